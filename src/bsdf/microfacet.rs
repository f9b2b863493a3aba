//! The GGX (Trowbridge-Reitz) microfacet distribution with α = roughness² (glTF 2.0, Appendix
//! B): its normal distribution D, the height-correlated Smith masking-shadowing G2, and the
//! sampling of its visible normals (Heitz 2018), all in the local frame (z = the macro normal).

use glam::Vec3;
use std::f32::consts::PI;

/// The smallest α of a rough surface (roughness 0.01): narrower lobes would overflow f32 in D
/// (1 / (π α²) at the peak); roughness 0 itself is a delta reflection.
pub const MIN_ALPHA: f32 = 1e-4;

/// D(h): the density of microfacet normals h per solid angle, projected (∫ D cos θh dω = 1).
/// α² / (π (α² cos²θh + sin²θh)²), the usual cos²θh (α² − 1) + 1 written without the
/// cancellation that makes it 0 near the peak of a narrow lobe.
pub fn d(h: Vec3, alpha: f32) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let k = a2 * h.z * h.z + h.x * h.x + h.y * h.y;
    a2 / (PI * k * k)
}

/// Smith's Λ(w) for GGX: Λ = (√(1 + α² tan²θ) − 1) / 2.
pub fn lambda(w: Vec3, alpha: f32) -> f32 {
    let cos2 = w.z * w.z;
    if cos2 <= 0.0 {
        return f32::INFINITY;
    }
    let tan2 = ((1.0 - cos2) / cos2).max(0.0);
    0.5 * ((1.0 + alpha * alpha * tan2).sqrt() - 1.0)
}

/// G1(w) = 1 / (1 + Λ(w)): the fraction of visible normals not masked from w.
pub fn g1(w: Vec3, alpha: f32) -> f32 {
    1.0 / (1.0 + lambda(w, alpha))
}

/// Height-correlated masking-shadowing G2(wo, wi) = 1 / (1 + Λ(wo) + Λ(wi)).
pub fn g2(wo: Vec3, wi: Vec3, alpha: f32) -> f32 {
    1.0 / (1.0 + lambda(wo, alpha) + lambda(wi, alpha))
}

/// Samples a normal h of the normals visible from `wo` (wo.z > 0), with density
/// `visible_pdf(wo, h)`: stretch wo to the hemisphere configuration, sample the projected disk,
/// warp the half disk that the hemisphere hides, and unstretch.
pub fn sample_visible(wo: Vec3, alpha: f32, u: [f32; 2]) -> Vec3 {
    let v = Vec3::new(alpha * wo.x, alpha * wo.y, wo.z).normalize();
    let len2 = v.x * v.x + v.y * v.y;
    let t1 = if len2 > 0.0 {
        Vec3::new(-v.y, v.x, 0.0) / len2.sqrt()
    } else {
        Vec3::X
    };
    let t2 = v.cross(t1);
    let r = u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    let p1 = r * phi.cos();
    let mut p2 = r * phi.sin();
    let s = 0.5 * (1.0 + v.z);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    let n = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * v;
    Vec3::new(alpha * n.x, alpha * n.y, n.z.max(0.0)).normalize()
}

/// Density per solid angle of `sample_visible` drawing h: G1(wo) max(0, wo·h) D(h) / wo.z.
pub fn visible_pdf(wo: Vec3, h: Vec3, alpha: f32) -> f32 {
    if wo.z <= 0.0 {
        return 0.0;
    }
    g1(wo, alpha) * wo.dot(h).max(0.0) * d(h, alpha) / wo.z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d_is_normalised_and_visible_normals_project_to_cos() {
        // ∫ D(h) cos θh dω = 1, and ∫ G1(wo) max(0, wo·h) D(h) dω = wo.z, by a midpoint rule.
        for alpha in [0.05f32, 0.3, 1.0] {
            let wo = Vec3::new(0.6, 0.0, 0.8);
            let (n_t, n_p) = (2000, 64);
            let (mut a, mut b) = (0.0f64, 0.0f64);
            for i in 0..n_t {
                // Denser near the pole where narrow lobes live: θ = (π/2) s².
                let s = (i as f32 + 0.5) / n_t as f32;
                let theta = 0.5 * PI * s * s;
                let dtheta = PI * s / n_t as f32;
                for j in 0..n_p {
                    let phi = (j as f32 + 0.5) / n_p as f32 * 2.0 * PI;
                    let h = Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    );
                    let dw = (theta.sin() * dtheta * 2.0 * PI / n_p as f32) as f64;
                    a += (d(h, alpha) * h.z) as f64 * dw;
                    b += (visible_pdf(wo, h, alpha)) as f64 * dw;
                }
            }
            assert!((a - 1.0).abs() < 2e-3, "alpha {alpha}: ∫ D cos = {a}");
            assert!((b - 1.0).abs() < 2e-3, "alpha {alpha}: ∫ visible pdf = {b}");
        }
    }
}
