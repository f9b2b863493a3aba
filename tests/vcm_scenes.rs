//! Vertex connection and merging on the scenes made for it (issue 39), against Mitsuba 3:
//! `caustic_mirror` (a glass sphere's caustic on the floor, seen in a mirror: paths L S D S E)
//! and `bulb_in_shade` (a bulb inside a closed smooth glass shade: all the light reaches the
//! room through two delta interfaces). CPU vcm converges to the Mitsuba path reference in
//! each channel's mean and in every 16×16 block; bdpt, an estimator that merges nothing, is
//! held to the same reference (more loosely: it is noisy there), so the reference's
//! consistency does not rest on vcm alone. The scenes come from scenes/make_spheres.py
//! (`caustics()`); the references and their commands are in tests/data/reference/README.md.

mod common;

use common::{job, load, render_job};
use pathwave::film::stats::{self, Bounds};
use pathwave::film::Film;
use pathwave::render::{Integrator, Merging, RenderJob};
use pathwave::scene::Scene;

/// The Mitsuba path reference `NAME_path_d8` (256×256) box-filtered down to 64×64.
fn reference(name: &str) -> Film {
    common::mitsuba_reference(&format!("{name}_path_d8"), 4).0
}

/// `film` against `reference`: prints the comparison and asserts the per-channel mean and
/// worst-block bounds (writing the images on failure).
fn assert_close(name: &str, film: &Film, reference: &Film, mean: f64, block: f64) {
    common::assert_bounds(
        name,
        film,
        reference,
        None,
        None,
        Bounds {
            max_mean_err: Some(mean),
            max_block_err: Some(block),
            ..Default::default()
        },
    );
}

#[test]
fn the_scenes_for_users_are_the_test_scenes() {
    for name in ["caustic_mirror", "bulb_in_shade"] {
        let read = |dir: &str| std::fs::read(common::repo(&format!("{dir}/{name}.gltf"))).unwrap();
        assert!(
            read("scenes") == read("tests/data/scenes"),
            "scenes/{name}.gltf differs from tests/data/scenes/{name}.gltf: run scenes/make_spheres.py"
        );
        let scene = load(&format!("tests/data/scenes/{name}.gltf"), 8, 8);
        assert!(scene.warnings.is_empty(), "{name}: {:?}", scene.warnings);
    }
}

/// One scene's test: the iterations of vcm (at its default radius) and the spp of bdpt, with
/// the bounds on each one's worst per-channel mean error and worst block error against the
/// Mitsuba reference at 64×64.
struct Case {
    name: &'static str,
    vcm_iterations: u32,
    vcm_bounds: (f64, f64),
    bdpt_spp: u32,
    bdpt_bounds: (f64, f64),
}

const CAUSTIC_MIRROR: Case = Case {
    name: "caustic_mirror",
    vcm_iterations: 128,
    vcm_bounds: (0.01, 0.05),
    bdpt_spp: 128,
    bdpt_bounds: (0.015, 0.15),
};

const BULB_IN_SHADE: Case = Case {
    name: "bulb_in_shade",
    vcm_iterations: 64,
    vcm_bounds: (0.012, 0.05),
    bdpt_spp: 64,
    bdpt_bounds: (0.015, 0.08),
};

impl Case {
    fn scene(&self) -> Scene {
        load(&format!("tests/data/scenes/{}.gltf", self.name), 64, 64)
    }

    /// vcm's job: the default radius (a pixel's footprint at the scene's centre: 0.038 for
    /// caustic_mirror and 0.020 for bulb_in_shade at 64×64), α = 0.75. (At SmallVCM's 0.003 ×
    /// the scene's radius, 0.0052, the merges get little weight at 64×64 and vcm was about as
    /// noisy as bdpt: worst blocks to 8% at 128 iterations.)
    fn vcm(&self, seed: u32) -> RenderJob {
        job(Integrator::Vcm, self.vcm_iterations, 8, seed)
    }

