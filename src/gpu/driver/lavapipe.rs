//! lavapipe, Mesa's Vulkan on the CPU (its driver name is llvmpipe): where it differs from a
//! GPU, and the settings it reads.
//!
//! It LLVM-compiles each pipeline at its first dispatch, on the queue thread of its device, and
//! writes what it compiled to Mesa's shader disk cache, which a second device can fill for it
//! (`compile_helper`). It runs a dispatch's workgroups on `LP_NUM_THREADS` threads (one per
//! core by default), each running a subgroup's 8 lanes in lockstep: the queue stages may claim
//! their items there.
//!
//! How hard LLVM optimises (`Compile`): a small render spends most of its time in LLVM, and
//! LLVM without its optimisation passes (`GALLIVM_PERF=nopt`) compiles in about half the time
//! kernels that run about 2.2x slower (BENCHMARKS.md, "Time to a first image"). The kernels
//! compute the same bits either way: llvmpipe allows no fast-math, and tests/first_image.rs
//! checks the sums. The quick compile also makes llvmpipe's vectors 128 bits wide
//! (`LP_NATIVE_VECTOR_WIDTH`; 256 on this machine otherwise): LLVM compiles the narrower kernels
//! in about 60% of the time (bdpt's first image 2.38-2.47 s cold against 3.99-4.05 s), the same
//! bits again; with both, the kernels run about 3x slower than optimised ones (0.46-0.49
//! against 1.35-1.47 M samples/s on the Cornell box).
//!
//! lavapipe reads these variables once, when the driver loads, so the choice is made for the
//! process before its first device. llvmpipe's disk cache keys its entries by `GALLIVM_PERF`
//! but not by the vector width, so the quick kernels get a Mesa shader cache of their own
//! (`pathwave-lp128` under the one Mesa would use): a 256-bit process never loads a 128-bit
//! kernel. Other drivers ignore the flags (and cache quick renders' shaders there too).

use super::Profile;
use std::path::{Path, PathBuf};

/// lavapipe's profile.
pub struct Lavapipe;

impl Profile for Lavapipe {
    fn compiles_at_first_dispatch(&self) -> bool {
        true
    }

    /// Mesa's shader disk cache is on and its folder writable: the hand-over goes through it.
    fn compile_helper(&self) -> bool {
        let writable = |dir: PathBuf| {
            std::fs::create_dir_all(&dir).is_ok()
                && std::fs::metadata(&dir).is_ok_and(|m| !m.permissions().readonly())
        };
        let cache_off = std::env::var("MESA_SHADER_CACHE_DISABLE")
            .is_ok_and(|v| matches!(v.to_lowercase().as_str(), "1" | "true" | "yes"));
        !cache_off && mesa_cache_base().is_some_and(writable)
    }

    /// One workgroup per lavapipe thread: a group more than it has threads finds the queue
    /// used up and returns at once.
    fn claiming_groups(&self) -> Option<u32> {
        let threads = std::env::var("LP_NUM_THREADS")
            .ok()
            .and_then(|v| v.parse::<u32>().ok())
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get() as u32));
        Some(threads.max(1))
    }
}

/// The environment that changes llvmpipe's code or the place of Mesa's cache: what a kernel's
/// key in the list of compiled kernels holds besides its SPIR-V (`compile_helper`).
pub const CACHE_ENV: [&str; 5] = [
    "GALLIVM_PERF",
    "LP_NATIVE_VECTOR_WIDTH",
    "MESA_SHADER_CACHE_DIR",
    "XDG_CACHE_HOME",
    "HOME",
];

/// Sets `GALLIVM_PERF` (and the vector width, with a Mesa cache of its own) for quick kernels;
/// a `GALLIVM_PERF` or `LP_NATIVE_VECTOR_WIDTH` the user set stays as it is. Returns whether
/// the kernels compile quickly. See `driver::request_compile`.
pub fn request_compile(quick: bool) -> bool {
    if let Some(flags) = std::env::var_os("GALLIVM_PERF") {
        return flags.to_string_lossy().contains("nopt");
    }
    if quick {
        std::env::set_var("GALLIVM_PERF", "nopt");
        if std::env::var_os("LP_NATIVE_VECTOR_WIDTH").is_none() {
            if let Some(dir) = narrow_cache_dir() {
                // Mesa makes the cache's own folder but not its parents: on a machine with no
                // ~/.cache yet it would compile every kernel of every process again.
                let _ = std::fs::create_dir_all(&dir);
                std::env::set_var("MESA_SHADER_CACHE_DIR", dir);
                std::env::set_var("LP_NATIVE_VECTOR_WIDTH", "128");
            }
        }
    }
    quick
}

/// The Mesa shader cache of the 128-bit kernels: `pathwave-lp128` in the folder Mesa would put
/// its cache in (`mesa_cache_base`); None where there is none (the vectors then stay as they
/// are).
fn narrow_cache_dir() -> Option<PathBuf> {
    Some(mesa_cache_base()?.join("pathwave-lp128"))
}

/// The folder Mesa puts its shader cache in: `MESA_SHADER_CACHE_DIR`, else `XDG_CACHE_HOME`,
/// else `~/.cache`.
pub fn mesa_cache_base() -> Option<PathBuf> {
    let var = |name| std::env::var_os(name).filter(|v| !v.is_empty());
    var("MESA_SHADER_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME"))
        .map(PathBuf::from)
        .or_else(|| var("HOME").map(|h| Path::new(&h).join(".cache")))
}
