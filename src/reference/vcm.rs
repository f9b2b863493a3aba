//! Vertex connection and merging (Georgiev, Křivánek, Davidovič and Slusallek 2012), with
//! bidirectional and progressive photon mapping as its special cases (`weight::Estimator`).
//!
//! A render is a sequence of iterations, one per sample index (spp = iterations). Iteration i
//! (from 1: sample index + 1) traces N_L light subpaths (`bdpt::light_subpath`, by default one
//! per pixel), keeps them, and puts their vertices that can merge (surfaces after y0 with a
//! BSDF that is not all delta) into a hashed grid (`grid`) of the iteration's radius
//! r_i = r_1 · i^((α−1)/2). Then every pixel traces one camera subpath (`bdpt::camera_subpath`)
//! and, as the estimator runs them:
//! - connects it to light subpath (pixel mod N_L) by every bdpt strategy (s, t ≥ 2) (`vcm`);
//!   light tracing's strategies (t = 1) of every light subpath are splatted in the light pass
//!   (`splat_light_path`), scaled by P / N_L (P pixels);
//! - merges at each camera vertex z_{t-1} that is not all delta (`vcm`, `bpm`; `ppm`: only the
//!   first that the camera subpath did not leave through a delta lobe) with every light vertex
//!   y_{s-1} within r_i: the path z0 … z_{t-1} y_{s-2} … y0 of s + t − 2 segments, whose
//!   estimate is β_z · f_s(z_{t-1}; to z_{t-2}, to y_{s-2}) · β_y / (π r_i² N_L), with the camera
//!   vertex's BSDF in radiance mode (the light vertex's β holds Le and the adjoint BSDFs);
//! - adds the emitter it finds (s = 0; `bpm`, `ppm`: only through delta lobes alone, which no
//!   merge can make).
//!
//! Every estimate is weighted by `weight::weight` over the full path's densities
//! (`densities`), with bdpt's conventions: Russian roulette is left out of the densities, delta
//! lobes count 1, the environment is a vertex at infinity. The random numbers: light subpath j of
//! the iteration of sample index k draws light stream (j mod P, k · ⌈N_L / P⌉ + ⌊j / P⌋) (with
//! N_L = P, bdpt's light subpath of pixel j's sample k), the camera subpath bdpt's camera stream
//! of (pixel, k). Everything depends on the sample index alone, so sample ranges (parts) merge.

pub mod densities;
pub mod grid;
pub mod weight;

use super::bdpt::{self, direction, Contribution, Kind, StrategyTarget, Vertex};
use super::Tracer;
use crate::bsdf::Mode;
use crate::integrator::Integrator;
use crate::sampling::{SampleStream, Sampler};
use glam::Vec3;
use grid::HashGrid;
use std::f32::consts::PI;
pub use weight::{Counts, Estimator, PathVertex, Technique};

impl Estimator {
    /// The estimator of a merging integrator (None for the others).
    pub fn of(integrator: Integrator) -> Option<Estimator> {
        match integrator {
            Integrator::Vcm => Some(Estimator::Vcm),
            Integrator::Bpm => Some(Estimator::Bpm),
            Integrator::Ppm => Some(Estimator::Ppm),
            _ => None,
        }
    }
}

/// What one iteration needs to know.
#[derive(Clone, Copy, Debug)]
pub struct Iteration {
    /// The techniques it runs.
    pub estimator: Estimator,
    /// The longest path, in segments.
    pub max_depth: u32,
    /// The merge radius r_i.
    pub radius: f32,
    /// Light subpaths traced, N_L.
    pub light_paths: u32,
    /// Pixels, P (camera subpaths traced).
    pub pixels: u32,
}

impl Iteration {
    /// The counts the weights take.
    pub fn counts(&self) -> Counts {
        Counts {
            estimator: self.estimator,
            eta: PI * self.radius * self.radius * self.light_paths as f32,
            light_tracing: self.light_paths as f32 / self.pixels as f32,
        }
    }

