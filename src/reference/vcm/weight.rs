//! The MIS weight of vertex connection and merging, from the densities of one full path
//! x0 … xk (x0 the pinhole, xk on an emitter) and the techniques that could have made it.
//!
//! - Connection t (bdpt's strategy (s, t), s = k + 1 − t): camera vertices x0 … x_{t-1}, light
//!   vertices x_t … x_k; density P_VC(t) = Π_{i<t} p→(x_i) · Π_{i≥t} p←(x_i), with p→ the
//!   density of x_i sampled from the camera side and p← from the light side (x0 is fixed).
//! - Merge at x_i (1 ≤ i ≤ k − 1): the camera subpath x0 … x_i and the light subpath x_k … x_i
//!   both reach x_i; the light vertex falls within r of the camera's with probability
//!   π r² p←(x_i), and each camera vertex merges with all N_L light paths of the iteration, so
//!   P_VM(i) = P_VC(i + 1) · p←(x_i) · η with η = π r² N_L (Georgiev et al. 2012, eq. 10;
//!   SmallVCM's η_VCM with n_VC = 1, n_VM = N_L).
//! - Light tracing (t = 1) takes N_L samples where the other connections take P (one camera
//!   subpath per pixel): its density counts N_L / P times.
//!
//! The weight is the power heuristic (β = 2) over the techniques the estimator runs, as bdpt's:
//! (n_j P_j)² / Σ (n_i P_i)², with the ratios P_i / P_j built by sweeping along the path from
//! the technique that made it (bdpt's `mis_weight`, with the merges added). Densities of a
//! delta lobe (`DELTA`) count 1 in the ratios; no technique connects or merges at a vertex the
//! path scatters at through a delta lobe.

use crate::integrator::DELTA;

/// Which estimator weighs: the techniques it runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Estimator {
    /// Every connection (bdpt's strategies) and a merge at every non-specular vertex.
    Vcm,
    /// Merges at every non-specular vertex; an emitter found through specular vertices only
    /// (which no merge can make) is its own technique.
    Bpm,
    /// The merge at the first non-specular vertex from the camera, or the emitter found through
    /// specular vertices only: one technique per path, weight 1.
    Ppm,
}

impl Estimator {
    /// The estimator's number in the wavefront's parameters (MERGE_* in the prelude; 0 is no
    /// merging).
    pub fn code(self) -> u32 {
        match self {
            Estimator::Vcm => 1,
            Estimator::Bpm => 2,
            Estimator::Ppm => 3,
        }
    }
}

/// One vertex x_i of a full path as the weights see it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathVertex {
    /// Density of x_i sampled from the camera side (from x_{i-1}; area measure, solid angle at
    /// infinity; `DELTA` through a delta lobe). Unused at x0.
    pub from_camera: f32,
    /// Density of x_i sampled from the light side (from x_{i+1}; at x_k the density of choosing
    /// it as y0). Unused at x0.
    pub from_light: f32,
    /// The path scatters at x_i through a delta lobe: no technique connects or merges there.
    pub specular: bool,
}

/// A technique that makes a path of k segments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// Connection with t camera vertices (1 ≤ t ≤ k + 1; t = k + 1 is s = 0).
    Connect {
        /// Camera vertices.
        t: usize,
    },
    /// Merge at x_i (1 ≤ i ≤ k − 1).
    Merge {
        /// The merged vertex.
        i: usize,
    },
}

/// The estimator and the sample counts the weights need.
#[derive(Clone, Copy, Debug)]
pub struct Counts {
    /// Which techniques take part.
    pub estimator: Estimator,
    /// η = π r² N_L: the merges' density factor.
    pub eta: f32,
    /// N_L / P: light tracing's (t = 1) samples per camera subpath.
    pub light_tracing: f32,
}

/// `DELTA` as 1.
fn remap(p: f32) -> f64 {
    if p == DELTA {
        1.0
    } else {
        p as f64
    }
}

