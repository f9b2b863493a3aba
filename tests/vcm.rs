//! Vertex connection and merging on the CPU reference (issue 39): vcm agrees with bdpt where
//! both converge, reads the white furnace, converges towards Mitsuba through glass and a
//! mirror with a bias that falls as the radius shrinks, and renders the same bits for the same
//! seed, threads and sample ranges included.

mod common;

use common::{assert_agree, job, load, render_job};
use pathwave::film::stats::{self, Bounds};
use pathwave::film::Film;
use pathwave::render::{self, Integrator, Merging, RenderJob};

#[test]
fn cornell_vcm_agrees_with_bdpt_within_the_noise() {
    // 48×48 at r_1 = 0.005 (0.003 × the scene's radius, SmallVCM's), 64 iterations against
    // bdpt at 256 spp, both in 16 batches: the per-channel means, 16×16 blocks and the per-pixel
    // z-test. Measured: means within 0.1%, blocks 1.3%, no pixel-channel outside the bound. The
    // default radius (a pixel's footprint, 12× larger at 48²) is the faster one to a given
    // relMSE, and its blur of the light shows in the z-test: 8 of 6912 pixel-channels out at 64
    // iterations (the bias falls with the radius: BENCHMARKS.md's table).
    let scene = load("scenes/cornell.gltf", 48, 48);
    let mut vcm = job(Integrator::Vcm, 64, 8, 3);
    vcm.merging.radius = Some(0.005);
    let (film, var) = common::render_job_with_variance(&scene, &vcm, 16);
    let (reference, var_ref) =
        common::render_job_with_variance(&scene, &job(Integrator::Bdpt, 256, 8, 4), 16);
    common::assert_bounds(
        "cornell_vcm_vs_bdpt",
        &film,
        &reference,
        Some(&var),
        Some(&var_ref),
        Bounds {
            max_mean_err: Some(0.01),
            max_block_err: Some(0.05),
            max_outside: Some(1e-3),
            ..Default::default()
        },
    );
}

#[test]
fn bpm_and_ppm_agree_with_bdpt_on_cornell() {
    // Merging alone is far noisier than vcm at the default radius (light vertices stand in for
    // every connection: relative MSE 1.1 at 128 iterations of 32×32), so a radius 4× larger
    // (0.02; biased where the light changes within it, by the light and in the corners).
    let scene = load("scenes/cornell.gltf", 32, 32);
    let reference = render_job(&scene, &job(Integrator::Bdpt, 256, 8, 4)).film;
    let merging = Merging {
        radius: Some(0.02),
        ..Default::default()
    };
    for integrator in [Integrator::Bpm, Integrator::Ppm] {
        let j = RenderJob {
            merging,
            ..job(integrator, 128, 8, 5)
        };
        let film = render_job(&scene, &j).film;
        let name = format!("cornell_{}_vs_bdpt", integrator.name());
        // The bounds are 2.5× the usual: the per-pixel noise (relative MSE 0.05) puts a
        // standard error of about 0.7% on the image mean. Measured: bpm mean 1.1%, block 4.7%;
        // ppm mean 1.2%, block 5.7% (the same light paths: the two are correlated).
        assert_agree(&name, &film, &reference, 0.025, 0.08);
    }
}

#[test]
fn white_sphere_under_the_environment_reads_one_with_vcm() {
    // The white furnace (tests/estimators.rs): a convex sphere of albedo 1 under the uniform
    // environment of radiance 1 reads exactly 1 from 2 segments on. The merges' bias vanishes
    // here too: the light arriving at the sphere is the same everywhere. 256 iterations;
    // measured 1.00014 ± 0.00034 (bound 2e-3). (bpm alone: 0.990 ± 0.026, too noisy to hold
    // to a tight bound at a test's cost.)
    let scene = load("tests/data/scenes/white_sphere.gltf", 64, 64);
    let direct = render_job(&scene, &job(Integrator::Path, 16, 1, 1)).film;
    let film = render_job(&scene, &job(Integrator::Vcm, 256, 3, 41)).film;
    common::assert_covered_mean("white sphere, vcm", &film, &direct, 1.0, 2e-3);
}

/// `film` against the Mitsuba path reference of glass_mirror at 64×64: (worst mean error, worst
/// block error) over the channels.
fn glass_mirror_error(film: &Film) -> (f64, f64) {
    let (reference, _) = common::mitsuba_reference("glass_mirror_path_d8", 4);
    let c = stats::compare(film, &reference);
    let mean = (0..3)
        .map(|i| (c.mean_ratio[i] - 1.0).abs())
        .fold(0.0, f64::max);
    let block = c.block_error.iter().fold(0.0f64, |a, &b| a.max(b));
    (mean, block)
}

#[test]
fn glass_mirror_vcm_converges_to_mitsuba_and_its_bias_falls_with_the_radius() {
    // Glass and a mirror: caustics through the sphere and the mirrored room, which merging
    // makes and bdpt's connections cannot. The radius starts at 4× the default (larger bias,
    // so that its fall shows above the noise at these counts) and shrinks with α = 0.75.
    let scene = load("tests/data/reference/glass_mirror.gltf", 64, 64);
    let r1 = 4.0 * 0.003 * scene.emitters.scene_radius;
    let merging = Merging {
        radius: Some(r1),
        ..Default::default()
    };
    let mut errors = Vec::new();
    for spp in [8, 128] {
        let j = RenderJob {
            merging,
            ..job(Integrator::Vcm, spp, 8, 7)
        };
        let (mean, block) = glass_mirror_error(&render_job(&scene, &j).film);
        println!("glass_mirror vcm, {spp} iterations: mean {mean:.4}, worst block {block:.4}");
        errors.push((mean, block));
    }
    let (mean, block) = errors[1];
    assert_agree_bounds(mean, block, 0.01, 0.06);
    assert!(
        errors[1].1 < errors[0].1,
        "the worst block does not fall: {errors:?}"
    );
}

