//! `pathwave explain`: one camera sample's paths, as the path integral sees them. The CPU
//! reference replays sample I of pixel (x, y) with the numbers a render draws for it (the
//! wavefront draws the same), watched step by step (`reference::watch`); every path the sample
//! builds is then written out term by term: its vertices, each segment's density as sampled and
//! its conversion to the area measure, p_A(x_{i+1}) = p⊥(x_i → x_{i+1}) · G(x_i ↔ x_{i+1}),
//! f(x̄) = W_e · ∏ G · ∏ f_s · L_e and p(x̄) = ∏ p_A factor by factor, the MIS weight against
//! every strategy that makes the same path, and the contribution w · f / p.
//!
//! Conventions (the renderer's): the cosine at a segment's sending vertex is over its shading
//! normal (the BSDF's projected solid angle), the one at its receiving vertex over the
//! geometric normal (the area measure there); a delta lobe's f_s and density share a Dirac δ,
//! which cancels, so each is written without it; a vertex at infinity (the environment) has
//! no area measure, and its segment's density stays in solid angle. Every estimator: path
//! tracing (`path`), light tracing (`light`: the light path of that pixel's sample, whose camera
//! connections splat wherever they project), bdpt (`bdpt`: both subpaths and every strategy
//! that added something) and vertex merging (`vcm`: its iteration rebuilt, and the merges).

mod bdpt;
pub mod draw;
mod light;
mod path;
mod terms;
mod text;
mod vcm;

use crate::bvh::Bvh;
use crate::render::{Integrator, RenderJob};
use crate::scene::Scene;
use crate::{Error, Result};
use serde::Serialize;

pub use text::{write_text, write_top};

/// The format `Explanation::format` names.
pub const FORMAT: &str = "pathwave-explain/1";

/// Where the sample is: the pixel and the sample index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Target {
    /// The pixel, (x, y) from the top left.
    pub pixel: (u32, u32),
    /// The sample index, below the render's sample count.
    pub sample: u32,
}

/// One sample explained.
#[derive(Clone, Debug, Serialize)]
pub struct Explanation {
    /// `FORMAT`.
    pub format: &'static str,
    /// The estimator (`path`, `light`, `bdpt`, `vcm`, `bpm`, `ppm`).
    pub integrator: &'static str,
    /// The pixel, x and y.
    pub pixel: [u32; 2],
    /// The sample index, and the render's sample count.
    pub sample: u32,
    /// See `sample`.
    pub spp: u32,
    /// The render's seed.
    pub seed: u32,
    /// The longest path, in segments.
    pub max_depth: u32,
    /// Where in the pixel the camera ray went (pixels, from the top left; none for light
    /// tracing, whose path starts at a light).
    pub film_position: Option<[f32; 2]>,
    /// Vertex merging (`vcm`, `bpm`, `ppm`): the iteration's radius r_i and its light paths
    /// N_L, by which a merge's estimate is divided (π r_i² N_L).
    pub merging: Option<MergeIteration>,
    /// Every vertex the sample made, x0 the camera; emitter samples after the camera path's.
    pub vertices: Vec<Vertex>,
    /// Every path the sample built that adds to the pixel, in the order the tracer added them.
    pub paths: Vec<PathTerm>,
    /// The sum of the paths' contributions: the sample's value in the pixel (light tracing:
    /// the sum of its splats, wherever they land, before the film's 1 / spp; the bidirectional
    /// estimators: of its paths with t ≥ 2, which the pixel holds beside the splats that land
    /// in it).
    pub contribution: [f32; 3],
}