    fn bdpt(&self, seed: u32) -> RenderJob {
        job(Integrator::Bdpt, self.bdpt_spp, 8, seed)
    }

    fn check(&self) {
        let scene = self.scene();
        let reference = reference(self.name);
        let vcm = render_job(&scene, &self.vcm(1)).film;
        let (mean, block) = self.vcm_bounds;
        assert_close(
            &format!("{}_vcm_vs_mitsuba", self.name),
            &vcm,
            &reference,
            mean,
            block,
        );
        let bdpt = render_job(&scene, &self.bdpt(2)).film;
        let (mean, block) = self.bdpt_bounds;
        assert_close(
            &format!("{}_bdpt_vs_mitsuba", self.name),
            &bdpt,
            &reference,
            mean,
            block,
        );
    }
}

#[test]
fn caustic_mirror_vcm_converges_to_mitsuba_and_bdpt_agrees() {
    // The caustic under the glass sphere, seen in the mirror (L S D S E), and through the
    // sphere. Measured over 8 seeds (the `calibrate` test below): vcm's means within 0.47%,
    // blocks within 2.7%, 2.9 s; bdpt's means within 0.71%, blocks within 9.0%, 2.2 s (it finds
    // the mirrored caustic only by hitting the light from the floor through the sphere: heavy
    // tails, hence its loose block bound). Mitsuba itself at 4096 spp is within 1% in blocks.
    CAUSTIC_MIRROR.check();
}

#[test]
fn bulb_in_shade_vcm_converges_to_mitsuba_and_bdpt_agrees() {
    // All the light through two smooth interfaces. Measured over 8 seeds: vcm's means within
    // 0.71%, blocks within 2.9%, 2.8 s; bdpt's means within 0.82%, blocks within 4.9%, 2.0 s.
    // Both read low on average (vcm −0.43%, bdpt −0.40% over the 8 seeds): 0.24% of it is
    // pathwave's, whose coarse smooth-normal shade loses a little more light than Mitsuba's
    // (tests/data/reference/README.md), the rest the heavy tail of the light through the shade
    // (the mean of few samples is more often low than high).
    BULB_IN_SHADE.check();
}

/// The worst signed error of the per-channel image means of `film` against `reference`, and
/// its worst per-channel block error.
fn errors(film: &Film, reference: &Film) -> (f64, f64) {
    let c = stats::compare(film, reference);
    let mean =
        (0..3)
            .map(|i| c.mean_ratio[i] - 1.0)
            .fold(0.0f64, |a, e| if e.abs() > a.abs() { e } else { a });
    (mean, c.block_error.iter().fold(0.0f64, |a, &b| a.max(b)))
}

#[test]
#[ignore = "the measurements behind the bounds: cargo test --release --test vcm_scenes calibrate -- --ignored --nocapture"]
fn calibrate() {
    for case in [CAUSTIC_MIRROR, BULB_IN_SHADE] {
        let scene = case.scene();
        let reference = reference(case.name);
        for seed in 100..108 {
            for (what, j) in [("vcm", case.vcm(seed)), ("bdpt", case.bdpt(seed))] {
                let r = render_job(&scene, &j);
                let (mean, block) = errors(&r.film, &reference);
                println!(
                    "{} {what} {} spp seed {seed}: mean {mean:+.4}, block {block:.4}, {:.2} s",
                    case.name, j.spp, r.seconds
                );
            }
        }
    }
}

