//! The image statistics themselves (`film::stats`, what every image test and `pathwave diff`
//! use): each must accept two independent correct renders and reject the kinds of wrong image
//! that the old R+G+B statistics let through.

mod common;

use common::{load, render_with_variance};
use pathwave::film::stats::{self, Bounds, Comparison, Variance};
use pathwave::film::Film;
use pathwave::render::Integrator;

/// The statistics of a candidate against the reference, and which of them reject it.
struct Verdict {
    mean: bool,
    block: bool,
    rel_mse: bool,
    z: bool,
}

fn verdict(c: &Comparison, expected_rel_mse: [f64; 3]) -> Verdict {
    // Bounds: 1% on the means and 5% on a block (two independent correct renders below give at
    // most 0.3% and 2.4% per channel); the relative MSE at 1.2 times what the two variance
    // images predict (the correct pair gives 0.93-1.03 times); the z-test at alpha 0.01.
    let (mean, _) = c.mean_error();
    let (block, _, _) = c.worst_block();
    let rel_mse = (0..3).any(|k| c.relative_mse[k] > 1.2 * expected_rel_mse[k]);
    let z = c.z_test.expect("variance given");
    Verdict {
        mean: mean > 0.01,
        block: block > 0.05,
        rel_mse,
        z: z.p_value < 0.01,
    }
}

fn map(film: &Film, f: impl Fn(u32, u32, glam::Vec3) -> glam::Vec3) -> Film {
    let mut out = film.clone();
    for (i, p) in out.pixels.iter_mut().enumerate() {
        *p = f(i as u32 % film.width, i as u32 / film.width, *p);
    }
    out
}

#[test]
fn statistics_reject_wrong_images_and_accept_correct_ones() {
    // Smooth normals, colours that differ per channel, an area light.
    let scene = load("tests/data/scenes/smooth_area.gltf", 64, 64);
    let (reference, var_ref) = render_with_variance(&scene, Integrator::Path, 1024, 8, 1, 16);
    let (good, var_good) = render_with_variance(&scene, Integrator::Path, 256, 8, 2, 16);
    let expected = stats::expected_relative_mse(&reference, &var_good, Some(&var_ref));
    let judge = |name: &str, candidate: &Film, var: &Variance| {
        let c = stats::compare_with(candidate, &reference, Some(var), Some(&var_ref), 0.01);
        println!("{name}:\n{}", c.report());
        println!(
            "relative MSE / expected: {:.3} {:.3} {:.3}",
            c.relative_mse[0] / expected[0],
            c.relative_mse[1] / expected[1],
            c.relative_mse[2] / expected[2]
        );
        verdict(&c, expected)
    };

    let v = judge("correct", &good, &var_good);
    assert!(
        !v.mean && !v.block && !v.rel_mse && !v.z,
        "an independent correct render is rejected (mean {}, block {}, rel MSE {}, z {})",
        v.mean,
        v.block,
        v.rel_mse,
        v.z
    );

    // The kinds of wrong image, and the statistics that must see each (the mean cannot see a
    // 16×16 region or a few wrong pixels; the relative MSE cannot see a 2% gain under this noise).
    let swapped = map(&good, |_, _, p| glam::Vec3::new(p.z, p.y, p.x));
    let lost = map(&good, |_, _, p| glam::Vec3::new(p.x, 0.0, p.z));
    let gain = map(&good, |_, _, p| p * 1.02);
    let region = map(&good, |x, y, p| {
        if (32..48).contains(&x) && (32..48).contains(&y) {
            p * 1.15
        } else {
            p
        }
    });
    // One pixel in 200 off by half its value: the old same-seed check let 5% of pixels be
    // arbitrarily wrong.
    let scattered = map(&good, |x, y, p| {
        if (x * 7 + y * 13) % 200 == 0 {
            p * 1.5
        } else {
            p
        }
    });
    let cases: [(&str, &Film, [bool; 4]); 5] = [
        // [mean, block, rel MSE, z]
        ("swapped R and B", &swapped, [true, true, true, true]),
        ("lost G", &lost, [true, true, true, true]),
        ("2% gain", &gain, [true, false, false, true]),
        ("biased 16x16 region", &region, [false, true, false, true]),
        (
            "scattered wrong pixels",
            &scattered,
            [false, false, true, true],
        ),
    ];
    for (name, film, must) in cases {
        let v = judge(name, film, &var_good);
        let got = [v.mean, v.block, v.rel_mse, v.z];
        for (k, stat) in ["mean ratio", "block", "relative MSE", "z-test"]
            .iter()
            .enumerate()
        {
            if must[k] {
                assert!(got[k], "{name}: the {stat} does not reject it");
            }
        }
        assert!(got.iter().any(|&g| g), "{name}: nothing rejects it");
    }
}

#[test]
fn z_test_false_alarm_rate_is_as_stated() {
    // Pure noise of known variance: with alpha 0.01 over 12288 pixel-channels, the Šidák bound
    // is crossed in about 1% of images. Twenty pairs of independent normal images (seeded) must
    // nearly all pass, and the fraction of pixels outside the bound is tiny.
    let (w, h) = (64u32, 64u32);
    let mut failures = 0;
    let mut state = 12345u64;
    let mut normal = move || {
        // Box–Muller from a 64-bit LCG.
        let mut u = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    };
    let sigma = 0.05f64;
    for _ in 0..20 {
        let mut a = Film::new(w, h);
        let mut b = Film::new(w, h);
        for i in 0..a.pixels.len() {
            for c in 0..3 {
                a.pixels[i][c] = (1.0 + sigma * normal()) as f32;
                b.pixels[i][c] = (1.0 + sigma * normal()) as f32;
            }
        }
        let var = Variance {
            film: Film {
                width: w,
                height: h,
                pixels: vec![glam::Vec3::splat((sigma * sigma) as f32); (w * h) as usize],
            },
            batches: None,
        };
        let c = stats::compare_with(&a, &b, Some(&var), Some(&var), 0.01);
        let z = c.z_test.unwrap();
        assert!(z.fraction_outside < 1e-3, "{}", c.report());
        if z.p_value < 0.01 {
            failures += 1;
        }
    }
    assert!(failures <= 2, "{failures} of 20 correct pairs rejected");
    let _ = Bounds::default();
}
