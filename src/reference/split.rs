//! A full path x0 … xk (x0 the camera, xk on a light) as each strategy that makes it would have
//! sampled it: the camera and light subpaths of each connection (s, t) and of each merge at x_i,
//! every vertex's densities recomputed from both sides (`DELTA` where the path scatters through a
//! delta lobe). The weights' tests split real paths with them, and weigh every strategy of
//! each from its own subpaths.

use super::bdpt::{pdf, pdf_emitter_origin, Kind, Vertex, DELTA};
use crate::scene::Scene;

/// One strategy's subpaths of a path.
#[derive(Clone, Debug)]
pub struct Split {
    /// The light subpath's vertices, s.
    pub s: usize,
    /// The camera subpath's vertices, t (x0 included).
    pub t: usize,
    /// A merge of the light subpath's last vertex into the camera subpath's (both x_{t-1}).
    pub merge: bool,
    /// x0 … x_{t-1}, with the densities of being sampled from the camera.
    pub camera: Vec<Vertex>,
    /// y0 = xk … y_{s-1}, with the densities of being sampled from the light.
    pub light: Vec<Vertex>,
}

impl Split {
    /// The vertex that `bdpt::mis_weight` takes as replacing y0 (s = 1, t ≥ 2) or z0.
    pub fn sampled(&self) -> &Vertex {
        if self.t == 1 || self.s != 1 {
            &self.camera[0]
        } else {
            &self.light[0]
        }
    }
}

/// Density of `from` (reached from `before`) sampling `to`: `DELTA` where the path scatters at
/// `from` through a delta lobe, and 0 for a punctual light, which no direction finds (as the
/// tracer stores them).
fn density(scene: &Scene, before: Option<&Vertex>, from: &Vertex, to: &Vertex) -> f32 {
    if to.is_delta_light() {
        0.0
    } else if from.delta && matches!(from.kind, Kind::Surface { .. }) {
        DELTA
    } else {
        pdf(scene, before, from, to)
    }
}

/// `x` as a subpath sampled from its first vertex (`from_light`: a light, which becomes y0's
/// kind): each vertex's densities from both sides.
pub fn subpath(scene: &Scene, mut x: Vec<Vertex>, from_light: bool) -> Vec<Vertex> {
    if from_light && !x.is_empty() {
        if let Some(emitter) = x[0].emitter() {
            x[0].kind = Kind::Emitter { emitter };
        }
        x[0].pdf_fwd = pdf_emitter_origin(scene, &x[0]);
    }
    for j in 1..x.len() {
        let before = j.checked_sub(2).map(|i| x[i]);
        x[j].pdf_fwd = density(scene, before.as_ref(), &x[j - 1], &x[j]);
    }
    for j in 1..x.len().saturating_sub(1) {
        x[j - 1].pdf_rev = density(scene, Some(&x[j + 1]), &x[j], &x[j - 1]);
    }
    x
}

/// Every connection (s, t) that can make `x`: none joins a vertex that the path scatters at
/// through a delta lobe, no direction finds a punctual light (s = 0) and the pinhole sees none
/// (t = 1 at y0).
pub fn connections(scene: &Scene, x: &[Vertex]) -> Vec<Split> {
    let k = x.len() - 1;
    (1..=k + 1)
        .filter_map(|t| {
            let s = k + 1 - t;
            let joins_delta = (t >= 2 && x[t - 1].delta) || (t <= k && x[t].delta);
            let delta_light = x[k].is_delta_light() && (s == 0 || (t == 1 && k == 1));
            if joins_delta || delta_light {
                return None;
            }
            Some(Split {
                s,
                t,
                merge: false,
                camera: subpath(scene, x[..t].to_vec(), false),
                light: subpath(scene, (0..s).map(|j| x[k - j]).collect(), true),
            })
        })
        .collect()
}

/// Every merge that can make `x`: at each x_i (0 < i < k) that does not scatter through a delta
/// lobe, the light subpath xk … x_i merged into the camera subpath x0 … x_i.
pub fn merges(scene: &Scene, x: &[Vertex]) -> Vec<Split> {
    let k = x.len() - 1;
    (1..k)
        .filter(|&i| !x[i].delta && !x[i].it.is_delta())
        .map(|i| Split {
            s: k - i + 1,
            t: i + 1,
            merge: true,
            camera: subpath(scene, x[..=i].to_vec(), false),
            light: subpath(scene, (i..=k).rev().map(|j| x[j]).collect(), true),
        })
        .collect()
}