/// One row of the bias table: `seeds` renders of `job` on `scene` against `reference`.
/// Returns the signed error of the image mean of their average (over the channels' means)
/// with its standard error from the spread of the seeds, and the worst 16×16 block error of
/// their average (per channel, as `stats::compare`, |a − b| / max(b, m / 10)) with that
/// block's standard error from the seeds, and the seconds of one render.
fn bias_row(
    scene: &Scene,
    job: &RenderJob,
    reference: &Film,
    seeds: u32,
) -> ((f64, f64), (f64, f64), f64) {
    let blocks = |f: &Film| f.downsample(stats::BLOCK);
    let mean = |f: &Film| {
        let n = f.pixels.len() as f64;
        f.pixels
            .iter()
            .map(|p| (p.x + p.y + p.z) as f64 / 3.0)
            .sum::<f64>()
            / n
    };
    let ref_blocks = blocks(reference);
    let ref_mean = mean(reference);
    let channel_mean: [f64; 3] = std::array::from_fn(|c| {
        reference.pixels.iter().map(|p| p[c] as f64).sum::<f64>() / reference.pixels.len() as f64
    });
    let (mut means, mut block_sets, mut seconds) = (Vec::new(), Vec::new(), 0.0);
    for k in 0..seeds {
        let r = render_job(
            scene,
            &RenderJob {
                seed: job.seed + 1000 * k,
                ..*job
            },
        );
        seconds += r.seconds / seeds as f64;
        means.push(mean(&r.film) / ref_mean - 1.0);
        block_sets.push(blocks(&r.film));
    }
    let avg_se = |xs: &[f64]| {
        let n = xs.len() as f64;
        let m = xs.iter().sum::<f64>() / n;
        let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        (m, (v / n).sqrt())
    };
    let mut worst = (0.0, 0.0);
    for (i, b) in ref_blocks.pixels.iter().enumerate() {
        for c in 0..3 {
            let scale = (b[c] as f64).max(channel_mean[c] / 10.0);
            let errs: Vec<f64> = block_sets
                .iter()
                .map(|s| (s.pixels[i][c] as f64 - b[c] as f64) / scale)
                .collect();
            let (e, se) = avg_se(&errs);
            if e.abs() > worst.0 {
                worst = (e.abs(), se);
            }
        }
    }
    (avg_se(&means), worst, seconds)
}

#[test]
#[ignore = "the bias table of BENCHMARKS.md (about 12 minutes): cargo test --release --test vcm_scenes bias_table -- --ignored --nocapture"]
fn bias_table() {
    // At 64×64 against the Mitsuba references (4096 spp at 256², box-filtered down), with a
    // large first radius, r_1 = 16 × 0.003 × the scene's radius = 0.083 (2.2× the default, a
    // pixel's footprint at 64², 0.038), so that the bias is well above the noise at first:
    // α = 0.75 (the radius shrinks as i^(−1/8)) and α = 1 (it never does: the bias stays).
    // Each row averages 4 seeds, so the standard errors (from their spread) say how much of an
    // error is noise.
    let seeds = 4;
    let rows: &[(&str, Integrator, f32)] = &[
        ("caustic_mirror", Integrator::Vcm, 0.75),
        ("caustic_mirror", Integrator::Vcm, 1.0),
        ("caustic_mirror", Integrator::Bpm, 0.75),
        ("caustic_mirror", Integrator::Ppm, 0.75),
    ];
    println!(
        "| scene | integrator | α | iterations | radius at the end | mean error ± se | worst block ± se | s per render |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for &(name, integrator, alpha) in rows {
        let scene = load(&format!("tests/data/scenes/{name}.gltf"), 64, 64);
        let reference = reference(name);
        let r1 = 16.0 * 0.003 * scene.emitters.scene_radius;
        for iterations in [16, 64, 256, 1024] {
            let merging = Merging {
                radius: Some(r1),
                alpha,
                ..Default::default()
            };
            let j = RenderJob {
                merging,
                ..job(integrator, iterations, 8, 31)
            };
            let ((mean, mean_se), (block, block_se), seconds) =
                bias_row(&scene, &j, &reference, seeds);
            println!(
                "| {name} | {} | {alpha} | {iterations} | {:.4} | {:+.2}% ± {:.2}% | {:.2}% ± {:.2}% | {seconds:.1} |",
                integrator.name(),
                merging.radius_at(r1, iterations - 1),
                100.0 * mean,
                100.0 * mean_se,
                100.0 * block,
                100.0 * block_se,
            );
        }
    }
}

