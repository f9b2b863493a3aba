//! Adaptive sampling (`--adaptive THRESHOLD`): which pixels go on sampling, and the sums that
//! decide it and make the image.
//!
//! A pixel stops once the estimated relative error of its mean, and of its eight neighbours'
//! means, is at most the threshold × sqrt(n / min_spp) after n samples. The estimate is half
//! the spread between the means of the pixel's even and odd samples (one degree of freedom;
//! the 3×3 maximum keeps a lucky pixel from stopping alone), over sqrt(mean² + 0.01), the
//! denominator of the relative MSE.
//!
//! Why the bound grows with n: a pixel of per-sample relative variance v (error² v / n)
//! stops after n ≈ sqrt(v · min_spp) / threshold samples, in proportion to sqrt(v), which is
//! the split of a sample budget that minimises the mean relative MSE over the image (Neyman's
//! allocation: the least Σ v/n at fixed Σ n). A bound that did not grow would give every pixel the same
//! error, n in proportion to v, and in the mean no less error than uniform sampling's
//! (BENCHMARKS.md, "Adaptive sampling").
//! Decisions are made only after fixed pass counts (`Adaptive::is_check`), from the sums of
//! the passes done, so they are a function of those sums alone: a render cut into steps, or
//! stopped and resumed, decides the same and gives the same image bit for bit. A stopped
//! pixel never starts again, so a pixel goes on exactly while its count equals the passes done.
//!
//! bdpt's t = 1 strategies splat into any pixel from light subpaths that every active pixel's
//! samples trace: their sums are kept apart and normalised by the light paths traced (the sum
//! of the counts over the image), not by the receiving pixel's count. Each strategy stays an
//! unbiased estimate of its MIS-weighted part, so the weights still sum to one.

use super::sums::{FilmSums, FIXED_ONE};
use super::Film;
use crate::{Error, Result};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// How an adaptive render stops its pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adaptive {
    /// A pixel stops once the estimated relative error of its mean and its neighbours' is at
    /// most this after `min_spp` samples, this × sqrt(n / min_spp) after n (0: no pixel
    /// stops).
    pub threshold: f32,
    /// Samples every pixel takes before the first decision (at least 2: one even, one odd).
    pub min_spp: u32,
}

/// Film regions of an adaptive render on the backends: camera samples of even index, of odd
/// index, then (bdpt) the t = 1 splats of even and of odd index, each a film of the image's
/// pixels. `region_of` picks a sample's.
pub fn regions(bdpt: bool) -> u32 {
    if bdpt {
        4
    } else {
        2
    }
}

/// The region of a contribution of sample `sample` (`light`: a bdpt t = 1 splat).
pub fn region_of(sample: u32, light: bool) -> u32 {
    (sample & 1) + 2 * light as u32
}

impl Adaptive {
    /// Stops at `threshold`, the first decision after the default minimum for `spp` samples.
    pub fn new(threshold: f32, spp: u32) -> Adaptive {
        Adaptive {
            threshold,
            min_spp: Adaptive::default_min_spp(spp),
        }
    }

    /// A sixteenth of the samples, at least 8 and at most 64 (and never more than `spp`).
    pub fn default_min_spp(spp: u32) -> u32 {
        (spp / 16).clamp(8, 64).min(spp).max(2)
    }

    /// A clear error for a threshold that is not a finite number ≥ 0 or a minimum under 2.
    pub fn validate(&self) -> Result<()> {
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return Err(Error::Settings(format!(
                "--adaptive {} is not a relative error ≥ 0 (say 0.02)",
                self.threshold
            )));
        }
        if self.min_spp < 2 {
            return Err(Error::Settings(format!(
                "--adaptive-min-spp {} is under 2: the error estimate needs an even and an odd \
                 sample",
                self.min_spp
            )));
        }
        Ok(())
    }

    /// Whether pixels are decided on after `passes` passes: at `min_spp`, then each time a
    /// quarter more (at least 4) have passed, so that deciding costs little against rendering.
    pub fn is_check(&self, passes: u32) -> bool {
        passes >= self.min_spp && self.check_at_or_after(passes) == passes
    }

    /// The first decision after `passes` passes.
    pub fn next_check(&self, passes: u32) -> u32 {
        self.check_at_or_after(passes.saturating_add(1))
    }

    fn check_at_or_after(&self, passes: u32) -> u32 {
        let mut c = self.min_spp.max(1);
        while c < passes {
            c = c.saturating_add((c / 4).max(4));
        }
        c
    }
}

