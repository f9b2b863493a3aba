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
    /// The sampler's name ("independent", "sobol", "zsobol"; `apply_sampler` says which exist).
    pub sampler: String,
    /// Adaptive sampling's threshold, where asked for.
    pub adaptive: Option<f32>,
}

impl Configuration {
    /// "bdpt vulkan independent" (with ", adaptive T" where set).
    pub fn label(&self) -> String {
        let mut s = format!(
            "{} {} {}",
            integrator_name(self.integrator),
            backend_name(self.backend),
            self.sampler
        );
        if let Some(t) = self.adaptive {
            s += &format!(" adaptive {t}");
        }
        s
    }
}

/// "path", "light" or "bdpt".
pub fn integrator_name(i: Integrator) -> &'static str {
    match i {
        Integrator::Path => "path",
        Integrator::Light => "light",
        Integrator::Bdpt => "bdpt",
    }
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

// The sampler and adaptive sampling of a configuration reach the render settings here, and
// only here. Adaptive sampling is not built yet (issue 36).
/// `settings` with `sampler` and `adaptive`, or why this build cannot render them.
pub fn apply_sampler(
    settings: RenderSettings,
    sampler: &str,
    adaptive: Option<f32>,
) -> std::result::Result<RenderSettings, String> {
    if let Some(t) = adaptive {
        return Err(format!(
            "adaptive sampling (threshold {t}) is not available in this build"
        ));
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
    fn every_sampler_applies_and_adaptive_sampling_is_refused() {
        let s = RenderSettings::new(8, 8);
        for kind in SamplerKind::ALL {
            let applied = apply_sampler(s.clone(), kind.name(), None).unwrap();
            assert_eq!(applied.sampler, kind);
        }
        let e = apply_sampler(s.clone(), "halton", None).unwrap_err();
        assert!(e.contains("not available in this build"), "{e}");
        let e = apply_sampler(s, "independent", Some(0.01)).unwrap_err();
        assert!(e.contains("not available in this build"), "{e}");
    }
}
