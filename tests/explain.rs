//! `pathwave explain` (issue 40): the explained sample is the one a render draws (path tracing:
//! its contribution is the pixel of a one-sample render; light tracing: every pixel's light
//! path's splats add up to the one-sample render; bdpt and vertex merging: each pixel is its
//! own sample's paths and the t = 1 splats that land in it), on the CPU to the film's step and
//! on the wavefront to float rounding (1e-4); every path's factors give the
//! contribution the tracer added, and its MIS weights sum to 1; bad input is refused with what
//! is wrong.

mod common;

use common::{gpu, job, load, render_job};
use pathwave::bvh::Bvh;
use pathwave::explain::{explain, Explanation, Target};
use pathwave::render::{self, Integrator};
use pathwave::scene::Scene;
use pathwave::wavefront::GpuOptions;

/// Scenes whose paths take every term: an area light (emission found and emitter samples),
/// glass and a mirror (delta lobes), the environment, punctual lights, absorbing glass.
const SCENES: &[&str] = &[
    "scenes/cornell.gltf",
    "tests/data/reference/glass_mirror.gltf",
    "tests/data/scenes/smooth_env.gltf",
    "tests/data/scenes/punctual_mirror.gltf",
    "tests/data/scenes/absorbing_glass.gltf",
];

fn explained(
    (scene, bvh): (&Scene, &Bvh),
    s: &render::RenderJob,
    pixel: (u32, u32),
    sample: u32,
) -> Explanation {
    explain(scene, bvh, s, Target { pixel, sample }).expect("explained")
}

/// |a - b| within `rel` of the larger, or both below `floor`.
fn close(a: f32, b: f32, rel: f32, floor: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) || (a.abs() < floor && b.abs() < floor)
}

#[test]
fn the_explained_sample_is_the_pixel_of_a_one_sample_render() {
    for file in SCENES {
        let scene = load(file, 24, 24);
        let bvh = render::build_bvh(&scene);
        let s = job(Integrator::Path, 1, 8, 77);
        let image = render_job(&scene, &s).film;
        let (mut lit, mut paths) = (0, 0);
        for y in 0..24 {
            for x in 0..24 {
                let e = explained((&scene, &bvh), &s, (x, y), 0);
                let pixel = image.get(x, y).to_array();
                // The film keeps 32 fractional bits of each sample: within 1e-6, or a step of
                // them.
                let step = 1.0 / (1u64 << 32) as f32;
                for (c, (a, b)) in e.contribution.into_iter().zip(pixel).enumerate() {
                    assert!(
                        close(a, b, 1e-6, 1e-9) || (a - b).abs() <= 1.01 * step,
                        "{file} ({x}, {y}) channel {c}: explained {a} but the render has {b}"
                    );
                }
                lit += (e.contribution.iter().any(|&v| v > 0.0)) as u32;
                paths += e.paths.len();
            }
        }
        println!("{file}: {lit} of 576 pixels lit, {paths} paths explained");
        assert!(lit > 100, "{file}: only {lit} pixels lit");
    }
}

