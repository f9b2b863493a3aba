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
