//! How hard the driver optimises the kernels it compiles: a small render on lavapipe spends
//! most of its time in LLVM (each pipeline at its first dispatch), and LLVM without its
//! optimisation passes compiles in about half the time for kernels that run about 2.2x slower
//! (BENCHMARKS.md, "Time to a first image"). The kernels compute the same bits either way:
//! llvmpipe allows no fast-math, and tests/first_image.rs checks the sums.
//!
//! lavapipe reads `GALLIVM_PERF` once, when the driver loads, so the choice is made for the
//! process before its first device; llvmpipe's disk cache keys its entries by these flags, so
//! quick and optimised kernels are cached apart. Other drivers ignore it.

use serde::Serialize;

/// Renders with at most this many samples (pixels × spp) compile quickly under `Auto`: below
/// it the quick compile saves more than its slower kernels cost, even with a warm cache.
pub const QUICK_COMPILE_SAMPLES: u64 = 1 << 18;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Compile {
    /// Quick for renders of at most 2^18 samples (pixels × spp), optimised above.
    #[default]
    Auto,
    /// LLVM without optimisation passes (lavapipe): about half the compile time, kernels about
    /// 2.2x slower.
    Quick,
    /// LLVM's optimisation passes (lavapipe): the fastest kernels.
    Optimised,
}

impl Compile {
    /// Whether a render of `samples` samples compiles quickly.
    pub fn quick(self, samples: u64) -> bool {
        match self {
            Compile::Auto => samples <= QUICK_COMPILE_SAMPLES,
            Compile::Quick => true,
            Compile::Optimised => false,
        }
    }

    /// Sets the process's choice for a render of `samples` samples; call it before the first
    /// device opens, with no other threads running (it sets an environment variable). A
    /// `GALLIVM_PERF` the user set stays as it is. Returns whether the kernels compile quickly.
    pub fn apply(self, samples: u64) -> bool {
        if let Some(flags) = std::env::var_os("GALLIVM_PERF") {
            return flags.to_string_lossy().contains("nopt");
        }
        let quick = self.quick(samples);
        if quick {
            std::env::set_var("GALLIVM_PERF", "nopt");
        }
        quick
    }
}
