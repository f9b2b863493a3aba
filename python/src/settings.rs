//! The keyword arguments of `Renderer.render`, checked and turned into the library's
//! settings: every bad one is a `ValueError` that names it.

use crate::errors::bad_arg;
use pathwave::film::part::Aov;
use pathwave::{Integrator, MaxDepth, RenderSettings, SamplerKind};
use pyo3::prelude::*;
use std::ops::Range;
use std::path::PathBuf;

/// The image side and spp limit of a Python int: pathwave counts in u32.
fn positive_u32(name: &str, v: i64) -> PyResult<u32> {
    if v < 1 {
        return Err(bad_arg(name, format!("must be at least 1 (got {v})")));
    }
    u32::try_from(v).map_err(|_| bad_arg(name, format!("{v} is too large")))
}

pub fn integrator(name: &str) -> PyResult<Integrator> {
    match name {
        "path" => Ok(Integrator::Path),
        "light" => Ok(Integrator::Light),
        "bdpt" => Ok(Integrator::Bdpt),
        "vcm" => Ok(Integrator::Vcm),
        "bpm" => Ok(Integrator::Bpm),
        "ppm" => Ok(Integrator::Ppm),
        _ => Err(bad_arg(
            "integrator",
            format!("unknown integrator '{name}' (path, light, bdpt, vcm, bpm or ppm)"),
        )),
    }
}

fn sampler(name: &str) -> PyResult<SamplerKind> {
    match name {
        "independent" => Ok(SamplerKind::Independent),
        "sobol" => Ok(SamplerKind::Sobol),
        "zsobol" => Ok(SamplerKind::ZSobol),
        _ => Err(bad_arg(
            "sampler",
            format!("unknown sampler '{name}' (independent, sobol or zsobol)"),
        )),
    }
}

pub fn aov(name: &str) -> PyResult<Aov> {
    match name {
        "albedo" => Ok(Aov::Albedo),
        "normal" => Ok(Aov::Normal),
        "depth" => Ok(Aov::Depth),
        _ => Err(bad_arg(
            "aovs",
            format!("unknown AOV '{name}' (albedo, normal or depth)"),
        )),
    }
}

/// `samples`: a Python `range` with step 1, or a (start, end) pair, start < end.
fn sample_range(v: &Bound<'_, PyAny>) -> PyResult<Range<u32>> {
    let bad = || {
        bad_arg(
            "samples",
            "give range(START, END) or (START, END) with 0 <= START < END",
        )
    };
    let (start, end, step): (i64, i64, i64) = match v.extract::<(i64, i64)>() {
        Ok((a, b)) => (a, b, 1),
        Err(_) => (
            v.getattr("start").map_err(|_| bad())?.extract()?,
            v.getattr("stop").map_err(|_| bad())?.extract()?,
            v.getattr("step").map_err(|_| bad())?.extract()?,
        ),
    };
    if step != 1 || start < 0 || start >= end || end > u32::MAX as i64 {
        return Err(bad());
    }
    Ok(start as u32..end as u32)
}

/// What lights the scene from infinity for one render (`environment=`, `background=`).
#[derive(Clone, Debug, PartialEq)]
pub enum Lights {
    /// The scene's own.
    Scene,
    /// A constant environment of this radiance (0: none).
    Radiance([f32; 3]),
    /// An equirectangular image, scaled and turned about +Y (degrees).
    Map(PathBuf, f32, f32),
}

