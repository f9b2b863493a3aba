//! Image statistics that separate noise from bias, channel by channel: the ratio of image means,
//! the worst relative error of 16×16 block means, relative MSE, and, where a variance image of
//! the reference (and of the candidate) is known, a per-pixel z-test (Welch's t where the
//! variances come from batches) with a Šidák correction for the number of pixels tested, so a
//! correct image passes with a stated false-alarm rate.
//!
//! The same code judges every image test and `pathwave diff`.

use super::Film;
use serde::Serialize;

/// Side in pixels of the square blocks whose means `Comparison::block_error` compares.
pub const BLOCK: u32 = 16;
/// The channels' names, by index.
pub const CHANNELS: [&str; 3] = ["R", "G", "B"];

/// The per-pixel variance of an image's mean (a `*_var.exr`), and from how many independent
/// batches it was estimated (its degrees of freedom are batches − 1); `None`: treat it as exact.
#[derive(Clone, Debug)]
pub struct Variance {
    /// The variance of each pixel's mean, per channel.
    pub film: Film,
    /// Independent batches it was estimated from; `None`: the variance is taken as exact.
    pub batches: Option<u32>,
}

/// What the z-test found: pixel-channels tested, how many lie outside the Šidák bound, and the
/// p-value of the whole image (the smallest per-pixel p-value, corrected for their number).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ZTest {
    /// Family-wise false-alarm rate the bound is set for.
    pub alpha: f64,
    /// Pixel-channels tested (those equal in both images, with zero variance, are left out).
    pub tested: u64,
    /// Pixel-channels whose p-value lies below the Šidák per-test bound.
    pub outside: u64,
    /// `outside` / `tested`.
    pub fraction_outside: f64,
    /// Šidák-corrected p-value of the most extreme pixel: below `alpha` means "differs".
    pub p_value: f64,
    /// The most extreme pixel-channel: (x, y, channel).
    pub worst: (u32, u32, usize),
    /// Its |z| (|t| where a variance comes from batches).
    pub worst_z: f64,
}

/// Statistics of a candidate image against a reference, per channel (R, G, B).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Comparison {
    /// mean(a) / mean(b) per channel (1 where both are 0).
    pub mean_ratio: [f64; 3],
    /// Per channel, max over 16×16 blocks of |mean_a - mean_b| / max(mean_b, m / 10), with m the
    /// reference's mean in that channel (dark blocks are judged against a tenth of it).
    pub block_error: [f64; 3],
    /// Top-left pixel of each channel's worst block.
    pub block_at: [(u32, u32); 3],
    /// Per channel, mean over pixels of (a - b)² / (b² + 1e-2) (Rousselle et al. 2011).
    pub relative_mse: [f64; 3],
    /// Where a variance image was given.
    pub z_test: Option<ZTest>,
}

/// The bounds a comparison must keep; `None` leaves a statistic unchecked.
#[derive(Clone, Copy, Debug, Default)]
pub struct Bounds {
    /// On the largest per-channel relative MSE.
    pub max_rel_mse: Option<f64>,
    /// On |mean ratio - 1| of every channel.
    pub max_mean_err: Option<f64>,
    /// On the worst block error of every channel (`Comparison::block_error`).
    pub max_block_err: Option<f64>,
    /// The z-test's family-wise false-alarm rate (needs a variance image): the image differs
    /// when its Šidák-corrected p-value is below it...
    pub alpha: Option<f64>,
    /// ...or, where this is set, only when more than this fraction of its pixel-channels lie
    /// outside the Šidák bound: for references from another renderer, whose ray offsets differ
    /// from ours in a few pixels where surfaces touch.
    pub max_outside: Option<f64>,
}

impl Comparison {
    /// The largest |mean ratio - 1| over channels, and its channel.
    pub fn mean_error(&self) -> (f64, usize) {
        worst_of(self.mean_ratio.map(|r| (r - 1.0).abs()))
    }

    /// The worst block error over channels: (error, channel, block).
    pub fn worst_block(&self) -> (f64, usize, (u32, u32)) {
        let (e, c) = worst_of(self.block_error);
        (e, c, self.block_at[c])
    }

    /// The relative MSE over all pixels and channels (the mean of the three): one figure of an
    /// image's error, as benches/bdpt.rs reports it.
    pub fn relative_mse_overall(&self) -> f64 {
        self.relative_mse.iter().sum::<f64>() / 3.0
    }

    /// The largest per-channel relative MSE, and its channel.
    pub fn worst_relative_mse(&self) -> (f64, usize) {
        worst_of(self.relative_mse)
    }

