//! What a camera sample of the path tracer, or a light path of the light tracer, does, told step
//! by step to whoever watches it (`pathwave explain`, which rebuilds the paths and their factors
//! from it). Rendering watches nothing: `()` ignores every step, and `WATCHING` lets the tracer
//! skip what only a watcher needs.

use super::path::EmitterConnection;
use super::Interaction;
use crate::bsdf::Sample;
use glam::Vec3;

/// The environment as a camera path found it: (Le, MIS weight, (p_bsdf, p_environment)).
pub type EnvironmentFound = (Vec3, f32, Option<(f32, f32)>);

/// The steps of one camera sample (`path::sample_pixel_watched`), in the order they happen.
/// `depth` is the segments from the camera to the vertex the step is at.
pub trait PathWatch {
    /// Whether the steps are heard (false: the tracer may skip what only they need).
    const WATCHING: bool = true;
    /// The camera ray through film position `film` (pixels, from the top left), along `dir`.
    fn camera(&mut self, _film: [f32; 2], _dir: Vec3) {}
    /// The ray of segment `depth` found surface vertex `x`.
    fn hit(&mut self, _depth: u32, _x: &Interaction) {}
    /// The ray of segment `depth` left the scene along `dir`; where the environment takes it,
    /// its radiance, the MIS weight of finding it so, and the solid-angle densities of BSDF
    /// sampling and of environment sampling there (none for the camera ray, or after a delta
    /// lobe).
    fn escaped(&mut self, _depth: u32, _dir: Vec3, _found: Option<EnvironmentFound>) {}
    /// The vertex at `depth` emits `le` towards the path, found by BSDF sampling with MIS
    /// weight `weight`; `pdfs`: the area densities of BSDF sampling and of emitter sampling
    /// there (none for the camera ray, or after a delta lobe).
    fn emission(&mut self, _depth: u32, _le: Vec3, _weight: f32, _pdfs: Option<(f32, f32)>) {}
    /// Next-event estimation from the vertex at `depth`: the emitter sample that reached it,
    /// and its MIS weight.
    fn next_event(&mut self, _depth: u32, _c: &EmitterConnection, _weight: f32) {}
    /// The BSDF sample that leaves the vertex at `depth`.
    fn scattered(&mut self, _depth: u32, _s: &Sample) {}
    /// Russian roulette at the vertex at `depth`: the path goes on with probability `q` (the
    /// steps after it are those of a path that did).
    fn roulette(&mut self, _depth: u32, _q: f32) {}
}

/// Rendering: nothing watches.
impl PathWatch for () {
    const WATCHING: bool = false;
}

/// Where a light path started (`light::trace_light_path_watched`).
#[derive(Clone, Copy, Debug)]
pub enum LightStart {
    /// y0 on area emitter `emitter` (front normal `normal`), chosen with `pdf_area` per area.
    Area {
        /// The emitter's index (`Emitters::triangles`).
        emitter: u32,
        /// y0.
        position: Vec3,
        /// The emitter's front normal.
        normal: Vec3,
        /// y0's density per area, the choice of the emitter included.
        pdf_area: f32,
    },
    /// y0 at the environment, towards `to_env` (chosen with `pdf_dir` per steradian, the
    /// choice of the environment included); the first ray comes from a disk across the scene.
    Environment {
        /// The direction towards the environment.
        to_env: Vec3,
        /// See `to_env`.
        pdf_dir: f32,
    },
    /// y0 at punctual light `light`, chosen with probability `pdf_select`.
    Punctual {
        /// The light's index in `Emitters::punctual`.
        light: u32,
        /// See `light`.
        pdf_select: f32,
    },
}

/// A light vertex connected to the camera and splatted (before the film's 1 / spp).
#[derive(Clone, Copy, Debug)]
pub struct CameraConnection {
    /// The splat: β · f_s · G · W_e, or for y0 L_e · G · W_e / p(y0).
    pub value: Vec3,
    /// The pixel it lands in.
    pub pixel: (u32, u32),
    /// y0's radiance towards the camera (y0 seen directly), else none.
    pub le: Option<Vec3>,
    /// The vertex's adjoint BSDF towards the camera (a surface vertex), else none.
    pub fs: Option<Vec3>,
    /// |cos| at the vertex towards the camera (at a surface the adjoint correction's, over the
    /// geometric normal; 1 at infinity) and at the camera, and the distance (none at infinity).
    pub cos_vertex: f32,
    /// See `cos_vertex`.
    pub cos_camera: f32,
    /// See `cos_vertex`.
    pub distance: Option<f32>,
    /// The pinhole's importance over the sensor, W_e = 1 / (A cos⁴θ).
    pub we: f32,
}

/// The steps of one light path (`light::trace_light_path_watched`), in the order they happen;
/// `i` is the light vertex y_i a step is at.
pub trait LightWatch {
    /// Whether the steps are heard.
    const WATCHING: bool = true;
    /// y0, and the first ray from it (none where it carries nothing).
    fn start(&mut self, _y0: &LightStart, _ray: Option<&super::light::Emission>) {}
    /// The ray from y_(i-1) found surface vertex y_i.
    fn hit(&mut self, _i: u32, _y: &Interaction) {}
    /// y_i connected to the camera.
    fn splat(&mut self, _i: u32, _c: &CameraConnection) {}
    /// The BSDF sample (importance mode) that leaves y_i.
    fn scattered(&mut self, _i: u32, _s: &Sample) {}
    /// Russian roulette after y_i: the path goes on with probability `q`.
    fn roulette(&mut self, _i: u32, _q: f32) {}
}

/// Rendering: nothing watches.
impl LightWatch for () {
    const WATCHING: bool = false;
}
