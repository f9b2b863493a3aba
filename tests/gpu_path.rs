//! The wavefront path tracer on Vulkan (lavapipe in CI) against the CPU reference, with the
//! validation layer on. Skipped, with a message, where no Vulkan device exists.

mod common;

use common::{assert_agree, gpu, load};
use pathwave::film::{stats, Film};
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob, Rendered};
use pathwave::scene::Scene;
use pathwave::wavefront::{self, GpuStats, Stage, Traversal};

fn settings(spp: u32, max_depth: u32, seed: u32) -> RenderJob {
    RenderJob {
        integrator: Integrator::Path,
        spp,
        max_depth,
        seed,
        first_sample: 0,
        ..Default::default()
    }
}

fn render_gpu(gpu: &Gpu, scene: &Scene, s: RenderJob, size: Option<u32>) -> (Rendered, GpuStats) {
    let bvh = render::build_bvh(scene);
    let out = wavefront::render(gpu, scene, &bvh, &s, size, &|_| {}).expect("GPU render");
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    assert_eq!(out.0.invalid_samples, 0, "non-finite samples");
    out
}

fn render_cpu(scene: &Scene, s: RenderJob) -> Film {
    let bvh = render::build_bvh(scene);
    render::render_cpu(scene, &bvh, &s, &|_| {}).unwrap().film
}

/// The stats' JSON names the stages and the traversal by the strings that scripts and the bench
/// readers parse.
#[test]
fn the_stats_json_names_stages_and_traversals() {
    for stage in Stage::ALL {
        assert_eq!(serde_json::to_value(stage).unwrap(), stage.name());
    }
    assert_eq!(Stage::ExtendShade.to_string(), "extend_shade");
    assert_eq!(serde_json::to_value(Traversal::Bvh).unwrap(), "bvh");
    assert_eq!(
        serde_json::to_value(Traversal::RayQuery).unwrap(),
        "ray-query"
    );
}

#[test]
fn same_seed_traces_the_same_paths_as_the_cpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    for &(file, size) in common::SAME_SEED_SCENES {
        let scene = load(file, size, size);
        let s = settings(8, 8, 21);
        let (g, _) = render_gpu(&gpu, &scene, s, None);
        let c = render_cpu(&scene, s);
        let within = stats::fraction_within(&g.film, &c, 1e-3);
        println!("{file}: {:.2}% of pixels within 1e-3", within * 100.0);
        // At most 1% of pixels off by more than 1e-3 (float rounding that sends a path down
        // another branch); measured on lavapipe: all of them within.
        assert!(
            within >= 0.99,
            "{file}: only {:.2}% of pixels agree",
            within * 100.0
        );
    }
}

#[test]
fn deep_passes_that_end_early_trace_the_cpus_paths() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // A pass deeper than its first piece runs in pieces, and ends once a piece leaves no ray
    // (run.rs): inside the glass sphere paths bounce past 100 segments in most passes, in the
    // diffuse Cornell box roulette ends every path within a few pieces. Every estimator with
    // unbounded depth must still trace the CPU's paths (a pass ended while rays were left
    // would lose their light), and twice the same bits.
    for (file, size) in [
        ("tests/data/scenes/glass_sphere.gltf", 24),
        ("scenes/cornell.gltf", 24),
    ] {
        let scene = load(file, size, size);
        for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
            let s = RenderJob {
                integrator,
                ..settings(4, render::UNBOUNDED, 17)
            };
            let (g, _) = render_gpu(&gpu, &scene, s, None);
            let (again, _) = render_gpu(&gpu, &scene, s, None);
            assert!(
                g.film.pixels == again.film.pixels,
                "{file}, {integrator:?}: two runs differ"
            );
            let c = render_cpu(&scene, s);
            let within = stats::fraction_within(&g.film, &c, 1e-3);
            println!(
                "{file}, {integrator:?}, unbounded: {:.2}% of pixels within 1e-3",
                within * 100.0
            );
            assert!(
                within >= 0.99,
                "{file}, {integrator:?}: only {:.2}% of pixels agree",
                within * 100.0
            );
        }
    }
}

