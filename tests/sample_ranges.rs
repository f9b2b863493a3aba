//! Sample ranges (`RenderJob::first_sample`, `--samples START..END`): with the same seed,
//! sample k of a pixel draws the same random numbers whatever the range, and the film keeps
//! fixed-point sums, so the sums of disjoint ranges add up to the sums of their union exactly,
//! and the image made from them is the same bits, on both backends, every integrator and every
//! sampler (zsobol with a budget of 4, so the ranges cross it into its second round).

mod common;

use common::{gpu, load};
use pathwave::film::sums::FilmSums;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::SamplerKind;

const RANGES: [std::ops::Range<u32>; 3] = [3..6, 0..2, 2..3];

fn settings(integrator: Integrator, r: std::ops::Range<u32>) -> RenderJob {
    sampled(integrator, SamplerKind::Independent, r)
}

fn sampled(integrator: Integrator, sampler: SamplerKind, r: std::ops::Range<u32>) -> RenderJob {
    RenderJob {
        integrator,
        spp: r.end - r.start,
        first_sample: r.start,
        max_depth: 8,
        seed: 17,
        sampler,
        sampler_budget: 4,
        adaptive: None,
        merging: Default::default(),
    }
}

fn check(name: &str, render: impl Fn(&RenderJob) -> FilmSums) {
    for sampler in SamplerKind::ALL {
        check_sampler(&format!("{name} {}", sampler.name()), sampler, &render);
    }
}

fn check_sampler(name: &str, sampler: SamplerKind, render: impl Fn(&RenderJob) -> FilmSums) {
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let whole = render(&sampled(integrator, sampler, 0..6));
        let parts: Vec<FilmSums> = RANGES
            .iter()
            .map(|r| render(&sampled(integrator, sampler, r.clone())))
            .collect();
        let mut merged = FilmSums::new(whole.width, whole.height);
        for p in &parts {
            merged.add(p);
        }
        assert!(
            merged == whole,
            "{name} {integrator:?}: the parts' sums differ from the whole's"
        );
        assert_eq!(merged.to_film(6), whole.to_film(6));
        // And a range is not the same image as another.
        assert!(
            parts[0] != parts[2],
            "{name} {integrator:?}: ranges draw alike"
        );
    }
}

#[test]
fn sample_ranges_add_up_to_the_whole_on_the_cpu() {
    let scene = load("scenes/cornell.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    check("cpu", |s| {
        render::render_cpu(&scene, &bvh, s, &|_| {}).unwrap().sums
    });
}

#[test]
fn sample_ranges_add_up_to_the_whole_on_the_gpu() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = gpu() else { return };
    let scene = load("scenes/cornell.gltf", 32, 32);
    let bvh = render::build_bvh(&scene);
    check("gpu", |s| {
        let (r, _) = pathwave::wavefront::render(&gpu, &scene, &bvh, s, None, &|_| {}).unwrap();
        r.sums
    });
    // One wavefront rendering the ranges as steps (a render with checkpoints), in tiles
    // smaller than the image: the same sums.
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let whole = settings(integrator, 0..6);
        let (r, _) =
            pathwave::wavefront::render(&gpu, &scene, &bvh, &whole, None, &|_| {}).unwrap();
        let options = pathwave::wavefront::GpuOptions {
            wavefront_size: Some(256),
            ..Default::default()
        };
        let mut wf =
            pathwave::wavefront::Wavefront::new(&gpu, &scene, &bvh, &whole, &options).unwrap();
        let mut steps = FilmSums::new(32, 32);
        for range in RANGES {
            steps.add(&wf.render(range, &|_| {}).unwrap().sums);
        }
        assert!(
            steps == r.sums,
            "{integrator:?}: steps in tiles differ from one render"
        );
    }
}
