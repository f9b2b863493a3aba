//! Sample ranges (`RenderSettings::first_sample`, `--samples START..END`): with the same seed,
//! sample k of a pixel draws the same random numbers whatever the range, so renders of disjoint
//! ranges average (weighted by their sample counts) to the render of their union, on both
//! backends and every integrator. The average is equal up to float rounding, since the film
//! keeps means; an exact merge needs exact per-pixel sums (issue 17's film format).

mod common;

use common::{gpu, load};
use pathwave::film::{stats, Film};
use pathwave::render::{self, Integrator, RenderSettings};

const RANGES: [std::ops::Range<u32>; 3] = [0..2, 2..3, 3..6];

/// The parts' films weighted by their sample counts.
fn merge(parts: &[(Film, u32)]) -> Film {
    let total: u32 = parts.iter().map(|p| p.1).sum();
    let mut out = Film::new(parts[0].0.width, parts[0].0.height);
    for (film, n) in parts {
        let mut f = film.clone();
        f.scale(*n as f32 / total as f32);
        out.add(&f);
    }
    out
}

fn check(name: &str, render: impl Fn(&RenderSettings) -> Film) {
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let settings = |r: std::ops::Range<u32>| RenderSettings {
            integrator,
            spp: r.end - r.start,
            first_sample: r.start,
            max_depth: 8,
            seed: 17,
        };
        let whole = render(&settings(0..6));
        let parts: Vec<(Film, u32)> = RANGES
            .iter()
            .map(|r| (render(&settings(r.clone())), r.end - r.start))
            .collect();
        let merged = merge(&parts);
        let within = stats::fraction_within(&merged, &whole, 1e-5);
        println!(
            "{name} {integrator:?}: {:.3}% of pixels within 1e-5",
            within * 100.0
        );
        assert!(
            within >= 0.999,
            "{name} {integrator:?}: {:.3}% within 1e-5",
            within * 100.0
        );
        // And a range is not the same image as another.
        assert!(
            parts[0].0 != parts[2].0,
            "{name} {integrator:?}: ranges draw alike"
        );
    }
}

#[test]
fn sample_ranges_average_to_the_whole_on_the_cpu() {
    let scene = load("scenes/cornell.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    check("cpu", |s| {
        render::render_cpu(&scene, &bvh, s, &|_| {}).unwrap().film
    });
}

#[test]
fn sample_ranges_average_to_the_whole_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    check("gpu", |s| common::gpu_film(&gpu, &scene, &bvh, s));
}
