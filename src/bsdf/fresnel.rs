//! Fresnel reflectance: Schlick's approximation (the glTF model's metals and dielectric base),
//! and the exact equations for an unpolarised dielectric interface (glass, as Mitsuba and pbrt).

use glam::Vec3;

/// Schlick: F0 + (1 − F0)(1 − cos)^5.
pub fn schlick(f0: Vec3, cos: f32) -> Vec3 {
    let m = (1.0 - cos.abs()).clamp(0.0, 1.0);
    let m2 = m * m;
    f0 + (Vec3::ONE - f0) * (m2 * m2 * m)
}

/// Schlick for a scalar F0.
pub fn schlick_scalar(f0: f32, cos: f32) -> f32 {
    let m = (1.0 - cos.abs()).clamp(0.0, 1.0);
    let m2 = m * m;
    f0 + (1.0 - f0) * (m2 * m2 * m)
}

/// Reflectance of a dielectric interface for light arriving at cos θi to its normal, with
/// η = η_other / η_this for the side that cos θi > 0 points into (a negative cosine is the
/// other side, relative index 1/η). Returns (F, cos θt), F = 1 under total internal reflection.
pub fn dielectric(cos_i: f32, eta: f32) -> (f32, f32) {
    let (cos_i, eta) = if cos_i < 0.0 {
        (-cos_i, 1.0 / eta)
    } else {
        (cos_i, eta)
    };
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return (1.0, 0.0);
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let r_parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    (
        0.5 * (r_parallel * r_parallel + r_perpendicular * r_perpendicular),
        cos_t,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_matches_known_values() {
        // Normal incidence on glass: ((η − 1)/(η + 1))² = 0.04; the same from inside.
        assert!((dielectric(1.0, 1.5).0 - 0.04).abs() < 1e-6);
        assert!((dielectric(-1.0, 1.5).0 - 0.04).abs() < 1e-6);
        // Beyond the critical angle from inside (sin θ > 1/1.5): total internal reflection.
        assert_eq!(dielectric(-0.5, 1.5).0, 1.0);
        // Grazing: all reflected.
        assert!(dielectric(1e-6, 1.5).0 > 0.999);
        assert_eq!(schlick_scalar(0.04, 1.0), 0.04);
    }
}