/// What an adaptive render keeps per pixel besides the image's sums (which hold every camera
/// sample: for bdpt every strategy but t = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveSums {
    /// Samples each pixel took.
    pub counts: Vec<u32>,
    /// The sums of the odd-indexed samples alone (a part of the image's sums).
    pub odd: FilmSums,
    /// bdpt: the t = 1 strategies' splats.
    pub light: Option<LightSums>,
}

/// bdpt's t = 1 splats of an adaptive render: of every sample, and of the odd-indexed ones.
#[derive(Clone, Debug, PartialEq)]
pub struct LightSums {
    /// Every sample's splats.
    pub all: FilmSums,
    /// The odd-indexed samples' splats (a part of `all`).
    pub odd: FilmSums,
}

/// `a` − `b`, channel by channel, with the wrap of the sums' own arithmetic.
fn minus(a: &[u64; 3], b: &[u64; 3]) -> [u64; 3] {
    std::array::from_fn(|c| a[c].wrapping_sub(b[c]))
}

/// A sum over `n` as radiance (0 for no samples).
fn mean(s: &[u64; 3], n: f64) -> Vec3 {
    if n <= 0.0 {
        return Vec3::ZERO;
    }
    let scale = 1.0 / (FIXED_ONE * n);
    Vec3::new(
        (s[0] as f64 * scale) as f32,
        (s[1] as f64 * scale) as f32,
        (s[2] as f64 * scale) as f32,
    )
}

/// Of the `count` samples from `start` on, how many have an odd index.
fn odd_samples(start: u32, count: u32) -> u64 {
    (start as u64 + count as u64) / 2 - start as u64 / 2
}

impl AdaptiveSums {
    /// Nothing sampled yet, for `width` × `height` pixels (`bdpt`: with t = 1 sums).
    pub fn new(width: u32, height: u32, bdpt: bool) -> AdaptiveSums {
        AdaptiveSums {
            counts: vec![0; width as usize * height as usize],
            odd: FilmSums::new(width, height),
            light: bdpt.then(|| LightSums {
                all: FilmSums::new(width, height),
                odd: FilmSums::new(width, height),
            }),
        }
    }

    /// The image's sums and these, from a backend's film of `regions` regions (`regions`),
    /// each of `width` × `height` pixels, where `pixels` (None: every pixel) took `samples`
    /// samples each.
    pub fn from_regions(
        film: &FilmSums,
        width: u32,
        height: u32,
        pixels: Option<&[u32]>,
        samples: u32,
    ) -> (FilmSums, AdaptiveSums) {
        let n = width as usize * height as usize;
        let region = |r: usize| FilmSums {
            width,
            height,
            sums: film.sums[r * n..(r + 1) * n].to_vec(),
        };
        let both = |even: FilmSums, odd: FilmSums| {
            let mut all = even;
            all.add(&odd);
            (all, odd)
        };
        let (sums, odd) = both(region(0), region(1));
        let light = (film.sums.len() >= 4 * n).then(|| {
            let (all, odd) = both(region(2), region(3));
            LightSums { all, odd }
        });
        let mut counts = vec![if pixels.is_some() { 0 } else { samples }; n];
        for &p in pixels.unwrap_or(&[]) {
            counts[p as usize] = samples;
        }
        (sums, AdaptiveSums { counts, odd, light })
    }