/// `environment` (a radiance or an image file) or `background` (a colour), as the CLI's
/// `--environment` and `--background`.
pub fn lights(
    environment: Option<&Bound<'_, PyAny>>,
    background: Option<&Bound<'_, PyAny>>,
    scale: f64,
    rotation: f64,
) -> PyResult<Lights> {
    let non_negative = |name: &str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(v as f32)
        } else {
            Err(bad_arg(name, format!("{v} is not a non-negative radiance")))
        }
    };
    match (environment, background) {
        (Some(_), Some(_)) => Err(bad_arg(
            "background",
            "give environment or background, not both",
        )),
        (None, None) => Ok(Lights::Scene),
        (None, Some(b)) => {
            let rgb = match b.extract::<f64>() {
                Ok(v) => [v; 3],
                Err(_) => {
                    let t: (f64, f64, f64) = b.extract().map_err(|_| {
                        bad_arg(
                            "background",
                            "give (R, G, B) or one number, linear radiance",
                        )
                    })?;
                    [t.0, t.1, t.2]
                }
            };
            let mut out = [0.0f32; 3];
            for (o, v) in out.iter_mut().zip(rgb) {
                *o = non_negative("background", v)?;
            }
            Ok(Lights::Radiance(out))
        }
        (Some(e), None) => {
            if let Ok(v) = e.extract::<f64>() {
                return Ok(Lights::Radiance([non_negative("environment", v)?; 3]));
            }
            let path: PathBuf = e.extract().map_err(|_| {
                bad_arg(
                    "environment",
                    "give a radiance or the path of an .exr or .hdr image",
                )
            })?;
            if !(scale.is_finite() && rotation.is_finite()) {
                return Err(bad_arg(
                    "environment_scale",
                    "scale and rotation must be finite",
                ));
            }
            Ok(Lights::Map(path, scale as f32, rotation as f32))
        }
    }
}

/// The render's settings from `render`'s numeric keyword arguments.
pub struct Numbers {
    pub spp: i64,
    pub width: i64,
    pub height: i64,
    pub max_depth: i64,
    pub seed: i64,
    pub sampler_budget: Option<i64>,
    /// Vertex merging's first radius, α and light paths per iteration (vcm, bpm, ppm).
    pub merging: (Option<f64>, f64, Option<i64>),
}

/// Vertex merging's options from the keywords (`pathwave::Merging`).
fn merging(n: &Numbers) -> PyResult<pathwave::Merging> {
    let (radius, a, light_paths) = n.merging;
    let radius = match radius {
        Some(r) if r.is_finite() && r > 0.0 && (r as f32) > 0.0 => Some(r as f32),
        Some(r) => {
            return Err(bad_arg(
                "merge_radius",
                format!("must be a positive length (got {r})"),
            ))
        }
        None => None,
    };
    if !(a > 0.0 && a <= 1.0) {
        return Err(bad_arg(
            "merge_alpha",
            format!("must be in (0, 1] (got {a})"),
        ));
    }
    let light_paths = match light_paths {
        Some(l) => Some(positive_u32("light_paths", l)?),
        None => None,
    };
    Ok(pathwave::Merging {
        radius,
        alpha: a as f32,
        light_paths,
    })
}

/// The library's settings for `integrator` and the numbers, over `samples` where given
/// (else 0..spp), with zsobol's budget as the CLI sets it.
pub fn settings(
    integrator_name: &str,
    sampler_name: &str,
    n: &Numbers,
    samples: Option<&Bound<'_, PyAny>>,
    aovs: bool,
) -> PyResult<RenderSettings> {
    let integrator = integrator(integrator_name)?;
    let spp = positive_u32("spp", n.spp)?;
    let (width, height) = (
        positive_u32("width", n.width)?,
        positive_u32("height", n.height)?,
    );
    let max_depth = MaxDepth::from_signed(n.max_depth).ok_or_else(|| {
        bad_arg(
            "max_depth",
            format!(
                "must be at least 1, or -1 for unbounded (got {})",
                n.max_depth
            ),
        )
    })?;
    let seed = u32::try_from(n.seed)
        .map_err(|_| bad_arg("seed", format!("{} is not in 0..2^32", n.seed)))?;
    let range = match samples {
        Some(s) => sample_range(s)?,
        None => 0..spp,
    };
    let budget = match n.sampler_budget {
        Some(b) => positive_u32("sampler_budget", b)?,
        None if samples.is_some() => range.end,
        None => spp,
    };
    Ok(RenderSettings::new(width, height)
        .integrator(integrator)
        .samples(range)
        .max_depth(max_depth)
        .seed(seed)
        .sampler(sampler(sampler_name)?)
        .sampler_budget(budget)
        .merging(merging(n)?)
        .aovs(aovs))
}
