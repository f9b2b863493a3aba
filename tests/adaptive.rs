//! Adaptive sampling (`--adaptive`): unbiased against Mitsuba by the z-test over independent
//! adaptive renders, a threshold of 0 renders what uniform sampling renders, a render cut into
//! steps or stopped and resumed decides and renders the same bits, parts merge exactly with
//! their counts, and the settings it cannot take are refused.

mod common;

use common::{gpu, load};
use pathwave::api::{Ending, Progress};
use pathwave::film::adaptive::AdaptiveSums;
use pathwave::film::part::{self, Part, PartInfo, PartSettings, PartSums};
use pathwave::film::{stats, Film};
use pathwave::{Backend, Integrator, MaxDepth, Render, RenderSettings, Renderer, SamplerKind};
use std::sync::atomic::{AtomicU32, Ordering};

fn settings(integrator: Integrator, spp: u32, threshold: f32, min_spp: u32) -> RenderSettings {
    RenderSettings::new(64, 64)
        .integrator(integrator)
        .spp(spp)
        .max_depth(MaxDepth::Bounded(8))
        .sampler(SamplerKind::Sobol)
        .adaptive(threshold)
        .adaptive_min_spp(min_spp)
}

/// `batches` adaptive renders of their own seeds: their mean, the variance of that mean, and
/// the mean samples per pixel.
fn adaptive_batches(
    renderer: &mut Renderer,
    s: &RenderSettings,
    batches: u32,
) -> (Film, stats::Variance, f64) {
    let mut films = Vec::new();
    let mut samples = 0u64;
    for k in 0..batches {
        let r = renderer
            .render(&s.clone().seed(pathwave::render::batch_seed(31, k)))
            .expect("render");
        assert_eq!(r.invalid_samples, 0, "non-finite samples");
        let counts = &r
            .adaptive
            .as_ref()
            .expect("an adaptive render's counts")
            .counts;
        samples += counts.iter().map(|&n| n as u64).sum::<u64>();
        films.push(r.film);
    }
    let (mean, var) = stats::batch_mean_and_variance(&films);
    let spp = samples as f64 / (batches as f64 * mean.pixels.len() as f64);
    (mean, var, spp)
}

#[test]
fn adaptive_sampling_matches_mitsuba_by_the_z_test() {
    // Stopping on a noisy estimate is where adaptive sampling could bias: the pixels must stop
    // at very different counts (asserted), and the mean over 16 independent adaptive renders
    // must still pass the Cornell box's z-test against Mitsuba (64×64: the reference at a
    // quarter of its resolution).
    let scene = load("tests/data/reference/cornell.gltf", 64, 64);
    let mut renderer = Renderer::with_scene(scene, Backend::Cpu, None).unwrap();
    for (integrator, spp, threshold, min, reference) in [
        (Integrator::Path, 32, 0.2, 8, "cornell_path_d8"),
        (Integrator::Bdpt, 16, 0.2, 4, "cornell_path_d8"),
    ] {
        let s = settings(integrator, spp, threshold, min);
        let (film, var, mean_spp) = adaptive_batches(&mut renderer, &s, 16);
        println!("{integrator:?}: {mean_spp:.1} samples per pixel on average, at most {spp}");
        assert!(
            mean_spp > min as f64 + 2.0 && mean_spp < 0.9 * spp as f64,
            "{integrator:?}: {mean_spp:.1} spp on average: the test needs pixels that stop and \
             pixels that go on"
        );
        let name = format!("cornell_{integrator:?}_adaptive_vs_mitsuba");
        common::assert_matches_cornell_reference_at(&name, &film, &var, reference, 4);
    }
}

#[test]
fn a_noise_free_image_stops_every_pixel_at_the_minimum() {
    // Emitters seen directly (one segment) under a white environment: every sample of a pixel
    // is the same, so its even and odd halves agree and it stops at the first decision.
    let scene = load("scenes/furnace.gltf", 32, 32);
    let mut renderer = Renderer::with_scene(scene, Backend::Cpu, None).unwrap();
    let s = RenderSettings::new(32, 32)
        .spp(64)
        .max_depth(MaxDepth::Bounded(1))
        .adaptive(0.001)
        .adaptive_min_spp(8);
    let r = renderer.render(&s).unwrap();
    let counts = &r.adaptive.as_ref().unwrap().counts;
    // Pixels the sphere's edge crosses vary with the jitter, and so do their neighbours.
    let at_min = counts.iter().filter(|&&n| n == 8).count();
    assert!(
        at_min as f64 > 0.7 * counts.len() as f64,
        "{at_min} of {}",
        counts.len()
    );
    assert_eq!(counts[0], 8, "a corner sees the environment alone");
    // Every pixel stopped: the range is done.
    assert_eq!(
        (r.ending, r.sample_range.clone()),
        (Ending::Finished, 0..64)
    );
}

