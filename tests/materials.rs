//! The glTF material model (src/bsdf/) on every CPU estimator: a furnace that smooth glass and a
//! perfect mirror cannot darken, rough lobes that path, light and bdpt must agree on, and
//! Mitsuba 3's glass and mirror scene, and cut-out and blended surfaces with analytic values. The wavefront traces the same paths as the CPU on these
//! scenes (the same-seed tests of tests/gpu_*.rs) and is checked against Mitsuba too.

mod common;

use common::{assert_agree, load, render};
use pathwave::film::{stats, Film};
use pathwave::render::{Integrator, UNBOUNDED};

#[test]
fn glass_and_mirror_furnace_reads_two_with_every_estimator() {
    // Walls of albedo 1/2 emitting 1, a smooth glass sphere and a white mirror sphere, both
    // lossless: every path-traced pixel reads 2 with unbounded depth. A light tracer cannot see
    // a specular surface directly, so it reads 2 × the pixel's share of directly seen wall,
    // which the depth-1 render (the walls emit 1) measures.
    let scene = load("tests/data/scenes/furnace_glass_mirror.gltf", 48, 48);
    let two = Film {
        width: 48,
        height: 48,
        pixels: vec![glam::Vec3::splat(2.0); 48 * 48],
    };
    let mut walls = render(&scene, Integrator::Path, 256, 1, 9);
    walls.scale(2.0);
    let covered = walls.pixels.iter().filter(|p| p.x < 1.99).count();
    assert!(covered > 400, "the spheres cover {covered} pixels");
    // Measured per channel: means within 0.1% (path), 0.2% (bdpt: both read a little low, the
    // spheres' interpolated normals losing light at grazing silhouettes under the no-leak rule),
    // 0.1% (light); worst blocks 0.7%, 0.7%, 2.4% (light tracing is noisiest on the spheres'
    // edge pixels, which are most of a block that shows a sphere).
    for (integrator, spp, reference, block) in [
        (Integrator::Path, 64, &two, 0.03),
        (Integrator::Bdpt, 32, &two, 0.03),
        (Integrator::Light, 512, &walls, 0.05),
    ] {
        let film = render(&scene, integrator, spp, UNBOUNDED, 10);
        let name = format!("furnace_glass_mirror_{integrator:?}");
        assert_agree(&name, &film, reference, 0.01, block);
    }
}

#[test]
fn rough_metal_glass_and_normal_mapped_lobes_agree_across_estimators() {
    // Every lobe here is rough (gold, two dielectrics, a half metal, rough glass, a normal-mapped
    // wall): path, light and bdpt sample different techniques of the same integral (light
    // tracing with the adjoint BSDF and shading-normal correction) and must converge to one
    // image.
    let scene = load("tests/data/scenes/materials.gltf", 64, 64);
    let path = render(&scene, Integrator::Path, 1024, 8, 21);
    let light = render(&scene, Integrator::Light, 1024, 8, 22);
    let bdpt = render(&scene, Integrator::Bdpt, 256, 8, 23);
    // Measured per channel: means within 0.04%, worst blocks 1.2% (light), 1.7% (bdpt).
    assert_agree("materials_light_vs_path", &light, &path, 0.01, 0.05);
    assert_agree("materials_bdpt_vs_path", &bdpt, &path, 0.01, 0.05);
}

#[test]
fn cut_out_and_blended_surfaces_read_their_analytic_values() {
    // alphaMode MASK through TEXCOORD_1 and KHR_texture_transform, and BLEND with factor and
    // COLOR_0 alpha (tests/common: assert_alpha_screen). Measured: blended half 0.7009 (path),
    // 0.7022 (light), 0.7006 (bdpt) at 64 spp.
    let scene = load("tests/data/scenes/alpha_screen.gltf", 64, 64);
    for (integrator, seed) in [
        (Integrator::Path, 41),
        (Integrator::Light, 42),
        (Integrator::Bdpt, 43),
    ] {
        let film = render(&scene, integrator, 64, 8, seed);
        common::assert_alpha_screen(&format!("alpha_screen_{integrator:?}"), &film);
    }
}

#[test]
fn an_absorbing_slab_transmits_its_attenuation_colour() {
    // Index-matched glass (ior 1: straight through, no reflection) 0.5 thick with attenuation
    // colour c at distance 0.5 reads c = exp(−σ · 0.5), σ = −ln c / 0.5, in front of a wall
    // emitting 1 (the narrow view's rays are oblique by at most 0.07 rad: 0.2% longer paths).
    // A light tracer cannot see through glass (its vertices there are delta).
    let scene = load("tests/data/scenes/volume_slab.gltf", 16, 16);
    for (integrator, seed) in [(Integrator::Path, 45), (Integrator::Bdpt, 46)] {
        let film = render(&scene, integrator, 4, 8, seed);
        let m = film.mean_rgb();
        println!("volume_slab {integrator:?}: {m:.4?}");
        for (got, want) in m.into_iter().zip([0.5, 0.25, 0.8]) {
            assert!(
                (got - want).abs() < 0.003 * want.max(0.1) + 0.001,
                "{integrator:?}: the slab transmits {m:.4?}, not (0.5, 0.25, 0.8)"
            );
        }
    }
}

