//! The wavefront light tracer on Vulkan (lavapipe in CI) against the CPU light tracer, the
//! furnace's exact value and Mitsuba, with validation on. Skipped where no Vulkan device exists.

mod common;

use common::{assert_agree, gpu, load};
use pathwave::film::{stats, Film};
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::scene::Scene;

fn light(spp: u32, max_depth: u32, seed: u32) -> RenderJob {
    RenderJob {
        integrator: Integrator::Light,
        spp,
        max_depth,
        seed,
        first_sample: 0,
        ..Default::default()
    }
}

fn on_gpu(gpu: &Gpu, scene: &Scene, s: RenderJob) -> Film {
    let bvh = render::build_bvh(scene);
    let (r, _) = pathwave::wavefront::render(gpu, scene, &bvh, &s, None, &|_| {}).unwrap();
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    r.film
}

fn on_cpu(scene: &Scene, s: RenderJob) -> Film {
    let bvh = render::build_bvh(scene);
    render::render_cpu(scene, &bvh, &s, &|_| {}).unwrap().film
}

fn total(f: &Film) -> f64 {
    f.pixels.iter().map(|p| (p.x + p.y + p.z) as f64).sum()
}

#[test]
fn same_seed_splats_what_the_cpu_splats() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    for &(file, size) in common::SAME_SEED_SCENES {
        let scene = load(file, size, size);
        let s = light(8, 8, 71);
        let g = on_gpu(&gpu, &scene, s);
        let c = on_cpu(&scene, s);
        let within = stats::fraction_within(&g, &c, 1e-3);
        // The fixed-point film is exact, so its total equals the sum of the splats: a lost add
        // would show as a gap to the CPU's total far above float rounding.
        let energy = (total(&g) - total(&c)).abs() / total(&c);
        println!(
            "{file}: {:.2}% of pixels within 1e-3, total energy off by {energy:.2e}",
            within * 100.0
        );
        assert!(
            within >= 0.99,
            "{file}: only {:.2}% of pixels agree",
            within * 100.0
        );
        // Rough refraction sends a few paths another way on either side (float rounding at a
        // grazing microfacet), which moves the total by more than rounding alone.
        let bound = if file.ends_with("materials.gltf") {
            1e-4
        } else {
            1e-5
        };
        assert!(energy < bound, "{file}: splat energy differs by {energy:e}");
    }
}

