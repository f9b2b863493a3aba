//! A false-colour picture of where two images differ, with its scale in a legend: what
//! `pathwave diff --heatmap` and failing image tests write. The error and its colours are the
//! library's (the Python package draws them too); the legend, drawn with plotters, is the
//! command line's (`write`, behind the `cli` feature).

use super::stats::{self, Comparison, Variance};
use super::Film;
#[cfg(feature = "cli")]
use crate::{Error, Result};
#[cfg(feature = "cli")]
use std::path::Path;

/// Viridis at nine evenly spaced stops (dark blue, through green, to yellow): it reads in order
/// for people with any kind of colour vision and in grey.
const COLOR_MAP: [[f32; 3]; 9] = [
    [0.267, 0.005, 0.329],
    [0.283, 0.141, 0.458],
    [0.254, 0.265, 0.530],
    [0.207, 0.372, 0.553],
    [0.164, 0.471, 0.558],
    [0.128, 0.567, 0.551],
    [0.135, 0.659, 0.518],
    [0.267, 0.749, 0.441],
    [0.993, 0.906, 0.144],
];

/// The colour of `t` in [0, 1] (NaN: the top), viridis interpolated between its stops.
pub fn color(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 1.0 } else { t.clamp(0.0, 1.0) } as f32;
    let x = t * (COLOR_MAP.len() - 1) as f32;
    let i = (x.floor() as usize).min(COLOR_MAP.len() - 2);
    let f = x - i as f32;
    let (a, b) = (COLOR_MAP[i], COLOR_MAP[i + 1]);
    std::array::from_fn(|c| ((a[c] + f * (b[c] - a[c])) * 255.0 + 0.5) as u8)
}

/// The per-pixel error shown, the largest over R, G and B: |z| where the reference's variance
/// is known, else the relative error |a - b| / (|b| + 0.01). Returns the values, the quantity's
/// name and the top of the scale: twice the Šidák bound, or the relative error's 99th
/// percentile.
pub fn errors(
    a: &Film,
    b: &Film,
    var_a: Option<&Variance>,
    var_b: Option<&Variance>,
    c: &Comparison,
) -> (Vec<f64>, String, f64) {
    let mut out = vec![0.0f64; a.pixels.len()];
    if let (Some(vb), Some(z)) = (var_b, &c.z_test) {
        for (i, e) in out.iter_mut().enumerate() {
            for ch in 0..3 {
                let va = var_a.map_or(0.0, |v| v.film.pixels[i][ch] as f64);
                let t = stats::pixel_test(
                    a.pixels[i][ch] as f64,
                    b.pixels[i][ch] as f64,
                    va,
                    vb.film.pixels[i][ch] as f64,
                    None,
                    None,
                );
                *e = e.max(t.map_or(0.0, |t| t.0));
            }
        }
        // The scale ends at twice the Šidák bound (the normal's, for the picture).
        let m = z.tested.max(1) as f64;
        let per_pixel = -((-z.alpha).ln_1p() / m).exp_m1();
        let (mut lo, mut hi) = (0.0f64, 40.0f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if stats::erfc(mid / std::f64::consts::SQRT_2) > per_pixel {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let label = format!(
            "|z|, max over R,G,B (Sidak bound {:.2} at alpha {})",
            lo, z.alpha
        );
        (out, label, 2.0 * lo)
    } else {
        for (i, e) in out.iter_mut().enumerate() {
            for ch in 0..3 {
                let (x, y) = (a.pixels[i][ch] as f64, b.pixels[i][ch] as f64);
                *e = e.max((x - y).abs() / (y.abs() + 0.01));
            }
        }
        let mut sorted: Vec<f64> = out.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let p99 = sorted
            .get((sorted.len() as f64 * 0.99) as usize)
            .copied()
            .unwrap_or(1.0);
        // The scale ends at the 99th percentile, so one hot pixel does not wash out the rest.
        let label = "relative error |a-b|/(|b|+0.01), max over R,G,B".to_string();
        (out, label, p99.max(1e-6))
    }
}

/// Writes the heatmap of `a` against `b` as a PNG (under a temporary name, then renamed).
#[cfg(feature = "cli")]
pub fn write(
    path: &Path,
    a: &Film,
    b: &Film,
    var_a: Option<&Variance>,
    var_b: Option<&Variance>,
    c: &Comparison,
) -> Result<()> {
    use plotters::prelude::*;
    let fail = |e: String| Error::Image {
        path: path.to_path_buf(),
        message: format!("cannot draw the heatmap: {e}"),
    };
    let (values, label, top) = errors(a, b, var_a, var_b, c);
    let scale = (512 / a.width.max(a.height)).max(1);
    let (iw, ih) = (a.width * scale, a.height * scale);
    let (legend, title) = (170u32, 36u32);
    let (w, h) = (iw + legend, ih.max(320) + title);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    for y in 0..ih {
        for x in 0..iw {
            let v = values[((y / scale) * a.width + x / scale) as usize];
            let o = (((y + title) * w + x) * 3) as usize;
            rgb[o..o + 3].copy_from_slice(&color(v / top));
        }
    }
    crate::plot::register_font().map_err(fail)?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let text = ("sans-serif", 13).into_font().color(&BLACK);
        root.draw(&Text::new(label, (6, 10), text.clone()))
            .map_err(|e| fail(e.to_string()))?;
        // The colour bar: top of the scale at the top, with five labelled ticks.
        let (bx, by, bw, bh) = (iw as i32 + 20, title as i32 + 10, 24i32, 260i32);
        for k in 0..bh {
            let t = 1.0 - k as f64 / (bh - 1) as f64;
            let [r, g, bl] = color(t);
            root.draw(&Rectangle::new(
                [(bx, by + k), (bx + bw, by + k + 1)],
                RGBColor(r, g, bl).filled(),
            ))
            .map_err(|e| fail(e.to_string()))?;
        }
        for i in 0..=4 {
            let t = i as f64 / 4.0;
            let y = by + ((1.0 - t) * (bh - 1) as f64) as i32;
            let v = t * top;
            let s = if i == 4 {
                format!("≥ {v:.3}")
            } else {
                format!("{v:.3}")
            };
            root.draw(&PathElement::new(
                vec![(bx + bw, y), (bx + bw + 5, y)],
                BLACK,
            ))
            .map_err(|e| fail(e.to_string()))?;
            root.draw(&Text::new(s, (bx + bw + 8, y - 6), text.clone()))
                .map_err(|e| fail(e.to_string()))?;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    super::write_rgb8_png(path, &rgb, w, h)
}