#[test]
fn cut_out_and_blended_surfaces_read_their_analytic_values_on_the_gpu() {
    // The traversal's alpha test (shared/bvh.wgsl), with TEXCOORD_1, KHR_texture_transform and
    // COLOR_0 alpha, for every estimator: tests/common's assert_alpha_screen.
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("tests/data/scenes/alpha_screen.gltf", 64, 64);
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let s = RenderJob {
            integrator,
            ..settings(64, 8, 44)
        };
        let (g, _) = render_gpu(&gpu, &scene, s, None);
        common::assert_alpha_screen(&format!("gpu_alpha_screen_{integrator:?}"), &g.film);
    }
}

#[test]
fn a_texture_beyond_the_first_texel_layer_reads_the_same() {
    // The texel table's layers hold 2^26 texels each (gpu::table::LAYER_ROWS, four to a row): an
    // unused 4096 × 16385 texture in front of alpha_screen's checker puts the checker in the
    // second layer, where the shader's layer arithmetic must still find it.
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let mut scene = load("tests/data/scenes/alpha_screen.gltf", 64, 64);
    let filler = pathwave::scene::Texture {
        width: 4096,
        height: 16385,
        texels: vec![[255, 0, 255, 255]; 4096 * 16385],
        ..scene.textures[0].clone()
    };
    assert!(filler.texels.len() as u64 > 4 * pathwave::gpu::table::LAYER_ROWS);
    scene.textures.insert(0, filler);
    for m in &mut scene.materials {
        if let Some(r) = &mut m.base_color_texture {
            r.texture += 1;
        }
    }
    let (g, _) = render_gpu(&gpu, &scene, settings(16, 8, 45), None);
    common::assert_alpha_screen("gpu_alpha_screen_second_layer", &g.film);
}

#[test]
fn cornell_matches_the_cpu_and_mitsuba_statistically() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // A Cornell camera sample has a heavy tail (light reached by BSDF sampling), so the image
    // mean needs millions of samples to settle within 1%: 2M on the GPU here.
    let scene = load("scenes/cornell.gltf", 128, 128);
    let (g, _) = render_gpu(&gpu, &scene, settings(128, 8, 31), None);
    // Different seeds: independent estimates, so agreement is not a shared-noise artefact.
    let c = render_cpu(&scene, settings(512, 8, 32));
    // Measured per channel: means 0.05% and 0.08%, worst blocks 3.3% and 2.7%.
    assert_agree("gpu_vs_cpu_cornell", &g.film, &c, 0.01, 0.05);
    let path = common::repo("tests/data/reference/cornell_path_d8.exr");
    let mitsuba = Film::load_exr(&path).unwrap().downsample(2);
    assert_agree("gpu_vs_mitsuba_cornell", &g.film, &mitsuba, 0.01, 0.05);
}

#[test]
fn furnace_is_exact_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/furnace.gltf", 64, 64);
    let (g, _) = render_gpu(&gpu, &scene, settings(32, 8, 41), None);
    let exact = Film {
        width: 64,
        height: 64,
        pixels: vec![glam::Vec3::splat(2.0 * (1.0 - 0.5f32.powi(8))); 64 * 64],
    };
    // Measured per channel: mean 0.00%, worst block 0.5%.
    assert_agree("gpu_furnace_d8", &g.film, &exact, 0.01, 0.02);
}

#[test]
fn tiles_and_batches_do_not_change_the_image() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 40, 40);
    let s = settings(4, 6, 51);
    // 1600 pixels in tiles of 1000 and 600, against one tile of all.
    let (a, _) = render_gpu(&gpu, &scene, s, Some(1000));
    let (b, _) = render_gpu(&gpu, &scene, s, None);
    assert!(a.film == b.film, "tiling changed the image");
    let (c, _) = render_gpu(&gpu, &scene, s, None);
    assert!(b.film == c.film, "the same render gave another image");
}