    /// A light subpath's splats (t = 1) count P / N_L: the film divides by one light path per
    /// pixel.
    pub fn splat_scale(&self) -> f32 {
        self.pixels as f32 / self.light_paths as f32
    }

    /// The light stream of light subpath `j` at sample index `sample` (see the module's docs).
    pub fn light_stream(&self, sampler: &Sampler, j: u32, sample: u32) -> SampleStream {
        let per_sample = self.light_paths.div_ceil(self.pixels);
        let k = sample
            .wrapping_mul(per_sample)
            .wrapping_add(j / self.pixels);
        sampler.light(j % self.pixels, k)
    }
}

/// One iteration's light subpaths, flat: path j is `vertices[starts[j] .. starts[j + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct LightPaths {
    /// Every path's vertices y0 y1 …, path after path.
    pub vertices: Vec<Vertex>,
    /// Where each path starts, and the end.
    pub starts: Vec<u32>,
}

impl LightPaths {
    /// Appends one path.
    pub fn push(&mut self, path: &[Vertex]) {
        if self.starts.is_empty() {
            self.starts.push(0);
        }
        self.vertices.extend_from_slice(path);
        self.starts.push(self.vertices.len() as u32);
    }

    /// Appends every path of `other`.
    pub fn append(&mut self, other: &LightPaths) {
        for j in 0..other.len() {
            self.push(other.path(j));
        }
    }

    /// Paths held.
    pub fn len(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// Whether no path is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Path j's vertices.
    pub fn path(&self, j: usize) -> &[Vertex] {
        &self.vertices[self.starts[j] as usize..self.starts[j + 1] as usize]
    }
}

/// The light vertices that can merge, in a grid of the iteration's radius.
#[derive(Clone, Debug, Default)]
pub struct Photons {
    grid: HashGrid,
    /// (path, vertex index in it) of each grid point.
    refs: Vec<(u32, u32)>,
}

/// A light vertex merges where it is a surface after y0 with a BSDF that is not all delta.
fn mergeable(index: usize, v: &Vertex) -> bool {
    index >= 1 && matches!(v.kind, Kind::Surface { .. }) && !v.it.is_delta()
}

impl Photons {
    /// The grid of `paths`' mergeable vertices, in path order, for searches of `radius`.
    pub fn build(paths: &LightPaths, radius: f32) -> Photons {
        let mut refs = Vec::new();
        let mut points = Vec::new();
        for j in 0..paths.len() {
            for (i, v) in paths.path(j).iter().enumerate() {
                if mergeable(i, v) {
                    refs.push((j as u32, i as u32));
                    points.push(v.it.position);
                }
            }
        }
        Photons {
            grid: HashGrid::build(points, radius),
            refs,
        }
    }

    /// Vertices in the grid.
    pub fn len(&self) -> usize {
        self.refs.len()
    }

    /// Whether the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.refs.is_empty()
    }
}

/// The t = 1 strategies of light subpath `light` (`vcm` only): each light vertex connected to
/// the pinhole and splatted, scaled by `Iteration::splat_scale`. Returns the rays cast.
pub fn splat_light_path(
    tracer: &Tracer,
    it: &Iteration,
    light: &[Vertex],
    rng: SampleStream,
    target: &mut impl StrategyTarget,
) -> u64 {
    if it.estimator != Estimator::Vcm {
        return 0;
    }
    let scene = tracer.scene;
    let counts = it.counts();
    let weigh = |s, t, sampled: &Vertex| {
        let path = densities::connection(scene, light, &[], s, t, sampled);
        weight::weight(&path, Technique::Connect { t }, &counts)
    };
    let mut rays = 0;
    for s in 1..=light.len().min(it.max_depth as usize) {
        let (c, r) = bdpt::connect_weighted(tracer, light, &[], (s, 1), (0, 0), rng, &weigh);
        rays += r;
        if let Some(mut c) = c {
            c.value *= it.splat_scale();
            target.add(&c);
        }
    }
    rays
}

