//! bdpt's strategy images (`--bdpt-strategies`): the weighted ones sum to the image, and each
//! unweighted one, a complete estimator of its own, converges to the paths of its length.

mod common;

use common::{load, render};
use pathwave::film::Film;
use pathwave::render::{self, Integrator, RenderJob};

/// The light carried by paths of exactly k segments, from path tracing at depths k and k - 1
/// with the same seed: both trace the same first k - 1 segments, so the difference has little
/// noise.
fn paths_of_length(scene: &pathwave::scene::Scene, k: u32, spp: u32) -> Film {
    let mut film = render(scene, Integrator::Path, spp, k, 21);
    if k > 1 {
        let shorter = render(scene, Integrator::Path, spp, k - 1, 21);
        for (a, b) in film.pixels.iter_mut().zip(&shorter.pixels) {
            *a -= *b;
        }
    }
    film
}

#[test]
fn strategy_images_sum_to_the_image_and_each_converges() {
    let scene = load("scenes/cornell.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    let settings = RenderJob {
        integrator: Integrator::Bdpt,
        spp: 1024,
        max_depth: 3,
        seed: 20,
        first_sample: 0,
        ..Default::default()
    };
    let (rendered, films) =
        render::render_cpu_strategies(&scene, &bvh, &settings, &|_| {}).expect("render");
    assert_eq!(rendered.invalid_samples, 0);

    // The weighted strategies add up to the image.
    let mut sum = Film::new(32, 32);
    for (_, _, weighted, _) in films.iter() {
        sum.add(weighted);
    }
    let (a, b) = (sum.mean(), rendered.film.mean());
    assert!((a / b - 1.0).abs() < 1e-4, "weighted sum {a} vs image {b}");

    // Every unweighted strategy of length k estimates the paths of k segments.
    for k in 1..=3 {
        let reference = paths_of_length(&scene, k, 4096).mean();
        for (s, t, _, unweighted) in films.iter().filter(|(s, t, ..)| s + t - 1 == k) {
            let ratio = unweighted.mean() / reference;
            eprintln!("k = {k}, s = {s}, t = {t}: mean ratio {ratio:.4}");
            // s = 0 relies on BSDF samples hitting the small light: the noisiest by far.
            let tol = if s == 0 { 0.06 } else { 0.02 };
            assert!(
                (ratio - 1.0).abs() < tol,
                "strategy s = {s}, t = {t}: mean {} vs {reference} for paths of {k} segments",
                unweighted.mean()
            );
        }
    }
}