#[test]
fn paired_deep_passes_give_the_pixel_by_pixel_image() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // A small image of unbounded depth fills the wavefront with (pixel, sample) pairs (light
    // tracing: (index, sample)): 128² × 32 spp is 8 tiles of 65,536 pairs in two lists, each
    // tile run open-ended, its end in the next tile's first batch and the list's last end in
    // a batch of its own. A tile whose end were lost, or run over another list, would change
    // the sums; pixel by pixel (a wavefront of 16,384, one sample a pass) they are the same.
    let scene = load("scenes/cornell.gltf", 128, 128);
    for integrator in [Integrator::Path, Integrator::Light] {
        let s = RenderJob {
            integrator,
            ..settings(32, render::UNBOUNDED, 71)
        };
        let (paired, ps) = render_gpu(&gpu, &scene, s, None);
        let (by_pixel, bs) = render_gpu(&gpu, &scene, s, Some(128 * 128));
        assert_eq!(
            (ps.paths_in_flight, bs.paths_in_flight),
            (65_536, 16_384),
            "{integrator:?}: the plans"
        );
        assert!(
            ps.batches < bs.batches,
            "{integrator:?}: {} batches paired, {} by pixel",
            ps.batches,
            bs.batches
        );
        assert!(
            paired.film == by_pixel.film,
            "{integrator:?}: paired deep passes changed the image"
        );
        assert_eq!(paired.rays, by_pixel.rays, "{integrator:?}: the same rays");
    }
}

#[test]
fn stats_count_every_stage_and_add_up() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // Large enough that the submit overhead outside the timestamps (about 8 ms a batch on
    // lavapipe) is small: at 8 spp the faster wavefront left the ratio at 0.90-0.93.
    let scene = load("scenes/cornell.gltf", 128, 128);
    let spp = 32;
    let depth = 5;
    let bvh = render::build_bvh(&scene);
    for schedule in [wavefront::Schedule::Wavefront, wavefront::Schedule::Staged] {
        let options = wavefront::GpuOptions {
            schedule,
            ..Default::default()
        };
        let (r, st) = wavefront::render_with(
            &gpu,
            &scene,
            &bvh,
            &settings(spp, depth, 61),
            &options,
            &|_| {},
        )
        .unwrap();
        assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
        assert_eq!(st.rays_per_bounce.len(), depth as usize);
        assert_eq!(
            st.rays_per_bounce[0],
            128 * 128 * spp as u64,
            "every camera ray extended"
        );
        assert!(
            st.rays_per_bounce.windows(2).all(|w| w[1] <= w[0]),
            "queues only shrink"
        );
        assert_eq!(
            st.shadow_rays_per_bounce[depth as usize - 1],
            0,
            "no NEE past max depth"
        );
        assert_eq!(
            r.rays,
            st.rays_per_bounce.iter().sum::<u64>() + st.shadow_rays_per_bounce.iter().sum::<u64>()
        );
        let dispatches = |n: Stage| {
            st.stages
                .iter()
                .find(|s| s.name == n)
                .map_or(0, |s| s.dispatches)
        };
        // Where the queue stages claim their items (lavapipe), no dispatch needs sizing.
        let setups = if st.claim_groups.is_some() {
            0
        } else {
            depth + 1
        };
        // A pass per sample of the image; an image smaller than the wavefront fills it with
        // several samples a pixel (Plan::paired), so it takes fewer passes.
        let passes = (128 * 128 * spp as u64).div_ceil(st.paths_in_flight as u64);
        if schedule == wavefront::Schedule::Staged {
            assert_eq!(passes, spp as u64, "staged passes take one sample a pixel");
        }
        // The wavefront's shade finds the closest hits itself; staged, extend does.
        let staged = schedule == wavefront::Schedule::Staged;
        let (extend, fused) = if staged { (depth, 0) } else { (0, depth) };
        for (name, per_pass) in [
            (Stage::Generate, 1),
            (Stage::Extend, extend),
            (Stage::Shade, extend),
            (Stage::ExtendShade, fused),
            (Stage::Connect, depth),
            (Stage::DispatchSetup, setups),
            (Stage::Accumulate, 1),
        ] {
            assert_eq!(
                dispatches(name),
                per_pass as u64 * passes,
                "{schedule:?}: {name} dispatches"
            );
        }
        let ratio = st.gpu_seconds / st.batch_wall_seconds;
        println!(
            "stage times {:.4} s, batch wall time {:.4} s",
            st.gpu_seconds, st.batch_wall_seconds
        );
        assert!(
            (0.9..=1.1).contains(&ratio),
            "{schedule:?}: stage times add up to {ratio:.3} of the batch time"
        );
    }
}

