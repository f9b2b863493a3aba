//! What one of our curves renders: the estimator, the backend, the sampler and adaptive
//! sampling, and the one function that turns the last two into render settings.

use crate::api::RenderSettings;
use crate::integrator::Integrator;
use crate::render::Backend;
use crate::sampling::SamplerKind;
use serde::Serialize;

/// One of our configurations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Configuration {
    /// The estimator.
    pub integrator: Integrator,
    /// `Cpu` or `Vulkan`.
    pub backend: Backend,
    /// The sampler's name ("independent", "sobol", "zsobol"; `apply_sampler` says which exist),
    /// or `ADAPTIVE`.
    pub sampler: String,
}

impl Configuration {
    /// "bdpt vulkan independent".
    pub fn label(&self) -> String {
        format!(
            "{} {} {}",
            integrator_name(self.integrator),
            backend_name(self.backend),
            self.sampler
        )
    }
}

/// "path", "light", "bdpt", "vcm", "bpm" or "ppm".
pub fn integrator_name(i: Integrator) -> &'static str {
    i.name()
}

/// "cpu", "vulkan" or "auto".
pub fn backend_name(b: Backend) -> &'static str {
    match b {
        Backend::Cpu => "cpu",
        Backend::Vulkan => "vulkan",
        Backend::Auto => "auto",
    }
}

/// zsobol's budget in a curve: a curve resumes its render at doubling sample counts, so every
/// checkpoint's samples must be a prefix of one layout (each pixel's first 2^j samples are then
/// an aligned block of its 2^16, a net); a budget that followed the checkpoints would lay each
/// doubling out anew.
pub const CURVE_SAMPLER_BUDGET: u32 = 1 << 16;

/// The configuration that samples adaptively: sobol's numbers, a curve over thresholds
/// (`ADAPTIVE_THRESHOLDS`), each a render of its own.
pub const ADAPTIVE: &str = "adaptive";
/// Adaptive curves' thresholds, from coarse to fine (each 1/√2 of the last: the time of a
/// render grows about as 1 / threshold).
pub const ADAPTIVE_THRESHOLDS: [f32; 13] = [
    0.4, 0.28, 0.2, 0.14, 0.1, 0.07, 0.05, 0.035, 0.025, 0.018, 0.0125, 0.009, 0.006,
];
/// The samples every pixel of an adaptive curve's render takes before the first decision.
pub const ADAPTIVE_MIN_SPP: u32 = 8;
/// The most samples a pixel of an adaptive curve's render takes.
pub const ADAPTIVE_MAX_SPP: u32 = 4096;

// A configuration's sampler and adaptive sampling reach the render settings here, and only
// here.
/// `settings` with `sampler` (or `ADAPTIVE`, at its coarsest threshold), or why this build
/// cannot render it.
pub fn apply_sampler(
    settings: RenderSettings,
    sampler: &str,
) -> std::result::Result<RenderSettings, String> {
    if sampler == ADAPTIVE {
        return Ok(settings
            .sampler(SamplerKind::Sobol)
            .spp(ADAPTIVE_MAX_SPP)
            .adaptive(ADAPTIVE_THRESHOLDS[0])
            .adaptive_min_spp(ADAPTIVE_MIN_SPP));
    }
    match SamplerKind::ALL.iter().find(|k| k.name() == sampler) {
        Some(&kind) => Ok(settings.sampler(kind).sampler_budget(CURVE_SAMPLER_BUDGET)),
        None => Err(format!(
            "sampler {sampler:?} is not available in this build"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sampler_and_adaptive_sampling_apply() {
        let s = RenderSettings::new(8, 8);
        for kind in SamplerKind::ALL {
            let applied = apply_sampler(s.clone(), kind.name()).unwrap();
            assert_eq!(applied.sampler, kind);
            assert_eq!(applied.adaptive, None);
        }
        let e = apply_sampler(s.clone(), "halton").unwrap_err();
        assert!(e.contains("not available in this build"), "{e}");
        let a = apply_sampler(s, ADAPTIVE).unwrap();
        assert_eq!(a.adaptive, Some(ADAPTIVE_THRESHOLDS[0]));
        assert_eq!(a.samples, 0..ADAPTIVE_MAX_SPP);
    }
}
