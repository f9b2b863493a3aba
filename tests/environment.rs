//! HDR environment maps: the sampling routine against its pdf, the `sky` scene against Mitsuba 3
//! on both backends, and the wavefront against the CPU reference with the same seed.

mod common;

use common::{gpu, load, repo};
use glam::Vec3;
use pathwave::film::{stats, Film};
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::sampling::chi2::sphere_chi2;
use pathwave::scene::{EnvironmentMap, Scene};

/// `tests/data/reference/sky.gltf` (from ../shared/reference) lit by its `sky_env.exr`.
fn sky(size: u32) -> Scene {
    let mut scene = load("tests/data/reference/sky.gltf", size, size);
    let (map, warning) =
        EnvironmentMap::load(&repo("tests/data/reference/sky_env.exr"), 1.0, 0.0).unwrap();
    assert!(warning.is_none(), "{warning:?}");
    scene.set_environment_map(map).unwrap();
    scene
}

/// A smooth sky (brighter at the horizon, bluer above) with a sun of `sun` × the sky's
/// radiance, `spread` texels wide, turned 30° about +Y.
fn sky_with_sun(sun: f32, spread: f32) -> EnvironmentMap {
    let (w, h) = (64u32, 32u32);
    let texels = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| {
            let v = j as f32 / (h - 1) as f32;
            let sky = Vec3::new(0.3, 0.5, 1.0) * (0.2 + (std::f32::consts::PI * v).sin());
            let (di, dj) = (i as f32 - 20.0, j as f32 - 9.0);
            sky + Vec3::splat(sun * (-(di * di + dj * dj) / (2.0 * spread * spread)).exp())
        })
        .collect();
    EnvironmentMap::new(w, h, texels, 30f32.to_radians()).unwrap()
}

fn assert_chi2(name: &str, r: pathwave::sampling::chi2::Chi2Result) {
    println!(
        "{name}: chi2 {:.1} dof {} p {:.4} integral {:.5}",
        r.statistic, r.dof, r.p_value, r.pdf_integral
    );
    assert!(r.p_value > 0.01, "{name}: p-value {}", r.p_value);
}

#[test]
fn environment_sampling_matches_its_pdf() {
    // Which cell a sample lands in, against the cells' probabilities (the density times the
    // cell's solid angle: exact), with a small sun 500 times the sky.
    let map = sky_with_sun(500.0, 1.0);
    let (w, h) = (map.width as usize, map.height as usize);
    let omega = |r: usize| {
        let cos = |j: usize| (std::f64::consts::PI * j as f64 / (h - 1) as f64).cos();
        2.0 * std::f64::consts::PI / w as f64 * (cos(r) - cos(r + 1))
    };
    let n = 1_000_000u32;
    let mut observed = vec![0u64; (h - 1) * w];
    for i in 0..n {
        let u = pathwave::sampling::rng::pcg4d([i, 0x5eed, 3, 5])
            .map(pathwave::sampling::rng::to_unit_float);
        let (d, _) = map.sample([u[0], u[1]]);
        let (r, c) = map.cell_of(d);
        observed[r * w + c] += 1;
    }
    let expected: Vec<f64> = (0..(h - 1) * w)
        .map(|k| map.cell_pdf[k] as f64 * omega(k / w) * n as f64)
        .collect();
    let total: f64 = expected.iter().sum::<f64>() / n as f64;
    assert!(
        (total - 1.0).abs() < 1e-4,
        "the cells' probabilities sum to {total}"
    );
    assert_chi2(
        "environment cells",
        pathwave::sampling::chi2::discrete_chi2(&observed, &expected),
    );

    // The directions themselves on the sphere, against the density `pdf` reports (which must
    // integrate to 1), on a gentler sun: the test's midpoint integration of each bin does not
    // resolve the density's steps where they are large.
    let map = sky_with_sun(20.0, 3.0);
    let r = sphere_chi2(
        |u| Some(map.sample([u[0], u[1]]).0),
        |d| map.pdf(d) as f64,
        1_000_000,
        32,
        64,
    );
    assert!(
        (r.pdf_integral - 1.0).abs() < 2e-3,
        "integral {}",
        r.pdf_integral
    );
    assert_chi2("environment directions", r);
}

/// The sky scene at `size`² against Mitsuba's reference (box-downsampled to it): image means
/// within 1% and every 16×16 block within `block`, per channel.
fn assert_sky_matches(name: &str, film: &Film, reference: &str, block: f64) {
    let (mitsuba, _) = common::mitsuba_reference(reference, 256 / film.width);
    common::assert_agree(name, film, &mitsuba, 0.01, block);
}

#[test]
fn sky_matches_mitsuba_on_the_cpu() {
    // A grey floor, a red box, a mirror and a glass sphere under an HDR sky with a soft sun, at
    // 128² (the reference downsampled 2×). Path and bdpt match Mitsuba's path tracer, light
    // tracing its light tracer (which sees neither sphere directly).
    let scene = sky(128);
    for (integrator, spp, reference, block) in [
        (Integrator::Path, 256, "sky_path_d8", 0.05),
        (Integrator::Bdpt, 256, "sky_path_d8", 0.05),
        (Integrator::Light, 512, "sky_ptracer_d8", 0.10),
    ] {
        let film = common::render(&scene, integrator, spp, 8, 61);
        assert_sky_matches(
            &format!("sky_{integrator:?}_vs_mitsuba"),
            &film,
            reference,
            block,
        );
    }
}