/// A film (and AOV film) needing more storage buffers than the device binds to a stage is a
/// clear error, not a panic: forced here with tiny buffers (`film_buffer_pixels`), since a
/// real one is an image the device's buffers cannot split to (lavapipe: about 61 M pixels, or
/// about 17 M with the AOVs; tests/gpu_big_film.rs renders 4096²).
#[test]
fn a_film_over_the_buffer_limit_is_a_clear_error() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 64, 48);
    let bvh = render::build_bvh(&scene);
    // 3072 buffers of one pixel, past every limit; 31 of 100 pixels each for the film and the
    // AOVs, past 32 together.
    for (film_buffer_pixels, aovs) in [(1, false), (100, true)] {
        let options = wavefront::GpuOptions {
            film_buffer_pixels: Some(film_buffer_pixels),
            aovs,
            ..Default::default()
        };
        let err = wavefront::render_with(&gpu, &scene, &bvh, &settings(1, 2, 0), &options, &|_| {})
            .expect_err("an error");
        let msg = err.to_string();
        assert!(
            matches!(err, pathwave::Error::Settings(_))
                && msg.contains("film needs")
                && msg.contains("storage buffers")
                && msg.contains("maxStorageBufferRange")
                && msg.contains("AOV") == aovs,
            "{msg}"
        );
    }
}

/// An oversized wavefront: path state past the device's buffer limit, or more workgroups than
/// it dispatches, is an error that names the buffer or the limit and what to change.
#[test]
fn an_oversized_wavefront_is_a_clear_error() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 2048, 2048);
    let bvh = render::build_bvh(&scene);
    let bdpt = RenderJob {
        integrator: Integrator::Bdpt,
        ..settings(1, 8, 0)
    };
    let msg = wavefront::render(&gpu, &scene, &bvh, &bdpt, Some(4_000_000), &|_| {})
        .expect_err("an error")
        .to_string();
    assert!(
        msg.contains("buffer '")
            && msg.contains("maxStorageBufferRange")
            && msg.contains("--wavefront-size"),
        "{msg}"
    );
    let groups = gpu.limits.max_compute_work_group_count[0] as u64;
    let too_many = ((groups + 1) * 64).min(2048 * 2048) as u32;
    if too_many as u64 > groups * 64 {
        let msg = wavefront::render(
            &gpu,
            &scene,
            &bvh,
            &settings(1, 2, 0),
            Some(too_many),
            &|_| {},
        )
        .expect_err("an error")
        .to_string();
        assert!(
            msg.contains("workgroups") && msg.contains("--wavefront-size"),
            "{msg}"
        );
    }
}

/// A batch past its fence's time bound (forced here to 1 ms; a hung or lost device on real
/// hardware) is reported with the batch and the stage it was in, and the command exits 1 at
/// once, writing nothing, instead of waiting on the device or tearing it down under its work.
#[test]
fn a_device_that_stops_answering_is_reported_with_its_stage() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fault.exr");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .args([
            "render",
            "scenes/cornell.gltf",
            "--backend",
            "vulkan",
            "--spp",
            "4",
        ])
        .args([
            "--width",
            "64",
            "--height",
            "64",
            "-o",
            out.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("PATHWAVE_FENCE_TIMEOUT_MS", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    for needle in [
        "device fault",
        "did not finish within",
        // An image smaller than the wavefront runs (pixel, sample) pairs (Plan::paired).
        "batch 1 ((pixel, sample) pairs 0..",
        // The stage the marker had reached (the kernels are compiled before the first batch,
        // so which one depends on the machine).
        "(stage ",
    ] {
        assert!(stderr.contains(needle), "{needle:?} not in {stderr}");
    }
    assert!(!out.exists());
}

#[test]
fn an_unknown_device_is_a_clear_error() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    if gpu().is_none() {
        return;
    }
    let msg = Gpu::with_validation(Some("no-such-device-xyz"), false)
        .err()
        .unwrap()
        .to_string();
    assert!(
        msg.contains("no Vulkan device matches 'no-such-device-xyz'"),
        "{msg}"
    );
}

#[test]
fn megakernel_and_staged_give_the_wavefronts_image() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 64, 64);
    let bvh = render::build_bvh(&scene);
    let s = settings(8, 8, 121);
    let run = |schedule| {
        let options = wavefront::GpuOptions {
            schedule,
            ..Default::default()
        };
        wavefront::render_with(&gpu, &scene, &bvh, &s, &options, &|_| {}).unwrap()
    };
    let (w, ws) = run(wavefront::Schedule::Wavefront);
    let (m, ms) = run(wavefront::Schedule::Megakernel);
    let (st, _) = run(wavefront::Schedule::Staged);
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    // Extend in its own dispatch or in shade's: the same paths, the same sums.
    let within = stats::fraction_within(&st.film, &w.film, 1e-5);
    assert!(
        within >= 0.99,
        "staged: {:.2}% of pixels agree",
        within * 100.0
    );
    assert_eq!(st.rays, w.rays, "staged: the same rays");
    // The same shared functions trace the same paths: only compiler rounding may differ.
    let within = stats::fraction_within(&m.film, &w.film, 1e-5);
    assert!(within >= 0.99, "{:.2}% of pixels agree", within * 100.0);
    assert_eq!(m.rays, w.rays, "both cast the same rays");
    assert_eq!(
        ms.rays_per_bounce[0],
        ws.rays_per_bounce.iter().sum::<u64>()
    );
    assert!(ms
        .stages
        .iter()
        .any(|s| s.name == Stage::Megakernel && s.dispatches == 8));
}

