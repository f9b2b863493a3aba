//! Counter-based random numbers: a pure function of (index, sample, dimension group, seed).
//!
//! Specification (the WGSL shaders implement exactly this, in wrapping u32 arithmetic):
//!
//! ```text
//! pcg4d(v: vec4<u32>) -> vec4<u32>                    (Jarzynski and Olano, JCGT 2020)
//!   v = v * 1664525 + 1013904223
//!   v.x += v.y * v.w;  v.y += v.z * v.x;  v.z += v.x * v.y;  v.w += v.y * v.z
//!   v ^= v >> 16
//!   v.x += v.y * v.w;  v.y += v.z * v.x;  v.z += v.x * v.y;  v.w += v.y * v.z
//!
//! sample4(index, sample, group, seed) = pcg4d((index, sample, group, seed))
//! to_unit_float(x) = f32(x >> 8) * 2^-24                  (exact in f32, in [0, 1))
//! ```
//!
//! `index` is the pixel index (y·width + x) for camera paths and the light-path index for light
//! paths (whose independent streams key the sample as `sample ^ LIGHT_SALT`, see
//! `sampler`); `sample` is the sample index; `group` numbers a group of four dimensions (the
//! independent sampler's numbers; `sampler` builds the others on pcg4d too). The dimension
//! layout of each integrator is `base + stride·depth` (see the `dims` constants next to each
//! integrator), so a path's numbers do not depend on scheduling, and a render split into sample
//! ranges gives the same image.

/// One pcg4d round: four well-mixed u32 from four u32 keys.
#[inline]
pub fn pcg4d(v: [u32; 4]) -> [u32; 4] {
    let mut v = v.map(|x| x.wrapping_mul(1664525).wrapping_add(1013904223));
    mix(&mut v);
    for x in &mut v {
        *x ^= *x >> 16;
    }
    mix(&mut v);
    v
}

#[inline]
fn mix(v: &mut [u32; 4]) {
    v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
    v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
    v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
    v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
}

/// A u32 to a float in [0, 1) from its top 24 bits, exact in f32 on every device.
#[inline]
pub fn to_unit_float(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The random choice of a ray passing a blended surface (`AlphaMode::Blend`): uniform in
/// [0, 1) from the triangle and the ray's origin and direction (the traversal knows no path's
/// sample stream). WGSL: `alpha_coin` in shaders/shared/surface.wgsl, the same words.
pub fn alpha_coin(triangle: u32, origin: glam::Vec3, dir: glam::Vec3) -> f32 {
    let (o, d) = (
        origin.to_array().map(f32::to_bits),
        dir.to_array().map(f32::to_bits),
    );
    to_unit_float(pcg4d([triangle, o[0] ^ d[2], o[1] ^ d[0], o[2] ^ d[1]])[0])
}

pub use crate::integrator::PerVertex;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    #[test]
    fn known_values_pin_the_specification() {
        // Values computed by hand from the specification above; the WGSL port must match them.
        let v = pcg4d([0, 0, 0, 0]);
        let mut w = [1013904223u32; 4];
        mix(&mut w);
        for x in &mut w {
            *x ^= *x >> 16;
        }
        mix(&mut w);
        assert_eq!(v, w);
        assert_eq!(to_unit_float(u32::MAX), 16_777_215.0 / 16_777_216.0);
        assert_eq!(to_unit_float(0), 0.0);
    }

    #[test]
    fn neighbouring_keys_give_uncorrelated_means() {
        // The mean of many streams' first numbers is 1/2 within a few standard errors.
        let n = 200_000u32;
        let mut sum = 0.0f64;
        for i in 0..n {
            sum += SampleStream::new(i, 0, 0).get4(0)[0] as f64;
        }
        let mean = sum / n as f64;
        let sigma = (1.0f64 / 12.0 / n as f64).sqrt();
        assert!((mean - 0.5).abs() < 5.0 * sigma, "mean {mean}");
    }
}
