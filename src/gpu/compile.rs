//! How hard the driver optimises the kernels it compiles: a small render on lavapipe spends
//! most of its time in LLVM (each pipeline at its first dispatch), and LLVM without its
//! optimisation passes compiles in about half the time for kernels that run about 2.2x slower
//! (BENCHMARKS.md, "Time to a first image"). The kernels compute the same bits either way:
//! llvmpipe allows no fast-math, and tests/first_image.rs checks the sums.
//!
//! The quick compile also makes llvmpipe's vectors 128 bits wide (`LP_NATIVE_VECTOR_WIDTH`;
//! 256 on this machine otherwise): LLVM compiles the narrower kernels in about 60% of the time
//! (bdpt's first image 2.38-2.47 s cold against 3.99-4.05 s), the same bits again; with both,
//! the kernels run about 3x slower than optimised ones (0.46-0.49 against 1.35-1.47 M
//! samples/s on the Cornell box).
//!
//! lavapipe reads these variables once, when the driver loads, so the choice is made for the
//! process before its first device. llvmpipe's disk cache keys its entries by `GALLIVM_PERF`
//! but not by the vector width, so the quick kernels get a Mesa shader cache of their own
//! (`pathwave-lp128` under the one Mesa would use): a 256-bit process never loads a 128-bit
//! kernel. Other drivers ignore the two flags (and cache quick renders' shaders there too).

use serde::Serialize;

/// Renders with at most this many samples (pixels × spp) compile quickly under `Auto`. Cold
/// (nothing in Mesa's cache), the quick compile wins at 2^16 and 2^18 samples (Cornell path
/// 0.92 against 2.04 s and 1.37 against 2.22 s; bdpt 3.37 against 7.73 s and 6.24 against
/// 9.00 s); warm, its slower kernels lose (path 0.44 against 0.34 s and 0.87 against 0.54 s;
/// bdpt 1.55 against 1.03 s and 4.23 against 1.87 s). 2^17 keeps the warm loss small.
pub const QUICK_COMPILE_SAMPLES: u64 = 1 << 17;

/// How hard the driver optimises the kernels (`--compile`; lavapipe only, see the module
/// docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Compile {
    /// Quick for renders of at most 2^17 samples (pixels × spp), optimised above.
    #[default]
    Auto,
    /// LLVM without optimisation passes and with 128-bit vectors (lavapipe): about 40% of the
    /// compile time, kernels about 3x slower.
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
    /// device opens, with no other threads running (it sets environment variables). A
    /// `GALLIVM_PERF` or `LP_NATIVE_VECTOR_WIDTH` the user set stays as it is. Returns whether
    /// the kernels compile quickly.
    pub fn apply(self, samples: u64) -> bool {
        if let Some(flags) = std::env::var_os("GALLIVM_PERF") {
            return flags.to_string_lossy().contains("nopt");
        }
        let quick = self.quick(samples);
        if quick {
            std::env::set_var("GALLIVM_PERF", "nopt");
            if std::env::var_os("LP_NATIVE_VECTOR_WIDTH").is_none() {
                if let Some(dir) = narrow_cache_dir() {
                    std::env::set_var("MESA_SHADER_CACHE_DIR", dir);
                    std::env::set_var("LP_NATIVE_VECTOR_WIDTH", "128");
                }
            }
        }
        quick
    }
}

/// The Mesa shader cache of the 128-bit kernels: `pathwave-lp128` in the folder Mesa would put
/// its cache in (`mesa_cache_base`); None where there is none (the vectors then stay as they
/// are).
fn narrow_cache_dir() -> Option<std::path::PathBuf> {
    Some(mesa_cache_base()?.join("pathwave-lp128"))
}

/// The folder Mesa puts its shader cache in: `MESA_SHADER_CACHE_DIR`, else `XDG_CACHE_HOME`,
/// else `~/.cache`.
pub fn mesa_cache_base() -> Option<std::path::PathBuf> {
    let var = |name| std::env::var_os(name).filter(|v| !v.is_empty());
    var("MESA_SHADER_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME"))
        .map(std::path::PathBuf::from)
        .or_else(|| var("HOME").map(|h| std::path::Path::new(&h).join(".cache")))
}