#[test]
fn claimed_and_indirect_queues_give_the_same_image() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 48, 48);
    let bvh = render::build_bvh(&scene);
    let (spp, depth) = (4, 6);
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let s = RenderJob {
            integrator,
            ..settings(spp, depth, 131)
        };
        let run = |queues| {
            let options = wavefront::GpuOptions {
                queues,
                ..Default::default()
            };
            wavefront::render_with(&gpu, &scene, &bvh, &s, &options, &|_| {})
        };
        let (i, is) = run(wavefront::Queues::Indirect).unwrap();
        assert_eq!(is.claim_groups, None);
        let setups = is.stages.iter().find(|s| s.name == Stage::DispatchSetup);
        assert!(setups.is_some_and(|s| s.dispatches > 0), "{integrator:?}");
        let (c, cs) = match run(wavefront::Queues::Claimed) {
            Ok(out) => out,
            Err(e) => {
                // Only lavapipe's lockstep subgroups make claiming safe.
                let msg = e.to_string();
                assert!(msg.contains("--queues claimed needs a CPU"), "{msg}");
                println!("{}: claimed queues not offered: {msg}", gpu.info.name);
                return;
            }
        };
        assert!(cs.claim_groups.is_some_and(|g| g > 0));
        assert!(
            !cs.stages.iter().any(|s| s.name == Stage::DispatchSetup),
            "claimed queues need no dispatch sizes"
        );
        assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
        // The same paths in another order: only compiler rounding may differ.
        assert_eq!(c.rays, i.rays, "{integrator:?}: both cast the same rays");
        let within = stats::fraction_within(&c.film, &i.film, 1e-5);
        assert!(
            within >= 0.99,
            "{integrator:?}: {:.2}% of pixels agree",
            within * 100.0
        );
    }
}

#[test]
fn the_gpu_wide_bvh_finds_the_cpu_bvh_hits() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // Through the GPU's 4-wide BVH (shaders/bvh_test.wgsl) and the CPU's binary one.
    assert_traversal_finds_the_cpu_bvh_hits(&gpu, Traversal::Bvh);
}

