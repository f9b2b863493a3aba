//! Tone mapping of linear radiance to the [0, 1] display range of an 8-bit image (PNG only; EXR
//! stays linear and untouched).

use glam::Vec3;

/// How a PNG maps linear radiance (after the exposure scale) to display values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Tonemap {
    /// Khronos PBR Neutral: colours below about 0.76 pass unchanged (base colours under white
    /// light stay as authored), brighter ones roll off smoothly towards white.
    #[default]
    PbrNeutral,
    /// Clip each channel to [0, 1].
    Clamp,
}

impl Tonemap {
    /// Maps linear RGB `c` to display values in [0, 1] (still linear, before sRGB encoding).
    pub fn apply(self, c: Vec3) -> Vec3 {
        match self {
            Tonemap::PbrNeutral => pbr_neutral(c),
            Tonemap::Clamp => c.clamp(Vec3::ZERO, Vec3::ONE),
        }
    }
}

/// The Khronos PBR Neutral tone mapper (its published reference formula): a small toe that
/// offsets the darkest channel, then above `START` a hyperbolic compression of the peak channel
/// that keeps hue, with desaturation towards white as it compresses. NaN and negative values
/// read as 0.
pub fn pbr_neutral(c: Vec3) -> Vec3 {
    const START: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let c = Vec3::select(c.cmpgt(Vec3::ZERO), c, Vec3::ZERO); // NaN and negatives to 0
    let x = c.min_element();
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c - Vec3::splat(offset);
    let peak = c.max_element();
    if peak < START {
        return c;
    }
    let d = 1.0 - START;
    let new_peak = 1.0 - d * d / (peak + d - START);
    let c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.lerp(Vec3::splat(new_peak), g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pbr_neutral_keeps_base_colours_and_rolls_off_highlights() {
        // Below the compression start a colour whose darkest channel is at least 0.08 moves by
        // exactly the 0.04 offset; black stays black.
        let c = Vec3::new(0.5, 0.3, 0.1);
        assert!((pbr_neutral(c) - (c - 0.04)).abs().max_element() < 1e-6);
        assert_eq!(pbr_neutral(Vec3::ZERO), Vec3::ZERO);
        // White 1 maps below 1, and the curve never reaches 1 however bright.
        let w = pbr_neutral(Vec3::ONE);
        assert!(w.x < 1.0 && w.x > 0.8 && w.x == w.y && w.y == w.z, "{w}");
        let bright = pbr_neutral(Vec3::new(1e6, 1e6, 1e6));
        assert!(
            bright.max_element() <= 1.0 && bright.min_element() > 0.99,
            "{bright}"
        );
        // Monotonic in brightness, and a saturated highlight desaturates towards white.
        let mut last = 0.0;
        for i in 0..200 {
            let v = pbr_neutral(Vec3::splat(i as f32 * 0.05)).x;
            assert!(v >= last, "not monotonic at {i}");
            last = v;
        }
        let red = pbr_neutral(Vec3::new(20.0, 0.1, 0.1));
        assert!(red.x > red.y && red.y > 0.1, "{red}");
        // NaN and negative input give no NaN.
        assert!(pbr_neutral(Vec3::new(f32::NAN, -1.0, 2.0)).is_finite());
    }

    #[test]
    fn clamp_clips() {
        assert_eq!(
            Tonemap::Clamp.apply(Vec3::new(-1.0, 0.5, 3.0)),
            Vec3::new(0.0, 0.5, 1.0)
        );
    }
}
