//! `KHR_lights_punctual`: the loader's reading of the lights, path = light = bdpt on a scene with
//! a point, a spot and a directional light beside an area light, and Mitsuba 3's image of the
//! point and directional lights (which it has in the same form) on both backends. The wavefront
//! against the CPU with the same seed: tests/gpu_*.rs (`common::SAME_SEED_SCENES`).

mod common;

use common::{assert_agree, gpu, load};
use glam::Vec3;
use pathwave::film::stats;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::scene::punctual::PunctualKind;

#[test]
fn the_loader_reads_the_lights_from_their_nodes() {
    // scenes/make_spheres.py's punctual(): a point at (0.8, 0.6, -0.8), a spot at
    // (-0.2, 1.2, 1.0) aimed at (0.4, -1, -0.2), a directional light along (0.4, -1, -0.3).
    let scene = load("tests/data/scenes/punctual.gltf", 16, 16);
    let lights = &scene.emitters.punctual;
    assert_eq!(lights.len(), 3, "{lights:?}");
    let near = |a: Vec3, b: Vec3| (a - b).length() < 1e-5;
    let point = &lights[0];
    assert_eq!(point.kind, PunctualKind::Point);
    assert!(near(point.position, Vec3::new(0.8, 0.6, -0.8)));
    assert!(near(point.intensity, Vec3::new(1.5, 1.275, 0.9)));
    let spot = &lights[1];
    let aim = (Vec3::new(0.4, -1.0, -0.2) - Vec3::new(-0.2, 1.2, 1.0)).normalize();
    assert!(near(spot.direction, aim), "{:?}", spot.direction);
    match spot.kind {
        PunctualKind::Spot {
            cos_inner,
            cos_outer,
        } => assert!(
            (cos_inner - 0.25f32.cos()).abs() < 1e-6 && (cos_outer - 0.45f32.cos()).abs() < 1e-6
        ),
        k => panic!("{k:?}"),
    }
    let sun = &lights[2];
    assert_eq!(sun.kind, PunctualKind::Directional);
    assert!(near(sun.direction, Vec3::new(0.4, -1.0, -0.3).normalize()));
    // With lights the scene is not given the white environment.
    assert!(scene.emitters.environment.is_none());
    // Each light's selection probability is its share of the power.
    let total: f32 = (0..3).map(|i| scene.emitters.pdf_select_punctual(i)).sum();
    assert!(
        total > 0.0 && total < 1.0,
        "the area light has its share: {total}"
    );
}

#[test]
fn path_light_and_bdpt_agree_under_punctual_lights() {
    // Each estimator reaches the delta lights by its own technique: next-event estimation only
    // (path), light paths from them (light), and bdpt's strategies with light vertices.
    let scene = load("tests/data/scenes/punctual.gltf", 64, 64);
    let path = common::render(&scene, Integrator::Path, 1024, 8, 71);
    let light = common::render(&scene, Integrator::Light, 1024, 8, 72);
    let bdpt = common::render(&scene, Integrator::Bdpt, 256, 8, 73);
    assert_agree("punctual_light_vs_path", &light, &path, 0.01, 0.05);
    assert_agree("punctual_bdpt_vs_path", &bdpt, &path, 0.01, 0.05);
}

#[test]
fn light_tracing_and_bdpt_agree_on_the_delta_lights_caustics() {
    // A mirror sphere (just outside the view: a light tracer would read it black) reflects
    // the punctual lights onto the floor. No path tracer samples those paths (a BSDF sample
    // never hits a delta light); light tracing and bdpt reach them from the light side, where
    // bdpt's light subpaths leave a delta light through a delta lobe and the s = 0 strategy
    // must stay out of the weights (the GPU read 4% low in a mirror caustic's block when it
    // did not). Path tracing reads 0.5% less here.
    let scene = load("tests/data/scenes/punctual_mirror.gltf", 64, 64);
    let light = common::render(&scene, Integrator::Light, 2048, 8, 74);
    let bdpt = common::render(&scene, Integrator::Bdpt, 512, 8, 75);
    assert_agree("punctual_mirror_light_vs_bdpt", &light, &bdpt, 0.01, 0.05);
}

/// Mitsuba 3's references of punctual_mitsuba.gltf (tests/data/reference/README.md has the
/// commands): a point and a directional light beside an area light, diffuse surfaces.
fn assert_matches_mitsuba(
    name: &str,
    film: &pathwave::film::Film,
    var: Option<&stats::Variance>,
    integrator: Integrator,
) {
    let reference = if integrator == Integrator::Light {
        "punctual_mitsuba_ptracer_d8"
    } else {
        "punctual_mitsuba_path_d8"
    };
    let (mitsuba, var_ref) = common::mitsuba_reference(reference, 1);
    common::assert_bounds(
        name,
        film,
        &mitsuba,
        var,
        var.map(|_| &var_ref),
        stats::Bounds {
            max_mean_err: Some(0.01),
            max_block_err: Some(0.05),
            max_outside: var.map(|_| 2e-3),
            ..Default::default()
        },
    );
}

#[test]
fn point_and_directional_lights_match_mitsuba_on_the_cpu() {
    let scene = load("tests/data/scenes/punctual_mitsuba.gltf", 64, 64);
    for (integrator, spp) in [
        (Integrator::Path, 1024),
        (Integrator::Bdpt, 256),
        (Integrator::Light, 1024),
    ] {
        let (film, var) = common::render_with_variance(&scene, integrator, spp, 8, 81, 16);
        assert_matches_mitsuba(
            &format!("punctual_{integrator:?}_vs_mitsuba"),
            &film,
            Some(&var),
            integrator,
        );
    }
}

#[test]
fn point_and_directional_lights_match_mitsuba_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("tests/data/scenes/punctual_mitsuba.gltf", 64, 64);
    let bvh = render::build_bvh(&scene);
    for (integrator, spp) in [
        (Integrator::Path, 512),
        (Integrator::Bdpt, 128),
        (Integrator::Light, 512),
    ] {
        let s = RenderJob {
            integrator,
            spp,
            max_depth: 8,
            seed: 82,
            first_sample: 0,
            ..Default::default()
        };
        let film = common::gpu_film(&gpu, &scene, &bvh, &s);
        assert_matches_mitsuba(
            &format!("gpu_punctual_{integrator:?}_vs_mitsuba"),
            &film,
            None,
            integrator,
        );
    }
}
