//! What a camera sample of the path tracer does, told step by step to whoever watches it
//! (`pathwave explain`, which rebuilds the sample's paths and their factors from it). Rendering
//! watches nothing: `()` ignores every step, and `WATCHING` lets the tracer skip what only a
//! watcher needs.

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