    /// The bounds this comparison breaks, each said in a line (empty: it keeps them all).
    pub fn failures(&self, b: &Bounds) -> Vec<String> {
        let mut out = Vec::new();
        let (e, c) = self.mean_error();
        if let Some(max) = b.max_mean_err.filter(|&m| !holds(e, m)) {
            out.push(format!(
                "mean error {e:.5} in {} (mean ratio {:.5}) > {max}",
                CHANNELS[c], self.mean_ratio[c]
            ));
        }
        let (e, c, at) = self.worst_block();
        if let Some(max) = b.max_block_err.filter(|&m| !holds(e, m)) {
            out.push(format!(
                "worst 16x16 block error {e:.4} in {} at {at:?} > {max}",
                CHANNELS[c]
            ));
        }
        let (e, c) = self.worst_relative_mse();
        if let Some(max) = b.max_rel_mse.filter(|&m| !holds(e, m)) {
            out.push(format!("relative MSE {e:.3e} in {} > {max}", CHANNELS[c]));
        }
        if let (Some(alpha), Some(z)) = (b.alpha, &self.z_test) {
            let differs = match b.max_outside {
                Some(max) => !holds(z.fraction_outside, max),
                None => !holds(alpha, z.p_value),
            };
            if differs {
                out.push(format!(
                    "z-test: {} of {} pixel-channels outside the Sidak bound at alpha {alpha}{} (p = {:.3e}; worst |z| {:.2} at {:?} in {})",
                    z.outside,
                    z.tested,
                    b.max_outside
                        .map_or(String::new(), |m| format!(", more than the fraction {m} allowed")),
                    z.p_value,
                    z.worst_z,
                    (z.worst.0, z.worst.1),
                    CHANNELS[z.worst.2]
                ));
            }
        }
        out
    }

    /// One line per statistic, for people.
    pub fn report(&self) -> String {
        let f3 =
            |v: [f64; 3], p: usize| format!("R {:.*}  G {:.*}  B {:.*}", p, v[0], p, v[1], p, v[2]);
        let mut s = format!(
            "mean ratio          {}\nworst 16x16 block   {}  (at R {:?}, G {:?}, B {:?})\nrelative MSE        R {:.3e}  G {:.3e}  B {:.3e}",
            f3(self.mean_ratio, 5),
            f3(self.block_error, 4),
            self.block_at[0],
            self.block_at[1],
            self.block_at[2],
            self.relative_mse[0],
            self.relative_mse[1],
            self.relative_mse[2]
        );
        if let Some(z) = &self.z_test {
            s += &format!(
                "\nz-test              {} of {} pixel-channels outside the Sidak bound at alpha {} ({:.4}%), p = {:.3e}, worst |z| {:.2} at ({}, {}) in {}",
                z.outside,
                z.tested,
                z.alpha,
                100.0 * z.fraction_outside,
                z.p_value,
                z.worst_z,
                z.worst.0,
                z.worst.1,
                CHANNELS[z.worst.2]
            );
        }
        s
    }
}

/// `value <= bound`, false when either is NaN (a NaN statistic breaks every bound).
fn holds(value: f64, bound: f64) -> bool {
    value.partial_cmp(&bound).is_some_and(|o| o.is_le())
}

fn worst_of(v: [f64; 3]) -> (f64, usize) {
    let mut best = (v[0], 0);
    for (c, &e) in v.iter().enumerate().skip(1) {
        // NaN counts as the worst.
        if e > best.0 || (e.is_nan() && !best.0.is_nan()) {
            best = (e, c);
        }
    }
    best
}

fn channel(p: glam::Vec3, c: usize) -> f64 {
    p[c] as f64
}

/// Compares image `a` against reference `b` (same size), without a variance image.
pub fn compare(a: &Film, b: &Film) -> Comparison {
    compare_with(a, b, None, None, 0.01)
}