impl Explanation {
    /// The explanation of `target` in a render with `job`, by the tracer `integrator`.
    fn new(
        job: &RenderJob,
        target: Target,
        integrator: &'static str,
        film_position: Option<[f32; 2]>,
        vertices: Vec<Vertex>,
        paths: Vec<PathTerm>,
        contribution: [f32; 3],
    ) -> Explanation {
        Explanation {
            format: FORMAT,
            integrator,
            pixel: [target.pixel.0, target.pixel.1],
            sample: target.sample,
            spp: job.first_sample + job.spp,
            seed: job.seed,
            max_depth: job.max_depth,
            film_position,
            merging: None,
            vertices,
            paths,
            contribution,
        }
    }
}

/// What a merge's estimate is divided by: π r² N_L.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct MergeIteration {
    /// The iteration's merge radius r_i.
    pub radius: f32,
    /// The iteration's light paths N_L.
    pub light_paths: u32,
}

/// A vertex of the sample.
#[derive(Clone, Debug, Serialize)]
pub struct Vertex {
    /// Its name: x0 … on the camera path, y_i for the emitter sample taken from x_i.
    pub name: String,
    /// `camera`, `surface`, `emitter` (a surface that emits), `environment`, `punctual`.
    pub kind: &'static str,
    /// The position; for the environment the unit direction towards it.
    pub position: [f32; 3],
    /// The geometric normal, on the side the path arrived from (surfaces and area emitters).
    pub geometric_normal: Option<[f32; 3]>,
    /// The shading normal (surfaces).
    pub shading_normal: Option<[f32; 3]>,
    /// The material's name (surfaces).
    pub material: Option<String>,
    /// How the camera path left it: `scattering` (a non-delta lobe), `delta reflection`,
    /// `delta transmission`; none where it ended.
    pub lobe: Option<&'static str>,
}

/// A segment x_i → x_{i+1} of a path, as it was sampled and in the area measure.
#[derive(Clone, Debug, Serialize)]
pub struct Segment {
    /// The vertices' names.
    pub from: String,
    /// See `from`.
    pub to: String,
    /// The side that sampled it: `camera` (the camera path or subpath), `light` (the light
    /// path or subpath), `connection` (an emitter sample, a shadow ray or the pinhole joining
    /// the two), `merge` (a light vertex taken as the camera vertex near it).
    pub subpath: &'static str,
    /// What sampled the receiving vertex: `camera` (the pixel's ray), `bsdf`, `emission`,
    /// `emitter` (an emitter sample); `connection` and `merge`: nothing did.
    pub sampled_by: &'static str,
    /// A delta lobe sampled it: `pdf_solid_angle` is the probability of choosing the lobe,
    /// whose δ f_s shares (and so cancels).
    pub delta: bool,
    /// The density of the direction, per steradian (for a delta lobe, the lobe's probability;
    /// for an emitter sample, the density of the point, see `pdf_area`).
    pub pdf_solid_angle: f32,
    /// The same per projected solid angle at the sender: pdf_solid_angle / cos_from.
    pub pdf_projected: f32,
    /// |cos| at the sender, over its shading normal (the camera: over its axis).
    pub cos_from: f32,
    /// |cos| at the receiver, over its geometric normal (1 at infinity).
    pub cos_to: f32,
    /// The segment's length (none at infinity).
    pub distance: Option<f32>,
    /// G(x_i ↔ x_{i+1}) = cos_from · cos_to / d² (cos_from at infinity).
    pub g: f32,
    /// The receiver's density in the area measure, pdf_projected · G (in solid angle at
    /// infinity; a punctual light's: the probability of choosing it).
    pub pdf_area: f32,
    /// The measure `pdf_area` is in: `area`, `solid angle`, `discrete`; `connection` (a shadow
    /// ray, or the connection to the pinhole: nothing sampled it, no density) and `merge` (a
    /// light vertex taken as the camera vertex near it: the kernel 1 / (π r² N_L) stands for
    /// its density).
    pub measure: &'static str,
}

/// A named factor of f or of p.
#[derive(Clone, Debug, Serialize)]
pub struct Factor {
    /// What it is, as `f_s(x1)`, `G(x0 ↔ x1)`, `p_A(x2)`.
    pub name: String,
    /// Its value per channel (the same three for a scalar).
    pub value: [f32; 3],
}

