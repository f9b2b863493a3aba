//! The library's front door: load a scene, make a renderer for a backend once, and render it
//! as often as needed with settings built step by step: whole, in steps (checkpoints, a time
//! limit, a cancel), in batches with the variance of their mean, or timed.
//!
//! ```no_run
//! use pathwave::{Backend, MaxDepth, RenderSettings, Renderer, Scene};
//!
//! let scene = Scene::load("scenes/cornell.gltf")?;
//! let mut renderer = Renderer::new(&scene, Backend::Auto)?;
//! let settings = RenderSettings::new(256, 256).spp(64).max_depth(MaxDepth::Bounded(8));
//! let render = renderer.render(&settings)?;
//! render.film.save("cornell.exr".as_ref(), 0.0)?;
//! # Ok::<(), pathwave::Error>(())
//! ```

mod kept;
mod renderer;
mod settings;

pub use crate::bench::BenchReport;
pub use crate::gpu::compile::Compile;
pub use crate::gpu::DeviceInfo;
pub use crate::progressive::{Ending, State as Progress};
pub use crate::render::StrategyFilms;
pub use renderer::{BenchSweep, Render, Renderer, SetUp, Steps};
pub use settings::RenderSettings;

use crate::film::stats::{self, Bounds, Comparison, Variance};
use crate::film::Film;
use crate::warning::{Warning, WarningKind};
use crate::{Error, Result};

/// The Vulkan devices there are, with the limits that matter to the wavefront.
pub fn devices() -> Result<Vec<DeviceInfo>> {
    crate::gpu::list_devices()
}

/// With `strict`, the first warning as an error.
fn check_strict(settings: &RenderSettings, warnings: &[Warning]) -> Result<()> {
    match warnings.first() {
        Some(w) if settings.strict => Err(Error::Strict(w.clone())),
        _ => Ok(()),
    }
}

/// What a finished render warns of: samples dropped, and film adds that saturated.
pub fn render_warnings(invalid_samples: u64, saturated: u64) -> Vec<Warning> {
    let mut out = Vec::new();
    if invalid_samples > 0 {
        out.push(Warning::new(
            WarningKind::InvalidSamples,
            format!("{invalid_samples} samples gave a non-finite value and were dropped"),
        ));
    }
    if saturated > 0 {
        out.push(Warning::new(
            WarningKind::FilmSaturated,
            format!(
                "{saturated} film adds passed the fixed-point range (one sample's value 2^31, a \
                 pixel's sum over its samples 2^32) and were clamped or wrapped: the image is \
                 wrong where they landed: render fewer samples per pixel, or scale the scene's \
                 emission down"
            ),
        ));
    }
    out
}

/// Compares image `a` with reference `b`, channel by channel (ratio of means, worst 16×16
/// block, relative MSE, and the per-pixel z-test where `b_variance` is given), and holds the
/// figures to `bounds` (`Comparison::failures`). An error for images of different sizes.
pub fn compare(
    a: &Film,
    b: &Film,
    b_variance: Option<&Variance>,
    bounds: &Bounds,
) -> Result<(Comparison, Vec<String>)> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Settings(format!(
            "image sizes differ: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let alpha = bounds.alpha.unwrap_or(0.01);
    let c = stats::compare_with(a, b, None, b_variance, alpha);
    let failures = c.failures(bounds);
    Ok((c, failures))
}