/// Compares `a` against `b`; with `var_b` (and `var_a`, the candidate's own, where known) also
/// the per-pixel z-test at family-wise false-alarm rate `alpha`.
pub fn compare_with(
    a: &Film,
    b: &Film,
    var_a: Option<&Variance>,
    var_b: Option<&Variance>,
    alpha: f64,
) -> Comparison {
    assert_eq!(
        (a.width, a.height),
        (b.width, b.height),
        "image sizes differ"
    );
    let n = a.pixels.len() as f64;
    let mean_a = a.mean_rgb();
    let mean_b = b.mean_rgb();
    let mean_ratio = std::array::from_fn(|c| {
        if mean_a[c] == mean_b[c] {
            1.0
        } else {
            mean_a[c] / mean_b[c]
        }
    });
    let mut relative_mse = [0.0f64; 3];
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for (c, r) in relative_mse.iter_mut().enumerate() {
            let (x, y) = (channel(*pa, c), channel(*pb, c));
            *r += (x - y).powi(2) / (y * y + 1e-2);
        }
    }
    let relative_mse = relative_mse.map(|r| r / n);

    // A block dimmer than a tenth of its channel's image mean is judged relative to that tenth:
    // in the dark corners of an image a relative error is noise over almost nothing.
    let floor = mean_b.map(|m| 0.1 * m);
    let (mut block_error, mut block_at) = ([0.0f64; 3], [(0u32, 0u32); 3]);
    for by in (0..a.height).step_by(BLOCK as usize) {
        for bx in (0..a.width).step_by(BLOCK as usize) {
            let (sa, sb) = (block_sum(a, bx, by), block_sum(b, bx, by));
            for c in 0..3 {
                let denominator = sb[c].max(floor[c]);
                if denominator <= 0.0 && sa[c] == sb[c] {
                    continue; // black in both
                }
                let e = (sa[c] - sb[c]).abs() / denominator;
                if e > block_error[c] || e.is_nan() {
                    block_error[c] = e;
                    block_at[c] = (bx, by);
                }
            }
        }
    }
    let z_test = var_b.map(|vb| z_test(a, b, var_a, vb, alpha));
    Comparison {
        mean_ratio,
        block_error,
        block_at,
        relative_mse,
        z_test,
    }
}

/// Per-channel mean of the block at (bx, by).
fn block_sum(f: &Film, bx: u32, by: u32) -> [f64; 3] {
    let mut s = [0.0f64; 3];
    let mut count = 0u32;
    for y in by..(by + BLOCK).min(f.height) {
        for x in bx..(bx + BLOCK).min(f.width) {
            let p = f.get(x, y);
            for (c, v) in s.iter_mut().enumerate() {
                *v += channel(p, c);
            }
            count += 1;
        }
    }
    s.map(|v| v / count as f64)
}

/// The per-pixel |z| (|t|) of `a` against `b` and its two-sided p-value; `None` for a pixel
/// that is exactly equal in both with no variance.
pub fn pixel_test(
    a: f64,
    b: f64,
    var_a: f64,
    var_b: f64,
    dof_a: Option<f64>,
    dof_b: Option<f64>,
) -> Option<(f64, f64)> {
    // A floor under the variance: float rounding of exact pixels (a background seen directly)
    // is not a difference.
    let rounding = (1e-5 * a.abs().max(b.abs())).powi(2) + 1e-30;
    let v = var_a.max(0.0) + var_b.max(0.0);
    if v == 0.0 && a == b {
        return None;
    }
    let z = (a - b).abs() / (v + rounding).sqrt();
    // Welch–Satterthwaite: the degrees of freedom of a sum of estimated variances.
    let inv = |var: f64, dof: Option<f64>| dof.map_or(0.0, |d| var.max(0.0).powi(2) / d);
    let denominator = inv(var_a, dof_a) + inv(var_b, dof_b);
    let dof = if denominator > 0.0 {
        (v * v / denominator).max(1.0)
    } else {
        f64::INFINITY
    };
    Some((z, student_t_two_sided(z, dof)))
}

fn z_test(a: &Film, b: &Film, var_a: Option<&Variance>, var_b: &Variance, alpha: f64) -> ZTest {
    assert_eq!(
        (var_b.film.width, var_b.film.height),
        (b.width, b.height),
        "variance image size differs"
    );
    let dof = |v: &Variance| v.batches.map(|n| (n.max(2) - 1) as f64);
    let (dof_a, dof_b) = (var_a.and_then(dof), dof(var_b));
    let mut results = Vec::with_capacity(3 * a.pixels.len());
    let (mut p_min, mut worst, mut worst_z) = (1.0f64, (0, 0, 0), 0.0f64);
    for (i, (pa, pb)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        for c in 0..3 {
            let va = var_a.map_or(0.0, |v| channel(v.film.pixels[i], c));
            let vb = channel(var_b.film.pixels[i], c);
            let (x, y) = (channel(*pa, c), channel(*pb, c));
            let Some((z, p)) = pixel_test(x, y, va, vb, dof_a, dof_b) else {
                continue;
            };
            // NaN pixels are as far out as it gets.
            let p = if p.is_nan() { 0.0 } else { p };
            if p < p_min || (p == p_min && z > worst_z) || results.is_empty() {
                p_min = p;
                worst = (i as u32 % a.width, i as u32 / a.width, c);
                worst_z = z;
            }
            results.push(p);
        }
    }
    let tested = results.len() as u64;
    // Šidák: each of the m tests at 1 - (1 - alpha)^(1/m) keeps the family-wise rate at alpha.
    let m = tested.max(1) as f64;
    let per_pixel = -((-alpha).ln_1p() / m).exp_m1();
    let outside = results.iter().filter(|&&p| p < per_pixel).count() as u64;
    let p_value = -(m * (-p_min).ln_1p()).exp_m1();
    ZTest {
        alpha,
        tested,
        outside,
        fraction_outside: outside as f64 / m,
        p_value: p_value.clamp(0.0, 1.0),
        worst,
        worst_z,
    }
}