#[test]
fn absorbing_glass_agrees_across_estimators() {
    // Two rough glass spheres, both absorbing: traced segments inside them and (for bdpt)
    // connections between points inside them are attenuated the same way by every estimator.
    // Measured per channel: means within 0.09% (light) and 0.04% (bdpt), worst blocks 4.2% and
    // 1.4% (a light tracer sees glossy glass through its rare light paths); without the
    // absorption a sphere's blocks are off by far more than that.
    let scene = load("tests/data/scenes/absorbing_glass.gltf", 64, 64);
    let path = render(&scene, Integrator::Path, 1024, 8, 47);
    let light = render(&scene, Integrator::Light, 1024, 8, 48);
    let bdpt = render(&scene, Integrator::Bdpt, 256, 8, 49);
    assert_agree("absorbing_light_vs_path", &light, &path, 0.01, 0.07);
    assert_agree("absorbing_bdpt_vs_path", &bdpt, &path, 0.01, 0.05);
}

/// `../shared/reference/glass_mirror` (copied to tests/data/reference): the Cornell box with a
/// smooth glass sphere and a mirror sphere, rendered with 16 batches for the variance; the image
/// means within 1%, every 16×16 block within `block`, and with `z_test` the per-pixel z-test at
/// alpha 0.01 with at most 0.1% of pixel-channels outside its bound.
fn assert_glass_mirror_matches(
    integrator: Integrator,
    spp: u32,
    reference: &str,
    block: f64,
    z_test: bool,
) {
    let scene = load("tests/data/reference/glass_mirror.gltf", 128, 128);
    let (film, var) = common::render_with_variance(&scene, integrator, spp, 8, 31, 16);
    let (reference, var_ref) = common::mitsuba_reference(reference, 2);
    common::assert_bounds(
        &format!("glass_mirror_{integrator:?}_vs_mitsuba"),
        &film,
        &reference,
        z_test.then_some(&var),
        z_test.then_some(&var_ref),
        stats::Bounds {
            max_mean_err: Some(0.01),
            max_block_err: Some(block),
            max_outside: z_test.then_some(1e-3),
            ..Default::default()
        },
    );
}

#[test]
fn glass_and_mirror_path_tracing_matches_mitsuba() {
    // Path tracing finds the caustics on the ceiling (light focused by the spheres) only by
    // BSDF sampling into the small lamp: rare, bright samples, whose spread 16 batches
    // underestimate, so the per-pixel z-test is not valid there (hundreds of pixels off at
    // |z| ≈ 6, the image means agreeing). Measured per channel: mean 0.1%, worst block 6.8%
    // (Mitsuba's own 256 spp render against the reference: 8.1% at 256×256).
    assert_glass_mirror_matches(Integrator::Path, 512, "glass_mirror_path_d8", 0.07, false);
}

#[test]
fn glass_and_mirror_bdpt_matches_mitsuba() {
    // Light subpaths find the caustics: measured per channel mean 0.06%, worst block 4.2%, 28 of
    // 45651 pixel-channels outside the z-test's bound.
    assert_glass_mirror_matches(Integrator::Bdpt, 128, "glass_mirror_path_d8", 0.07, true);
}

#[test]
fn glass_and_mirror_light_tracing_matches_mitsubas_light_tracer() {
    // A light tracer sees neither sphere directly; it finds the caustics easily. Measured per
    // channel: mean 0.01%, worst block 1.2%, no pixel-channel outside the z-test's bound.
    assert_glass_mirror_matches(
        Integrator::Light,
        512,
        "glass_mirror_ptracer_d8",
        0.05,
        true,
    );
}

/// tests/data/scenes/grey_sphere.gltf with a base colour of `base` (grey), roughness
/// `roughness` (1: the Lambertian convention) and the material extensions `extensions`, written
/// to `dir` and loaded at 64 × 64.
fn sphere_with(
    dir: &std::path::Path,
    name: &str,
    base: f32,
    roughness: f32,
    extensions: serde_json::Value,
) -> pathwave::scene::Scene {
    let text = std::fs::read_to_string(common::repo("tests/data/scenes/grey_sphere.gltf")).unwrap();
    let mut d: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = &mut d["materials"][0];
    m["pbrMetallicRoughness"]["baseColorFactor"] = serde_json::json!([base, base, base, 1.0]);
    m["pbrMetallicRoughness"]["roughnessFactor"] = serde_json::json!(roughness);
    m["extensions"] = extensions;
    let path = dir.join(name);
    std::fs::write(&path, d.to_string()).unwrap();
    pathwave::scene::Scene::load_sized(&path, 64, 64).unwrap()
}