/// A render of `s` on `renderer` with a threshold of 0 (no pixel stops) and without adaptive
/// sampling.
fn with_and_without(renderer: &mut Renderer, s: &RenderSettings) -> (Render, Render) {
    let adaptive = renderer.render(&s.clone().adaptive(0.0)).unwrap();
    let mut uniform = s.clone();
    uniform.adaptive = None;
    (adaptive, renderer.render(&uniform).unwrap())
}

#[test]
fn a_threshold_of_zero_renders_what_uniform_sampling_renders() {
    let scene = load("scenes/cornell.gltf", 32, 24);
    let mut backends = vec![Backend::Cpu];
    if gpu().is_some() {
        backends.push(Backend::Vulkan);
    }
    for backend in backends {
        let mut renderer = Renderer::with_scene(scene.clone(), backend, None).unwrap();
        let s = RenderSettings::new(32, 24).spp(12).adaptive_min_spp(4);
        // Path tracing: the same sums and the same image, bit for bit.
        let (a, u) = with_and_without(&mut renderer, &s);
        assert_eq!(a.sums, u.sums, "{backend:?} path: sums");
        assert_eq!(a.film, u.film, "{backend:?} path: image");
        assert!(a.adaptive.unwrap().counts.iter().all(|&n| n == 12));
        // bdpt keeps its t = 1 splats apart: the same samples, added in another order of
        // floats, so the images agree to rounding.
        let (a, u) = with_and_without(&mut renderer, &s.clone().integrator(Integrator::Bdpt));
        for (p, q) in a.film.pixels.iter().zip(&u.film.pixels) {
            assert!(
                (*p - *q).abs().max_element() <= 1e-5 * (1.0 + q.max_element()),
                "{p} {q}"
            );
        }
    }
}

#[test]
fn a_resumed_adaptive_render_is_the_uninterrupted_one() {
    let scene = load("scenes/cornell.gltf", 48, 32);
    let mut backends = vec![Backend::Cpu];
    if gpu().is_some() {
        backends.push(Backend::Vulkan);
    }
    for backend in backends {
        let mut renderer = Renderer::with_scene(scene.clone(), backend, None).unwrap();
        for integrator in [Integrator::Path, Integrator::Bdpt] {
            let s = RenderSettings::new(48, 32)
                .integrator(integrator)
                .samples(3..40)
                .adaptive(0.08)
                .adaptive_min_spp(6);
            let whole = renderer.render(&s).unwrap();
            let counts = &whole.adaptive.as_ref().unwrap().counts;
            assert!(counts.iter().any(|&n| n < 37) && counts.contains(&37));
            // Cancelled after two steps (steps of one pass at first: one is timed), resumed.
            let asked = AtomicU32::new(0);
            let cancel = || asked.fetch_add(1, Ordering::SeqCst) >= 2;
            let mut saved: Option<Progress> = None;
            let steps = pathwave::Steps {
                cancel: Some(&cancel),
                ..Default::default()
            };
            let first = renderer
                .render_steps(&s, steps, &|_| {}, &mut |p| {
                    saved = Some(p.clone());
                    Ok(())
                })
                .unwrap();
            assert_eq!(first.ending, Ending::Interrupted);
            let steps = pathwave::Steps {
                resume: saved,
                ..Default::default()
            };
            let rest = renderer
                .render_steps(&s, steps, &|_| {}, &mut |_| Ok(()))
                .unwrap();
            let what = format!("{backend:?} {integrator:?}");
            assert_eq!(rest.sample_range, 3..40, "{what}");
            assert_eq!(rest.sums, whole.sums, "{what}: sums");
            assert_eq!(rest.adaptive, whole.adaptive, "{what}: counts and sums");
            assert_eq!(rest.film, whole.film, "{what}: image");
        }
    }
}

