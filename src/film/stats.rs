//! Image statistics that separate noise from bias: relative MSE, the ratio of image means, and
//! the worst relative error of 16×16 block means.

use super::Film;
use serde::Serialize;

pub const BLOCK: u32 = 16;

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Comparison {
    /// mean over pixels and channels of (a - b)² / (b² + 1e-2) (Rousselle et al. 2011).
    pub relative_mse: f64,
    /// mean(a) / mean(b).
    pub mean_ratio: f64,
    /// max over 16×16 blocks of |mean_a - mean_b| / mean_b, skipping blocks whose reference mean
    /// is below 1% of the image mean (their relative error is noise over nothing).
    pub worst_block_error: f64,
    /// Top-left pixel of the worst block.
    pub worst_block: (u32, u32),
}

/// Compares image `a` against reference `b` (same size).
pub fn compare(a: &Film, b: &Film) -> Comparison {
    assert_eq!(
        (a.width, a.height),
        (b.width, b.height),
        "image sizes differ"
    );
    let mut rel = 0.0f64;
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let (x, y) = (pa[c] as f64, pb[c] as f64);
            rel += (x - y).powi(2) / (y * y + 1e-2);
        }
    }
    let relative_mse = rel / (3 * a.pixels.len()) as f64;
    let mean_b = b.mean();
    let mean_ratio = a.mean() / mean_b;
    let block_mean = |f: &Film, bx: u32, by: u32| {
        let mut s = 0.0f64;
        let mut n = 0u32;
        for y in by..(by + BLOCK).min(f.height) {
            for x in bx..(bx + BLOCK).min(f.width) {
                let p = f.get(x, y);
                s += (p.x + p.y + p.z) as f64;
                n += 1;
            }
        }
        s / (3 * n) as f64
    };
    let (mut worst, mut at) = (0.0f64, (0, 0));
    for by in (0..a.height).step_by(BLOCK as usize) {
        for bx in (0..a.width).step_by(BLOCK as usize) {
            let mb = block_mean(b, bx, by);
            if mb < 0.01 * mean_b {
                continue;
            }
            let e = (block_mean(a, bx, by) - mb).abs() / mb;
            if e > worst || e.is_nan() {
                worst = e;
                at = (bx, by);
            }
        }
    }
    Comparison {
        relative_mse,
        mean_ratio,
        worst_block_error: worst,
        worst_block: at,
    }
}

/// The fraction of pixels whose every channel agrees within `rel` relative error.
pub fn fraction_within(a: &Film, b: &Film, rel: f32) -> f64 {
    let ok = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(pa, pb)| {
            (0..3).all(|c| (pa[c] - pb[c]).abs() <= rel * pa[c].abs().max(pb[c].abs()))
        })
        .count();
    ok as f64 / a.pixels.len() as f64
}
