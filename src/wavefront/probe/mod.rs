//! The shader probe: shaders/probe.wgsl runs the shipping WGSL's shared functions (composed with
//! the wavefront's own prelude, on a scene's tables) on a grid of inputs, and each result is set
//! beside the Rust function that WGSL ports, one `Comparison` per number, so that a test can hold
//! the two sides to each other. Probed: the BSDF's lobes (eval, pdf, sample), the emitters'
//! choice, area densities and sampling, the punctual lights' emission, the environment's
//! radiance, density and sampling, and bdpt's strategies (their MIS weights, values and pixels)
//! on subpaths the CPU traced, uploaded as the wavefront's vertices.
//!
//! The kernel borrows the resources of a bdpt render (which it never runs): the scene's tables,
//! the vertex table, `bdpt_mis`, and three path-state buffers for its inputs and outputs.

mod cases;
mod compare;
mod device;

use crate::bvh::Bvh;
use crate::gpu::Gpu;
use crate::reference::Tracer;
use crate::scene::Scene;
use crate::Result;
use cases::{cases, subpaths, vertex_rows};
use device::Device;

/// Rows (16 bytes) of input per case, in `shadow_origin`.
const IN_ROWS: usize = 9;
/// Rows of output per case, in `shadow_value`.
const OUT_ROWS: usize = 4;
/// Path length of the probed bdpt subpaths (max_depth + 1 vertices each at most).
const MAX_DEPTH: u32 = 5;
/// Path slots of the borrowed render: its buffers hold MAX_DEPTH + 1 rows per slot, which the
/// cases and the vertices must fit.
const SLOTS: u32 = 8192;
/// Pairs of subpaths (camera, light) whose strategies are probed.
const SUBPATHS: u32 = 96;
/// The seed of the subpaths' sample streams.
const SEED: u32 = 7;

/// What the kernel does in one dispatch (`push.a`), in this order: the vertices into the vertex
/// table, bdpt_mis's partial sums, the cases.
const PHASE_VERTICES: u32 = 0;
const PHASE_MIS_SUMS: u32 = 1;
const PHASE_CASES: u32 = 2;

/// One probed value: what the Rust function and its WGSL port gave for the same input.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The Rust function and its WGSL port, e.g. "Bsdf::eval / bsdf_local_eval".
    pub function: &'static str,
    /// The input, in words.
    pub input: String,
    /// Which number of the result, e.g. "f[1]" or "pdf".
    pub quantity: String,
    /// What the Rust function gave.
    pub rust: f32,
    /// What the WGSL gave.
    pub gpu: f32,
    /// How far apart the two may be besides (absolute), from the device's own precision: 0 but
    /// for what looks up the environment map (`ACOS_ERROR`).
    pub slack: f32,
}

/// How far the device's acos may be off, in radians: lavapipe (Mesa 25.0) lowers it to
/// π/2 − asin~ with asin~(x) = π/2 − √(1 − x)(π/2 + x(π/4 − 1 + x(0.08132463 − 0.02363318 x))),
/// off by up to 1.5604e-4 at |x| = 0.304, which Vulkan's precision rules allow. The environment
/// map's row coordinate is an acos, so a lookup may be the Rust function's at a direction that
/// far away in θ.
pub const ACOS_ERROR: f32 = 1.6e-4;
/// The same for atan2 (the map's column coordinate): lavapipe's measured 1.3e-6, with room.
pub const ATAN2_ERROR: f32 = 4e-6;

impl Comparison {
    /// (|gpu − rust| − slack)⁺ / max(1, |rust|): absolute below 1, relative above (densities
    /// and throughputs run to thousands); 0 where both are the same infinity or both NaN, and
    /// infinite where only one is finite.
    pub fn error(&self) -> f32 {
        if self.rust == self.gpu || (self.rust.is_nan() && self.gpu.is_nan()) {
            return 0.0;
        }
        let e = ((self.gpu - self.rust).abs() - self.slack).max(0.0) / self.rust.abs().max(1.0);
        if e.is_nan() {
            f32::INFINITY
        } else {
            e
        }
    }

    /// `error` as it would be without the slack.
    pub fn error_without_slack(&self) -> f32 {
        Comparison {
            slack: 0.0,
            ..self.clone()
        }
        .error()
    }
}

/// Runs the probe on `scene` (through `bvh`, which the CPU's subpaths are traced with).
pub fn run(gpu: &Gpu, scene: &Scene, bvh: &Bvh) -> Result<Vec<Comparison>> {
    let tracer = Tracer::new(scene, bvh);
    let pairs = subpaths(&tracer);
    let cases = cases(scene, &pairs);
    let inputs: Vec<[f32; 4]> = cases.iter().flat_map(|c| c.encode(&pairs)).collect();
    let device = Device::new(gpu, scene, bvh)?;
    let out = device.run(gpu, &inputs, &vertex_rows(scene, &pairs), pairs.len())?;
    let mut comparisons = Vec::new();
    for (case, out) in cases.iter().zip(out.chunks(OUT_ROWS)) {
        case.compare(&tracer, &pairs, out, &mut comparisons);
    }
    Ok(comparisons)
}

/// The override constants of shaders/probe.wgsl: its layout, phases and codes.
fn overrides(workgroup_size: u32) -> Vec<(&'static str, f64)> {
    let mut c = vec![
        ("WORKGROUP_SIZE", workgroup_size as f64),
        ("PROBE_IN_ROWS", IN_ROWS as f64),
        ("PROBE_OUT_ROWS", OUT_ROWS as f64),
        ("PROBE_PHASE_VERTICES", PHASE_VERTICES as f64),
        ("PROBE_PHASE_MIS_SUMS", PHASE_MIS_SUMS as f64),
    ];
    for (name, code) in [
        ("PROBE_BSDF", Code::Bsdf),
        ("PROBE_ENVIRONMENT", Code::Environment),
        ("PROBE_EMITTER_SAMPLE", Code::EmitterSample),
        ("PROBE_EMITTER_SELECT", Code::EmitterSelect),
        ("PROBE_LIGHT", Code::Light),
        ("PROBE_STRATEGY", Code::Strategy),
        ("PROBE_SOBOL", Code::Sobol),
        ("PROBE_STREAM", Code::Stream),
    ] {
        c.push((name, code as u32 as f64));
    }
    c
}

/// Which function group a case calls (row 0, x, of its input).
#[derive(Clone, Copy)]
enum Code {
    Bsdf = 1,
    Environment,
    EmitterSample,
    EmitterSelect,
    Light,
    Strategy,
    Sobol,
    Stream,
}