#[test]
#[ignore = "the floor of the bias table (about a minute): cargo test --release --test vcm_scenes bias_floor -- --ignored --nocapture"]
fn bias_floor() {
    // bias_table's row for bdpt, which merges nothing: what is left at 1024 spp is pathwave's
    // difference from Mitsuba on the scene (and the two references' noise), not a radius's.
    let scene = load("tests/data/scenes/caustic_mirror.gltf", 64, 64);
    let ((mean, mean_se), (block, block_se), seconds) = bias_row(
        &scene,
        &job(Integrator::Bdpt, 1024, 8, 31),
        &reference("caustic_mirror"),
        4,
    );
    println!(
        "| caustic_mirror | bdpt | – | 1024 spp | – | {:+.2}% ± {:.2}% | {:.2}% ± {:.2}% | {seconds:.1} |",
        100.0 * mean,
        100.0 * mean_se,
        100.0 * block,
        100.0 * block_se,
    );
}

/// The seconds `job` (its spp ignored) takes on `scene` to reach relMSE `threshold` against
/// `reference`: renders of 1, 2, 4, ... spp, each from the start, log-log interpolated between
/// the two that bracket the first crossing (as `pathwave bench --efficiency`); None where the
/// error is still above it once a render takes `budget` seconds.
fn time_to(
    scene: &Scene,
    job: &RenderJob,
    reference: &Film,
    threshold: f64,
    budget: f64,
) -> Option<f64> {
    let mut last: Option<(f64, f64)> = None;
    let mut spp = 1;
    loop {
        let r = render_job(scene, &RenderJob { spp, ..*job });
        let e = stats::compare(&r.film, reference).relative_mse_overall();
        if e <= threshold {
            return Some(match last {
                None => r.seconds,
                Some((t0, e0)) => {
                    let f = (e0 / threshold).ln() / (e0 / e).ln();
                    t0 * (r.seconds / t0).powf(f)
                }
            });
        }
        if r.seconds > budget {
            return None;
        }
        last = Some((r.seconds, e));
        spp *= 2;
    }
}

#[test]
#[ignore = "BENCHMARKS.md's time to relMSE 0.01 on caustic_mirror (a few minutes): cargo test --release --test vcm_scenes time_to_relmse -- --ignored --nocapture"]
fn time_to_relmse() {
    // 64×64 on the CPU, independent sampler, against the Mitsuba reference box-filtered to
    // 64×64 (its floor 1.9e-4); seeds 7, 8 and 9. vcm at the default radius (a pixel's
    // footprint, 0.038 here) and at 0.0208 (4 × 0.003 × the scene's radius).
    let scene = load("tests/data/scenes/caustic_mirror.gltf", 64, 64);
    let reference = reference("caustic_mirror");
    let small = RenderJob {
        merging: Merging {
            radius: Some(4.0 * 0.003 * scene.emitters.scene_radius),
            ..Default::default()
        },
        ..job(Integrator::Vcm, 1, 8, 0)
    };
    let configs = [
        ("vcm, the default radius", job(Integrator::Vcm, 1, 8, 0)),
        ("vcm, r_1 = 0.0208", small),
        ("bdpt", job(Integrator::Bdpt, 1, 8, 0)),
        ("path", job(Integrator::Path, 1, 8, 0)),
    ];
    // Seed by seed, every configuration in turn, so that a change in the machine's load
    // reaches them all alike.
    let mut times = vec![Vec::new(); configs.len()];
    for seed in [7, 8, 9] {
        for (i, (what, j)) in configs.iter().enumerate() {
            let t = time_to(&scene, &RenderJob { seed, ..*j }, &reference, 0.01, 20.0);
            let t = t.map_or("> 20 s".into(), |t| format!("{t:.2} s"));
            println!("caustic_mirror {what}, seed {seed}: time to relMSE 0.01 {t}");
            times[i].push(t);
        }
    }
    for ((what, _), t) in configs.iter().zip(&times) {
        println!("caustic_mirror {what}: {}", t.join(", "));
    }
}