/// The part of render `r` of `s`.
fn part_of(s: &RenderSettings, r: &Render) -> (PartInfo, Part) {
    let info = PartInfo {
        format: part::FORMAT.into(),
        pathwave_version: "test".into(),
        build: part::BUILD_ID.into(),
        scene_file: "cornell".into(),
        scene_hash: "0".repeat(64),
        settings: PartSettings {
            integrator: s.integrator,
            max_depth: 8,
            seed: s.seed,
            sampler: s.sampler,
            sampler_budget: 0,
            width: s.width,
            height: s.height,
            exact: true,
            aovs: vec![part::Aov::Albedo],
            adaptive: s.resolved_adaptive(),
            merging: None,
        },
        samples: [r.sample_range.start, r.sample_range.end],
        requested: [s.samples.start, s.samples.end],
        backends: vec!["cpu".into()],
        wall_seconds: r.seconds,
        invalid_samples: 0,
        saturated: 0,
    };
    let part = Part {
        info: info.clone(),
        sums: r.sums.clone(),
        aovs: r.aovs.clone(),
        adaptive: r.adaptive.clone(),
    };
    (info, part)
}

#[test]
fn adaptive_parts_keep_their_counts_and_merge_exactly() {
    let scene = load("scenes/cornell.gltf", 40, 30);
    let mut renderer = Renderer::with_scene(scene, Backend::Cpu, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut parts = Vec::new();
    for (k, range) in [0..20, 20..40].into_iter().enumerate() {
        let s = RenderSettings::new(40, 30)
            .integrator(Integrator::Bdpt)
            .samples(range)
            .aovs(true)
            .adaptive(0.1)
            .adaptive_min_spp(4);
        let r = renderer.render(&s).unwrap();
        let (info, p) = part_of(&s, &r);
        let path = dir.path().join(format!("part{k}.exr"));
        let sums = PartSums {
            image: &r.sums,
            aovs: r.aovs.as_ref(),
            adaptive: r.adaptive.as_ref(),
        };
        part::save(&path, &info, sums).unwrap();
        // The file holds what the render had, the counts with it, and the same image.
        let loaded = Part::load(&path).unwrap();
        assert_eq!(loaded.adaptive, p.adaptive);
        assert_eq!(loaded.image(), r.film);
        parts.push((path, loaded));
    }
    let (a, b) = (&parts[0].1, &parts[1].1);
    let mut expect: AdaptiveSums = a.adaptive.clone().unwrap();
    expect.add(b.adaptive.as_ref().unwrap());
    let mut sums = a.sums.clone();
    sums.add(&b.sums);
    let merged = part::merge(parts.clone()).unwrap().part;
    assert_eq!(merged.info.samples, [0, 40]);
    assert_eq!(merged.adaptive.as_ref(), Some(&expect));
    assert_eq!(merged.sums, sums);
    assert_eq!(merged.image(), expect.image(&sums));
    // AOV means are over each pixel's own count.
    let albedo = &merged.aov_layers()[0].data[0];
    assert!(
        albedo.iter().all(|v| (0.0..=1.0).contains(v)),
        "albedo out of [0, 1]"
    );
}

#[test]
fn what_adaptive_sampling_cannot_take_is_refused() {
    let scene = load("scenes/cornell.gltf", 16, 16);
    let mut renderer = Renderer::with_scene(scene, Backend::Cpu, None).unwrap();
    let s = RenderSettings::new(16, 16).spp(8).adaptive(0.1);
    let light = renderer.render(&s.clone().integrator(Integrator::Light));
    assert!(format!("{}", light.unwrap_err()).contains("light tracing"));
    let batches = renderer.render_batches(&s, 2, &|_| {});
    assert!(format!("{}", batches.unwrap_err()).contains("--adaptive"));
    for bad in [f32::NAN, -0.1, f32::INFINITY] {
        let e = renderer.render(&s.clone().adaptive(bad)).unwrap_err();
        assert!(format!("{e}").contains("relative error"), "{e}");
    }
    let e = renderer.render(&s.clone().adaptive_min_spp(1)).unwrap_err();
    assert!(format!("{e}").contains("under 2"), "{e}");
}
