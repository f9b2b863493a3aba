//! CPU reference integrators: plain, multi-threaded (rayon), and independent of the GPU code.
//!
//! Each is written as the estimator f(x̄)/p(x̄) of the path integral: Le, each fs, each G, We and
//! each pdf appear by name.

pub mod bdpt;
pub mod light;
pub mod path;
#[cfg(test)]
pub mod split;
mod surface;
pub mod vcm;
pub mod watch;

use glam::Vec3;
pub use surface::{Interaction, Tracer};

pub use crate::integrator::RR_DEPTH;

/// Russian roulette on throughput `beta`: the path goes on with probability
/// q = min(max(beta) / reference, 0.95), and then `beta` is divided by q; false when it ends.
/// `reference` is 1 for camera paths and the starting throughput for light paths (whose β
/// carries Le / p, not just albedos).
#[inline]
pub fn roulette(beta: &mut Vec3, reference: f32, u: f32) -> bool {
    let q = survival(*beta, reference);
    if u >= q {
        return false;
    }
    *beta /= q;
    true
}

/// Russian roulette's probability that a path of throughput `beta` goes on.
#[inline]
pub fn survival(beta: Vec3, reference: f32) -> f32 {
    (beta.max_element() / reference).min(0.95)
}

/// The roulette reference of a radiance path after it sampled `wi` at `x`: a refraction
/// divides it by η'², as Mitsuba's path tracer multiplies its survival probability by η², so
/// that the 1/η'² by which refraction compresses radiance (no loss of energy: `Bsdf::sample_glass`)
/// does not make the path likelier to end inside glass. Only the variance changes.
pub fn radiance_reference(reference: f32, x: &Interaction, wi: Vec3) -> f32 {
    if wi.dot(x.ng) < 0.0 && !x.bsdf.thin {
        reference / (x.bsdf.eta * x.bsdf.eta)
    } else {
        reference
    }
}

/// Power heuristic (β = 2) weight of a technique with pdf `a` against one with pdf `b`.
#[inline]
pub fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 {
        a2 / (a2 + b2)
    } else {
        0.0
    }
}
