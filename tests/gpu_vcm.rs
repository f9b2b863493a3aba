//! Vertex connection and merging on the wavefront (issue 39) against the CPU reference: the same
//! image for the same seed on every scene of `common::SAME_SEED_SCENES` and the two caustic
//! scenes, for vcm, bpm and ppm; the same bits between runs, when sample ranges are rendered
//! apart and merged, and when an iteration is split into tiles; and the settings it cannot run
//! refused with the reason. Validation on;
//! skipped where no Vulkan device exists.

mod common;

use common::{gpu, job, load};
use pathwave::film::stats;
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob, Rendered};
use pathwave::scene::Scene;
use pathwave::wavefront::GpuOptions;

fn on_gpu(gpu: &Gpu, scene: &Scene, s: &RenderJob, options: &GpuOptions) -> Rendered {
    let bvh = render::build_bvh(scene);
    let (r, _) = pathwave::wavefront::render_with(gpu, scene, &bvh, s, options, &|_| {}).unwrap();
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    assert_eq!(r.invalid_samples, 0, "non-finite contributions");
    r
}

fn on_cpu(scene: &Scene, s: &RenderJob) -> Rendered {
    let bvh = render::build_bvh(scene);
    render::render_cpu(scene, &bvh, s, &|_| {}).unwrap()
}

#[test]
fn same_seed_gives_the_cpu_image_for_vcm_bpm_and_ppm() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // Every scene with vcm (connections and merges weighed together); bpm and ppm (merges
    // alone, s = 0 through delta vertices) on glass and a mirror, and with punctual lights.
    // And the two scenes vertex merging is for (tests/vcm_scenes.rs holds the CPU's images to
    // Mitsuba's there).
    let scenes = common::SAME_SEED_SCENES.iter().chain(&[
        ("tests/data/scenes/caustic_mirror.gltf", 40),
        ("tests/data/scenes/bulb_in_shade.gltf", 40),
    ]);
    let cases = scenes.flat_map(|&(file, size)| {
        let size = size.min(40);
        // (bpm and ppm share every kernel with vcm: the two caustic scenes take vcm alone.)
        let merging_only = ["/glass_mirror.gltf", "punctual"]
            .iter()
            .any(|n| file.contains(n));
        let integrators: &[Integrator] = if merging_only {
            &[Integrator::Vcm, Integrator::Bpm, Integrator::Ppm]
        } else {
            &[Integrator::Vcm]
        };
        integrators.iter().map(move |&i| (file, size, i))
    });
    for (file, size, integrator) in cases {
        let scene = load(file, size, size);
        let s = job(integrator, 3, 8, 141);
        let g = on_gpu(&gpu, &scene, &s, &GpuOptions::default());
        let c = on_cpu(&scene, &s);
        let within = stats::fraction_within(&g.film, &c.film, 1e-3);
        println!(
            "{file}, {integrator:?}: {:.2}% of pixels within 1e-3",
            within * 100.0
        );
        assert!(
            within >= 0.99,
            "{file}, {integrator:?}: only {:.2}% of pixels agree",
            within * 100.0
        );
    }
}

#[test]
fn same_bits_between_runs_and_when_sample_ranges_merge() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("tests/data/reference/glass_mirror.gltf", 32, 32);
    let options = GpuOptions::default();
    for integrator in [Integrator::Vcm, Integrator::Bpm] {
        let whole = job(integrator, 4, 8, 9);
        let a = on_gpu(&gpu, &scene, &whole, &options);
        // The points of a grid slot come in any order from run to run; the sums do not.
        assert_eq!(
            a.sums,
            on_gpu(&gpu, &scene, &whole, &options).sums,
            "{integrator:?}: two runs differ"
        );
        // An iteration's radius depends on its sample index alone: ranges merge exactly.
        let mut sums = pathwave::film::sums::FilmSums::new(32, 32);
        for (first, spp) in [(2, 2), (0, 1), (1, 1)] {
            let part = RenderJob {
                first_sample: first,
                spp,
                ..whole
            };
            sums.add(&on_gpu(&gpu, &scene, &part, &options).sums);
        }
        assert_eq!(sums, a.sums, "{integrator:?}: split ranges differ");
        // An image larger than a tile: each tile's light subpaths are stored, then merged with
        // by every tile's camera subpaths (the last tile a short one).
        let tiles = GpuOptions {
            wavefront_size: Some(300),
            ..Default::default()
        };
        let split = on_gpu(&gpu, &scene, &whole, &tiles);
        assert_eq!(split.sums, a.sums, "{integrator:?}: tiles differ from one");
    }
}

#[test]
fn settings_the_wavefront_cannot_merge_with_are_refused() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    let refused = |s: &RenderJob, options: &GpuOptions| {
        let r = pathwave::wavefront::render_with(&gpu, &scene, &bvh, s, options, &|_| {});
        match r {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{:?} with {options:?} rendered", s.integrator),
        }
    };
    // An iteration's light vertices and their grid must fit the device: 2048² pixels at depth
    // 16 keep 15 a light path, a grid of 1 GiB (before anything is allocated).
    let big = load("scenes/cornell.gltf", 2048, 2048);
    let big_bvh = render::build_bvh(&big);
    let r = pathwave::wavefront::render_with(
        &gpu,
        &big,
        &big_bvh,
        &job(Integrator::Vcm, 1, 16, 1),
        &GpuOptions::default(),
        &|_| {},
    );
    let Err(e) = r.map(|_| ()) else {
        panic!("a 2048² vcm render at depth 16 rendered")
    };
    let e = e.to_string();
    assert!(
        e.contains("62914560 light vertices") && e.contains("maxStorageBufferRange"),
        "{e}"
    );
    // One light path per pixel.
    let mut s = job(Integrator::Bpm, 1, 8, 1);
    s.merging.light_paths = Some(100);
    let e = refused(&s, &GpuOptions::default());
    assert!(
        e.contains("--light-paths 100") && e.contains("one light path per pixel"),
        "{e}"
    );
    // Merges are splats of whole paths: no megakernel.
    let mega = GpuOptions {
        schedule: pathwave::wavefront::Schedule::Megakernel,
        ..Default::default()
    };
    let e = refused(&job(Integrator::Ppm, 1, 8, 1), &mega);
    assert!(e.contains("ppm runs as a wavefront only"), "{e}");
}
