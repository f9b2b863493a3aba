//! Chi-square goodness-of-fit tests of a sampling routine against its own pdf (Mitsuba's harness,
//! in a few lines per routine): histogram many samples over a grid, integrate the pdf over each
//! cell, pool cells whose expected count is small, and turn the statistic into a p-value.

use super::rng::{pcg4d, to_unit_float};
use glam::Vec3;
use std::f64::consts::PI;

/// The outcome of a chi-square test: a small `p_value` says the samples do not follow the pdf.
#[derive(Clone, Copy, Debug)]
pub struct Chi2Result {
    /// Pearson's statistic Σ (observed − expected)² / expected over the cells kept; infinite
    /// where many samples fell in cells the pdf gives almost nothing.
    pub statistic: f64,
    /// Degrees of freedom: the cells counted (the pooled one included) less one, at least 1.
    pub dof: usize,
    /// Probability of a statistic at least this large if the samples followed the pdf.
    pub p_value: f64,
    /// The pdf integrated over the whole domain (1 for a normalised pdf; NaN from
    /// `discrete_chi2`, which has no pdf).
    pub pdf_integral: f64,
}

/// Pearson's test of observed counts against expected counts; cells expected below 5 are pooled.
pub fn discrete_chi2(observed: &[u64], expected: &[f64]) -> Chi2Result {
    assert_eq!(observed.len(), expected.len());
    let (mut stat, mut cells) = (0.0, 0usize);
    let (mut pooled_obs, mut pooled_exp) = (0.0, 0.0);
    for (&o, &e) in observed.iter().zip(expected) {
        if e < 5.0 {
            pooled_obs += o as f64;
            pooled_exp += e;
        } else {
            stat += (o as f64 - e).powi(2) / e;
            cells += 1;
        }
    }
    if pooled_exp >= 5.0 {
        stat += (pooled_obs - pooled_exp).powi(2) / pooled_exp;
        cells += 1;
    } else if pooled_obs > 10.0 {
        // Many samples where the pdf says almost none: a plain failure.
        stat = f64::INFINITY;
    }
    let dof = cells.saturating_sub(1).max(1);
    Chi2Result {
        statistic: stat,
        dof,
        p_value: chi2_survival(stat, dof as f64),
        pdf_integral: f64::NAN,
    }
}