#[test]
fn every_path_s_factors_give_what_the_tracer_added_and_its_weights_sum_to_one() {
    let mut checked = 0;
    let mut two_strategies = 0;
    let mut merges: std::collections::BTreeMap<&str, u32> = Default::default();
    // (paths checked, listed densities over 1% off the path's p).
    let mut densities = (0u32, 0u32);
    for (file, integrator) in SCENES.iter().flat_map(|f| {
        [
            (f, Integrator::Path),
            (f, Integrator::Light),
            (f, Integrator::Bdpt),
            (f, Integrator::Vcm),
            (f, Integrator::Bpm),
            (f, Integrator::Ppm),
        ]
    }) {
        let scene = load(file, 16, 16);
        let bvh = render::build_bvh(&scene);
        let s = job(integrator, 4, 8, 5);
        for y in 0..16 {
            for x in 0..16 {
                for sample in 0..4 {
                    for p in explained((&scene, &bvh), &s, (x, y), sample).paths {
                        let w = p.weight;
                        // The first strategy is the one that made the path, its weight
                        // computed again from the path's densities, by the weight function
                        // of every strategy (bdpt's sweep is its own).
                        let this = &p.mis[0];
                        assert_eq!(
                            (this.s, this.t, this.merge),
                            (p.s, p.t, p.merge),
                            "{file} {integrator:?}: {:?} {:?} w {}",
                            p.vertices,
                            p.mis,
                            p.weight
                        );
                        assert!(
                            close(this.weight, w, 1e-4, 1e-6),
                            "{file} {integrator:?}: the weight {} against the tracer's {w}",
                            this.weight
                        );
                        *merges.entry(integrator.name()).or_default() += p.merge as u32;
                        // The strategy's listed density is its path's p without the roulette
                        // (per pixel, as p is), but for the tracer's offset points.
                        let bidirectional =
                            matches!(integrator, Integrator::Bdpt | Integrator::Vcm);
                        if bidirectional
                            && p.t >= 2
                            && !p.merge
                            && p.segments.iter().all(|g| !g.delta)
                        {
                            let q: f32 = p
                                .p_factors
                                .iter()
                                .filter(|f| f.name.contains("roulette"))
                                .map(|f| f.value[0])
                                .product();
                            densities.0 += 1;
                            densities.1 += !close(this.pdf, p.p / q, 1e-2, 0.0) as u32;
                        }
                        for c in 0..3 {
                            let from_factors = w * p.f_over_p[c];
                            assert!(
                                close(from_factors, p.contribution[c], 1e-4, 1e-12),
                                "{file} ({x}, {y}) sample {sample}, {} path {:?}: w · f / p = \
                                 {from_factors}, the tracer added {}",
                                p.strategy,
                                p.vertices,
                                p.contribution[c]
                            );
                        }
                        if p.mis.len() >= 2 {
                            two_strategies += 1;
                            assert!(
                                (p.weights_sum - 1.0).abs() <= 1e-5,
                                "{file}: weights sum to {}: {:?}",
                                p.weights_sum,
                                p.mis
                            );
                        } else {
                            assert_eq!(p.weights_sum, 1.0, "{file}: a lone strategy's weight");
                        }
                        checked += 1;
                    }
                }
            }
        }
    }
    println!("{checked} paths, {two_strategies} of them with two strategies or more");
    println!("merges: {merges:?}; densities over 1% off p: {densities:?}");
    assert!(
        densities.0 > 10000 && densities.1 as f64 <= 5e-3 * densities.0 as f64,
        "{} of {} listed densities are over 1% off the path's p",
        densities.1,
        densities.0
    );
    assert!(merges["vcm"] > 1000, "only {} merges", merges["vcm"]);
    assert!(checked > 15000, "only {checked} paths");
    assert!(
        two_strategies > 1000,
        "only {two_strategies} paths that two strategies make"
    );
}

#[test]
fn the_wavefront_draws_the_explained_sample() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("tests/data/reference/glass_mirror.gltf", 24, 24);
    let s = job(Integrator::Path, 1, 8, 77);
    let bvh = render::build_bvh(&scene);
    let options = GpuOptions::default();
    let (r, _) =
        pathwave::wavefront::render_with(&gpu, &scene, &bvh, &s, &options, &|_| {}).unwrap();
    let mut agree = 0;
    for y in 0..24 {
        for x in 0..24 {
            let e = explained((&scene, &bvh), &s, (x, y), 0);
            let pixel = r.film.get(x, y).to_array();
            agree += (0..3).all(|c| close(e.contribution[c], pixel[c], 1e-4, 1e-7)) as u32;
        }
    }
    // The float order of the GPU's arithmetic moves a pixel by an ulp or so (552 of 576 agree
    // to 1e-6, 575 to 1e-5 on lavapipe), a ray that grazes an edge more.
    println!("{agree} of 576 pixels agree within 1e-4");
    assert!(agree >= 570, "only {agree} of 576 pixels agree");
}

#[test]
fn bad_targets_are_refused_with_what_is_wrong() {
    let scene = load("scenes/cornell.gltf", 16, 8);
    let bvh = render::build_bvh(&scene);
    let s = job(Integrator::Path, 4, 8, 1);
    let refused = |s: &render::RenderJob, pixel, sample| match explain(
        &scene,
        &bvh,
        s,
        Target { pixel, sample },
    ) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("{pixel:?} sample {sample} was explained"),
    };
    let e = refused(&s, (16, 0), 0);
    assert!(e.contains("pixel (16, 0) is outside the 16×8 image"), "{e}");
    let e = refused(&s, (0, 8), 0);
    assert!(e.contains("outside"), "{e}");
    let e = refused(&s, (3, 3), 4);
    assert!(
        e.contains("sample 4 is not one of the render's samples 0..4"),
        "{e}"
    );
    let light = job(Integrator::Light, 4, 8, 1);
    let e = pathwave::explain::top(&scene, &bvh, &light, (3, 3), 4, 2)
        .err()
        .map(|e| e.to_string());
    assert!(
        e.is_some_and(|e| e.contains("--top hunts")),
        "light's --top"
    );
}

