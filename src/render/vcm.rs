//! Vertex merging's render on the CPU (`reference::vcm`): iteration after iteration (one per
//! sample index), a light pass, the grid, then a camera pass. Both passes run in chunks fixed
//! by index (never by thread), each into the fixed-point splat film, whose integer sums do not
//! depend on the order; a chunk keeps its strategy films and counts across the iterations, and
//! they are summed in chunk order at the end, so nothing depends on the number of threads.

use super::{BdptChunk, BdptSplats, Dropped, RenderJob, Tally, Target};
use crate::film::sums::{FilmSums, SplatFilm};
use crate::integrator::Merging;
use crate::reference::vcm::{self, Estimator, Iteration, LightPaths, Photons};
use crate::reference::{bdpt, Tracer};
use crate::render::StrategyFilms;
use crate::sampling::Sampler;
use crate::scene::Scene;
use rayon::prelude::*;

/// Samples (light paths or pixels) per chunk of a pass; with strategy films, the pass in
/// `FILM_CHUNKS` chunks (each holds a set of films).
const CHUNK: u32 = 1024;
const FILM_CHUNKS: u32 = 8;

/// r_1 of `merging` for `scene`: the one given, or `Merging::default_radius`.
pub fn first_radius(scene: &Scene, merging: &Merging) -> f32 {
    merging.radius.unwrap_or_else(|| {
        let cam = &scene.camera;
        let em = &scene.emitters;
        let pixels = cam.width as f32 * cam.height as f32;
        let pixel_side = (cam.image_plane_area() / pixels).sqrt();
        let distance = (em.scene_center - cam.position).length();
        Merging::default_radius(em.scene_radius, distance, pixel_side)
    })
}

/// A pass's chunks: (first index, end) of each, `total` indices in all.
fn chunks(total: u32, keep: bool) -> Vec<(u32, u32)> {
    let size = if keep {
        total.div_ceil(FILM_CHUNKS).max(1)
    } else {
        CHUNK
    };
    (0..total.div_ceil(size))
        .map(|c| (c * size, ((c + 1) * size).min(total)))
        .collect()
}

/// One pass's worker: its chunk of indices, its counts and films, and the light paths it traced.
struct Worker {
    range: (u32, u32),
    chunk: BdptChunk,
    paths: LightPaths,
    saturated: u64,
}

/// What every pass of the render shares.
struct Render<'a> {
    tracer: &'a Tracer<'a>,
    sampler: Sampler,
    film: SplatFilm,
    r1: f32,
    light_paths: u32,
    estimator: Estimator,
}

/// Renders `s` with vertex merging; fills `strategies` when given, and `counts`.
pub(super) fn render(
    tracer: &Tracer,
    s: &RenderJob,
    strategies: Option<&mut StrategyFilms>,
    counts: &mut Tally,
    progress: &(dyn Fn(u64) + Sync),
) -> (FilmSums, Dropped) {
    let cam = &tracer.scene.camera;
    let (w, h) = (cam.width, cam.height);
    let pixels = w * h;
    let r = Render {
        tracer,
        sampler: s.sampler(w, h),
        film: SplatFilm::new(w, h, rayon::current_num_threads()),
        r1: first_radius(tracer.scene, &s.merging),
        light_paths: s.merging.light_paths.unwrap_or(pixels).max(1),
        estimator: Estimator::of(s.integrator).expect("a merging integrator"),
    };
    let keep = strategies.is_some();
    let target = Target::new(s, w, h);
    let workers = |total| {
        chunks(total, keep)
            .into_iter()
            .map(|range| Worker {
                range,
                chunk: BdptChunk::new(target, (w, h), keep, s.max_depth, true),
                paths: LightPaths::default(),
                saturated: 0,
            })
            .collect::<Vec<_>>()
    };
    let (mut lights, mut cameras) = (workers(r.light_paths), workers(pixels));
    for sample in s.first_sample..s.first_sample + s.spp {
        let it = Iteration {
            estimator: r.estimator,
            max_depth: s.max_depth,
            radius: s.merging.radius_at(r.r1, sample),
            light_paths: r.light_paths,
            pixels,
        };
        r.light_pass(&it, sample, &mut lights);
        let mut paths = LightPaths::default();
        for worker in &lights {
            paths.append(&worker.paths);
        }
        let photons = Photons::build(&paths, it.radius);
        r.camera_pass(&it, sample, &paths, &photons, &mut cameras);
        progress(pixels as u64);
    }
    let mut total = BdptChunk::new(target, (w, h), keep, s.max_depth, true);
    let mut saturated = 0;
    for worker in lights.iter().chain(&cameras) {
        total.absorb(&worker.chunk);
        saturated += worker.saturated;
    }
    let dropped = total.finish(s.spp, strategies, counts, saturated);
    (r.film.into_sums(), dropped)
}

impl Render<'_> {
    /// Traces the iteration's light subpaths, each worker keeping its own, and splats their
    /// t = 1 strategies (vcm).
    fn light_pass(&self, it: &Iteration, sample: u32, workers: &mut [Worker]) {
        workers.par_iter_mut().for_each(|worker| {
            worker.paths = LightPaths::default();
            let mut splats = self.film.lock();
            let mut path = Vec::new();
            let mut rays = 0;
            worker.chunk.sample = sample;
            for j in worker.range.0..worker.range.1 {
                let rng = it.light_stream(&self.sampler, j, sample);
                rays += bdpt::light_subpath(self.tracer, it.max_depth, rng, &mut path);
                let mut target = BdptSplats {
                    chunk: &mut worker.chunk,
                    film: &mut splats,
                };
                rays += vcm::splat_light_path(self.tracer, it, &path, rng, &mut target);
                worker.paths.push(&path);
            }
            worker.saturated += splats.finish();
            self.tracer.count_rays(rays);
        });
    }

    /// Traces every pixel's camera subpath with its connections and merges.
    fn camera_pass(
        &self,
        it: &Iteration,
        sample: u32,
        paths: &LightPaths,
        photons: &Photons,
        workers: &mut [Worker],
    ) {
        let w = self.tracer.scene.camera.width;
        workers.par_iter_mut().for_each(|worker| {
            let mut splats = self.film.lock();
            let mut camera = Vec::new();
            let mut rays = 0;
            worker.chunk.sample = sample;
            for index in worker.range.0..worker.range.1 {
                let rng = self.sampler.camera(index, sample);
                let mut target = BdptSplats {
                    chunk: &mut worker.chunk,
                    film: &mut splats,
                };
                let pixel = (index % w, index / w);
                rays += vcm::sample_pixel(
                    self.tracer,
                    it,
                    pixel,
                    rng,
                    paths,
                    photons,
                    &mut camera,
                    &mut target,
                );
            }
            worker.saturated += splats.finish();
            self.tracer.count_rays(rays);
        });
    }
}