#[test]
fn sky_matches_mitsuba_and_the_cpu_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let run =
        |scene: &Scene, s: &RenderJob| common::gpu_film(&gpu, scene, &render::build_bvh(scene), s);
    // The same paths as the CPU's with the same seed (the map's lookups and its sampling's
    // searches agree), then Mitsuba's image at 64² (the reference downsampled 4×).
    let small = sky(48);
    let scene = sky(64);
    for (integrator, spp, reference, block) in [
        (Integrator::Path, 256, "sky_path_d8", 0.05),
        (Integrator::Bdpt, 128, "sky_path_d8", 0.05),
        (Integrator::Light, 512, "sky_ptracer_d8", 0.10),
    ] {
        let s = RenderJob {
            integrator,
            spp: 8,
            max_depth: 8,
            seed: 21,
            first_sample: 0,
            ..Default::default()
        };
        let g = run(&small, &s);
        let bvh = render::build_bvh(&small);
        let c = render::render_cpu(&small, &bvh, &s, &|_| {}).unwrap().film;
        let within = stats::fraction_within(&g, &c, 1e-3);
        println!(
            "sky {integrator:?}: {:.2}% of pixels within 1e-3 of the CPU's",
            within * 100.0
        );
        // A sampled sky direction differs from the CPU's in its last bits (the GPU's f32 cos,
        // sin and the cell bounds' cosines, the CPU's from f64): a light path from it lands a
        // little apart, and some splats cross a pixel edge, where path tracing only evaluates
        // the direction (measured: 98.7% of pixels agree for light tracing, 99.8% for path and
        // bdpt; moving φ into [-π, π), where WGSL's sin and cos are most accurate, changed
        // nothing).
        let bound = if integrator == Integrator::Light {
            0.98
        } else {
            0.99
        };
        assert!(
            within >= bound,
            "{integrator:?}: only {:.2}% of pixels agree",
            within * 100.0
        );

        let s = RenderJob { spp, seed: 62, ..s };
        let film = run(&scene, &s);
        assert_sky_matches(
            &format!("gpu_sky_{integrator:?}_vs_mitsuba"),
            &film,
            reference,
            block,
        );
    }
}

#[test]
fn every_kind_of_emitter_in_one_light_set() {
    // An area light, a point, a spot and a directional light and the HDR sky in one scene: one
    // distribution by power chooses among them all, and every estimator must reach each by its
    // own technique (path = light = bdpt), the wavefront as the CPU with the same seed.
    let mut scene = load("tests/data/scenes/punctual.gltf", 64, 64);
    let (map, _) =
        EnvironmentMap::load(&repo("tests/data/reference/sky_env.exr"), 0.3, 40.0).unwrap();
    scene.set_environment_map(map).unwrap();
    let em = &scene.emitters;
    assert_eq!((em.triangles.len(), em.punctual.len()), (2, 3));
    assert!(em.pdf_select_environment() > 0.0);
    let path = common::render(&scene, Integrator::Path, 1024, 8, 91);
    let light = common::render(&scene, Integrator::Light, 1024, 8, 92);
    let bdpt = common::render(&scene, Integrator::Bdpt, 256, 8, 93);
    common::assert_agree("all_emitters_light_vs_path", &light, &path, 0.01, 0.05);
    common::assert_agree("all_emitters_bdpt_vs_path", &bdpt, &path, 0.01, 0.05);

    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let bvh = render::build_bvh(&scene);
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let s = RenderJob {
            integrator,
            spp: 8,
            max_depth: 8,
            seed: 94,
            first_sample: 0,
            ..Default::default()
        };
        let g = common::gpu_film(&gpu, &scene, &bvh, &s);
        let c = render::render_cpu(&scene, &bvh, &s, &|_| {}).unwrap().film;
        let within = stats::fraction_within(&g, &c, 1e-3);
        println!(
            "all emitters {integrator:?}: {:.2}% of pixels within 1e-3",
            within * 100.0
        );
        // As the sky's light paths (sky_matches_mitsuba_and_the_cpu_on_the_gpu).
        assert!(
            within >= 0.98,
            "{integrator:?}: only {:.2}% of pixels agree",
            within * 100.0
        );
    }
}

#[test]
fn radiance_hdr_and_openexr_maps_read_alike() {
    // The same 16 × 8 sky written as OpenEXR (float) and as Radiance RGBE (8-bit mantissas and
    // a shared exponent): the texels agree to RGBE's precision (1% of a texel's largest
    // channel), in the same places.
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (16u32, 8u32);
    let texel = |x: u32, y: u32| {
        Vec3::new(
            0.2 + x as f32 * 0.3,
            1.0 + y as f32 * 0.5,
            if (x, y) == (3, 2) { 40.0 } else { 0.7 },
        )
    };
    let mut film = Film::new(w, h);
    let mut rgbe = Vec::new();
    for y in 0..h {
        for x in 0..w {
            film.pixels[(y * w + x) as usize] = texel(x, y);
            rgbe.push(image::Rgb(texel(x, y).to_array()));
        }
    }
    let exr = dir.path().join("sky.exr");
    film.save(&exr, 0.0).unwrap();
    let hdr = dir.path().join("sky.hdr");
    let file = std::io::BufWriter::new(std::fs::File::create(&hdr).unwrap());
    image::codecs::hdr::HdrEncoder::new(file)
        .encode(&rgbe, w as usize, h as usize)
        .unwrap();
    let (a, _) = EnvironmentMap::load(&exr, 1.0, 0.0).unwrap();
    let (b, _) = EnvironmentMap::load(&hdr, 1.0, 0.0).unwrap();
    assert_eq!((a.width, a.height), (b.width, b.height));
    for (i, (p, q)) in a.texels.iter().zip(&b.texels).enumerate() {
        assert!(
            (*p - *q).abs().max_element() < 0.01 * p.max_element(),
            "texel {i}: {p} vs {q}"
        );
    }
    assert_eq!(a.texels[2 * 16 + 3], Vec3::new(1.1, 2.0, 40.0));
}