#[test]
fn extension_factors_of_zero_read_bit_for_bit_as_the_base() {
    // A clearcoat of factor 0 and a black sheen (with roughnesses that are not the defaults,
    // so the extended code runs) leave the base as it was, on both backends.
    let dir = tempfile::tempdir().unwrap();
    let none = serde_json::json!({
        "KHR_materials_clearcoat": { "clearcoatFactor": 0.0, "clearcoatRoughnessFactor": 0.3 },
        "KHR_materials_sheen": { "sheenColorFactor": [0.0, 0.0, 0.0], "sheenRoughnessFactor": 0.5 }
    });
    let gpu = common::gpu();
    for roughness in [1.0, 0.4] {
        let base = sphere_with(
            dir.path(),
            "base.gltf",
            0.5,
            roughness,
            serde_json::json!({}),
        );
        let zero = sphere_with(dir.path(), "zero.gltf", 0.5, roughness, none.clone());
        // The Lambertian base takes no specular layer, so only layers would make it extended.
        assert_eq!(zero.materials[0].extended(), roughness < 1.0);
        for integrator in [Integrator::Path, Integrator::Bdpt] {
            let a = render(&base, integrator, 8, 8, 5);
            let b = render(&zero, integrator, 8, 8, 5);
            assert!(
                a.pixels == b.pixels,
                "{integrator:?}, roughness {roughness}"
            );
        }
        let Some(gpu) = &gpu else { continue };
        let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
        let job = pathwave::render::RenderJob {
            spp: 8,
            seed: 5,
            ..Default::default()
        };
        let film = |s: &pathwave::scene::Scene| {
            common::gpu_film(gpu, s, &pathwave::render::build_bvh(s), &job)
        };
        assert!(
            film(&base).pixels == film(&zero).pixels,
            "GPU, roughness {roughness}"
        );
    }
}

#[test]
fn a_smooth_clearcoat_on_a_sphere_reads_its_fresnel_over_the_base() {
    // glTF's layering under the white environment, single scattering (depth 2) on a convex
    // sphere: a pixel reads F_c + (1 − F_c) · (the base's pixel), F_c = Schlick(0.04, n·v).
    // A Lambertian base of albedo a reads a alone, so a coated black base reads F_c, a coated
    // grey one 0.5 (1 + F_c) and a coated white one exactly 1.
    let dir = tempfile::tempdir().unwrap();
    let coat = serde_json::json!({ "KHR_materials_clearcoat": { "clearcoatFactor": 1.0 } });
    let sphere = |name: &str, base: f32| sphere_with(dir.path(), name, base, 1.0, coat.clone());
    let (black, grey, white) = (
        sphere("black.gltf", 0.0),
        sphere("grey.gltf", 0.5),
        sphere("white.gltf", 1.0),
    );
    let direct = render(&white, Integrator::Path, 16, 1, 1);
    for (integrator, seed) in [(Integrator::Path, 31), (Integrator::Bdpt, 32)] {
        let fc = render(&black, integrator, 256, 2, seed);
        let expected = Film {
            pixels: fc
                .pixels
                .iter()
                .map(|p| 0.5 * (glam::Vec3::ONE + *p))
                .collect(),
            ..fc.clone()
        };
        let g = render(&grey, integrator, 256, 2, seed + 10);
        assert_agree(
            &format!("coated_grey_{integrator:?}"),
            &g,
            &expected,
            0.01,
            0.05,
        );
        let w = render(&white, integrator, 64, 2, seed + 20);
        common::assert_covered_mean(
            &format!("coated white, {integrator:?}"),
            &w,
            &direct,
            1.0,
            2e-3,
        );
        // F_c runs from 0.04 at the centre to 1 at the rim: its mean over the disc is near 0.1.
        let (mean, _) = common::covered_mean(&fc, &direct);
        assert!(
            mean[0] > 0.06 && mean[0] < 0.2,
            "{integrator:?}: mean F_c {mean:?}"
        );
    }
}

#[test]
fn extension_lobes_agree_across_estimators() {
    // Clearcoats (smooth and rough, over metal, plastic and a normal-mapped Lambertian wall
    // whose coat has a normal texture of its own), sheens, a coloured specular, an iridescent
    // film and a rough thin wall (tests/data/scenes/layers.gltf): path, light and bdpt
    // converge to one image, light tracing with the adjoint of the layered BSDF.
    let scene = load("tests/data/scenes/layers.gltf", 32, 32);
    let path = render(&scene, Integrator::Path, 1024, 8, 51);
    let light = render(&scene, Integrator::Light, 1024, 8, 52);
    let bdpt = render(&scene, Integrator::Bdpt, 256, 8, 53);
    assert_agree("layers_light_vs_path", &light, &path, 0.01, 0.05);
    assert_agree("layers_bdpt_vs_path", &bdpt, &path, 0.01, 0.05);
}