fn assert_agree_bounds(mean: f64, block: f64, mean_tol: f64, block_tol: f64) {
    assert!(
        mean <= mean_tol && block <= block_tol,
        "glass_mirror vcm vs Mitsuba: mean {mean}, block {block} (bounds {mean_tol}, {block_tol})"
    );
}

#[test]
fn same_seed_same_bits_any_thread_count_and_sample_ranges_merge() {
    let scene = load("tests/data/reference/glass_mirror.gltf", 24, 24);
    for integrator in [Integrator::Vcm, Integrator::Bpm, Integrator::Ppm] {
        let pool = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let whole = job(integrator, 5, 8, 9);
        let a = pool(3).install(|| render_job(&scene, &whole));
        let b = pool(1).install(|| render_job(&scene, &whole));
        assert_eq!(a.sums, b.sums, "{integrator:?}: 3 threads and 1 differ");
        assert_eq!(a.strategies.len(), b.strategies.len());
        let mut sums = pathwave::film::sums::FilmSums::new(24, 24);
        for (first, spp) in [(3, 2), (0, 1), (1, 2)] {
            let part = RenderJob {
                first_sample: first,
                spp,
                ..whole
            };
            sums.add(&render_job(&scene, &part).sums);
        }
        assert_eq!(
            sums, a.sums,
            "{integrator:?}: split ranges differ from the whole"
        );
        let other = render_job(&scene, &job(integrator, 5, 8, 10));
        assert_ne!(
            other.sums, a.sums,
            "{integrator:?}: the seed changes nothing"
        );
    }
}

#[test]
fn light_paths_other_than_one_per_pixel_estimate_the_same_image() {
    // N_L light paths per iteration: splats scale by P / N_L, merges by 1 / N_L, and the
    // weights count them; the image is the same within the noise.
    let scene = load("scenes/cornell.gltf", 32, 32);
    let reference = render_job(&scene, &job(Integrator::Bdpt, 256, 8, 4)).film;
    for n in [300, 3000] {
        let j = RenderJob {
            merging: Merging {
                light_paths: Some(n),
                ..Default::default()
            },
            ..job(Integrator::Vcm, 64, 8, 12)
        };
        let film = render_job(&scene, &j).film;
        assert_agree(
            &format!("cornell_vcm_{n}_light_paths"),
            &film,
            &reference,
            0.01,
            0.05,
        );
    }
}

#[test]
fn bad_merging_options_are_refused() {
    let scene = load("scenes/cornell.gltf", 8, 8);
    let bvh = render::build_bvh(&scene);
    for (merging, says) in [
        (
            Merging {
                radius: Some(0.0),
                ..Default::default()
            },
            "--merge-radius must be a positive length",
        ),
        (
            Merging {
                radius: Some(f32::NAN),
                ..Default::default()
            },
            "--merge-radius must be a positive length",
        ),
        (
            Merging {
                alpha: 1.5,
                ..Default::default()
            },
            "--merge-alpha must be in (0, 1]",
        ),
        (
            Merging {
                alpha: 0.0,
                ..Default::default()
            },
            "--merge-alpha must be in (0, 1]",
        ),
        (
            Merging {
                light_paths: Some(0),
                ..Default::default()
            },
            "--light-paths must be at least 1",
        ),
    ] {
        let j = RenderJob {
            merging,
            ..job(Integrator::Vcm, 1, 8, 0)
        };
        let e = render::render_cpu(&scene, &bvh, &j, &|_| {}).unwrap_err();
        assert!(e.to_string().contains(says), "{e} does not say {says}");
    }
}

#[test]
#[ignore = "the bias table of BENCHMARKS.md (minutes): cargo test --release --test vcm bias_table -- --ignored --nocapture"]
fn bias_table() {
    // glass_mirror at 64×64 against Mitsuba's path reference (4096 spp at 256², averaged to
    // 64×64), r_1 = 4 × the default; α = 0.75 (shrinking) and α = 1 (a fixed radius).
    let scene = load("tests/data/reference/glass_mirror.gltf", 64, 64);
    let r1 = 4.0 * 0.003 * scene.emitters.scene_radius;
    println!("| iterations | alpha | radius at the end | mean error | worst block | seconds |");
    for alpha in [0.75f32, 1.0] {
        for spp in [16, 64, 256, 1024] {
            let merging = Merging {
                radius: Some(r1),
                alpha,
                ..Default::default()
            };
            let j = RenderJob {
                merging,
                ..job(Integrator::Vcm, spp, 8, 21)
            };
            let r = render_job(&scene, &j);
            let (mean, block) = glass_mirror_error(&r.film);
            let end = merging.radius_at(r1, spp - 1);
            println!(
                "| {spp} | {alpha} | {end:.5} | {:.2}% | {:.2}% | {:.1} |",
                100.0 * mean,
                100.0 * block,
                r.seconds
            );
        }
    }
}
