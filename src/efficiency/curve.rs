//! An error curve: relMSE against seconds at a render's checkpoints, the time it takes to
//! reach a threshold (log-log interpolated between the checkpoints that bracket it, never
//! extrapolated) and its efficiency.

use crate::film::Film;
use crate::{Error, Result};
use serde::Serialize;

/// The relMSE thresholds the tables report the time to.
pub const THRESHOLDS: [f64; 3] = [0.05, 0.01, 0.002];

/// One checkpoint of a render: its samples per pixel, its seconds of rendering and its error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Point {
    /// Samples per pixel (light tracing: light paths per pixel) in the image.
    pub spp: u32,
    /// Seconds of rendering to this checkpoint (set-up and warm-up apart).
    pub seconds: f64,
    /// relMSE of the image against the reference (`rel_mse`).
    pub rel_mse: f64,
}

/// The relative MSE of image `a` against reference `r`: the mean over pixels and channels of
/// (a − r)² / (r² + 0.01). An error for images of different sizes.
pub fn rel_mse(a: &Film, r: &Film) -> Result<f64> {
    if (a.width, a.height) != (r.width, r.height) {
        return Err(Error::Settings(format!(
            "the image is {}x{}, its reference {}x{}",
            a.width, a.height, r.width, r.height
        )));
    }
    let mut sum = 0.0f64;
    for (pa, pr) in a.pixels.iter().zip(&r.pixels) {
        for c in 0..3 {
            let (x, y) = (pa[c] as f64, pr[c] as f64);
            sum += (x - y).powi(2) / (y * y + 0.01);
        }
    }
    Ok(sum / (3 * a.pixels.len()).max(1) as f64)
}

/// The time a curve takes to reach a relMSE threshold.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", content = "seconds", rename_all = "snake_case")]
pub enum TimeTo {
    /// Reached between two checkpoints: the log-log interpolation between them.
    Reached(f64),
    /// Already at or below the threshold at the first checkpoint, taken at these seconds.
    AtFirst(f64),
    /// Still above the threshold at the last checkpoint, taken at these seconds.
    NotReached(f64),
    /// No checkpoint.
    Unknown,
}

impl TimeTo {
    /// The seconds where the threshold was reached (None when it was not, or only bounded).
    pub fn seconds(&self) -> Option<f64> {
        match *self {
            TimeTo::Reached(t) => Some(t),
            _ => None,
        }
    }

    /// As the tables print it: "1.23 s", "<= 0.01 s", "> 8.0 s" or "-".
    pub fn text(&self) -> String {
        match *self {
            TimeTo::Reached(t) => format!("{} s", seconds_text(t)),
            TimeTo::AtFirst(t) => format!("<= {} s", seconds_text(t)),
            TimeTo::NotReached(t) => format!("> {} s", seconds_text(t)),
            TimeTo::Unknown => "-".into(),
        }
    }
}

/// Seconds with three significant digits.
pub fn seconds_text(t: f64) -> String {
    if t >= 100.0 {
        format!("{t:.0}")
    } else if t >= 10.0 {
        format!("{t:.1}")
    } else if t >= 1.0 {
        format!("{t:.2}")
    } else {
        format!("{t:.3}")
    }
}

/// The time `points` (in checkpoint order) take to reach `threshold`: at its first crossing,
/// log t interpolated linearly in log relMSE between the two checkpoints that bracket it. A
/// curve below the threshold from its first point, or never below it, gives a bound instead.
pub fn time_to(points: &[Point], threshold: f64) -> TimeTo {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return TimeTo::Unknown;
    };
    if first.rel_mse <= threshold {
        return TimeTo::AtFirst(first.seconds);
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b.rel_mse > threshold {
            continue;
        }
        // a.rel_mse > threshold >= b.rel_mse: the logs are finite where both are positive.
        let (ta, tb) = (a.seconds.max(1e-9).ln(), b.seconds.max(1e-9).ln());
        let (ea, eb) = (a.rel_mse.ln(), b.rel_mse.max(1e-300).ln());
        let f = (threshold.ln() - ea) / (eb - ea);
        return TimeTo::Reached((ta + f * (tb - ta)).exp());
    }
    TimeTo::NotReached(last.seconds)
}

/// 1 / (relMSE × seconds) at the last checkpoint: how much error a second buys, independent
/// of the time where the error falls as 1 / time.
pub fn efficiency(points: &[Point]) -> Option<f64> {
    let p = points.last()?;
    let cost = p.rel_mse * p.seconds;
    (cost > 0.0).then(|| 1.0 / cost)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn p(seconds: f64, rel_mse: f64) -> Point {
        Point {
            spp: 1,
            seconds,
            rel_mse,
        }
    }

    #[test]
    fn interpolates_in_log_log_between_the_bracketing_points() {
        // relMSE = 0.1 / t: 0.01 is reached at t = 10, between the points at 4 and 16.
        let curve = [p(1.0, 0.1), p(4.0, 0.025), p(16.0, 0.1 / 16.0)];
        let TimeTo::Reached(t) = time_to(&curve, 0.01) else {
            panic!("not reached")
        };
        assert!((t - 10.0).abs() < 1e-9, "{t}");
        // Exactly on a checkpoint.
        assert_eq!(time_to(&curve, 0.025), TimeTo::Reached(4.0));
    }

    #[test]
    fn the_first_crossing_counts() {
        let curve = [p(1.0, 0.1), p(2.0, 0.04), p(4.0, 0.06), p(8.0, 0.01)];
        let t = time_to(&curve, 0.05).seconds().unwrap();
        assert!(t > 1.0 && t < 2.0, "{t}");
    }

    #[test]
    fn never_extrapolates() {
        let curve = [p(1.0, 0.1), p(2.0, 0.05)];
        assert_eq!(time_to(&curve, 0.01), TimeTo::NotReached(2.0));
        assert_eq!(time_to(&curve, 0.2), TimeTo::AtFirst(1.0));
        assert_eq!(time_to(&[], 0.2), TimeTo::Unknown);
        assert_eq!(TimeTo::NotReached(2.0).text(), "> 2.00 s");
        assert_eq!(TimeTo::AtFirst(0.5).text(), "<= 0.500 s");
    }

    #[test]
    fn rel_mse_of_known_images() {
        let mut r = Film::new(2, 1);
        r.pixels = vec![Vec3::splat(0.0), Vec3::splat(1.0)];
        let mut a = r.clone();
        assert_eq!(rel_mse(&a, &r).unwrap(), 0.0);
        // Pixel 0: 0.1² / 0.01 = 1 in each channel; pixel 1: 0.
        a.pixels[0] = Vec3::splat(0.1);
        assert!((rel_mse(&a, &r).unwrap() - 0.5).abs() < 1e-6);
        // Pixel 1 at 2 against 1: 1 / 1.01 per channel.
        a.pixels = vec![Vec3::ZERO, Vec3::new(2.0, 1.0, 1.0)];
        let want = (1.0 / 1.01) / 6.0;
        assert!((rel_mse(&a, &r).unwrap() - want).abs() < 1e-9);
        assert!(rel_mse(&Film::new(1, 1), &r).is_err());
    }

    #[test]
    fn efficiency_is_the_inverse_cost_at_the_last_point() {
        assert_eq!(efficiency(&[p(1.0, 1.0), p(2.0, 0.25)]), Some(2.0));
        assert_eq!(efficiency(&[]), None);
    }
}
