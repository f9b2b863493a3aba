//! The conventions every backend shares: which estimator runs, how deep its paths go, where
//! Russian roulette starts, the layout of the random numbers each vertex draws, and the layout
//! of bdpt's strategies. The CPU reference and the wavefront (through its generated WGSL
//! prelude) read these one definitions, so the two draw the same numbers for the same path.

use serde::{Deserialize, Serialize};

/// The path sampling technique of a render.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Path tracing from the camera with next-event estimation and MIS.
    Path,
    /// Light tracing from the emitters, every vertex connected to the camera.
    Light,
    /// Bidirectional path tracing: every connection of a camera and a light subpath, with MIS.
    Bdpt,
    /// Vertex connection and merging (Georgiev et al. 2012): bdpt's connections and photon
    /// density estimation at every non-specular camera vertex, combined by MIS.
    Vcm,
    /// Bidirectional photon mapping: merging alone, at every non-specular camera vertex, with
    /// MIS over the merges.
    Bpm,
    /// Progressive photon mapping: merging at the first non-specular camera vertex only, no
    /// MIS.
    Ppm,
}

impl Integrator {
    /// Vertex merging: the estimators that trace light paths per iteration and merge with them.
    pub fn merges(self) -> bool {
        matches!(self, Integrator::Vcm | Integrator::Bpm | Integrator::Ppm)
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Path => "path",
            Integrator::Light => "light",
            Integrator::Bdpt => "bdpt",
            Integrator::Vcm => "vcm",
            Integrator::Bpm => "bpm",
            Integrator::Ppm => "ppm",
        }
    }
}

/// The options of vertex merging (`Integrator::merges`): the radius r_i of iteration i (from
/// 1: sample index + 1) is r_1 · i^((α−1)/2) (Knaus and Zwicker's progressive radius, as
/// SmallVCM's), so that the estimator is consistent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Merging {
    /// r_1, in scene units; None: `default_radius` of the scene and the image.
    pub radius: Option<f32>,
    /// α in (0, 1]: how fast the radius shrinks (1: never).
    pub alpha: f32,
    /// Light paths per iteration; None: one per pixel.
    pub light_paths: Option<u32>,
}

impl Default for Merging {
    fn default() -> Self {
        Merging {
            radius: None,
            alpha: 0.75,
            light_paths: None,
        }
    }
}

impl Merging {
    /// Why the options are no good, or None.
    pub fn invalid(&self) -> Option<String> {
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Some(format!(
                    "--merge-radius must be a positive length (got {r})"
                ));
            }
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Some(format!(
                "--merge-alpha must be in (0, 1] (got {})",
                self.alpha
            ));
        }
        if self.light_paths == Some(0) {
            return Some("--light-paths must be at least 1".into());
        }
        None
    }

    /// r_1 when none is given: one pixel's footprint at the distance `distance` from the camera
    /// to the centre of the scene's bounding sphere (`pixel_side`: a pixel's side on the image
    /// plane at distance 1), at most 0.05 × the sphere's radius. With one light path per pixel
    /// the footprint keeps the light vertices a merge gathers about the same at every
    /// resolution; SmallVCM's fixed 0.003 × the radius equals it at 512² on its Cornell box,
    /// and at 64² it was 7× smaller and 6× slower to relMSE 0.01 on caustic_mirror (BENCHMARKS.md,
    /// "Vertex merging on the wavefront"). A larger radius blurs the light more (the bias the
    /// shrinking radius removes): tests that hold vcm to bdpt within the noise give a small one.
    pub fn default_radius(scene_radius: f32, distance: f32, pixel_side: f32) -> f32 {
        (distance * pixel_side).min(0.05 * scene_radius)
    }

    /// The radius of the iteration of sample index `sample` (iteration `sample + 1`), from r_1.
    pub fn radius_at(&self, r1: f32, sample: u32) -> f32 {
        let i = sample as f64 + 1.0;
        let r = r1 as f64 * i.powf((self.alpha as f64 - 1.0) / 2.0);
        (r as f32).max(1e-7 * r1)
    }
}

/// `max_depth` as a u32 where it means no bound.
pub const UNBOUNDED: u32 = u32::MAX;

/// The longest path a render traces, in segments from the camera: 1 = emitters seen directly,
/// 2 = direct lighting (Mitsuba's `max_depth`; pbrt's `maxdepth` is one less).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MaxDepth {
    /// At most this many segments (at least 1).
    Bounded(u32),
    /// Paths end only by Russian roulette (the wavefront stops at `wavefront::MAX_BOUNCES`).
    Unbounded,
}

impl MaxDepth {
    /// The depth as the integrators take it: `UNBOUNDED` for no bound.
    pub fn segments(self) -> u32 {
        match self {
            MaxDepth::Bounded(n) => n,
            MaxDepth::Unbounded => UNBOUNDED,
        }
    }

    /// From the integrators' u32 (`UNBOUNDED` for no bound).
    pub fn from_segments(n: u32) -> MaxDepth {
        if n == UNBOUNDED {
            MaxDepth::Unbounded
        } else {
            MaxDepth::Bounded(n)
        }
    }