/// A film larger than one storage buffer (4K UHD on lavapipe: two; 8K: six) is split over as
/// many as it needs; here the split is forced at a small size (four buffers of 777 pixels on a
/// 64×48 image, the last one short, each boundary mid-row): every integrator, on both schedules
/// that splat or accumulate differently, gives the sums of the one-buffer film, bit for bit, and
/// so do the AOVs (split over four buffers too). `--splat float` gives the fixed-point film's
/// image up to rounding, whole or split.
#[test]
fn a_film_split_over_many_buffers_has_the_sums_of_one_buffer() {
    use pathwave::wavefront::{GpuOptions, Schedule, Splat, Wavefront};
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 64, 48);
    let bvh = render::build_bvh(&scene);
    let range = gpu.limits.max_storage_buffer_range as u64;
    let films = pathwave::wavefront::Films::new(64 * 48, range, Some(777), true);
    assert_eq!((films.film.buffers(), films.aov.buffers()), (4, 4));
    assert_eq!(films.film.range(3), 2331..3072);
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let schedules: &[Schedule] = match integrator {
            Integrator::Bdpt => &[Schedule::Wavefront],
            _ => &[Schedule::Wavefront, Schedule::Megakernel],
        };
        for &schedule in schedules {
            let mut fixed = None;
            for splat in [Splat::Fixed, Splat::Float] {
                let s = RenderJob {
                    integrator,
                    ..light(3, 6, 5)
                };
                // The path tracer's fixed-point renders sum the AOVs too.
                let aovs = integrator == Integrator::Path && splat == Splat::Fixed;
                let sums = |film_buffer_pixels| {
                    let options = GpuOptions {
                        schedule,
                        splat,
                        film_buffer_pixels,
                        aovs,
                        ..Default::default()
                    };
                    let mut w = Wavefront::new(&gpu, &scene, &bvh, &s, &options).unwrap();
                    let r = w.render(0..s.spp, &|_| {}).unwrap();
                    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
                    (r.sums, w.aovs().unwrap())
                };
                let ((whole, whole_aovs), (split, split_aovs)) = (sums(None), sums(Some(777)));
                assert_eq!(whole_aovs.is_some(), aovs);
                assert!(
                    whole_aovs == split_aovs,
                    "{integrator:?} {schedule:?}: AOV sums differ"
                );
                if splat == Splat::Fixed {
                    assert!(
                        whole == split,
                        "{integrator:?} {schedule:?}: the split film's sums differ"
                    );
                    fixed = Some(whole.to_film(s.spp as u64));
                } else {
                    // f32 adds in another order: the same up to rounding, on both sides, and
                    // the fixed-point film's image.
                    let (a, b) = (whole.to_film(s.spp as u64), split.to_film(s.spp as u64));
                    let exact = fixed.as_ref().expect("the fixed-point film first");
                    for (f, what) in [(&a, "whole"), (&b, "split")] {
                        let within = stats::fraction_within(f, exact, 1e-4);
                        assert!(
                            within > 0.99 && total(f) > 0.0,
                            "{integrator:?} {schedule:?} float splats, {what}: {:.1}% of pixels \
                             within 1e-4 of the fixed-point film",
                            within * 100.0
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn splat_film_is_bit_identical_between_runs() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 48, 48);
    let a = on_gpu(&gpu, &scene, light(8, 8, 81));
    let b = on_gpu(&gpu, &scene, light(8, 8, 81));
    assert!(a == b, "two runs with the same seed differ");
}

#[test]
fn furnace_is_exact_with_gpu_light_tracing() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/furnace.gltf", 64, 64);
    let g = on_gpu(&gpu, &scene, light(128, 8, 91));
    let exact = Film {
        width: 64,
        height: 64,
        pixels: vec![glam::Vec3::splat(2.0 * (1.0 - 0.5f32.powi(8))); 64 * 64],
    };
    // Measured per channel: mean 0.14%, worst block 1.8%.
    assert_agree("gpu_light_furnace_d8", &g, &exact, 0.01, 0.03);
}

#[test]
fn cornell_light_matches_path_and_mitsuba() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("tests/data/reference/cornell.gltf", 128, 128);
    let g = on_gpu(&gpu, &scene, light(128, 8, 101));
    let reference = |name: &str| {
        Film::load_exr(&common::repo(&format!("tests/data/reference/{name}")))
            .unwrap()
            .downsample(2)
    };
    // Measured per channel: mean 0.04%, worst block 2.1%.
    assert_agree(
        "gpu_light_vs_mitsuba_path",
        &g,
        &reference("cornell_path_d8.exr"),
        0.01,
        0.05,
    );
    // Path tracing at 4× the samples (on the CPU, whose image the GPU path tracer reproduces per
    // pixel: tests/gpu_path.rs), so the comparison's noise is mostly the light tracer's.
    let path = on_cpu(
        &scene,
        RenderJob {
            integrator: Integrator::Path,
            ..light(512, 8, 102)
        },
    );
    // Measured per channel: mean 0.01%, worst block 2.7%.
    assert_agree("gpu_light_vs_path", &g, &path, 0.01, 0.05);
}

#[test]
fn float_splats_agree_with_fixed_point() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 48, 48);
    let bvh = render::build_bvh(&scene);
    let s = light(8, 8, 111);
    let run = |splat| {
        let options = pathwave::wavefront::GpuOptions {
            splat,
            ..Default::default()
        };
        pathwave::wavefront::render_with(&gpu, &scene, &bvh, &s, &options, &|_| {})
            .unwrap()
            .0
            .film
    };
    let fixed = run(pathwave::wavefront::Splat::Fixed);
    let float = run(pathwave::wavefront::Splat::Float);
    // Same paths, same splats; only the rounding of the sums differs.
    let within = stats::fraction_within(&float, &fixed, 1e-4);
    assert!(within >= 0.999, "{:.3}% within 1e-4", within * 100.0);
}

#[test]
fn light_megakernel_and_staged_give_the_wavefronts_image() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 48, 48);
    let bvh = render::build_bvh(&scene);
    let s = light(8, 8, 131);
    let run = |schedule| {
        let options = pathwave::wavefront::GpuOptions {
            schedule,
            ..Default::default()
        };
        pathwave::wavefront::render_with(&gpu, &scene, &bvh, &s, &options, &|_| {})
            .unwrap()
            .0
    };
    let w = run(pathwave::wavefront::Schedule::Wavefront);
    let m = run(pathwave::wavefront::Schedule::Megakernel);
    let st = run(pathwave::wavefront::Schedule::Staged);
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    for (other, name) in [(&m, "megakernel"), (&st, "staged")] {
        let within = stats::fraction_within(&other.film, &w.film, 1e-5);
        assert!(
            within >= 0.99,
            "{name}: {:.2}% of pixels agree",
            within * 100.0
        );
        assert_eq!(other.rays, w.rays, "{name}: the same rays");
    }
}

#[test]
fn glass_and_mirror_match_mitsubas_light_tracer_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // Caustics through smooth glass and off a mirror, at a quarter of the reference's
    // resolution. Measured per channel: mean 0.05%, worst block 1.3%.
    let scene = load("tests/data/reference/glass_mirror.gltf", 64, 64);
    let g = on_gpu(&gpu, &scene, light(512, 8, 181));
    let (mitsuba, _) = common::mitsuba_reference("glass_mirror_ptracer_d8", 4);
    assert_agree(
        "gpu_light_glass_mirror_vs_mitsuba",
        &g,
        &mitsuba,
        0.01,
        0.05,
    );
}
