//! Estimator correctness: analytic answers (furnace), agreement between path and light tracing,
//! and agreement with another renderer (Mitsuba 3 references in tests/data/reference).

mod common;

use common::{assert_agree, load, render};
use pathwave::film::Film;
use pathwave::render::{Integrator, UNBOUNDED};

/// Closed box of albedo 1/2 whose walls all emit radiance 1: with at most k segments the pixel
/// value is Σ_{i<k} 0.5^i = 2 (1 - 0.5^k).
fn furnace_exact(k: u32) -> f64 {
    2.0 * (1.0 - 0.5f64.powi(k as i32))
}

fn assert_constant(name: &str, film: &Film, exact: f64, mean_tol: f64, pixel_block_tol: f64) {
    let reference = Film {
        width: film.width,
        height: film.height,
        pixels: vec![glam::Vec3::splat(exact as f32); film.pixels.len()],
    };
    assert_agree(name, film, &reference, mean_tol, pixel_block_tol);
}

#[test]
fn furnace_path_depth_8_is_exact() {
    let scene = load("scenes/furnace.gltf", 64, 64);
    let film = render(&scene, Integrator::Path, 32, 8, 1);
    assert_constant("furnace_path_d8", &film, furnace_exact(8), 0.01, 0.02);
}

#[test]
fn furnace_light_depth_8_is_exact() {
    let scene = load("scenes/furnace.gltf", 64, 64);
    let film = render(&scene, Integrator::Light, 128, 8, 1);
    assert_constant("furnace_light_d8", &film, furnace_exact(8), 0.01, 0.03);
}

#[test]
fn furnace_bdpt_depth_8_is_exact() {
    let scene = load("scenes/furnace.gltf", 64, 64);
    let film = render(&scene, Integrator::Bdpt, 16, 8, 1);
    assert_constant("furnace_bdpt_d8", &film, furnace_exact(8), 0.01, 0.02);
}

#[test]
fn furnace_depths_count_segments() {
    // 1 segment: emission seen directly (1.0); 2: plus one bounce (1.5). Both integrators; light
    // tracing spreads each path's splats over the image, so it needs more paths per pixel.
    let scene = load("scenes/furnace.gltf", 32, 32);
    for (integrator, spp) in [
        (Integrator::Path, 32),
        (Integrator::Light, 256),
        (Integrator::Bdpt, 32),
    ] {
        for k in [1, 2, 3] {
            let film = render(&scene, integrator, spp, k, 2);
            let name = format!("furnace_{integrator:?}_d{k}");
            assert_constant(&name, &film, furnace_exact(k), 0.01, 0.05);
        }
    }
}

#[test]
fn furnace_path_unbounded_converges_to_two() {
    // Unbounded depth relies on Russian roulette, which must stay unbiased.
    let scene = load("scenes/furnace.gltf", 32, 32);
    let film = render(&scene, Integrator::Path, 64, UNBOUNDED, 3);
    assert_constant("furnace_path_dinf", &film, 2.0, 0.01, 0.05);
}

#[test]
fn cornell_path_and_light_agree() {
    let scene = load("scenes/cornell.gltf", 128, 128);
    let path = render(&scene, Integrator::Path, 256, 8, 4);
    let light = render(&scene, Integrator::Light, 256, 8, 5);
    assert_agree("cornell_path_vs_light", &light, &path, 0.01, 0.05);
}

#[test]
fn cornell_bdpt_agrees_with_path_and_light() {
    let scene = load("scenes/cornell.gltf", 128, 128);
    let bdpt = render(&scene, Integrator::Bdpt, 128, 8, 11);
    let path = render(&scene, Integrator::Path, 256, 8, 4);
    let light = render(&scene, Integrator::Light, 256, 8, 5);
    assert_agree("cornell_bdpt_vs_path", &bdpt, &path, 0.01, 0.05);
    assert_agree("cornell_bdpt_vs_light", &bdpt, &light, 0.01, 0.05);
}

/// scenes/lamp.gltf with its lamp double-sided (it then lights the floor too), written next to
/// the test's other files.
fn two_sided_lamp(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::repo("scenes/lamp.gltf")).unwrap();
    let mut gltf: serde_json::Value = serde_json::from_str(&text).unwrap();
    for m in gltf["materials"].as_array_mut().unwrap() {
        if m["name"] == "lamp" {
            m["doubleSided"] = true.into();
        }
    }
    let path = dir.join("lamp_two_sided.gltf");
    std::fs::write(&path, gltf.to_string()).unwrap();
    path
}

#[test]
fn lamp_bdpt_agrees_with_path_one_and_two_sided() {
    // Light that reaches the room only after a bounce (where bdpt wins), and a double-sided
    // emitter, whose light subpaths pick a side.
    let dir = tempfile::tempdir().unwrap();
    let two_sided = two_sided_lamp(dir.path());
    for (name, file) in [
        ("lamp", common::repo("scenes/lamp.gltf")),
        ("lamp_two_sided", two_sided),
    ] {
        let scene = pathwave::scene::Scene::load(&file, 64, 64).unwrap();
        let bdpt = render(&scene, Integrator::Bdpt, 256, 8, 13);
        let path = render(&scene, Integrator::Path, 1024, 8, 14);
        assert_agree(&format!("{name}_bdpt_vs_path"), &bdpt, &path, 0.01, 0.05);
    }
}

/// Mitsuba renders 256×256 with a box filter; averaging 2×2 blocks gives the 128×128 image of
/// the same camera, so the tests render at 128×128 and still use 16×16 blocks.
fn mitsuba(name: &str) -> Film {
    let path = common::repo(&format!("tests/data/reference/{name}"));
    Film::load_exr(&path)
        .expect("reference image")
        .downsample(2)
}

#[test]
fn cornell_path_matches_mitsuba() {
    let scene = load("tests/data/reference/cornell.gltf", 128, 128);
    let film = render(&scene, Integrator::Path, 256, 8, 6);
    assert_agree(
        "cornell_path_vs_mitsuba",
        &film,
        &mitsuba("cornell_path_d8.exr"),
        0.01,
        0.05,
    );
}

#[test]
fn cornell_light_matches_mitsuba_light_tracer() {
    let scene = load("tests/data/reference/cornell.gltf", 128, 128);
    let film = render(&scene, Integrator::Light, 256, 8, 7);
    assert_agree(
        "cornell_light_vs_mitsuba",
        &film,
        &mitsuba("cornell_ptracer_d8.exr"),
        0.01,
        0.05,
    );
}

#[test]
fn cornell_bdpt_matches_mitsuba() {
    let scene = load("tests/data/reference/cornell.gltf", 128, 128);
    let film = render(&scene, Integrator::Bdpt, 128, 8, 12);
    assert_agree(
        "cornell_bdpt_vs_mitsuba",
        &film,
        &mitsuba("cornell_path_d8.exr"),
        0.01,
        0.05,
    );
}

#[test]
fn same_seed_same_image_any_thread_count() {
    let scene = load("scenes/cornell.gltf", 48, 48);
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let pool = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let a = pool(3).install(|| render(&scene, integrator, 8, 8, 9));
        let b = pool(1).install(|| render(&scene, integrator, 8, 8, 9));
        assert!(
            a == b,
            "{integrator:?}: images differ between 3 threads and 1"
        );
        let c = render(&scene, integrator, 8, 8, 10);
        assert!(a != c, "{integrator:?}: the seed changes nothing");
    }
}
