//! Estimator correctness: analytic answers (furnace), agreement between path and light tracing,
//! and agreement with another renderer (Mitsuba 3 references in tests/data/reference).

mod common;

use common::{assert_agree, load, render};
use pathwave::film::{stats, Film};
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
    // Measured per channel: mean 0.05%, worst block 0.26%.
    assert_constant("furnace_path_d8", &film, furnace_exact(8), 0.01, 0.02);
}

#[test]
fn furnace_light_depth_8_is_exact() {
    let scene = load("scenes/furnace.gltf", 64, 64);
    let film = render(&scene, Integrator::Light, 128, 8, 1);
    // Measured per channel: mean 0.03%, worst block 1.45%.
    assert_constant("furnace_light_d8", &film, furnace_exact(8), 0.01, 0.03);
}

#[test]
fn furnace_bdpt_depth_8_is_exact() {
    let scene = load("scenes/furnace.gltf", 64, 64);
    let film = render(&scene, Integrator::Bdpt, 16, 8, 1);
    // Measured per channel: mean 0.01%, worst block 0.32%.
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
    // Measured per channel: mean 0.04%, worst block 3.45%.
    assert_agree("cornell_path_vs_light", &light, &path, 0.01, 0.05);
}

#[test]
fn cornell_bdpt_agrees_with_path_and_light() {
    let scene = load("scenes/cornell.gltf", 128, 128);
    let bdpt = render(&scene, Integrator::Bdpt, 128, 8, 11);
    let path = render(&scene, Integrator::Path, 256, 8, 4);
    let light = render(&scene, Integrator::Light, 256, 8, 5);
    // Measured per channel: means 0.04% and 0.03%, worst blocks 2.5% and 2.5%.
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
        let scene = pathwave::scene::Scene::load_sized(&file, 64, 64).unwrap();
        let bdpt = render(&scene, Integrator::Bdpt, 256, 8, 13);
        let path = render(&scene, Integrator::Path, 1024, 8, 14);
        // Measured per channel: means 0.08% and 0.07%, worst blocks 2.6% and 0.9%.
        assert_agree(&format!("{name}_bdpt_vs_path"), &bdpt, &path, 0.01, 0.05);
    }
}

/// A CPU render of the Mitsuba Cornell box with its variance (16 batches) against a Mitsuba
/// reference: per-channel means within 1% and blocks within 5% (measured: 0.03% and 2.2% at
/// worst), and the per-pixel z-test at alpha 0.01 with at most 0.1% of pixel-channels outside
/// its bound: where the boxes stand on the floor, Mitsuba's ray offsets light a sliver that ours
/// shadow (measured: path 2, bdpt 2, light 22 of 46128 outside, |z| up to 30).
fn assert_matches_mitsuba(
    name: &str,
    integrator: Integrator,
    spp: u32,
    seed: u32,
    reference: &str,
) {
    let scene = load("tests/data/reference/cornell.gltf", 128, 128);
    let (film, var) = common::render_with_variance(&scene, integrator, spp, 8, seed, 16);
    common::assert_matches_cornell_reference(name, &film, &var, reference);
}

#[test]
fn cornell_path_matches_mitsuba() {
    assert_matches_mitsuba(
        "cornell_path_vs_mitsuba",
        Integrator::Path,
        256,
        6,
        "cornell_path_d8",
    );
}

#[test]
fn cornell_light_matches_mitsuba_light_tracer() {
    assert_matches_mitsuba(
        "cornell_light_vs_mitsuba",
        Integrator::Light,
        256,
        7,
        "cornell_ptracer_d8",
    );
}

