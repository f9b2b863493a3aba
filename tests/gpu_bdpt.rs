//! The wavefront bdpt on Vulkan (lavapipe in CI) against the CPU reference bdpt: per pixel and
//! per strategy with the same seed, statistically with different seeds, and the furnace's exact
//! value; validation on. Skipped where no Vulkan device exists.

mod common;

use common::{assert_agree, gpu, load};
use pathwave::film::{stats, Film};
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob, Rendered};
use pathwave::scene::Scene;

fn bdpt(spp: u32, max_depth: u32, seed: u32) -> RenderJob {
    RenderJob {
        integrator: Integrator::Bdpt,
        spp,
        max_depth,
        seed,
        first_sample: 0,
        ..Default::default()
    }
}

fn on_gpu(gpu: &Gpu, scene: &Scene, s: RenderJob) -> Rendered {
    let bvh = render::build_bvh(scene);
    let (r, _) = pathwave::wavefront::render(gpu, scene, &bvh, &s, None, &|_| {}).unwrap();
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    assert_eq!(r.invalid_samples, 0, "non-finite contributions");
    r
}

fn on_cpu(scene: &Scene, s: RenderJob) -> Rendered {
    let bvh = render::build_bvh(scene);
    render::render_cpu(scene, &bvh, &s, &|_| {}).unwrap()
}

#[test]
fn same_seed_gives_the_cpu_image_and_strategy_counts() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    for &(file, size) in common::SAME_SEED_SCENES {
        let scene = load(file, size, size);
        let s = bdpt(8, 8, 141);
        let g = on_gpu(&gpu, &scene, s);
        let c = on_cpu(&scene, s);
        let within = stats::fraction_within(&g.film, &c.film, 1e-3);
        println!("{file}: {:.2}% of pixels within 1e-3", within * 100.0);
        assert!(
            within >= 0.99,
            "{file}: only {:.2}% of pixels agree",
            within * 100.0
        );
        // The same subpaths and connections: as many rays, every strategy contributing as often
        // (but for the few paths that float rounding sends another way at a branch: a rough
        // refraction that grazes its microfacet).
        let off = (g.rays as f64 - c.rays as f64).abs() / c.rays as f64;
        assert!(off < 1e-4, "{file}: rays cast {} vs {}", g.rays, c.rays);
        let counts = |r: &Rendered| -> Vec<(u32, u32, u64)> {
            r.strategies
                .iter()
                .map(|x| (x.s, x.t, x.contributions))
                .collect()
        };
        let (gc, cc) = (counts(&g), counts(&c));
        assert!(!cc.is_empty());
        for ((gs, gt, gn), (cs, ct, cn)) in gc.iter().zip(&cc) {
            assert_eq!((gs, gt), (cs, ct), "{file}: strategies listed");
            // At most 0.1%, or 2 where a strategy contributes rarely.
            let off = gn.abs_diff(*cn);
            assert!(
                off <= (cn / 1000).max(2),
                "{file}: strategy ({cs}, {ct}): {gn} vs {cn}"
            );
        }
    }
}

#[test]
fn gpu_bdpt_agrees_with_cpu_bdpt_statistically() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 64, 64);
    let g = on_gpu(&gpu, &scene, bdpt(128, 8, 151));
    let c = on_cpu(&scene, bdpt(128, 8, 152));
    // Measured per channel: mean 0.04%, worst block 1.45%.
    assert_agree("gpu_bdpt_vs_cpu_bdpt", &g.film, &c.film, 0.01, 0.05);
}

#[test]
fn furnace_is_exact_with_gpu_bdpt() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/furnace.gltf", 32, 32);
    let g = on_gpu(&gpu, &scene, bdpt(32, 8, 161));
    let exact = Film {
        width: 32,
        height: 32,
        pixels: vec![glam::Vec3::splat(2.0 * (1.0 - 0.5f32.powi(8))); 32 * 32],
    };
    // Measured per channel: mean 0.11%, worst block 0.38%.
    assert_agree("gpu_bdpt_furnace_d8", &g.film, &exact, 0.01, 0.03);
}

#[test]
fn gpu_bdpt_is_bit_identical_between_runs_tiles_and_schedules() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 40, 40);
    let bvh = render::build_bvh(&scene);
    let s = bdpt(4, 6, 171);
    let run = |size| {
        pathwave::wavefront::render(&gpu, &scene, &bvh, &s, size, &|_| {})
            .unwrap()
            .0
            .film
    };
    let a = run(None);
    assert!(a == run(None), "two runs with the same seed differ");
    // Tiles of 512 paths (not a divisor of 1600): the same paths, the same fixed-point sums.
    assert!(a == run(Some(512)), "tiling changes the image");
    // Extend in a dispatch of its own: the same hits, the same sums.
    let options = pathwave::wavefront::GpuOptions {
        schedule: pathwave::wavefront::Schedule::Staged,
        ..Default::default()
    };
    let staged = pathwave::wavefront::render_with(&gpu, &scene, &bvh, &s, &options, &|_| {});
    assert!(
        a == staged.unwrap().0.film,
        "the staged schedule changes the image"
    );
}

#[test]
fn glass_and_mirror_match_mitsuba_with_gpu_bdpt() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // Delta vertices in the MIS weights, at a quarter of the reference's resolution. Measured
    // per channel: mean 0.07%, worst block 4.0%.
    let scene = load("tests/data/reference/glass_mirror.gltf", 64, 64);
    let g = on_gpu(&gpu, &scene, bdpt(128, 8, 191));
    let (mitsuba, _) = common::mitsuba_reference("glass_mirror_path_d8", 4);
    assert_agree(
        "gpu_bdpt_glass_mirror_vs_mitsuba",
        &g.film,
        &mitsuba,
        0.01,
        0.05,
    );
}