/// num / den of densities (`DELTA` as 1); 0 where `den` is 0.
fn ratio(num: f32, den: f32) -> f64 {
    let d = remap(den);
    if d > 0.0 {
        remap(num) / d
    } else {
        0.0
    }
}

/// The first vertex from the camera that does not scatter through a delta lobe (x_k at most).
fn first_diffuse(path: &[PathVertex]) -> usize {
    (1..path.len())
        .find(|&i| !path[i].specular)
        .unwrap_or(path.len() - 1)
}

impl Counts {
    /// Whether the estimator merges at x_i.
    pub fn merges_at(&self, path: &[PathVertex], i: usize) -> bool {
        let k = path.len() - 1;
        if i == 0 || i >= k || path[i].specular {
            return false;
        }
        self.estimator != Estimator::Ppm || i == first_diffuse(path)
    }

    /// Whether the estimator runs connection t on `path`.
    pub fn connects(&self, path: &[PathVertex], t: usize) -> bool {
        let k = path.len() - 1;
        match self.estimator {
            Estimator::Vcm if t == k + 1 => true,
            Estimator::Vcm if t == 1 => !path[1].specular,
            Estimator::Vcm => !path[t - 1].specular && !path[t].specular,
            // Merging only: the emitter found through specular vertices alone.
            _ => t == k + 1 && (1..k).all(|i| !self.merges_at(path, i)),
        }
    }

    /// Samples of connection t per camera subpath.
    fn samples(&self, t: usize) -> f64 {
        if t == 1 {
            self.light_tracing as f64
        } else {
            1.0
        }
    }
}