    /// Adds `other`'s counts and sums (same size); returns the adds that wrapped.
    pub fn add(&mut self, other: &AdaptiveSums) -> u64 {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a = a.saturating_add(*b);
        }
        let mut wrapped = self.odd.add(&other.odd);
        if let (Some(a), Some(b)) = (&mut self.light, &other.light) {
            wrapped += a.all.add(&b.all) + a.odd.add(&b.odd);
        }
        wrapped
    }

    /// Light paths traced per pixel: bdpt traces one with every camera sample.
    fn light_paths_per_pixel(&self, odd: Option<u32>) -> f64 {
        let total: u64 = match odd {
            None => self.counts.iter().map(|&n| n as u64).sum(),
            Some(start) => self.counts.iter().map(|&n| odd_samples(start, n)).sum(),
        };
        total as f64 / self.counts.len().max(1) as f64
    }

    /// The image of `sums` (the image's sums) with these: each pixel's camera sums over its
    /// count, plus the t = 1 splats over the light paths per pixel.
    pub fn image(&self, sums: &FilmSums) -> Film {
        let lights = self.light_paths_per_pixel(None);
        let pixels = (sums.sums.iter().zip(&self.counts).enumerate())
            .map(|(p, (s, &n))| {
                let camera = mean(s, n as f64);
                match &self.light {
                    Some(l) => camera + mean(&l.all.sums[p], lights),
                    None => camera,
                }
            })
            .collect();
        Film {
            width: sums.width,
            height: sums.height,
            pixels,
        }
    }

    /// Per pixel, the estimated relative error of its mean, the largest over the channels
    /// (infinite while it lacks an even or an odd sample); the samples started at `start`.
    pub fn errors(&self, sums: &FilmSums, start: u32) -> Vec<f32> {
        let image = self.image(sums);
        let all = self.light_paths_per_pixel(None);
        let odd_lights = self.light_paths_per_pixel(Some(start));
        let even_lights = all - odd_lights;
        (0..self.counts.len())
            .map(|p| {
                let n = self.counts[p];
                let n_odd = odd_samples(start, n);
                let n_even = n as u64 - n_odd;
                if n_odd == 0 || n_even == 0 {
                    return f32::INFINITY;
                }
                let o = &self.odd.sums[p];
                let mut even = mean(&minus(&sums.sums[p], o), n_even as f64);
                let mut odd = mean(o, n_odd as f64);
                if let Some(l) = &self.light {
                    even += mean(&minus(&l.all.sums[p], &l.odd.sums[p]), even_lights);
                    odd += mean(&l.odd.sums[p], odd_lights);
                }
                let m = image.pixels[p];
                let spread = (even - odd).abs() * 0.5;
                let scale = (m * m + Vec3::splat(0.01)).powf(0.5);
                (spread / scale).max_element()
            })
            .collect()
    }

    /// The pixels that take the next pass after `passes` passes from sample `start`: those
    /// whose count is `passes` (none stopped them), less, after a check, those whose error and
    /// their neighbours' is under the threshold's bound (see the module). In ascending order.
    pub fn active_pixels(
        &self,
        adaptive: &Adaptive,
        sums: &FilmSums,
        start: u32,
        passes: u32,
    ) -> Vec<u32> {
        let going = |p: usize| self.counts[p] == passes;
        let n = self.counts.len();
        if !adaptive.is_check(passes) {
            return (0..n).filter(|&p| going(p)).map(|p| p as u32).collect();
        }
        let worst = neighbourhood_max(&self.errors(sums, start), sums.width, sums.height);
        let allowed = adaptive.threshold * (passes as f32 / adaptive.min_spp as f32).sqrt();
        (0..n)
            // A pixel goes on while its error is not under the bound: at 0, none stops.
            .filter(|&p| going(p) && worst[p] >= allowed)
            .map(|p| p as u32)
            .collect()
    }
}

