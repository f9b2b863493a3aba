//! The film's fixed-point range (issue 18): a tiny, very bright emitter (1e-4 m² of radiance
//! 1e6) renders right with every estimator on both backends and saturates nothing, and a
//! scene past the range is counted and warned about, never clamped in silence.

mod common;

use common::{gpu, load};
use pathwave::film::Film;
use pathwave::render::{self, Integrator, RenderJob};
use serde_json::Value;

const SCENE: &str = "tests/data/scenes/tiny_bright_light.gltf";

fn settings(integrator: Integrator, spp: u32) -> RenderJob {
    RenderJob {
        integrator,
        spp,
        max_depth: 8,
        seed: 3,
        first_sample: 0,
        ..Default::default()
    }
}

/// Per-channel mean of rows 16.. of 64: below the top band, where the light is seen directly
/// (one pixel, which path tracing finds with a few samples in 64).
fn lower_mean(f: &Film) -> [f64; 3] {
    let rows = &f.pixels[16 * f.width as usize..];
    let mut m = [0.0; 3];
    for p in rows {
        for c in 0..3 {
            m[c] += p[c] as f64 / rows.len() as f64;
        }
    }
    m
}

#[test]
fn a_tiny_very_bright_emitter_renders_right_and_saturates_nothing() {
    let scene = load(SCENE, 64, 64);
    let bvh = render::build_bvh(&scene);
    let gpu = {
        let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
        gpu()
    };
    let mut means = Vec::new();
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let s = settings(integrator, 64);
        let cpu = render::render_cpu(&scene, &bvh, &s, &|_| {}).unwrap();
        assert_eq!(cpu.saturated, 0, "{integrator:?}: CPU saturated");
        let m = lower_mean(&cpu.film);
        println!("{integrator:?} CPU: rows 16.. mean {m:?}");
        means.push(m);
        if let Some(gpu) = &gpu {
            let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
            let (g, _) = pathwave::wavefront::render(gpu, &scene, &bvh, &s, None, &|_| {}).unwrap();
            assert_eq!(g.saturated, 0, "{integrator:?}: GPU saturated");
            let mg = lower_mean(&g.film);
            for c in 0..3 {
                assert!(
                    (mg[c] / m[c] - 1.0).abs() < 1e-3,
                    "{integrator:?} GPU {mg:?} CPU {m:?}"
                );
            }
        }
    }
    for m in &means[1..] {
        for c in 0..3 {
            let r = m[c] / means[0][c];
            assert!((r - 1.0).abs() < 0.03, "estimators disagree: {means:?}");
        }
    }
}

/// The tiny light at radiance 1e14: the walls' pixels sum past 2^32 over 64 samples and a sample
/// that sees the light is past 2^31; both backends count the same adds, and the command line
/// warns with the count.
#[test]
fn a_scene_past_the_range_is_counted_and_warned() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut doc: Value =
        serde_json::from_str(&std::fs::read_to_string(root.join(SCENE)).unwrap()).unwrap();
    for m in doc["materials"].as_array_mut().unwrap() {
        if m["name"] == "light" {
            m["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] = 1e14.into();
        }
    }
    doc["buffers"][0]["uri"] = root.join("scenes/cornell.bin").display().to_string().into();
    let path = dir.path().join("too_bright.gltf");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();

    let scene = pathwave::scene::Scene::load_sized(&path, 64, 64).unwrap();
    let bvh = render::build_bvh(&scene);
    let s = settings(Integrator::Path, 64);
    let cpu = render::render_cpu(&scene, &bvh, &s, &|_| {}).unwrap();
    println!("CPU: {} saturated adds", cpu.saturated);
    assert!(cpu.saturated > 0);
    {
        let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(gpu) = gpu() {
            let (g, _) =
                pathwave::wavefront::render(&gpu, &scene, &bvh, &s, None, &|_| {}).unwrap();
            println!("GPU: {} saturated adds", g.saturated);
            assert_eq!(
                g.saturated, cpu.saturated,
                "the same samples saturate on both"
            );
        }
    }
    let out = dir.path().join("out.exr");
    let stats = dir.path().join("stats.json");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .args([
            "render",
            path.to_str().unwrap(),
            "--backend",
            "cpu",
            "--width",
            "64",
        ])
        .args([
            "--height",
            "64",
            "--spp",
            "64",
            "--seed",
            "3",
            // The sampler of `RenderJob::default()`, which made the CPU's count.
            "--sampler",
            "independent",
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--stats", stats.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("passed the fixed-point range"), "{stderr}");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["saturated"], cpu.saturated);
}