/// Tests a sampler of unit directions against its pdf (per solid angle) over a (cos θ, φ) grid.
/// `sample` gets four uniform numbers and may fail (None: no sample, as a zero-valued sample).
pub fn sphere_chi2(
    sample: impl Fn([f32; 4]) -> Option<Vec3> + Sync,
    pdf: impl Fn(Vec3) -> f64 + Sync,
    n_samples: u32,
    z_bins: usize,
    phi_bins: usize,
) -> Chi2Result {
    let cell = |d: Vec3| -> usize {
        let z = d.z.clamp(-1.0, 1.0) as f64;
        let phi = (d.y as f64).atan2(d.x as f64).rem_euclid(2.0 * PI);
        let iz = (((z + 1.0) * 0.5 * z_bins as f64) as usize).min(z_bins - 1);
        let ip = ((phi / (2.0 * PI) * phi_bins as f64) as usize).min(phi_bins - 1);
        iz * phi_bins + ip
    };
    let mut observed = vec![0u64; z_bins * phi_bins];
    for i in 0..n_samples {
        let u = pcg4d([i, 0x5eed, 7, 11]).map(to_unit_float);
        if let Some(d) = sample(u) {
            observed[cell(d.normalize())] += 1;
        }
    }
    // Midpoint rule on a sub-grid of each cell, refined where the pdf jumps inside the cell (an
    // edge of its support), so cells cut by an edge are not systematically under-counted.
    let (dz, dphi) = (2.0 / z_bins as f64, 2.0 * PI / phi_bins as f64);
    let cell_integral = |iz: usize, ip: usize, sub: usize| -> (f64, bool) {
        let (mut acc, mut zeros) = (0.0, 0usize);
        for a in 0..sub {
            for b in 0..sub {
                let z = -1.0 + (iz as f64 + (a as f64 + 0.5) / sub as f64) * dz;
                let phi = (ip as f64 + (b as f64 + 0.5) / sub as f64) * dphi;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let d = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                let p = pdf(d);
                zeros += (p == 0.0) as usize;
                acc += p;
            }
        }
        let partial = zeros > 0 && zeros < sub * sub;
        (acc * dz * dphi / (sub * sub) as f64, partial)
    };
    let coarse: Vec<(f64, bool)> = (0..z_bins * phi_bins)
        .map(|c| cell_integral(c / phi_bins, c % phi_bins, 16))
        .collect();
    // Refine cut cells, and empty cells next to non-empty ones (a sliver the grid missed).
    let near_support = |iz: usize, ip: usize| {
        (-1i64..=1).any(|a| {
            (-1i64..=1).any(|b| {
                let z = iz as i64 + a;
                let p = (ip as i64 + b).rem_euclid(phi_bins as i64) as usize;
                (0..z_bins as i64).contains(&z) && coarse[z as usize * phi_bins + p].0 > 0.0
            })
        })
    };
    let integral: Vec<f64> = (0..z_bins * phi_bins)
        .map(|c| {
            let (iz, ip) = (c / phi_bins, c % phi_bins);
            let (value, partial) = coarse[c];
            if partial || (value == 0.0 && near_support(iz, ip)) {
                cell_integral(iz, ip, 256).0
            } else {
                value
            }
        })
        .collect();
    let expected: Vec<f64> = integral.iter().map(|p| p * n_samples as f64).collect();
    let mut r = discrete_chi2(&observed, &expected);
    r.pdf_integral = integral.iter().sum();
    r
}

/// P(X > x) for X ~ χ²(k): the regularised upper incomplete gamma Q(k/2, x/2).
pub fn chi2_survival(x: f64, k: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    if x <= 0.0 {
        return 1.0;
    }
    let (a, x) = (0.5 * k, 0.5 * x);
    if x < a + 1.0 {
        1.0 - gamma_p_series(a, x)
    } else {
        gamma_q_fraction(a, x)
    }
}

fn ln_gamma(x: f64) -> f64 {
    // Lanczos approximation (g = 7, n = 9), accurate to ~1e-15 for x > 0.
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.5203681218851,
        -1259.1392167224028,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507343278686905,
        -0.13857109526572012,
        9.984_369_578_019_572e-6,
        1.5056327351493116e-7,
    ];
    let x = x - 1.0;
    let t = x + 7.5;
    let mut s = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        s += c / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

fn gamma_p_series(a: f64, x: f64) -> f64 {
    let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
    for _ in 0..10_000 {
        n += 1.0;
        term *= x / n;
        sum += term;
        if term.abs() < sum.abs() * 1e-15 {
            break;
        }
    }
    sum * (-x + a * x.ln() - ln_gamma(a)).exp()
}

fn gamma_q_fraction(a: f64, x: f64) -> f64 {
    // Modified Lentz evaluation of the continued fraction.
    let tiny = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..10_000 {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < tiny {
            d = tiny;
        }
        c = b + an / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-15 {
            break;
        }
    }
    (-x + a * x.ln() - ln_gamma(a)).exp() * h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn survival_function_matches_tables() {
        // χ² critical values: P(X > 3.841) = 0.05 for k = 1; P(X > 124.342) = 0.05 for k = 100.
        assert!((chi2_survival(3.841459, 1.0) - 0.05).abs() < 1e-5);
        assert!((chi2_survival(124.3421, 100.0) - 0.05).abs() < 1e-5);
        assert!((chi2_survival(2.0, 2.0) - (-1.0f64).exp()).abs() < 1e-12);
    }
}
