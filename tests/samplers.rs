//! The samplers (`--sampler independent|sobol|zsobol`) under every estimator: the furnace stays
//! exact (consecutive bounces' dimensions are independent), the Cornell box matches Mitsuba by
//! the z-test over independent scrambles (batches of their own seeds), the GPU draws the CPU's
//! numbers (the same image with the same seed), and the low-discrepancy samplers lower the error
//! at equal samples. tests/estimators.rs holds the independent sampler to the same references.

mod common;

use common::{assert_agree, gpu, load};
use pathwave::film::{stats, Film};
use pathwave::render::{self, Integrator, RenderJob, UNBOUNDED};
use pathwave::scene::Scene;
use pathwave::SamplerKind;

const SCRAMBLED: [SamplerKind; 2] = [SamplerKind::Sobol, SamplerKind::ZSobol];

fn job(
    integrator: Integrator,
    sampler: SamplerKind,
    spp: u32,
    max_depth: u32,
    seed: u32,
) -> RenderJob {
    RenderJob {
        integrator,
        spp,
        max_depth,
        seed,
        sampler,
        ..Default::default()
    }
}

fn on_cpu(scene: &Scene, s: &RenderJob) -> Film {
    let bvh = render::build_bvh(scene);
    let r = render::render_cpu(scene, &bvh, s, &|_| {}).expect("render");
    assert_eq!(r.invalid_samples, 0, "non-finite samples");
    r.film
}

fn constant(film: &Film, value: f64) -> Film {
    Film {
        width: film.width,
        height: film.height,
        pixels: vec![glam::Vec3::splat(value as f32); film.pixels.len()],
    }
}

#[test]
fn the_furnace_stays_exact_with_every_sampler() {
    let scene = load("scenes/furnace.gltf", 64, 64);
    let exact = 2.0 * (1.0 - 0.5f64.powi(8));
    for sampler in SCRAMBLED {
        for (integrator, spp) in [
            (Integrator::Path, 32),
            (Integrator::Light, 128),
            (Integrator::Bdpt, 16),
        ] {
            let film = on_cpu(&scene, &job(integrator, sampler, spp, 8, 1));
            let name = format!("furnace_{integrator:?}_{}_d8", sampler.name());
            assert_agree(&name, &film, &constant(&film, exact), 0.01, 0.03);
        }
        // Unbounded: Σ 0.5^i = 2, the roulette's dimensions at every depth.
        let film = on_cpu(&scene, &job(Integrator::Path, sampler, 64, UNBOUNDED, 2));
        let name = format!("furnace_path_{}_unbounded", sampler.name());
        assert_agree(&name, &film, &constant(&film, 2.0), 0.01, 0.03);
    }
}

#[test]
fn the_cornell_box_matches_mitsuba_with_every_sampler() {
    // 128×128 (the 256² reference at half its resolution), 16 batches of their own seeds: the
    // z-test's variance is the spread of independent scrambles. The bounds of
    // tests/estimators.rs, which holds the independent sampler to these references.
    let scene = load("tests/data/reference/cornell.gltf", 128, 128);
    for sampler in SCRAMBLED {
        for (integrator, spp, reference) in [
            (Integrator::Path, 256, "cornell_path_d8"),
            (Integrator::Light, 256, "cornell_ptracer_d8"),
            (Integrator::Bdpt, 128, "cornell_path_d8"),
        ] {
            let s = job(integrator, sampler, spp, 8, 21);
            let (film, var) = common::render_job_with_variance(&scene, &s, 16);
            let name = format!("cornell_{integrator:?}_{}_vs_mitsuba", sampler.name());
            common::assert_matches_cornell_reference(&name, &film, &var, reference);
        }
    }
}

/// relMSE against the reference: the mean over pixels and channels of (a − r)² / (r² + 0.01).
fn rel_mse(a: &Film, r: &Film) -> f64 {
    let mut sum = 0.0;
    for (p, q) in a.pixels.iter().zip(&r.pixels) {
        for c in 0..3 {
            let (x, y) = (p[c] as f64, q[c] as f64);
            sum += (x - y).powi(2) / (y * y + 0.01);
        }
    }
    sum / (3 * a.pixels.len()) as f64
}

#[test]
fn stratified_samples_lower_the_error_at_equal_samples() {
    // The Cornell box at 64×64 and 16 spp, path tracing, against Mitsuba's converged reference;
    // the mean over four seeds of each sampler's relMSE.
    let scene = load("tests/data/reference/cornell.gltf", 64, 64);
    let (reference, _) = common::mitsuba_reference("cornell_path_d8", 4);
    let mean_error = |sampler: SamplerKind| {
        let e: f64 = (0..4)
            .map(|seed| {
                rel_mse(
                    &on_cpu(&scene, &job(Integrator::Path, sampler, 16, 8, seed)),
                    &reference,
                )
            })
            .sum();
        e / 4.0
    };
    let independent = mean_error(SamplerKind::Independent);
    for sampler in SCRAMBLED {
        let e = mean_error(sampler);
        println!(
            "{}: relMSE {e:.3e}, {:.2}× independent's {independent:.3e}",
            sampler.name(),
            e / independent
        );
        assert!(
            e < 0.85 * independent,
            "{}: relMSE {e:.3e} against independent's {independent:.3e}",
            sampler.name()
        );
    }
}

#[test]
fn the_gpu_draws_the_cpus_numbers_with_every_sampler() {
    let Some(gpu) = gpu() else { return };
    for &(file, size) in &common::SAME_SEED_SCENES[..3] {
        let scene = load(file, size, size);
        let bvh = render::build_bvh(&scene);
        for sampler in SCRAMBLED {
            for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
                let s = job(integrator, sampler, 8, 6, 33);
                let (g, _) = pathwave::wavefront::render(&gpu, &scene, &bvh, &s, None, &|_| {})
                    .expect("gpu render");
                assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
                let c = on_cpu(&scene, &s);
                let within = stats::fraction_within(&g.film, &c, 1e-3);
                let what = format!("{file} {integrator:?} {}", sampler.name());
                println!("{what}: {:.2}% of pixels within 1e-3", within * 100.0);
                assert!(within >= 0.99, "{what}: only {:.2}% agree", within * 100.0);
            }
        }
    }
}