#[test]
fn the_traversal_counts_its_iterations() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // For the ray_order bench's lane efficiency (bvh_order with COUNT_ITERATIONS): rays from
    // inside the closed Cornell box iterate at least once and at most once per wide node and
    // leaf; a ray from outside pointing away from the box's bounds never enters the root's
    // children; and the counts follow the queue's order.
    let scene = load("scenes/cornell.gltf", 8, 8);
    let bvh = render::build_bvh(&scene);
    let (wide, _) = pathwave::wavefront::layout::wide_bvh(&bvh).unwrap();
    let c = scene.bounds().center();
    let mut origins = vec![[c.x, c.y, c.z, 0.0]; 64];
    let mut dirs: Vec<[f32; 4]> = (0..64)
        .map(|i| {
            let a = i as f32 * 0.7;
            let d = glam::Vec3::new(a.cos(), (i as f32 * 0.3).sin(), a.sin()).normalize();
            [d.x, d.y, d.z, 0.0]
        })
        .collect();
    let far = c + scene.bounds().extent() * 4.0;
    origins[63] = [far.x, far.y, far.z, 0.0];
    dirs[63] = [1.0, 1.0, 1.0, 0.0];
    let queue: Vec<u32> = (0..64).rev().collect();
    let rays = pathwave::wavefront::bvh_check::OrderedRays {
        origins: &origins,
        dirs: &dirs,
        queue: &queue,
    };
    let counts = rays.iterations(&gpu, &scene, &bvh).expect("GPU rays");
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    let most = (wide.len() + bvh.nodes.iter().filter(|n| n.is_leaf()).count()) as u32;
    assert_eq!(
        counts[0], 0,
        "the ray that misses the box (slot 63, first in the queue)"
    );
    for (k, &n) in counts.iter().enumerate().skip(1) {
        assert!((1..=most).contains(&n), "slot {}: {n} iterations", queue[k]);
    }
}

#[test]
fn ray_queries_find_the_cpu_bvh_hits() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    if !gpu.info.ray_query {
        common::skip(
            "ray-query test",
            &format!("device {} has no ray queries", gpu.info.name),
            "PATHWAVE_REQUIRE_GPU",
        );
        return;
    }
    // Through the acceleration structure the device built (--traversal ray-query).
    assert_traversal_finds_the_cpu_bvh_hits(&gpu, Traversal::RayQuery);
}

/// Random rays from inside each scene's bounding sphere find, through `traversal`, the closest
/// hits of the CPU's BVH, and any_hit answers as it does.
fn assert_traversal_finds_the_cpu_bvh_hits(gpu: &pathwave::gpu::Gpu, traversal: Traversal) {
    for file in [
        "scenes/cornell.gltf",
        "tests/data/scenes/smooth_area.gltf",
        "tests/data/scenes/white_sphere.gltf",
        "scenes/lamp.gltf",
        "tests/data/models/OrientationTest/glTF-Binary/OrientationTest.glb",
    ] {
        let scene = load(file, 8, 8);
        let bvh = render::build_bvh(&scene);
        let rays = pathwave::wavefront::bvh_check::trace_random_rays(
            gpu, &scene, &bvh, 20_000, 5, traversal,
        )
        .expect("GPU rays");
        assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
        let (mut hits, mut differ, mut any_wrong) = (0, 0, 0);
        for r in &rays {
            let cpu = bvh.closest_hit(&pathwave::bvh::Ray {
                origin: r.origin,
                dir: r.dir,
                t_max: f32::INFINITY,
            });
            match (r.hit, cpu) {
                (None, None) => {}
                (Some((t, b1, b2, tri)), Some(c)) => {
                    hits += 1;
                    // Another triangle at the same distance is a shared edge, not a difference.
                    let same_triangle =
                        tri == c.triangle && (b1 - c.b1).abs() < 1e-3 && (b2 - c.b2).abs() < 1e-3;
                    if !same_triangle && (t - c.t).abs() > 1e-4 * c.t.max(1.0) {
                        differ += 1;
                    }
                    if r.any_before_half || !r.any_before_end {
                        any_wrong += 1;
                    }
                }
                _ => differ += 1,
            }
        }
        println!(
            "{file} ({traversal:?}): {hits} of {} rays hit; {differ} closest hits differ, {any_wrong} any-hit answers wrong",
            rays.len()
        );
        assert!(
            hits > 1000,
            "{file}: too few hits ({hits}) to test anything"
        );
        // Rays through an edge may slip past on one side only: at most 1 in 5000.
        assert!(differ <= 4, "{file} ({traversal:?}): {differ} rays differ");
        assert!(
            any_wrong <= 4,
            "{file} ({traversal:?}): {any_wrong} any-hit answers wrong"
        );
    }
}