/// The MIS weight of `technique` for `path` (x0 … xk, k ≥ 1) among the techniques of `counts`:
/// 0 where the estimator does not run it.
pub fn weight(path: &[PathVertex], technique: Technique, counts: &Counts) -> f32 {
    let k = path.len() - 1;
    let eta = counts.eta as f64;
    // Start from the connection t0 next to the technique, with r0 = P_VC(t0) / P_technique.
    let (t0, r0, own) = match technique {
        Technique::Connect { t } => {
            if !counts.connects(path, t) {
                return 0.0;
            }
            (t, 1.0, counts.samples(t))
        }
        Technique::Merge { i } => {
            if !counts.merges_at(path, i) {
                return 0.0;
            }
            let p = remap(path[i].from_light) * eta;
            if p <= 0.0 {
                return 0.0;
            }
            (i + 1, 1.0 / p, 1.0)
        }
    };
    // Adds connection t and the merge at x_{t-1} (P_VM(t-1) = P_VC(t) · p←(x_{t-1}) · η).
    let mut sum = 0.0f64;
    let mut visit = |t: usize, r: f64| {
        if counts.connects(path, t) {
            sum += (counts.samples(t) * r).powi(2);
        }
        if t >= 2 && counts.merges_at(path, t - 1) {
            sum += (r * remap(path[t - 1].from_light) * eta).powi(2);
        }
    };
    visit(t0, r0);
    // Fewer camera vertices: P_VC(t) / P_VC(t + 1) = p←(x_t) / p→(x_t).
    let mut r = r0;
    for t in (1..t0).rev() {
        r *= ratio(path[t].from_light, path[t].from_camera);
        visit(t, r);
    }
    // More camera vertices: P_VC(t) / P_VC(t − 1) = p→(x_{t-1}) / p←(x_{t-1}).
    let mut r = r0;
    for t in t0 + 1..=k + 1 {
        r *= ratio(path[t - 1].from_camera, path[t - 1].from_light);
        visit(t, r);
    }
    if sum > 0.0 {
        (own * own / sum) as f32
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    /// Every technique of a path of k segments.
    fn techniques(k: usize) -> impl Iterator<Item = Technique> {
        (1..=k + 1)
            .map(|t| Technique::Connect { t })
            .chain((1..k).map(|i| Technique::Merge { i }))
    }

    /// Direct power heuristic: every technique's density as a product, in f64.
    fn direct(path: &[PathVertex], technique: Technique, c: &Counts) -> f64 {
        let k = path.len() - 1;
        let vc = |t: usize| -> f64 {
            let cam: f64 = (1..t).map(|i| remap(path[i].from_camera)).product();
            let light: f64 = (t..=k).map(|i| remap(path[i].from_light)).product();
            cam * light * c.samples(t)
        };
        let density = |tech: Technique| match tech {
            Technique::Connect { t } if c.connects(path, t) => vc(t),
            Technique::Merge { i } if c.merges_at(path, i) => {
                vc(i + 1) * remap(path[i].from_light) * c.eta as f64
            }
            _ => 0.0,
        };
        let norm: f64 = techniques(k).map(|t| density(t).powi(2)).sum();
        density(technique).powi(2) / norm
    }

    #[test]
    fn weights_of_constructed_paths_sum_to_one_and_equal_the_direct_power_heuristic() {
        let rng = SampleStream::new(1, 2, 3);
        let mut checked = 0;
        for n in 0..3000u32 {
            let u = |d: u32| rng.get4(n * 16 + d);
            let k = 1 + (u(0)[0] * 7.0) as usize;
            let path: Vec<PathVertex> = (0..=k)
                .map(|i| {
                    let v = u(1 + i as u32);
                    // Densities over six decades; some vertices specular (not x0, not xk).
                    let specular = i > 0 && i < k && v[2] < 0.25;
                    PathVertex {
                        from_camera: 10f32.powf(6.0 * v[0] - 3.0),
                        from_light: 10f32.powf(6.0 * v[1] - 3.0),
                        specular,
                    }
                })
                .collect();
            let path: Vec<PathVertex> = (0..=k)
                .map(|i| {
                    // A specular x_i samples its neighbours through a delta lobe.
                    let mut v = path[i];
                    if i >= 1 && path[i - 1].specular {
                        v.from_camera = DELTA;
                    }
                    if i < k && path[i + 1].specular {
                        v.from_light = DELTA;
                    }
                    v
                })
                .collect();
            for estimator in [Estimator::Vcm, Estimator::Bpm, Estimator::Ppm] {
                let c = Counts {
                    estimator,
                    eta: 10f32.powf(4.0 * u(15)[0] - 2.0),
                    light_tracing: [1.0, 0.25, 4.0][n as usize % 3],
                };
                let mut sum = 0.0f64;
                for tech in techniques(k) {
                    let w = weight(&path, tech, &c) as f64;
                    let exact = direct(&path, tech, &c);
                    assert!(
                        (w - exact).abs() <= 1e-4 * exact.max(1e-3),
                        "path {n}, {estimator:?}, {tech:?}: sweep {w}, direct {exact}"
                    );
                    sum += w;
                }
                assert!(
                    (sum - 1.0).abs() < 1e-4,
                    "path {n} ({k} segments), {estimator:?}: weights sum to {sum}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 9000);
    }

    #[test]
    fn ppm_weighs_one_technique_per_path() {
        let d = PathVertex {
            from_camera: 1.0,
            from_light: 2.0,
            specular: false,
        };
        let s = PathVertex {
            specular: true,
            ..d
        };
        let c = Counts {
            estimator: Estimator::Ppm,
            eta: 0.1,
            light_tracing: 1.0,
        };
        // x0, a mirror, a diffuse x2, a diffuse x3, the emitter.
        let path = [d, s, d, d, d];
        assert_eq!(weight(&path, Technique::Merge { i: 2 }, &c), 1.0);
        assert_eq!(weight(&path, Technique::Merge { i: 3 }, &c), 0.0);
        assert_eq!(weight(&path, Technique::Connect { t: 5 }, &c), 0.0);
        // Through the mirror straight to the emitter: only the emitter hit makes it.
        assert_eq!(weight(&[d, s, d], Technique::Connect { t: 3 }, &c), 1.0);
    }
}