    /// From the command line's and the files' spelling: a count, or -1 for unbounded; None for
    /// 0 or another negative number.
    pub fn from_signed(n: i64) -> Option<MaxDepth> {
        match n {
            -1 => Some(MaxDepth::Unbounded),
            // Past u32, a bound no path reaches: the largest that is not `UNBOUNDED`'s spelling.
            n if n >= 1 => Some(MaxDepth::Bounded(n.min(UNBOUNDED as i64 - 1) as u32)),
            _ => None,
        }
    }

    /// As the stats and parts write it: the count, or -1 for unbounded.
    pub fn signed(self) -> i64 {
        match self {
            MaxDepth::Bounded(n) => n as i64,
            MaxDepth::Unbounded => -1,
        }
    }
}

/// Russian roulette starts once a path has this many segments (as Mitsuba's `rr_depth`).
pub const RR_DEPTH: u32 = 5;

/// A group of random numbers drawn at every vertex i of a subpath: group `stride · i + offset`
/// (four numbers each, `SampleStream::get4`), so that a technique reads the same group at the
/// same depth whatever else the path did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PerVertex {
    /// Groups between two vertices.
    pub stride: u32,
    /// The group of vertex 0 (may be negative where vertex 0 draws none).
    pub offset: i32,
}

impl PerVertex {
    /// The group at vertex `i`.
    pub const fn at(self, i: u32) -> u32 {
        self.stride.wrapping_mul(i).wrapping_add(self.offset as u32)
    }

    /// `fn NAME(i: u32) -> u32` computing the same group in WGSL (u32 wrapping, as here).
    pub fn wgsl(self, name: &str) -> String {
        let offset = match self.offset {
            o if o < 0 => format!(" - {}u", o.unsigned_abs()),
            o => format!(" + {o}u"),
        };
        format!(
            "fn {name}(i: u32) -> u32 {{\n    return {}u * i{offset};\n}}\n",
            self.stride
        )
    }
}

/// The [choice, u, v] an emitter is sampled with, from an emitter group [u, v, choice, ·]
/// (WGSL: `u.zxy`). The point's two numbers sit in a group's first two slots, the only pair
/// of a 4D Sobol' point that is stratified in two dimensions at every power of two.
pub fn emitter_u(u: [f32; 4]) -> [f32; 3] {
    [u[2], u[0], u[1]]
}

/// Random-number layout of a camera sample (path tracing, and bdpt's camera subpath).
pub mod path_dims {
    use super::PerVertex;
    /// [pixel jitter x, pixel jitter y, -, -]
    pub const CAMERA: u32 = 0;
    /// At vertex x_i (i ≥ 1): [emitter u, emitter v, emitter choice, roulette]
    pub const EMITTER: PerVertex = PerVertex {
        stride: 2,
        offset: -1,
    };
    /// At vertex x_i (i ≥ 1): [BSDF u, BSDF v, BSDF lobe, -]
    pub const BSDF: PerVertex = PerVertex {
        stride: 2,
        offset: 0,
    };
    /// The emitter group of vertex i.
    pub fn emitter(i: u32) -> u32 {
        EMITTER.at(i)
    }
    /// The BSDF group of vertex i.
    pub fn bsdf(i: u32) -> u32 {
        BSDF.at(i)
    }
}

/// Random-number layout of a light path (light tracing, and bdpt's light subpath above
/// `bdpt_dims::LIGHT_BASE`).
pub mod light_dims {
    use super::PerVertex;
    /// [position u, position v, emitter choice, emitting side]
    pub const EMITTER: u32 = 0;
    /// [direction u, direction v, -, -]
    pub const EMISSION_DIR: u32 = 1;
    /// At vertex y_i (i ≥ 1): [BSDF u, BSDF v, roulette, BSDF lobe]
    pub const BSDF: PerVertex = PerVertex {
        stride: 1,
        offset: 1,
    };
    /// The BSDF group of vertex i.
    pub fn bsdf(i: u32) -> u32 {
        BSDF.at(i)
    }
}

/// Random-number layout of a bdpt sample.
pub mod bdpt_dims {
    /// Light subpath groups are `light_dims` plus this (far above any camera group; the
    /// camera subpath uses `path_dims` unchanged).
    pub const LIGHT_BASE: u32 = 1 << 30;
}

/// A stored bdpt density of a segment sampled by a delta lobe. Both strategies that sample
/// such a segment draw it the same way, so its ratio in the weights is 1 (pbrt-v4's `remap0`);
/// a marker of its own keeps a density that is really 0 (an impossible strategy) apart.
pub const DELTA: f32 = -1.0;

/// bdpt strategies (s light vertices, t camera vertices, s + t ≥ 2) of paths up to
/// `max_depth` segments.
pub fn strategy_count(max_depth: u32) -> usize {
    (max_depth * (max_depth + 3) / 2) as usize
}

/// Index of strategy (s, t) among `strategy_count`: by path length, then by s.
pub fn strategy_index(s: u32, t: u32) -> usize {
    let k = s + t - 1;
    ((k - 1) * (k + 2) / 2 + s) as usize
}