/// One camera sample of pixel (px, py) in an iteration: the camera subpath (into `camera`), its
/// connections to light subpath (pixel mod N_L), its merges and the emitters it finds. Returns
/// the rays cast.
#[allow(clippy::too_many_arguments)]
pub fn sample_pixel(
    tracer: &Tracer,
    it: &Iteration,
    (px, py): (u32, u32),
    rng: SampleStream,
    paths: &LightPaths,
    photons: &Photons,
    camera: &mut Vec<Vertex>,
    target: &mut impl StrategyTarget,
) -> u64 {
    let mut rays = bdpt::camera_subpath(tracer, it.max_depth, px, py, rng, camera);
    let width = tracer.scene.camera.width;
    let index = (py * width + px) as usize;
    let light: &[Vertex] = match paths.len() {
        0 => &[],
        n => paths.path(index % n),
    };
    let sample = Sample::new(tracer, it, camera, (px, py));
    rays += sample.connect(light, rng, target);
    sample.merge(paths, photons, &mut |_, c| target.add(&c));
    rays
}

/// One camera subpath's techniques.
pub struct Sample<'a> {
    tracer: &'a Tracer<'a>,
    it: &'a Iteration,
    counts: Counts,
    camera: &'a [Vertex],
    own: (u32, u32),
}