/// The relative MSE per channel that noise alone gives, in expectation, between two independent
/// images of the same mean with these variances: mean over pixels of (var_a + var_b) / (b² + 1e-2).
/// A test that knows its sample counts bounds the relative MSE by a multiple of it.
pub fn expected_relative_mse(b: &Film, var_a: &Variance, var_b: Option<&Variance>) -> [f64; 3] {
    let mut out = [0.0f64; 3];
    for (i, pb) in b.pixels.iter().enumerate() {
        for (c, o) in out.iter_mut().enumerate() {
            let y = channel(*pb, c);
            let v = channel(var_a.film.pixels[i], c)
                + var_b.map_or(0.0, |v| channel(v.film.pixels[i], c));
            *o += v / (y * y + 1e-2);
        }
    }
    out.map(|o| o / b.pixels.len() as f64)
}

/// The fraction of pixels whose every channel agrees within `rel` of the pixel's brightest
/// channel (in either image): a channel a million times dimmer than the others (a red metal's
/// blue, which only Schlick's grazing term lights) would otherwise compare float rounding.
pub fn fraction_within(a: &Film, b: &Film, rel: f32) -> f64 {
    let ok = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(pa, pb)| {
            let scale = pa.abs().max(pb.abs()).max_element();
            (0..3).all(|c| (pa[c] - pb[c]).abs() <= rel * scale)
        })
        .count();
    ok as f64 / a.pixels.len() as f64
}

/// Per-pixel variance of the mean of `batches` equal batch images (their sample variance over
/// the count), and their mean.
pub fn batch_mean_and_variance(batches: &[Film]) -> (Film, Variance) {
    assert!(!batches.is_empty());
    let (w, h) = (batches[0].width, batches[0].height);
    let k = batches.len() as f64;
    let mut mean = Film::new(w, h);
    let mut var = Film::new(w, h);
    for i in 0..mean.pixels.len() {
        for c in 0..3 {
            let m = batches.iter().map(|f| channel(f.pixels[i], c)).sum::<f64>() / k;
            let ss = batches
                .iter()
                .map(|f| (channel(f.pixels[i], c) - m).powi(2))
                .sum::<f64>();
            mean.pixels[i][c] = m as f32;
            var.pixels[i][c] = if k > 1.0 {
                (ss / (k - 1.0) / k) as f32
            } else {
                0.0
            };
        }
    }
    (
        mean,
        Variance {
            film: var,
            batches: Some(batches.len() as u32),
        },
    )
}

/// Two-sided p-value of |t| = `t` under Student's t with `dof` degrees of freedom (the normal
/// distribution for infinite `dof`).
pub fn student_t_two_sided(t: f64, dof: f64) -> f64 {
    if t.is_nan() {
        return 0.0;
    }
    if !dof.is_finite() || dof > 1e7 {
        return erfc(t / std::f64::consts::SQRT_2);
    }
    // P(|T| > t) = I_{ν/(ν+t²)}(ν/2, 1/2).
    regularized_incomplete_beta(dof / (dof + t * t), 0.5 * dof, 0.5)
}

/// The complementary error function (Numerical Recipes' Chebyshev fit, relative error below
/// 1.2e-7 everywhere, which is ample for p-values).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, nine coefficients).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// I_x(a, b), by its continued fraction (modified Lentz), on the side where it converges fast.
fn regularized_incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(x, a, b) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(1.0 - x, b, a) / b
    }
}

fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..300 {
        let m = m as f64;
        for numerator in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + numerator * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + numerator / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_and_t_tails_match_tables() {
        // Two-sided normal: 1.96 -> 0.05, 3.2905 -> 0.001.
        assert!((student_t_two_sided(1.959964, f64::INFINITY) - 0.05).abs() < 1e-6);
        assert!((student_t_two_sided(3.290527, f64::INFINITY) - 0.001).abs() < 1e-7);
        // Student t, 15 dof: t = 2.131 -> 0.05; t = 4.073 -> 0.001 (tables).
        assert!((student_t_two_sided(2.13145, 15.0) - 0.05).abs() < 1e-4);
        assert!((student_t_two_sided(4.07277, 15.0) - 0.001).abs() < 1e-5);
        // 1 dof is the Cauchy distribution: P(|T| > 1) = 0.5.
        assert!((student_t_two_sided(1.0, 1.0) - 0.5).abs() < 1e-9);
    }
}
