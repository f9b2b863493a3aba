//! Films larger than two storage buffers on the device (lavapipe: 128 MiB, 5.6 M pixels each):
//! 4096² (16.8 M pixels, three buffers there) with path tracing, light tracing (both schedules)
//! and bdpt, and 8K UHD (33 M pixels, six buffers) with path tracing, at 1 spp and two
//! segments. Each image, box-filtered down to 64 pixels wide, is held to a CPU path-traced
//! render of that size (the same camera, its pixels the means of squares of the large image's),
//! so a buffer left unwritten, written twice or in the wrong place shows as a band of wrong
//! pixels.
//!
//! Light tracing at 4096² runs in the suite (about 12 s on two cores); the others (10-25 s
//! each, about 80 s together, against a suite of about ten minutes) are ignored by default:
//! `cargo test --release --test gpu_big_film -- --ignored` runs them. tests/gpu_light.rs checks
//! the split bit for bit on small images.

mod common;

use common::{assert_agree, gpu, load};
use pathwave::film::Film;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::wavefront::{GpuOptions, Schedule};
use std::time::Instant;

/// The reference's width: each of its pixels is the mean of a square of the large image's.
const SMALL: u32 = 64;
const MAX_DEPTH: u32 = 2;

fn job(integrator: Integrator, spp: u32) -> RenderJob {
    RenderJob {
        integrator,
        spp,
        max_depth: MAX_DEPTH,
        seed: 11,
        first_sample: 0,
        ..Default::default()
    }
}

/// The CPU path tracer's image of the Cornell box at `width` × `height`, `spp` samples a pixel.
fn reference(width: u32, height: u32, spp: u32) -> Film {
    let scene = load("scenes/cornell.gltf", width, height);
    let bvh = render::build_bvh(&scene);
    render::render_cpu(&scene, &bvh, &job(Integrator::Path, spp), &|_| {})
        .expect("CPU render")
        .film
}

/// Renders the Cornell box at `width` × `height` (a multiple of 64 wide, of the same factor
/// high) with `integrator` on `schedule`, and holds it, downsampled to 64 wide, to the CPU's
/// path-traced image of that size (a sixteenth of the samples in each of its pixels).
fn renders(integrator: Integrator, schedule: Schedule, width: u32, height: u32) {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let range = gpu.limits.max_storage_buffer_range as u64;
    let films = pathwave::wavefront::Films::new(width * height, range, None, false);
    let scene = load("scenes/cornell.gltf", width, height);
    let bvh = render::build_bvh(&scene);
    let options = GpuOptions {
        schedule,
        ..Default::default()
    };
    let start = Instant::now();
    let (r, _) = pathwave::wavefront::render_with(
        &gpu,
        &scene,
        &bvh,
        &job(integrator, 1),
        &options,
        &|_| {},
    )
    .expect("GPU render");
    println!(
        "{integrator:?} {schedule:?} at {width}×{height}, the film in {} buffers of {} pixels: \
         {:.1} s ({:.1} s rendering)",
        films.film.buffers(),
        films.film.buffer_pixels,
        start.elapsed().as_secs_f64(),
        r.seconds
    );
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    assert_eq!(
        (r.invalid_samples, r.saturated),
        (0, 0),
        "non-finite or saturated"
    );
    let f = &r.film;
    assert_eq!((f.width, f.height), (width, height));
    assert!(
        f.pixels
            .iter()
            .all(|p| p.is_finite() && p.min_element() >= 0.0),
        "{integrator:?}: a pixel is negative or not finite"
    );
    let factor = width / SMALL;
    let small = f.downsample(factor);
    let cpu = reference(SMALL, height / factor, (factor * factor / 16).max(1));
    assert_agree(
        &format!("big_film_{integrator:?}_{schedule:?}_{width}_vs_cpu_path"),
        &small,
        &cpu,
        0.02,
        0.06,
    );
}

#[test]
#[ignore = "slow (11-15 s on two cores): cargo test --release --test gpu_big_film -- --ignored"]
fn path_tracing_renders_4096_squared() {
    renders(Integrator::Path, Schedule::Wavefront, 4096, 4096);
}

#[test]
#[ignore = "slow (11-15 s on two cores): cargo test --release --test gpu_big_film -- --ignored"]
fn path_tracing_megakernel_renders_4096_squared() {
    renders(Integrator::Path, Schedule::Megakernel, 4096, 4096);
}

#[test]
fn light_tracing_renders_4096_squared() {
    renders(Integrator::Light, Schedule::Wavefront, 4096, 4096);
}

#[test]
#[ignore = "slow (11-15 s on two cores): cargo test --release --test gpu_big_film -- --ignored"]
fn light_tracing_megakernel_renders_4096_squared() {
    renders(Integrator::Light, Schedule::Megakernel, 4096, 4096);
}

#[test]
#[ignore = "slow (about 15 s on two cores): cargo test --release --test gpu_big_film -- --ignored"]
fn bdpt_renders_4096_squared() {
    renders(Integrator::Bdpt, Schedule::Wavefront, 4096, 4096);
}

/// 8K UHD: 33 M pixels, six film buffers on lavapipe.
#[test]
#[ignore = "slow (about 25 s on two cores): cargo test --release --test gpu_big_film -- --ignored"]
fn path_tracing_renders_8k() {
    renders(Integrator::Path, Schedule::Wavefront, 7680, 4320);
}