#[test]
fn the_brightest_paths_of_a_pixel_are_found_and_named() {
    // The lamp (an emitter inside a shade): over 64 samples of a pixel on the lit floor, the
    // brightest paths are those of every sample's explanation that add to the pixel, brightest
    // first, with their strategies; path tracing's add up to the pixel of a 64-sample render.
    let scene = load("scenes/lamp.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    let pixel = (16, 26);
    for integrator in [Integrator::Path, Integrator::Bdpt] {
        let s = job(integrator, 64, 8, 3);
        let (top, sum) = pathwave::explain::top(&scene, &bvh, &s, pixel, 64, 5).unwrap();
        let mut every: Vec<(u32, f32, (u32, u32))> = Vec::new();
        for sample in 0..64 {
            for p in explained((&scene, &bvh), &s, pixel, sample).paths {
                if p.splat_pixel.is_none() {
                    let b = p.contribution.iter().sum::<f32>() / 3.0;
                    every.push((sample, b, (p.s, p.t)));
                }
            }
        }
        every.sort_by(|a, b| b.1.total_cmp(&a.1));
        assert_eq!(top.len(), 5);
        for (t, e) in top.iter().zip(&every) {
            let b = t.path.contribution.iter().sum::<f32>() / 3.0;
            assert_eq!(
                (t.sample, b, (t.path.s, t.path.t)),
                *e,
                "the brightest paths"
            );
            println!(
                "{integrator:?} sample {}: {} by {} (s = {}, t = {}): {b}",
                t.sample,
                t.path.vertices.join(" "),
                t.path.strategy,
                t.path.s,
                t.path.t
            );
        }
        assert!(
            top[0].path.contribution.iter().sum::<f32>() > 0.0,
            "a lit pixel"
        );
        if integrator == Integrator::Path {
            let mean = render_job(&scene, &s).film.get(pixel.0, pixel.1).to_array();
            for c in 0..3 {
                let m = (sum[c] / 64.0) as f32;
                assert!(
                    close(m, mean[c], 1e-5, 1e-9),
                    "channel {c}: {m} against {}",
                    mean[c]
                );
            }
        }
    }
}

#[test]
fn the_drawing_puts_the_first_vertex_in_its_pixel_and_labels_every_segment() {
    let scene = load("tests/data/reference/glass_mirror.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    let s = job(Integrator::Path, 4, 8, 11);
    let mut drawn = 0;
    for (x, y) in [(20, 22), (10, 12), (16, 8)] {
        let e = explained((&scene, &bvh), &s, (x, y), 1);
        let svg = pathwave::explain::draw::svg(&e, &scene.camera, None, 4.0);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        // x1, where the pixel's ray hit: its dot lies in pixel (x, y), 4 units a pixel.
        let at = svg.find("\">x1</text>").map(|end| {
            let circle = svg[..end].rfind("<circle").unwrap();
            let field = |name: &str| -> f32 {
                let from = svg[circle..].find(name).unwrap() + circle + name.len() + 2;
                let to = svg[from..].find('"').unwrap() + from;
                svg[from..to].parse().unwrap()
            };
            (field("cx"), field("cy"))
        });
        if let Some((cx, cy)) = at {
            assert!(
                (cx / 4.0).floor() as u32 == x && (cy / 4.0).floor() as u32 == y,
                "x1 drawn at ({cx}, {cy}), not in pixel ({x}, {y})"
            );
            drawn += 1;
        }
        // Every segment the paths hold that faces the camera is a line with its density.
        let labels = svg.matches("p_A ").count() + svg.matches("p_ω ").count();
        let lines = svg.matches("<line").count();
        assert_eq!(labels, lines, "a label per line");
        let dashed = svg.matches("stroke-dasharray").count();
        let connections = e
            .paths
            .iter()
            .filter(|p| p.strategy == "next-event estimation");
        assert!(dashed <= connections.count());
    }
    assert!(drawn >= 2, "x1 drawn for {drawn} of 3 pixels");
}

/// Each pixel's sum of `adds[pixel]` contributions, `sums`, is the pixel of `image` (`what`
/// made it): each contribution is rounded to the film's 32 fractional bits, then the sum to f32.
fn assert_sums_are_the_image(
    what: &str,
    image: &pathwave::film::Film,
    sums: &[[f64; 3]],
    adds: &[u32],
) {
    let step = 1.0 / (1u64 << 32) as f64;
    for (at, (sum, n)) in sums.iter().zip(adds).enumerate() {
        let (x, y) = (at as u32 % image.width, at as u32 / image.width);
        let pixel = image.get(x, y).to_array();
        for c in 0..3 {
            let (a, b) = (sum[c], pixel[c] as f64);
            let bound = 1e-6 * a.abs().max(b.abs()) + (*n as f64 + 1.0) * step;
            assert!(
                (a - b).abs() <= bound,
                "{what} pixel ({x}, {y}) channel {c}: {n} paths add to {a}, the render has {b}"
            );
        }
    }
}

/// Every pixel's explained sample 0 of a `size`² image, each path added where it lands: its
/// own pixel, or the one a t = 1 path splats to.
struct ExplainedImage {
    /// Per pixel, the sum of the contributions that land in it.
    sums: Vec<[f64; 3]>,
    /// Per pixel, how many paths land in it.
    adds: Vec<u32>,
    /// Paths added to their own pixel.
    own: u32,
    /// t = 1 paths splatted.
    splats: u32,
}

fn explained_image(
    (scene, bvh): (&Scene, &Bvh),
    s: &render::RenderJob,
    size: u32,
) -> ExplainedImage {
    let n = (size * size) as usize;
    let mut e = ExplainedImage {
        sums: vec![[0.0; 3]; n],
        adds: vec![0; n],
        own: 0,
        splats: 0,
    };
    for y in 0..size {
        for x in 0..size {
            for p in explained((scene, bvh), s, (x, y), 0).paths {
                let [px, py] = match p.splat_pixel {
                    Some(at) => {
                        assert_eq!(p.t, 1, "only t = 1 paths splat");
                        e.splats += 1;
                        at
                    }
                    None => {
                        e.own += 1;
                        [x, y]
                    }
                };
                let at = (py * size + px) as usize;
                for (sum, c) in e.sums[at].iter_mut().zip(p.contribution) {
                    *sum += c as f64;
                }
                e.adds[at] += 1;
            }
        }
    }
    e
}

#[test]
fn every_light_path_s_splats_add_up_to_the_one_sample_render() {
    for file in SCENES {
        let scene = load(file, 24, 24);
        let bvh = render::build_bvh(&scene);
        let s = job(Integrator::Light, 1, 8, 77);
        let image = render_job(&scene, &s).film;
        // Light path p of a one-sample render is pixel p's sample 0.
        let e = explained_image((&scene, &bvh), &s, 24);
        assert_eq!(e.own, 0, "{file}: every light tracing path splats");
        assert_sums_are_the_image(file, &image, &e.sums, &e.adds);
        println!("{file}: {} splats", e.splats);
        assert!(e.splats > 100, "{file}: only {} splats", e.splats);
    }
}

#[test]
fn every_bidirectional_pixel_is_its_own_strategies_and_the_splats_that_land_in_it() {
    // A one-sample render (vertex merging: one iteration): each pixel holds its sample's
    // strategies with t ≥ 2 (merges included), and the t = 1 splats of every pixel's sample
    // that project into it.
    let integrators = [
        Integrator::Bdpt,
        Integrator::Vcm,
        Integrator::Bpm,
        Integrator::Ppm,
    ];
    for (file, integrator) in SCENES.iter().flat_map(|f| integrators.map(|i| (f, i))) {
        let scene = load(file, 16, 16);
        let bvh = render::build_bvh(&scene);
        let s = job(integrator, 1, 8, 77);
        let image = render_job(&scene, &s).film;
        let e = explained_image((&scene, &bvh), &s, 16);
        let what = format!("{file} {integrator:?}");
        assert_sums_are_the_image(&what, &image, &e.sums, &e.adds);
        let merges = matches!(integrator, Integrator::Bpm | Integrator::Ppm);
        println!(
            "{what}: {} paths in their own pixel, {} splats",
            e.own, e.splats
        );
        assert!(e.own > 50, "{what}: {} paths", e.own);
        assert!(merges || e.splats > 50, "{what}: {} splats", e.splats);
    }
}

/// The wavefront draws the numbers the CPU does, so its one-sample light, bdpt and vcm images
/// are the explained paths too, pixel by pixel to float rounding (on lavapipe every pixel within
/// 1e-4, 241-256 of 256 within 1e-6).
#[test]
fn the_wavefront_draws_every_estimator_s_explained_paths() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let file = "tests/data/reference/glass_mirror.gltf";
    let scene = load(file, 16, 16);
    let bvh = render::build_bvh(&scene);
    for integrator in [Integrator::Light, Integrator::Bdpt, Integrator::Vcm] {
        let s = job(integrator, 1, 8, 77);
        let options = GpuOptions::default();
        let (r, _) =
            pathwave::wavefront::render_with(&gpu, &scene, &bvh, &s, &options, &|_| {}).unwrap();
        let e = explained_image((&scene, &bvh), &s, 16);
        let mut agree = 0;
        for (at, sum) in e.sums.iter().enumerate() {
            let pixel = r.film.get(at as u32 % 16, at as u32 / 16).to_array();
            agree += (0..3).all(|c| close(sum[c] as f32, pixel[c], 1e-4, 1e-7)) as u32;
        }
        println!(
            "{integrator:?}: {agree} of 256 pixels agree within 1e-4 ({} own paths, {} splats)",
            e.own, e.splats
        );
        assert!(e.splats > 50, "{integrator:?}: only {} splats", e.splats);
        assert!(
            agree >= 250,
            "{integrator:?}: only {agree} of 256 pixels agree"
        );
    }
}
