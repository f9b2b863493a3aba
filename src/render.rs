//! Rendering a scene with a chosen integrator and backend, and what a render reports.

use crate::bvh::{self, Bvh};
use crate::film::Film;
use crate::reference::{light, path, Tracer};
use crate::sampling::SampleStream;
use crate::scene::Scene;
use crate::{Error, Result};
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Path tracing from the camera with next-event estimation and MIS.
    Path,
    /// Light tracing from the emitters, every vertex connected to the camera.
    Light,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Vulkan when a device exists (and the integrator runs there), otherwise the CPU.
    Auto,
    /// The CPU reference renderer (rayon).
    Cpu,
    /// The wavefront on a Vulkan device (a GPU, or lavapipe on the CPU).
    Vulkan,
}

/// Unbounded `max_depth`.
pub const UNBOUNDED: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
pub struct RenderSettings {
    pub integrator: Integrator,
    pub spp: u32,
    /// Path segments from the camera: 1 = emitters seen directly, 2 = direct lighting.
    pub max_depth: u32,
    pub seed: u32,
}

impl RenderSettings {
    /// The checks every backend makes before rendering.
    pub fn validate(&self) -> Result<()> {
        if self.spp == 0 {
            return Err(Error::Settings("spp must be at least 1".into()));
        }
        if self.max_depth == 0 {
            return Err(Error::Settings(
                "max depth must be at least 1 (path segments; 1 = emitters seen directly)".into(),
            ));
        }
        Ok(())
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            integrator: Integrator::Path,
            spp: 16,
            max_depth: 8,
            seed: 0,
        }
    }
}

/// A finished render and its figures.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub film: Film,
    pub rays: u64,
    pub seconds: f64,
    /// Camera samples (path) or light paths (light) traced: spp × pixels.
    pub samples: u64,
    /// Samples whose estimate was not finite and was dropped (a bug if ever non-zero).
    pub invalid_samples: u64,
}

impl Rendered {
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.seconds.max(1e-9)
    }

    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.seconds.max(1e-9)
    }
}

/// The BVH over a scene's triangles.
pub fn build_bvh(scene: &Scene) -> Bvh {
    let tris: Vec<[Vec3; 3]> = (0..scene.triangle_count() as u32)
        .map(|t| scene.vertices(t))
        .collect();
    bvh::build(&tris)
}

/// Renders on the CPU; `progress` hears the number of samples finished since its last call.
pub fn render_cpu(
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered> {
    settings.validate()?;
    let tracer = Tracer::new(scene, bvh);
    let start = Instant::now();
    let (film, invalid) = match settings.integrator {
        Integrator::Path => render_path(&tracer, settings, progress),
        Integrator::Light => render_light(&tracer, settings, progress),
    };
    let cam = &scene.camera;
    Ok(Rendered {
        film,
        rays: tracer.rays_traced(),
        seconds: start.elapsed().as_secs_f64(),
        samples: settings.spp as u64 * cam.width as u64 * cam.height as u64,
        invalid_samples: invalid,
    })
}

/// Each pixel owns its samples and sums them in order: deterministic whatever the threads do.
fn render_path(
    tracer: &Tracer,
    s: &RenderSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, u64) {
    let (w, h) = (tracer.scene.camera.width, tracer.scene.camera.height);
    let mut film = Film::new(w, h);
    let invalid: u64 = film
        .pixels
        .par_chunks_mut(w as usize)
        .enumerate()
        .map(|(y, row)| {
            let (mut rays, mut invalid) = (0u64, 0u64);
            for (x, out) in row.iter_mut().enumerate() {
                let index = y as u32 * w + x as u32;
                let mut sum = Vec3::ZERO;
                for sample in 0..s.spp {
                    let rng = SampleStream::new(index, sample, s.seed);
                    let (l, r) = path::sample_pixel(tracer, s.max_depth, x as u32, y as u32, rng);
                    rays += r;
                    if l.is_finite() {
                        sum += l;
                    } else {
                        invalid += 1;
                    }
                }
                *out = sum / s.spp as f32;
            }
            tracer.count_rays(rays);
            progress(w as u64 * s.spp as u64);
            invalid
        })
        .sum();
    (film, invalid)
}

/// Light paths per chunk at least; chunks are fixed by index (never by thread), so the image does
/// not depend on threads. A chunk has at least as many paths as pixels, so adding its film costs
/// at most one addition per path.
const LIGHT_CHUNK: u64 = 16 * 1024;

struct ChunkFilm {
    film: Film,
    invalid: u64,
}

impl light::SplatTarget for ChunkFilm {
    fn splat(&mut self, x: u32, y: u32, value: Vec3) {
        if value.is_finite() {
            self.film.pixels[(y * self.film.width + x) as usize] += value;
        } else {
            self.invalid += 1;
        }
    }
}

/// Light paths are split into fixed chunks, each splatting into a film of its own; the chunk
/// films are added in chunk order, so the sum is the same for any number of threads.
fn render_light(
    tracer: &Tracer,
    s: &RenderSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, u64) {
    let (w, h) = (tracer.scene.camera.width, tracer.scene.camera.height);
    let pixels = w as u64 * h as u64;
    let total = pixels * s.spp as u64;
    let chunk = LIGHT_CHUNK.max(pixels);
    let chunks = total.div_ceil(chunk);
    let mut film = Film::new(w, h);
    let mut invalid = 0;
    let wave = (2 * rayon::current_num_threads()) as u64;
    for first in (0..chunks).step_by(wave as usize) {
        let films: Vec<ChunkFilm> = (first..(first + wave).min(chunks))
            .into_par_iter()
            .map(|c| {
                let mut target = ChunkFilm {
                    film: Film::new(w, h),
                    invalid: 0,
                };
                let mut rays = 0;
                let end = ((c + 1) * chunk).min(total);
                for p in c * chunk..end {
                    // Light path p is sample p / pixels of path index p % pixels.
                    let rng = SampleStream::new((p % pixels) as u32, (p / pixels) as u32, s.seed);
                    rays += light::trace_light_path(tracer, s.max_depth, rng, &mut target);
                }
                tracer.count_rays(rays);
                progress(end - c * chunk);
                target
            })
            .collect();
        for f in films {
            for (a, b) in film.pixels.iter_mut().zip(&f.film.pixels) {
                *a += *b;
            }
            invalid += f.invalid;
        }
    }
    let scale = light::splat_scale(s.spp);
    for p in &mut film.pixels {
        *p *= scale;
    }
    (film, invalid)
}