impl<'a> Sample<'a> {
    /// The techniques of camera subpath `camera` of pixel `own` in iteration `it`.
    pub fn new(
        tracer: &'a Tracer<'a>,
        it: &'a Iteration,
        camera: &'a [Vertex],
        own: (u32, u32),
    ) -> Sample<'a> {
        Sample {
            tracer,
            it,
            counts: it.counts(),
            camera,
            own,
        }
    }

    /// The camera vertices the estimator uses: all, or for `ppm` up to the first that the
    /// subpath did not leave through a delta lobe.
    fn camera_len(&self) -> usize {
        if self.it.estimator != Estimator::Ppm {
            return self.camera.len();
        }
        (1..self.camera.len())
            .find(|&i| !self.camera[i].delta)
            .map_or(self.camera.len(), |i| i + 1)
    }

    /// Connections (s, t ≥ 2) to `light` (`vcm`), and the emitters found (s = 0). Returns the
    /// rays cast.
    pub fn connect(
        &self,
        light: &[Vertex],
        rng: SampleStream,
        target: &mut impl StrategyTarget,
    ) -> u64 {
        let (scene, camera) = (self.tracer.scene, self.camera);
        let weigh = |s, t, sampled: &Vertex| {
            let path = densities::connection(scene, light, camera, s, t, sampled);
            weight::weight(&path, Technique::Connect { t }, &self.counts)
        };
        let light = match self.it.estimator {
            Estimator::Vcm => light,
            _ => &[],
        };
        let mut rays = 0;
        for t in 2..=self.camera_len() {
            for s in 0..=light.len() {
                if (s + t - 1) as u64 > self.it.max_depth as u64 {
                    break;
                }
                let (c, r) = bdpt::connect_weighted(
                    self.tracer,
                    light,
                    camera,
                    (s, t),
                    self.own,
                    rng,
                    &weigh,
                );
                rays += r;
                if let Some(c) = c.filter(|c| c.weight > 0.0) {
                    target.add(&c);
                }
            }
        }
        rays
    }

    /// Merges at every camera vertex that can (`vcm`, `bpm`; `ppm`: the last of `camera_len`)
    /// with the light vertices within the radius, each to `found` with its light path's index.
    pub fn merge(
        &self,
        paths: &LightPaths,
        photons: &Photons,
        found: &mut impl FnMut(u32, Contribution),
    ) {
        let max_depth = self.it.max_depth as usize;
        for t in 2..=self.camera_len() {
            // With s ≥ 2 light vertices the path has at least t segments.
            if t > max_depth {
                break;
            }
            let z = &self.camera[t - 1];
            if !matches!(z.kind, Kind::Surface { .. }) || z.it.is_delta() {
                continue;
            }
            photons.grid.search(z.it.position, |n| {
                let (j, i) = photons.refs[n as usize];
                let s = i as usize + 1;
                if s + t - 2 <= max_depth {
                    let light = &paths.path(j as usize)[..s];
                    if let Some(c) = self.merge_one(light, t) {
                        found(j, c);
                    }
                }
            });
        }
    }

    /// The merge of light vertex y_{s-1} (the last of `light`) into camera vertex z_{t-1}.
    fn merge_one(&self, light: &[Vertex], t: usize) -> Option<Contribution> {
        let s = light.len();
        let (z, y) = (&self.camera[t - 1], &light[s - 1]);
        let (wo, _) = direction(z, &self.camera[t - 2]);
        let (wi, _) = direction(y, &light[s - 2]);
        let f = z.it.bsdf(wo, wi, Mode::Radiance);
        if f == Vec3::ZERO {
            return None;
        }
        let path = densities::merge(light, &self.camera[..t]);
        let weight = weight::weight(&path, Technique::Merge { i: t - 1 }, &self.counts);
        if weight <= 0.0 {
            return None;
        }
        let r = self.it.radius;
        let value = z.beta * f * y.beta / (PI * r * r * self.it.light_paths as f32);
        Some(Contribution {
            s: s as u32,
            t: t as u32,
            pixel: self.own,
            value,
            weight,
            merge: true,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::build_for_scene as build_bvh;
    use crate::reference::split;
    use crate::scene::Scene;

    /// Every technique of the estimator that makes `x` (a camera subpath that found an
    /// emitter, x0 … xk), each weighed from its own subpaths: the weights must sum to 1.
    fn weights_sum(scene: &Scene, x: &[Vertex], counts: &Counts) -> f64 {
        let mut sum = 0.0f64;
        for c in split::connections(scene, x) {
            let path = densities::connection(scene, &c.light, &c.camera, c.s, c.t, c.sampled());
            sum += weight::weight(&path, Technique::Connect { t: c.t }, counts) as f64;
        }
        for m in split::merges(scene, x) {
            let path = densities::merge(&m.light, &m.camera);
            sum += weight::weight(&path, Technique::Merge { i: m.t - 1 }, counts) as f64;
        }
        sum
    }

    #[test]
    fn weights_of_real_paths_sum_to_one_over_connections_and_merges() {
        // Camera subpaths that found an emitter, split into every connection and merge, each
        // weighed from the subpaths and densities its builder recomputes: diffuse Cornell, and
        // glass and a mirror (delta vertices, which merges and connections skip alike).
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for file in [
            "scenes/cornell.gltf",
            "tests/data/reference/glass_mirror.gltf",
        ] {
            let scene = Scene::load_sized(&root.join(file), 32, 32).unwrap();
            let bvh = build_bvh(&scene);
            let tracer = Tracer::new(&scene, &bvh);
            let mut camera = Vec::new();
            let mut checked = 0;
            for n in 0..80_000u32 {
                let rng = SampleStream::new(n % 1024, n / 1024, 91);
                bdpt::camera_subpath(&tracer, 6, n % 32, (n / 32) % 32, rng, &mut camera);
                let Some(last) = camera.last() else { continue };
                if last.emitter().is_none() || camera.len() < 3 {
                    continue;
                }
                for estimator in [Estimator::Vcm, Estimator::Bpm, Estimator::Ppm] {
                    let counts = Counts {
                        estimator,
                        eta: [1e-4, 0.3, 30.0][n as usize % 3],
                        light_tracing: [1.0, 0.5][n as usize % 2],
                    };
                    let sum = weights_sum(&scene, &camera, &counts);
                    assert!(
                        (sum - 1.0).abs() < 1e-3,
                        "{file}, path {n} ({} segments), {estimator:?}: weights sum to {sum}",
                        camera.len() - 1
                    );
                }
                checked += 1;
            }
            assert!(checked > 200, "{file}: only {checked} paths");
        }
    }
}
