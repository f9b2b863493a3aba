//! `KHR_materials_sheen`'s lobe: the "Charlie" distribution of fibres and its visibility term
//! (Estevez and Kulla 2017, "Production Friendly Microfacet Sheen BRDF", as the extension
//! writes them), and its directional albedo E(μ), which scales the base below the sheen.
//!
//! E(μ, roughness) = ∫ f_sheen(wo, wi) cos θi dωi for a white sheen, tabulated here by
//! quadrature (`ALBEDO`) and read bilinearly. The extension leaves the table to the
//! implementation (its values are those of the Enterprise PBR model's table, which uses the same
//! visibility); the GPU reads the same numbers from a texture (`albedo_texels`).
//!
//! The fitted visibility is not energy conserving: at grazing views of a smooth sheen E
//! exceeds 1 (1.27 at 88° for roughness 0.1). The lobe is divided by max(1, E(wo), E(wi))
//! (`normalization`), symmetric, so that its albedo never exceeds 1 and the base's scaling
//! 1 − max(sheen) min(E, 1) keeps a white sheen over a white base at most 1.

use glam::Vec3;
use std::f32::consts::PI;
use std::sync::LazyLock;

/// Below this roughness the distribution's exponent (1/α = 1/roughness²) overflows f32 and its
/// peak is narrower than any lobe a renderer can sample: roughness is clamped to it.
pub const MIN_ROUGHNESS: f32 = 0.07;

/// Samples of the albedo table along μ = cos θo and along roughness, each from 0 to 1.
pub const ALBEDO_SIZE: usize = 32;

/// The largest albedo the table (and its texture, which stores E / ALBEDO_MAX) holds.
pub const ALBEDO_MAX: f32 = 4.0;

/// The Charlie distribution of fibre normals at cos θh, α = roughness²:
/// (2 + 1/α) sin^(1/α) θh / (2π).
pub fn d(cos_h: f32, alpha: f32) -> f32 {
    let sin2 = (1.0 - cos_h * cos_h).max(0.0);
    (2.0 + 1.0 / alpha) * sin2.powf(0.5 / alpha) / (2.0 * PI)
}

/// The fitted exponent of the visibility's Λ (the extension's l(x, α)).
fn l(x: f32, alpha: f32) -> f32 {
    let t = (1.0 - alpha) * (1.0 - alpha);
    let mix = |a: f32, b: f32| a + (b - a) * t;
    let (a, b, c) = (
        mix(21.5473, 25.3245),
        mix(3.82987, 3.32435),
        mix(0.19823, 0.16801),
    );
    let (d, e) = (mix(-1.97760, -1.27393), mix(-4.32054, -4.85967));
    a / (1.0 + b * x.powf(c)) + d * x + e
}

/// Λ(cos θ) of the sheen's visibility, mirrored about cos θ = 0.5 as the paper fits it.
fn lambda(cos: f32, alpha: f32) -> f32 {
    if cos < 0.5 {
        l(cos, alpha).exp()
    } else {
        (2.0 * l(0.5, alpha) - l(1.0 - cos, alpha)).exp()
    }
}

/// The roughness the lobe uses: clamped to [MIN_ROUGHNESS, 1].
pub fn clamp_roughness(roughness: f32) -> f32 {
    if roughness.is_nan() {
        return 1.0;
    }
    roughness.clamp(MIN_ROUGHNESS, 1.0)
}

/// f_sheen(wo, wi) of a white sheen, without the cosine: D(h) / ((1 + Λ(wo) + Λ(wi)) 4 cos θo
/// cos θi), for wo.z, wi.z > 0 (reciprocal).
pub fn eval(wo: Vec3, wi: Vec3, roughness: f32) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    let alpha = roughness * roughness;
    let h = (wo + wi).normalize_or_zero();
    let denom = (1.0 + lambda(wo.z, alpha) + lambda(wi.z, alpha)) * 4.0 * wo.z * wi.z;
    let f = d(h.z, alpha) / denom;
    if f.is_finite() {
        f
    } else {
        0.0
    }
}

