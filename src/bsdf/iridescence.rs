//! `KHR_materials_iridescence`: the Fresnel reflectance of a thin dielectric film over the base
//! (Belcour and Barla 2017, "A Practical Extension to Microfacet Theory for the Modeling of
//! Varying Iridescence"), evaluated in RGB as the extension's reference implementation does:
//! the Airy sum of the film's two interfaces to second order, each order's phase integrated
//! against the CIE colour matching functions' Gaussian fits, then XYZ to linear Rec. 709.

use glam::{Mat3, Vec3};
use std::f32::consts::PI;

/// Reflectance at normal incidence of an interface between indices n1 and n2.
fn f0_of_iors(n1: f32, n2: f32) -> f32 {
    let r = (n1 - n2) / (n1 + n2);
    r * r
}

fn schlick(f0: Vec3, cos: f32) -> Vec3 {
    let m = (1.0 - cos).clamp(0.0, 1.0);
    let m2 = m * m;
    f0 + (Vec3::ONE - f0) * (m2 * m2 * m)
}

/// XYZ → linear Rec. 709 (sRGB primaries, D65), by columns.
const XYZ_TO_REC709: Mat3 = Mat3::from_cols_array(&[
    3.2404542, -0.969266, 0.0556434, -1.5371385, 1.8760108, -0.2040259, -0.4985314, 0.041556,
    1.0572252,
]);

/// The phase-shifted sensitivity of the eye to an optical path difference `opd` (nm) with
/// phase shift `shift` per channel, in RGB: the Fourier transform of the colour matching
/// functions' Gaussian fits (Belcour and Barla's supplemental).
fn sensitivity(opd: f32, shift: Vec3) -> Vec3 {
    let phase = 2.0 * PI * opd * 1e-9;
    let val = Vec3::new(5.4856e-13, 4.4201e-13, 5.2481e-13);
    let pos = Vec3::new(1.6810e6, 1.7953e6, 2.2084e6);
    let var = Vec3::new(4.3278e9, 9.3046e9, 6.6121e9);
    let gauss = |v: f32, p: f32, s: f32, sh: f32| {
        v * (2.0 * PI * s).sqrt() * (p * phase + sh).cos() * (-phase * phase * s).exp()
    };
    let mut xyz = Vec3::new(
        gauss(val.x, pos.x, var.x, shift.x),
        gauss(val.y, pos.y, var.y, shift.y),
        gauss(val.z, pos.z, var.z, shift.z),
    );
    // X has a second lobe.
    xyz.x += gauss(9.7470e-14, 2.2399e6, 4.5282e9, shift.x);
    XYZ_TO_REC709 * (xyz / 1.0685e-7)
}

/// The film's reflectance at cos θ (outside the film, in a medium of index 1) for a film of
/// index `film_ior` and `thickness` nm over a base of normal-incidence reflectance `base_f0`.
pub fn fresnel(cos: f32, film_ior: f32, thickness: f32, base_f0: Vec3) -> Vec3 {
    let cos1 = cos.clamp(0.0, 1.0);
    // A vanishing film has the index of the outside, so the base shows unchanged.
    let t = (thickness / 30.0).clamp(0.0, 1.0);
    let eta2 = 1.0 + (film_ior - 1.0) * t * t * (3.0 - 2.0 * t);
    let sin2_t2 = (1.0 - cos1 * cos1) / (eta2 * eta2);
    let cos2_t2 = 1.0 - sin2_t2;
    if cos2_t2 < 0.0 {
        return Vec3::ONE; // total internal reflection in the film
    }
    let cos2 = cos2_t2.sqrt();
    // The outer interface (air to film): Schlick with its own F0, a phase flip of π where
    // the film is optically thinner than the outside.
    let r12 = schlick(Vec3::splat(f0_of_iors(eta2, 1.0)), cos1).x;
    let t121 = 1.0 - r12;
    let phi12 = if eta2 < 1.0 { PI } else { 0.0 };
    let phi21 = PI - phi12;
    // The inner interface (film to base): the base's index from its F0.
    let sqrt_f0 = base_f0
        .clamp(Vec3::ZERO, Vec3::splat(0.9999))
        .map(f32::sqrt);
    let base_ior = (Vec3::ONE + sqrt_f0) / (Vec3::ONE - sqrt_f0);
    let r1 = base_ior.map(|n| f0_of_iors(n, eta2));
    let r23 = schlick(r1, cos2);
    let phi23 = base_ior.map(|n| if n < eta2 { PI } else { 0.0 });
    // The Airy series: order 0 plus two orders of interference.
    let opd = 2.0 * eta2 * thickness * cos2;
    let phi = Vec3::splat(phi21) + phi23;
    let r123 = (r12 * r23).clamp(Vec3::splat(1e-5), Vec3::splat(0.9999));
    let r123_sqrt = r123.map(f32::sqrt);
    let rs = t121 * t121 * r23 / (Vec3::ONE - r123);
    let mut total = Vec3::splat(r12) + rs;
    let mut cm = rs - Vec3::splat(t121);
    for m in 1..=2 {
        cm *= r123_sqrt;
        total += cm * 2.0 * sensitivity(m as f32 * opd, m as f32 * phi);
    }
    total.max(Vec3::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vanishing_film_leaves_the_base_and_films_colour_it() {
        let f0 = Vec3::splat(0.04);
        let bare = fresnel(0.8, 1.3, 0.0, f0);
        assert!(
            (bare - schlick(f0, 0.8)).abs().max_element() < 0.01,
            "{bare}"
        );
        // A soap-bubble film tints the reflection: its channels differ.
        let film = fresnel(0.8, 1.3, 400.0, f0);
        assert!(film.is_finite() && film.min_element() >= 0.0, "{film}");
        assert!(film.max_element() - film.min_element() > 0.01, "{film}");
    }
}
