//! `--traversal ray-query`: the wavefront with the device's acceleration structure and ray
//! queries renders what it renders with our BVH, held to independent references (Mitsuba, the
//! BVH traversal with another seed, the analytic values of a furnace and of the alpha screen). The hits themselves are
//! held to the CPU BVH's in tests/gpu_path.rs.

mod common;

use common::{assert_agree, gpu, load};
use pathwave::film::Film;
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::scene::Scene;
use pathwave::wavefront::{self, GpuOptions, Traversal};

fn settings(integrator: Integrator, spp: u32, seed: u32) -> RenderJob {
    RenderJob {
        integrator,
        spp,
        max_depth: 8,
        seed,
        first_sample: 0,
        ..Default::default()
    }
}

fn render(gpu: &Gpu, scene: &Scene, s: RenderJob, traversal: Traversal) -> Film {
    let bvh = render::build_bvh(scene);
    let options = GpuOptions {
        traversal,
        ..Default::default()
    };
    let (r, _) =
        wavefront::render_with(gpu, scene, &bvh, &s, &options, &|_| {}).expect("GPU render");
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    assert_eq!(r.invalid_samples, 0, "non-finite samples");
    r.film
}

/// The device, where it has ray queries (a skip otherwise, a failure under PATHWAVE_REQUIRE_GPU:
/// CI's lavapipe 25 has them).
fn ray_query_gpu() -> Option<Gpu> {
    let gpu = gpu()?;
    if !gpu.info.ray_query {
        common::skip(
            "ray-query test",
            &format!("device {} has no ray queries", gpu.info.name),
            "PATHWAVE_REQUIRE_GPU",
        );
        return None;
    }
    Some(gpu)
}

#[test]
fn ray_query_renders_match_mitsuba_and_the_bvh() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = ray_query_gpu() else { return };
    // Path tracing against Mitsuba on the Cornell box (2M samples, as tests/gpu_path.rs).
    let cornell = load("scenes/cornell.gltf", 128, 128);
    let g = render(
        &gpu,
        &cornell,
        settings(Integrator::Path, 128, 61),
        Traversal::RayQuery,
    );
    let mitsuba = Film::load_exr(&common::repo("tests/data/reference/cornell_path_d8.exr"))
        .unwrap()
        .downsample(2);
    assert_agree("ray_query_cornell_vs_mitsuba", &g, &mitsuba, 0.01, 0.05);
    // Glass and a mirror in emitting walls read 2 (tests/gpu_path.rs's furnace), with the
    // deepest paths: rays that leave surfaces from inside, through the structure's back faces.
    let furnace = load("tests/data/scenes/furnace_glass_mirror.gltf", 32, 32);
    let s = RenderJob {
        max_depth: wavefront::MAX_BOUNCES,
        ..settings(Integrator::Path, 64, 62)
    };
    let g = render(&gpu, &furnace, s, Traversal::RayQuery);
    let two = Film {
        width: 32,
        height: 32,
        pixels: vec![glam::Vec3::splat(2.0); 32 * 32],
    };
    assert_agree("ray_query_furnace_glass_mirror", &g, &two, 0.01, 0.03);
    // Light tracing and bdpt (shadow rays to the camera and between subpaths) against the BVH
    // traversal with another seed.
    let small = load("scenes/cornell.gltf", 64, 64);
    for (integrator, spp) in [(Integrator::Light, 256), (Integrator::Bdpt, 64)] {
        let rq = render(
            &gpu,
            &small,
            settings(integrator, spp, 63),
            Traversal::RayQuery,
        );
        let bvh = render(&gpu, &small, settings(integrator, spp, 64), Traversal::Bvh);
        assert_agree(
            &format!("ray_query_vs_bvh_cornell_{integrator:?}"),
            &rq,
            &bvh,
            0.01,
            0.05,
        );
    }
}

#[test]
fn ray_queries_let_rays_through_cut_out_and_blended_surfaces() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = ray_query_gpu() else { return };
    // The alpha-tested triangles are the structure's second geometry, not opaque: their
    // candidates come back to the shader, which lets the ray pass where alpha says.
    let scene = load("tests/data/scenes/alpha_screen.gltf", 64, 64);
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let g = render(
            &gpu,
            &scene,
            settings(integrator, 64, 44),
            Traversal::RayQuery,
        );
        common::assert_alpha_screen(&format!("ray_query_alpha_screen_{integrator:?}"), &g);
    }
}

#[test]
fn the_command_line_takes_and_reports_the_traversal() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = ray_query_gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    // On lavapipe auto is our BVH (its ray queries are slower); on GPUs with them, ray queries.
    let auto = if gpu.info.kind == pathwave::gpu::DeviceKind::Cpu {
        "bvh"
    } else {
        "ray-query"
    };
    drop(gpu);
    for (asked, used) in [("ray-query", "ray-query"), ("bvh", "bvh"), ("auto", auto)] {
        let out = dir.path().join(format!("{asked}.exr"));
        let stats = dir.path().join(format!("{asked}.json"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_pathwave"))
            .args(["render", "scenes/cornell.gltf", "--backend", "vulkan"])
            .args(["--spp", "1", "--width", "16", "--height", "16"])
            .args(["--traversal", asked, "--output", out.to_str().unwrap()])
            .args(["--stats", stats.to_str().unwrap()])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        assert_eq!(
            json["gpu"]["traversal"], used,
            "--traversal {asked}: {json}"
        );
    }
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .arg("devices")
        .output()
        .unwrap();
    let listed = String::from_utf8_lossy(&o.stdout);
    assert!(listed.contains("ray queries true"), "{listed}");
}