/// E(μ, roughness) at the table's nodes, μ-major: row j is roughness j / (N − 1) (clamped to
/// MIN_ROUGHNESS), column i is μ = i / (N − 1). The midpoint rule over cos θi and φ (the lobe is
/// symmetric about the plane of wo, so φ runs over half the circle).
static ALBEDO: LazyLock<Vec<f32>> = LazyLock::new(|| {
    const COS_STEPS: usize = 96;
    const PHI_STEPS: usize = 48;
    let n = ALBEDO_SIZE;
    let mut table = Vec::with_capacity(n * n);
    for j in 0..n {
        let roughness = clamp_roughness(j as f32 / (n - 1) as f32);
        for i in 0..n {
            let mu = (i as f32 / (n - 1) as f32).max(1e-3);
            let wo = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
            let mut sum = 0.0f64;
            for a in 0..COS_STEPS {
                let cos_i = (a as f32 + 0.5) / COS_STEPS as f32;
                let sin_i = (1.0 - cos_i * cos_i).sqrt();
                for b in 0..PHI_STEPS {
                    let phi = PI * (b as f32 + 0.5) / PHI_STEPS as f32;
                    let wi = Vec3::new(sin_i * phi.cos(), sin_i * phi.sin(), cos_i);
                    sum += (eval(wo, wi, roughness) * cos_i) as f64;
                }
            }
            // dω = d(cos θ) dφ over the whole circle: twice the half.
            let cell = (1.0 / COS_STEPS as f64) * (PI as f64 / PHI_STEPS as f64) * 2.0;
            table.push((sum * cell).min(ALBEDO_MAX as f64) as f32);
        }
    }
    table
});

/// The sheen's directional albedo E(μ, roughness): the table, interpolated bilinearly.
pub fn albedo(mu: f32, roughness: f32) -> f32 {
    let n = ALBEDO_SIZE;
    let table = &*ALBEDO;
    let x = (mu.clamp(0.0, 1.0) * (n - 1) as f32).min((n - 1) as f32);
    let y = (roughness.clamp(0.0, 1.0) * (n - 1) as f32).min((n - 1) as f32);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(n - 1), (y0 + 1).min(n - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let at = |i: usize, j: usize| table[j * n + i];
    let top = at(x0, y0) + (at(x1, y0) - at(x0, y0)) * fx;
    let bottom = at(x0, y1) + (at(x1, y1) - at(x0, y1)) * fx;
    top + (bottom - top) * fy
}

/// The divisor that keeps the lobe's albedo at most 1: max(1, E(μo), E(μi)).
pub fn normalization(mu_o: f32, mu_i: f32, roughness: f32) -> f32 {
    albedo(mu_o, roughness)
        .max(albedo(mu_i, roughness))
        .max(1.0)
}

/// The table as the ALBEDO_SIZE² texels (row-major, rows by roughness) of a linear RGBA8
/// texture for the GPU: each value / ALBEDO_MAX in 16 bits, its high byte in red and its low
/// byte in green (a bilinear filter is linear, so filtering the bytes apart and joining them is
/// filtering the value). Texel (i, j) is the node of μ_i and roughness_j, so a lookup reads
/// u = (μ (N − 1) + 0.5) / N, and likewise v, with the edges clamped.
pub fn albedo_texels() -> Vec<[u8; 4]> {
    ALBEDO
        .iter()
        .map(|&e| {
            let q = ((e / ALBEDO_MAX).clamp(0.0, 1.0) * 65535.0).round() as u16;
            [(q >> 8) as u8, (q & 0xff) as u8, 0, 255]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distribution_is_normalised() {
        // ∫ D(h) cos θh dωh = 1 for every α.
        for roughness in [0.2f32, 0.5, 1.0] {
            let alpha = roughness * roughness;
            let steps = 4000;
            let integral: f32 = (0..steps)
                .map(|i| {
                    let c = (i as f32 + 0.5) / steps as f32;
                    d(c, alpha) * c * 2.0 * PI / steps as f32
                })
                .sum();
            assert!((integral - 1.0).abs() < 2e-3, "{roughness}: {integral}");
        }
    }

    #[test]
    fn the_texture_holds_the_albedo_table() {
        let t = albedo_texels();
        for j in 0..ALBEDO_SIZE {
            for i in 0..ALBEDO_SIZE {
                let e = ALBEDO[j * ALBEDO_SIZE + i];
                assert!((0.0..ALBEDO_MAX).contains(&e), "E({i}, {j}) = {e}");
                let [hi, lo, _, _] = t[j * ALBEDO_SIZE + i];
                let q = hi as f32 * 256.0 + lo as f32;
                assert!((q / 65535.0 * ALBEDO_MAX - e).abs() < 1e-4);
            }
        }
        // Grazing views see more sheen than head-on ones.
        assert!(albedo(0.1, 0.5) > albedo(1.0, 0.5));
    }
}
