//! Materials (the glTF 2.0 metallic-roughness model, `crate::bsdf`) with optional area
//! emission, and textures.

use crate::bsdf::microfacet::MIN_ALPHA;
use crate::bsdf::Bsdf;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// Base colour (linear RGB), multiplied by the texture and vertex colours.
    pub base_color: Vec3,
    pub base_color_texture: Option<u32>,
    pub metallic: f32,
    pub roughness: f32,
    /// Linear texture whose blue channel scales metallic and green roughness.
    pub metallic_roughness_texture: Option<u32>,
    /// `KHR_materials_transmission`: the fraction of the dielectric base that is glass.
    pub transmission: f32,
    /// `KHR_materials_ior`, inside over outside (the front side is outside).
    pub ior: f32,
    /// Without `KHR_materials_volume` (thickness 0) a transmissive surface is thin-walled.
    pub thin_walled: bool,
    /// Emitted radiance (linear RGB): emissiveFactor × emissiveStrength.
    pub emission: Vec3,
    /// sRGB texture that multiplies `emission`.
    pub emissive_texture: Option<u32>,
    /// Linear tangent-space normal texture, its x and y scaled by `normal_scale`.
    pub normal_texture: Option<u32>,
    pub normal_scale: f32,
    /// Both sides scatter and emit; otherwise the back side is black (but still occludes).
    /// A transmissive material scatters on both sides whatever this says.
    pub double_sided: bool,
}

impl Default for Material {
    /// The material of primitives without one: glTF 2.0's default (white, metallic 1,
    /// roughness 1).
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color: Vec3::ONE,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            transmission: 0.0,
            ior: 1.5,
            thin_walled: true,
            emission: Vec3::ZERO,
            emissive_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            double_sided: false,
        }
    }
}

impl Material {
    /// A Lambertian reflector (metallic 0, roughness 1: see `crate::bsdf`).
    pub fn diffuse(name: &str, albedo: Vec3) -> Material {
        Material {
            name: name.into(),
            base_color: albedo,
            metallic: 0.0,
            ..Material::default()
        }
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// Diffuse by the team's convention (`crate::bsdf`): metallic 0, roughness 1, untextured,
    /// opaque.
    pub fn is_lambertian(&self) -> bool {
        self.metallic == 0.0
            && self.roughness == 1.0
            && self.metallic_roughness_texture.is_none()
            && self.transmission == 0.0
    }

    /// Both sides scatter.
    pub fn two_sided(&self) -> bool {
        self.double_sided || self.transmission > 0.0
    }

    /// The BSDF at a point with base colour `base` (factor × texture × vertex colour) and
    /// metallic-roughness texel `mr` (white where untextured), hit from the front or not.
    pub fn bsdf(&self, base: Vec3, mr: Vec3, front: bool) -> Bsdf {
        if self.is_lambertian() {
            return Bsdf::lambertian(base);
        }
        let roughness = (self.roughness * mr.y).clamp(0.0, 1.0);
        let alpha = if roughness > 0.0 {
            (roughness * roughness).max(MIN_ALPHA)
        } else {
            0.0
        };
        Bsdf {
            base_color: base,
            metallic: (self.metallic * mr.z).clamp(0.0, 1.0),
            alpha,
            transmission: self.transmission,
            eta: if front { self.ior } else { 1.0 / self.ior },
            thin: self.thin_walled,
            lambertian: false,
        }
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
