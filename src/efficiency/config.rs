//! What one of our curves renders: the estimator, the backend, the sampler and adaptive
//! sampling, and the one function that turns the last two into render settings.

use crate::api::RenderSettings;
use crate::integrator::Integrator;
use crate::render::Backend;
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

// SAMPLER-HOOK: the sampler and adaptive sampling of a configuration reach the render
// settings here, and only here. This build has the independent sampler alone; when
// `RenderSettings` gains its sampler and adaptive settings, set them in the match below.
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
    match sampler {
        "independent" => Ok(settings),
        other => Err(format!("sampler {other:?} is not available in this build")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_independent_sampler_exists_in_this_build() {
        let s = RenderSettings::new(8, 8);
        assert!(apply_sampler(s.clone(), "independent", None).is_ok());
        let e = apply_sampler(s.clone(), "sobol", None).unwrap_err();
        assert!(e.contains("not available in this build"), "{e}");
        let e = apply_sampler(s, "independent", Some(0.01)).unwrap_err();
        assert!(e.contains("not available in this build"), "{e}");
    }
}