/// The largest value over each pixel's 3×3 neighbourhood (clipped at the image's edges).
fn neighbourhood_max(values: &[f32], width: u32, height: u32) -> Vec<f32> {
    let (w, h) = (width as usize, height as usize);
    let mut rows = vec![0.0f32; values.len()];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (x.saturating_sub(1), (x + 1).min(w - 1));
            rows[y * w + x] = values[y * w + a..=y * w + b]
                .iter()
                .fold(f32::MIN, |m, &v| m.max(v));
        }
    }
    let mut out = vec![0.0f32; values.len()];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (y.saturating_sub(1), (y + 1).min(h - 1));
            out[y * w + x] = (a..=b).fold(f32::MIN, |m, yy| m.max(rows[yy * w + x]));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_start_at_the_minimum_and_grow_by_a_quarter() {
        let a = Adaptive {
            threshold: 0.1,
            min_spp: 8,
        };
        let checks: Vec<u32> = (0..100).filter(|&p| a.is_check(p)).collect();
        assert_eq!(checks, [8, 12, 16, 20, 25, 31, 38, 47, 58, 72, 90]);
        assert_eq!(a.next_check(0), 8);
        assert_eq!(a.next_check(8), 12);
        assert_eq!(a.next_check(13), 16);
        assert_eq!(a.next_check(u32::MAX), u32::MAX);
    }

    #[test]
    fn odd_samples_count_odd_indices() {
        for start in 0..5u32 {
            for n in 0..7u32 {
                let expect = (start..start + n).filter(|k| k % 2 == 1).count() as u64;
                assert_eq!(odd_samples(start, n), expect, "{start} {n}");
            }
        }
    }

    #[test]
    fn neighbourhood_max_spreads_one_pixel_over_its_neighbours() {
        let mut v = vec![0.0; 16];
        v[5] = 1.0; // (1, 1) of 4×4
        let m = neighbourhood_max(&v, 4, 4);
        let ones: Vec<usize> = (0..16).filter(|&p| m[p] == 1.0).collect();
        assert_eq!(ones, [0, 1, 2, 4, 5, 6, 8, 9, 10]);
    }

    /// A pixel whose even and odd samples agree stops at the first check; one whose halves
    /// differ goes on, and so do its neighbours.
    #[test]
    fn a_converged_pixel_stops_and_a_noisy_one_keeps_its_neighbours() {
        let (w, h) = (5u32, 1u32);
        let a = Adaptive {
            threshold: 0.05,
            min_spp: 8,
        };
        let mut sums = FilmSums::new(w, h);
        let mut ad = AdaptiveSums::new(w, h, false);
        for p in 0..5usize {
            ad.counts[p] = 8;
            for k in 0..8u32 {
                let noisy = p == 4 && k % 2 == 1;
                let v = Vec3::splat(if noisy { 2.0 } else { 1.0 });
                sums.add_sample(p, v);
                if k % 2 == 1 {
                    ad.odd.add_sample(p, v);
                }
            }
        }
        let err = ad.errors(&sums, 0);
        assert!(err[0] < 1e-6 && err[4] > 0.3, "{err:?}");
        assert_eq!(ad.active_pixels(&a, &sums, 0, 8), [3, 4]);
        // Not a check: every pixel whose count is the passes done goes on.
        assert_eq!(ad.active_pixels(&a, &sums, 0, 9), Vec::<u32>::new());
        ad.counts[2] = 9;
        assert_eq!(ad.active_pixels(&a, &sums, 0, 9), [2]);
        let image = ad.image(&sums);
        assert!((image.pixels[4].x - 1.5).abs() < 1e-6);
    }

    /// The t = 1 splats are normalised by the light paths per pixel, the camera part by the
    /// pixel's own count.
    #[test]
    fn light_splats_are_normalised_by_the_light_paths_traced() {
        let mut sums = FilmSums::new(2, 1);
        let mut ad = AdaptiveSums::new(2, 1, true);
        ad.counts = vec![2, 6];
        sums.add_sample(0, Vec3::splat(2.0)); // camera: 2 over 2 samples = 1
        let light = ad.light.as_mut().expect("bdpt sums");
        light.all.add_sample(0, Vec3::splat(8.0)); // 8 over 4 light paths per pixel = 2
        let image = ad.image(&sums);
        assert!(
            (image.pixels[0].x - 3.0).abs() < 1e-6,
            "{:?}",
            image.pixels[0]
        );
        assert_eq!(image.pixels[1], Vec3::ZERO);
    }
}