#[test]
fn cornell_bdpt_matches_mitsuba() {
    assert_matches_mitsuba(
        "cornell_bdpt_vs_mitsuba",
        Integrator::Bdpt,
        128,
        12,
        "cornell_path_d8",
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

#[test]
fn white_sphere_under_the_environment_reads_one() {
    // A flat-shaded convex sphere of albedo 1 lit by the uniform environment of radiance 1 does
    // not see itself: from 2 segments on, every pixel is exactly 1, for every estimator.
    // 4096 spp leave a standard error over the covered pixels of about 8e-5 (path, bdpt) and 1e-3
    // (light); the bounds are 5e-4 and 5e-3.
    let scene = load("tests/data/scenes/white_sphere.gltf", 64, 64);
    let direct = render(&scene, Integrator::Path, 16, 1, 1);
    for (integrator, depths, tol) in [
        (Integrator::Path, &[2u32, 3][..], 5e-4),
        (Integrator::Bdpt, &[2][..], 5e-4),
        (Integrator::Light, &[2][..], 5e-3),
    ] {
        for &k in depths {
            let film = render(&scene, integrator, 4096, k, 40 + k);
            let (mean, err) = common::covered_mean(&film, &direct);
            println!("white sphere {integrator:?} depth {k}: {mean:?} ± {err:?}");
            for c in 0..3 {
                assert!(
                    (mean[c] - 1.0).abs() <= tol,
                    "white sphere, {integrator:?}, depth {k}, channel {c}: {} ± {} (bound {tol})",
                    mean[c],
                    err[c]
                );
            }
        }
    }
}

#[test]
fn grey_mirror_and_glass_spheres_under_the_environment_read_their_furnace_values() {
    // Convex: the sphere never sees itself, so albedo 0.5 reads 0.5 at any depth, and the
    // lossless mirror and glass return all the environment's light: 1. Bound: 0.5% of the
    // value (measured errors are printed).
    for &(file, depth, value, light_value) in common::FURNACE_SPHERES {
        let scene = load(file, 64, 64);
        let direct = render(&scene, Integrator::Path, 16, 1, 1);
        for (integrator, spp, expected) in [
            (Integrator::Path, 256, value),
            (Integrator::Bdpt, 256, value),
            (Integrator::Light, 1024, light_value),
        ] {
            let film = render(&scene, integrator, spp, depth, 90);
            let what = format!("{file}, {integrator:?}");
            common::assert_covered_mean(&what, &film, &direct, expected, 5e-3 * value);
        }
    }
}

#[test]
fn smooth_white_sphere_matches_mitsuba_with_every_estimator() {
    // With interpolated normals the shading-normal Lambertian loses the light between the two
    // horizons (Mitsuba reads 0.9941 over the covered pixels): every estimator must lose the
    // same, which it does only when the BSDF is zero below either horizon for both directions
    // (light tracing used |cos| and read 1.002 before).
    let scene = load("tests/data/scenes/smooth_white_sphere.gltf", 64, 64);
    let (reference, var_ref) = common::mitsuba_reference("smooth_white_sphere_path_d2", 1);
    for (integrator, spp, mean_tol) in [
        (Integrator::Path, 1024, 1e-3),
        (Integrator::Bdpt, 1024, 1e-3),
        (Integrator::Light, 2048, 4e-3),
    ] {
        let (film, var) = common::render_with_variance(&scene, integrator, spp, 2, 51, 16);
        common::assert_bounds(
            &format!("smooth_white_sphere_{integrator:?}_vs_mitsuba"),
            &film,
            &reference,
            Some(&var),
            Some(&var_ref),
            stats::Bounds {
                max_mean_err: Some(mean_tol),
                ..Default::default()
            },
        );
    }
}

/// Bounds on the per-channel mean and block errors of the smooth-normal scenes. Light tracing's
/// adjoint correction |wo·ns| / |wo·ng| grows without bound where light grazes the curved wall
/// near the lamp: its estimate stays unbiased (the z-test, which knows each pixel's variance,
/// passes) but is heavy-tailed, so at 1024 spp one block there is 52% off and the mean of B 3.5%;
/// its means are bounded at 5% and its blocks left to the z-test.
fn bounds_for(integrator: Integrator) -> (f64, Option<f64>) {
    match integrator {
        Integrator::Light => (0.05, None),
        _ => (0.01, Some(0.05)),
    }
}

#[test]
fn smooth_normal_scenes_agree_across_estimators_and_with_mitsuba() {
    // A diffuse sphere and a curved wall with interpolated normals, under an area light and under
    // the environment: path, light and bdpt handle shading normals differently (light paths
    // carry the adjoint correction), so they disagree when it is wrong. Each is checked against
    // Mitsuba's path image with the per-pixel z-test (both variances known, alpha 0.01), the
    // per-channel means (two independent correct renders differ by at most 0.3% at these
    // counts) and blocks (at most 3.1%).
    for name in ["smooth_area", "smooth_env"] {
        let scene = load(&format!("tests/data/scenes/{name}.gltf"), 64, 64);
        let (reference, var_ref) = common::mitsuba_reference(&format!("{name}_path_d8"), 1);
        let mut films = Vec::new();
        for (integrator, spp) in [
            (Integrator::Path, 512),
            (Integrator::Light, 1024),
            (Integrator::Bdpt, 256),
        ] {
            let (film, var) = common::render_with_variance(&scene, integrator, spp, 8, 61, 16);
            let (mean, block) = bounds_for(integrator);
            common::assert_bounds(
                &format!("{name}_{integrator:?}_vs_mitsuba"),
                &film,
                &reference,
                Some(&var),
                Some(&var_ref),
                stats::Bounds {
                    max_mean_err: Some(mean),
                    max_block_err: block,
                    // Where the sphere touches the floor and the wall meets it, ray offsets
                    // differ from Mitsuba's in a pixel or two (as on the Cornell box).
                    max_outside: Some(1e-3),
                    ..Default::default()
                },
            );
            films.push((integrator, film, var));
        }
        // And with each other, noise of both sides known.
        let (path, var_path) = (&films[0].1, &films[0].2);
        for (integrator, film, var) in &films[1..] {
            let (mean, block) = bounds_for(*integrator);
            common::assert_bounds(
                &format!("{name}_{integrator:?}_vs_path"),
                film,
                path,
                Some(var),
                Some(var_path),
                stats::Bounds {
                    max_mean_err: Some(mean),
                    max_block_err: block,
                    ..Default::default()
                },
            );
        }
    }
}