#[test]
fn the_white_sphere_reads_one_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // As tests/estimators.rs on the CPU: the flat white sphere under the environment reads 1 from
    // 2 segments on, within 5e-4 (path, bdpt; standard error about 1.6e-4 at 1024 spp) and 5e-3
    // (light, about 2e-3).
    let scene = load("tests/data/scenes/white_sphere.gltf", 64, 64);
    let direct = render_cpu(&scene, settings(16, 1, 1));
    for (integrator, tol) in [
        (Integrator::Path, 5e-4),
        (Integrator::Bdpt, 5e-4),
        (Integrator::Light, 5e-3),
    ] {
        let s = RenderJob {
            integrator,
            ..settings(1024, 2, 77)
        };
        let (g, _) = render_gpu(&gpu, &scene, s, None);
        let (mean, err) = common::covered_mean(&g.film, &direct);
        println!("white sphere on the GPU, {integrator:?}: {mean:?} ± {err:?}");
        for c in 0..3 {
            assert!(
                (mean[c] - 1.0).abs() <= tol,
                "{integrator:?}, channel {c}: {} ± {} (bound {tol})",
                mean[c],
                err[c]
            );
        }
    }
}

#[test]
fn grey_mirror_and_glass_spheres_read_their_furnace_values_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // As tests/estimators.rs on the CPU: 0.5, 1 and 1 on the sphere (a light tracer cannot see
    // the mirror or the glass: 0), within 0.5% of the value. Unbounded depth is MAX_BOUNCES
    // bounces of every pass, most of them empty, whose dispatches cost lavapipe about 0.1 ms
    // (path) and 1 ms (bdpt) each: many pixels and few passes keep that down.
    for &(file, depth, value, light_value) in common::FURNACE_SPHERES {
        let scene = load(file, 128, 128);
        let direct = render_cpu(&scene, settings(4, 1, 1));
        for (integrator, spp, expected) in [
            (Integrator::Path, 64, value),
            (Integrator::Bdpt, 32, value),
            (Integrator::Light, 128, light_value),
        ] {
            let s = RenderJob {
                integrator,
                ..settings(spp, depth, 91)
            };
            let (g, _) = render_gpu(&gpu, &scene, s, None);
            let what = format!("{file} on the GPU, {integrator:?}");
            common::assert_covered_mean(&what, &g.film, &direct, expected, 5e-3 * value);
        }
    }
}

#[test]
fn glass_and_mirror_match_mitsuba_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // Smooth glass and a mirror in the Cornell box (tests/materials.rs on the CPU), at a quarter
    // of the reference's resolution; blocks within 7%, as on the CPU (the ceiling's caustics). Measured per
    // channel: mean 0.13%, worst block 4.1%.
    let scene = load("tests/data/reference/glass_mirror.gltf", 64, 64);
    let (g, _) = render_gpu(&gpu, &scene, settings(1024, 8, 131), None);
    let (mitsuba, _) = common::mitsuba_reference("glass_mirror_path_d8", 4);
    assert_agree("gpu_glass_mirror_vs_mitsuba", &g.film, &mitsuba, 0.01, 0.07);
}

#[test]
fn glass_and_mirror_furnace_reads_two_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    // tests/materials.rs's furnace (smooth glass and a white mirror in emitting walls) with the
    // wavefront's deepest paths (MAX_BOUNCES = 256 segments: 2 − 2⁻²⁵⁵ on the walls): 2 for
    // path and bdpt; light tracing, which cannot see the spheres, 2 × each pixel's share of
    // directly seen wall.
    // Measured per channel: means within 0.16% (path and bdpt read 0.15% low, as on the CPU:
    // the spheres' interpolated normals, under the no-leak rule, lose light at grazing
    // silhouettes), worst blocks 0.4%.
    let scene = load("tests/data/scenes/furnace_glass_mirror.gltf", 32, 32);
    let two = Film {
        width: 32,
        height: 32,
        pixels: vec![glam::Vec3::splat(2.0); 32 * 32],
    };
    let mut walls = render_cpu(&scene, settings(256, 1, 9));
    walls.scale(2.0);
    for (integrator, spp, reference, block) in [
        (Integrator::Path, 64, &two, 0.03),
        (Integrator::Bdpt, 32, &two, 0.03),
        (Integrator::Light, 512, &walls, 0.05),
    ] {
        let s = RenderJob {
            integrator,
            ..settings(spp, wavefront::MAX_BOUNCES, 10)
        };
        let (g, _) = render_gpu(&gpu, &scene, s, None);
        let name = format!("gpu_furnace_glass_mirror_{integrator:?}");
        assert_agree(&name, &g.film, reference, 0.01, block);
    }
}