/// One path the sample built and what it adds.
#[derive(Clone, Debug, Serialize)]
pub struct PathTerm {
    /// The strategy that made it (`strategy_name`): `bsdf sampling` (the camera path found
    /// the emitter), `next-event estimation` (an emitter sample connected to the camera
    /// path's last vertex), `light tracing` (a light vertex connected to the pinhole),
    /// `connection` (a light and a camera vertex joined by a shadow ray), `merge`.
    pub strategy: String,
    /// The light vertices it takes, s (bdpt's notation; light tracing's camera connection
    /// from y_i is s = i + 1, t = 1; next-event estimation s = 1; the emitter found s = 0).
    pub s: u32,
    /// The camera vertices it takes, t, x0 included.
    pub t: u32,
    /// A merge: light vertex y_{s-1} taken as camera vertex x_{t-1}, within the radius (the
    /// path has s + t − 2 segments; a connection's has s + t − 1).
    pub merge: bool,
    /// Its vertices' names, from the camera (from the light for t = 1, as light tracing writes
    /// them; a merge lists its light vertex y_{s-1} after the camera vertex it merged into).
    pub vertices: Vec<String>,
    /// Its segments, in the order of `vertices`.
    pub segments: Vec<Segment>,
    /// f(x̄)'s factors, camera first.
    pub f_factors: Vec<Factor>,
    /// Their product.
    pub f: [f32; 3],
    /// p(x̄)'s factors: each vertex's area density, and each Russian roulette survived.
    pub p_factors: Vec<Factor>,
    /// Their product.
    pub p: f32,
    /// f / p from the factors.
    pub f_over_p: [f32; 3],
    /// The MIS weight the tracer gave it (`mis[0].weight` is the same weight recomputed
    /// from the path's vertices).
    pub weight: f32,
    /// The MIS weights of the strategies that make this path: this one first.
    pub mis: Vec<StrategyWeight>,
    /// Their sum (1 where more than one could).
    pub weights_sum: f32,
    /// weight · f / p as the tracer added it (its throughput, not the factors' product; light
    /// tracing: the splat, before the film's 1 / spp).
    pub contribution: [f32; 3],
    /// Light tracing: the pixel the path's camera connection splats to.
    pub splat_pixel: Option<[u32; 2]>,
}

/// A strategy that makes a path, with the path's density under it and its power-heuristic
/// weight.
#[derive(Clone, Debug, Serialize)]
pub struct StrategyWeight {
    /// Its name, as `PathTerm::strategy`.
    pub strategy: String,
    /// Its light vertices, as `PathTerm::s`.
    pub s: u32,
    /// Its camera vertices, as `PathTerm::t`.
    pub t: u32,
    /// A merge, as `PathTerm::merge`.
    pub merge: bool,
    /// The path's density under it, p_{s,t}(x̄), as the weights compare them: the product of
    /// the vertices' densities (area measure; solid angle at infinity) per pixel, Russian
    /// roulette left out and a delta lobe counted as 1; light tracing's (t = 1) times the N_L
    /// light paths that may land in the pixel (N_L = P by default); a merge's p_{s,t} times
    /// its vertex's density from the light side and π r² N_L. The weights are the power
    /// heuristic of these. Where two strategies differ in one vertex alone (path tracing), the
    /// common factors are left out.
    pub pdf: f32,
    /// Its weight.
    pub weight: f32,
}

/// The name of strategy (s, t): `merge`, or the connection's by what joins the subpaths.
pub fn strategy_name(s: u32, t: u32, merge: bool) -> &'static str {
    match (s, t, merge) {
        (_, _, true) => "merge",
        (0, _, _) => "bsdf sampling",
        (_, 1, _) => "light tracing",
        (1, _, _) => "next-event estimation",
        _ => "connection",
    }
}

