//! The converged image each configuration's error is measured against, and its own noise:
//! the relMSE floor it adds to every measured error (mean over pixels and channels of the
//! variance of its mean / (r² + 0.01)). A threshold near the floor cannot be timed honestly.

use super::config::integrator_name;
use super::scenes::{BenchScene, ReferencePlan};
use crate::api::{RenderSettings, Renderer};
use crate::film::stats::{self, Variance};
use crate::film::Film;
use crate::integrator::MaxDepth;
use crate::render::Backend;
use crate::scene::Scene;
use crate::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The seed of our references: unlike the configurations' seeds, so that their noise is
/// independent of the reference's.
pub const REFERENCE_SEED: u32 = 1_000_003;

/// Batches of our references: the variance of their mean comes from their spread.
const BATCHES: u32 = 16;

/// A reference and what it is.
#[derive(Clone, Debug, Serialize)]
pub struct Reference {
    /// The image.
    #[serde(skip)]
    pub film: Film,
    /// Where it came from, in words.
    pub source: String,
    /// The file it was read from or cached in.
    pub file: PathBuf,
    /// Its relMSE floor: the relMSE its own noise adds to every measured one.
    pub floor: f64,
}

impl Reference {
    /// Whether `threshold` is too close to the floor to be timed honestly (under 10 floors:
    /// the floor is then over a tenth of the measured error).
    pub fn too_noisy_for(&self, threshold: f64) -> bool {
        threshold < 10.0 * self.floor
    }
}

/// The relMSE floor of a reference `r` with the variance `var` of its mean.
pub fn floor(r: &Film, var: &Variance) -> f64 {
    let f = stats::expected_relative_mse(r, var, None);
    (f[0] + f[1] + f[2]) / 3.0
}

/// The reference of `s` at `size`², max depth `max_depth`: a Mitsuba image of the repository
/// box-downsampled where the plan has one and the settings match it, else ours from the cache
/// under `cache` or rendered into it (on Vulkan where a device opens, else on the CPU).
pub fn obtain(
    s: &BenchScene,
    scene: &Scene,
    size: u32,
    max_depth: MaxDepth,
    cache: &Path,
    log: &dyn Fn(&str),
) -> Result<Reference> {
    let (integrator, spp) = match &s.reference {
        ReferencePlan::Mitsuba { exr, spp } => {
            if max_depth == MaxDepth::Bounded(8) && size > 0 && 256 % size == 0 {
                return mitsuba(exr, *spp, 256 / size);
            }
            (crate::integrator::Integrator::Bdpt, 1024)
        }
        ReferencePlan::Ours { integrator, spp } => (*integrator, *spp),
    };
    let fingerprint = scene.fingerprint();
    let depth = max_depth.signed();
    let stem = format!(
        "ref_{}_{size}x{size}_d{depth}_{}_{spp}spp_seed{REFERENCE_SEED}_{}",
        s.name,
        integrator_name(integrator),
        &fingerprint[..12.min(fingerprint.len())]
    );
    let file = cache.join(format!("{stem}.exr"));
    let var_file = cache.join(format!("{stem}_var.exr"));
    let source = format!(
        "pathwave {} {spp} spp in {BATCHES} batches, seed {REFERENCE_SEED}",
        integrator_name(integrator)
    );
    if file.is_file() && var_file.is_file() {
        let film = Film::load_exr(&file)?;
        let var = Variance::load(&var_file)?;
        return Ok(Reference {
            floor: floor(&film, &var),
            film,
            source: format!("{source} (cached)"),
            file,
        });
    }
    std::fs::create_dir_all(cache).map_err(|cause| Error::Write {
        path: cache.to_path_buf(),
        cause,
    })?;
    let mut renderer = Renderer::new(scene, Backend::Auto)?;
    let backend = super::config::backend_name(renderer.backend());
    log(&format!(
        "{}: rendering the reference once ({source}, on {backend}; cached as {})",
        s.name,
        file.display()
    ));
    let settings = RenderSettings::new(size, size)
        .integrator(integrator)
        .spp(spp)
        .max_depth(max_depth)
        .seed(REFERENCE_SEED);
    let (render, var) = renderer.render_batches(&settings, BATCHES, &|_| {})?;
    render.film.save(&file, 0.0)?;
    var.film.save_variance(&var_file, BATCHES)?;
    Ok(Reference {
        floor: floor(&render.film, &var),
        film: render.film,
        source: format!("{source}, on {backend}, {:.0} s", render.seconds),
        file,
    })
}

/// A Mitsuba reference `exr` with its `_var.exr`, downsampled by `factor` (the mean of
/// factor² pixels of a box-filtered image is the pixel at the lower resolution; the variance
/// of that mean is their mean variance / factor²).
fn mitsuba(exr: &Path, spp: u32, factor: u32) -> Result<Reference> {
    let film = Film::load_exr(exr)?;
    let stem = exr.file_stem().unwrap_or_default().to_string_lossy();
    let var = Variance::load(&exr.with_file_name(format!("{stem}_var.exr")))?;
    if (film.width, film.height) != (256, 256) {
        return Err(Error::Settings(format!(
            "{}: the reference is {}x{}, not 256x256",
            exr.display(),
            film.width,
            film.height
        )));
    }
    let mut v = var.film.downsample(factor);
    v.scale(1.0 / (factor * factor) as f32);
    let film = film.downsample(factor);
    let var = Variance {
        film: v,
        batches: var.batches,
    };
    Ok(Reference {
        floor: floor(&film, &var),
        film,
        source: format!(
            "Mitsuba 3 path, {spp} spp at 256x256{}",
            if factor > 1 {
                format!(", box-downsampled {factor}x")
            } else {
                String::new()
            }
        ),
        file: exr.to_path_buf(),
    })
}
