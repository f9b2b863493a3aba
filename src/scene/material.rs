//! Materials: Lambertian diffuse reflection with optional area emission, and textures.

use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// Lambertian albedo (linear RGB), multiplied by the texture and vertex colours.
    pub base_color: Vec3,
    pub base_color_texture: Option<u32>,
    /// Emitted radiance (linear RGB): emissiveFactor × emissiveStrength.
    pub emission: Vec3,
    /// Both sides scatter and emit; otherwise the back side is black (but still occludes).
    pub double_sided: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color: Vec3::ONE,
            base_color_texture: None,
            emission: Vec3::ZERO,
            double_sided: false,
        }
    }
}

impl Material {
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMode {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

impl WrapMode {
    fn apply(self, i: i64, n: i64) -> usize {
        (match self {
            WrapMode::Repeat => i.rem_euclid(n),
            WrapMode::ClampToEdge => i.clamp(0, n - 1),
            WrapMode::MirroredRepeat => {
                let m = i.rem_euclid(2 * n);
                if m < n {
                    m
                } else {
                    2 * n - 1 - m
                }
            }
        }) as usize
    }
}

/// A linear RGB texture, sampled bilinearly.
#[derive(Clone, Debug)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    /// Row 0 is the top of the image (uv v = 0), as in glTF.
    pub texels: Vec<Vec3>,
    pub wrap_s: WrapMode,
    pub wrap_t: WrapMode,
}

impl Texture {
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        // Clamped so the integer texel coordinates below cannot overflow.
        let x = (uv.x * w as f32 - 0.5).clamp(-1e9, 1e9);
        let y = (uv.y * h as f32 - 0.5).clamp(-1e9, 1e9);
        if !x.is_finite() || !y.is_finite() {
            return self.texels[0];
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let at = |xi: i64, yi: i64| {
            let xs = self.wrap_s.apply(xi, w);
            let ys = self.wrap_t.apply(yi, h);
            self.texels[ys * self.width as usize + xs]
        };
        let top = at(x0, y0).lerp(at(x0 + 1, y0), fx);
        let bottom = at(x0, y0 + 1).lerp(at(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_modes() {
        assert_eq!(WrapMode::Repeat.apply(-1, 4), 3);
        assert_eq!(WrapMode::ClampToEdge.apply(7, 4), 3);
        assert_eq!(WrapMode::MirroredRepeat.apply(4, 4), 3);
        assert_eq!(WrapMode::MirroredRepeat.apply(-1, 4), 0);
    }
}