impl StrategyWeight {
    /// Strategy (s, t) (or its merge) with density `pdf` and weight `weight`.
    pub fn new(s: u32, t: u32, merge: bool, pdf: f32, weight: f32) -> StrategyWeight {
        StrategyWeight {
            strategy: strategy_name(s, t, merge).to_string(),
            s,
            t,
            merge,
            pdf,
            weight,
        }
    }
}

/// Explains sample `target.sample` of pixel `target.pixel` of a render of `scene` with `job`.
pub fn explain(scene: &Scene, bvh: &Bvh, job: &RenderJob, target: Target) -> Result<Explanation> {
    let camera = &scene.camera;
    let (x, y) = target.pixel;
    if x >= camera.width || y >= camera.height {
        return Err(Error::Settings(format!(
            "pixel ({x}, {y}) is outside the {}×{} image",
            camera.width, camera.height
        )));
    }
    let end = job.first_sample + job.spp;
    if target.sample < job.first_sample || target.sample >= end {
        return Err(Error::Settings(format!(
            "sample {} is not one of the render's samples {}..{end}",
            target.sample, job.first_sample
        )));
    }
    match job.integrator {
        Integrator::Path => Ok(path::explain(scene, bvh, job, target)),
        Integrator::Light => Ok(light::explain(scene, bvh, job, target)),
        Integrator::Bdpt => Ok(bdpt::explain(scene, bvh, job, target)),
        Integrator::Vcm | Integrator::Bpm | Integrator::Ppm => {
            Ok(vcm::explain(scene, bvh, job, target))
        }
    }
}

/// One of a pixel's brightest paths (`top`): the sample that built it, and the path.
#[derive(Clone, Debug, Serialize)]
pub struct TopPath {
    /// The sample index.
    pub sample: u32,
    /// The path, as `Explanation::paths` has it.
    pub path: PathTerm,
}

/// A path's brightness: the mean of its contribution's channels.
fn brightness(p: &PathTerm) -> f32 {
    p.contribution.iter().sum::<f32>() / 3.0
}

/// The firefly hunt: of the paths that samples `first_sample .. first_sample + samples` of
/// `pixel` add to it, the `k` that contribute most (by the mean of their channels), brightest
/// first; and the sum of those paths' contributions over the samples. Light tracing's paths,
/// and the t = 1 strategies of the bidirectional estimators, splat into other pixels: they are
/// not the pixel's (and the pixel's splats from other samples are not in the sum).
pub fn top(
    scene: &Scene,
    bvh: &Bvh,
    job: &RenderJob,
    pixel: (u32, u32),
    samples: u32,
    k: usize,
) -> Result<(Vec<TopPath>, [f64; 3])> {
    if job.integrator == Integrator::Light {
        return Err(Error::Settings(
            "--top hunts the paths a pixel's samples add to it: a light tracing sample's paths \
             land in other pixels (use --integrator path or bdpt)"
                .into(),
        ));
    }
    let mut kept: Vec<TopPath> = Vec::new();
    let mut sum = [0.0f64; 3];
    let by_brightness =
        |a: &TopPath, b: &TopPath| brightness(&b.path).total_cmp(&brightness(&a.path));
    for sample in job.first_sample..job.first_sample.saturating_add(samples) {
        let e = explain(scene, bvh, job, Target { pixel, sample })?;
        for (s, c) in sum.iter_mut().zip(e.contribution) {
            *s += c as f64;
        }
        let own = e.paths.into_iter().filter(|p| p.splat_pixel.is_none());
        kept.extend(own.map(|path| TopPath { sample, path }));
        // Keep a few more than asked for between sorts, so that the sort stays rare.
        if kept.len() > 4 * k + 64 {
            kept.sort_by(by_brightness);
            kept.truncate(k);
        }
    }
    kept.sort_by(by_brightness);
    kept.truncate(k);
    Ok((kept, sum))
}
