//! Materials (the glTF 2.0 metallic-roughness model, `crate::bsdf`) with optional area
//! emission, and textures.

use crate::bsdf::microfacet::MIN_ALPHA;
use crate::bsdf::{sheen, Bsdf, Layers};
use glam::{Vec2, Vec3, Vec4};
use std::sync::LazyLock;

/// A surface material: glTF 2.0 metallic-roughness, its extensions, and emission.
#[derive(Clone, Debug)]
pub struct Material {
    /// The material's name in the glTF file.
    pub name: String,
    /// Base colour (linear RGB), multiplied by the texture and vertex colours.
    pub base_color: Vec3,
    /// The base colour's alpha factor (multiplied by the texture's and vertex colours' alpha).
    pub base_alpha: f32,
    /// How the base colour's alpha is used (glTF `alphaMode`).
    pub alpha_mode: AlphaMode,
    /// sRGB texture that multiplies `base_color` (and `base_alpha`).
    pub base_color_texture: Option<TextureRef>,
    /// Metallic factor in [0, 1], times the texture's blue channel.
    pub metallic: f32,
    /// Perceptual roughness in [0, 1], times the texture's green channel.
    pub roughness: f32,
    /// Linear texture whose blue channel scales metallic and green roughness.
    pub metallic_roughness_texture: Option<TextureRef>,
    /// `KHR_materials_transmission`: the fraction of the dielectric base that is glass, times
    /// the red channel of `transmission_texture` (linear).
    pub transmission: f32,
    /// Linear texture whose red channel multiplies `transmission`.
    pub transmission_texture: Option<TextureRef>,
    /// `KHR_materials_ior`, inside over outside (the front side is outside).
    pub ior: f32,
    /// Without `KHR_materials_volume` (thickness 0) a transmissive surface is thin-walled.
    pub thin_walled: bool,
    /// `KHR_materials_volume`'s Beer-Lambert absorption coefficient inside the volume, per unit
    /// of world length: −ln(attenuationColor) / attenuationDistance (0: clear).
    pub absorption: Vec3,
    /// Emitted radiance (linear RGB): emissiveFactor × emissiveStrength.
    pub emission: Vec3,
    /// sRGB texture that multiplies `emission`.
    pub emissive_texture: Option<TextureRef>,
    /// Linear tangent-space normal texture, its x and y scaled by `normal_scale`.
    pub normal_texture: Option<TextureRef>,
    /// Scale of the normal texture's x and y (glTF `normalTexture.scale`).
    pub normal_scale: f32,
    /// Both sides scatter and emit; otherwise the back side is black (but still occludes).
    /// A transmissive material scatters on both sides whatever this says.
    pub double_sided: bool,
    /// `KHR_materials_specular` and `KHR_materials_clearcoat`, `_sheen`, `_iridescence`.
    pub extensions: Extensions,
}

/// The factors and textures of glTF's material extensions over the metallic-roughness base
/// (`crate::bsdf::Layers`); `Extensions::default()` is a material without them.
#[derive(Clone, Debug, PartialEq)]
pub struct Extensions {
    /// KHR_materials_specular: the dielectric's F90 and F0's scale, times the alpha of
    /// `specular_texture`.
    pub specular: f32,
    /// Linear texture whose alpha multiplies `specular`.
    pub specular_texture: Option<TextureRef>,
    /// F0's colour (linear RGB), times `specular_color_texture`.
    pub specular_color: Vec3,
    /// sRGB texture whose rgb multiplies `specular_color`.
    pub specular_color_texture: Option<TextureRef>,
    /// KHR_materials_clearcoat: the coat's weight, times the red of `clearcoat_texture`.
    pub clearcoat: f32,
    /// Linear texture whose red multiplies `clearcoat`.
    pub clearcoat_texture: Option<TextureRef>,
    /// The coat's perceptual roughness, times the green of `clearcoat_roughness_texture`.
    pub clearcoat_roughness: f32,
    /// Linear texture whose green multiplies `clearcoat_roughness`.
    pub clearcoat_roughness_texture: Option<TextureRef>,
    /// The coat's own tangent-space normal texture (linear; none: the coat follows the
    /// base's shading normal), its x and y scaled by `clearcoat_normal_scale`.
    pub clearcoat_normal_texture: Option<TextureRef>,
    /// clearcoatNormalTexture's scale.
    pub clearcoat_normal_scale: f32,
    /// KHR_materials_sheen: the sheen's colour (linear), times `sheen_color_texture`.
    pub sheen_color: Vec3,
    /// sRGB texture whose rgb multiplies `sheen_color`.
    pub sheen_color_texture: Option<TextureRef>,
    /// The sheen's roughness, times the alpha of `sheen_roughness_texture`.
    pub sheen_roughness: f32,
    /// Linear texture whose alpha multiplies `sheen_roughness`.
    pub sheen_roughness_texture: Option<TextureRef>,
    /// The sheen's albedo table as a texture (`bsdf::sheen::albedo_texels`), which the GPU
    /// reads; set by the loader on every material with a sheen.
    pub sheen_albedo_table: Option<TextureRef>,
    /// KHR_materials_iridescence: the film's weight, times the red of `iridescence_texture`.
    pub iridescence: f32,
    /// Linear texture whose red multiplies `iridescence`.
    pub iridescence_texture: Option<TextureRef>,
    /// The film's index of refraction.
    pub iridescence_ior: f32,
    /// The film's thickness in nm where `iridescence_thickness_texture`'s green is 0 and 1
    /// (the maximum alone without the texture).
    pub iridescence_thickness: [f32; 2],
    /// Linear texture whose green picks the thickness between the two.
    pub iridescence_thickness_texture: Option<TextureRef>,
}

impl Default for Extensions {
    /// The extensions' defaults: specular 1 in white, no coat, no sheen, no film.
    fn default() -> Self {
        Extensions {
            specular: 1.0,
            specular_texture: None,
            specular_color: Vec3::ONE,
            specular_color_texture: None,
            clearcoat: 0.0,
            clearcoat_texture: None,
            clearcoat_roughness: 0.0,
            clearcoat_roughness_texture: None,
            clearcoat_normal_texture: None,
            clearcoat_normal_scale: 1.0,
            sheen_color: Vec3::ZERO,
            sheen_color_texture: None,
            sheen_roughness: 0.0,
            sheen_roughness_texture: None,
            sheen_albedo_table: None,
            iridescence: 0.0,
            iridescence_texture: None,
            iridescence_ior: 1.3,
            iridescence_thickness: [100.0, 400.0],
            iridescence_thickness_texture: None,
        }
    }
}

impl Extensions {
    /// Whether any extension changes the base BSDF.
    pub fn any(&self) -> bool {
        *self
            != Extensions {
                sheen_albedo_table: self.sheen_albedo_table,
                ..Extensions::default()
            }
    }

    /// Every texture the extensions read (None where they have none).
    pub fn textures(&self) -> [Option<TextureRef>; 10] {
        [
            self.specular_texture,
            self.specular_color_texture,
            self.clearcoat_texture,
            self.clearcoat_roughness_texture,
            self.clearcoat_normal_texture,
            self.sheen_color_texture,
            self.sheen_roughness_texture,
            self.sheen_albedo_table,
            self.iridescence_texture,
            self.iridescence_thickness_texture,
        ]
    }

    /// Whether a coat, a sheen or a film lies over the base (`bsdf::Layers`).
    pub fn layered(&self) -> bool {
        self.clearcoat > 0.0 || self.sheen_color.max_element() > 0.0 || self.iridescence > 0.0
    }

    /// The dielectric's F0 and F90 (`Bsdf::specular_f0`, `specular_f90`) for a material of
    /// index `ior`, with the specular texture's alpha `s` and its colour texture's rgb `c`.
    pub fn specular_fresnel(&self, ior: f32, s: f32, c: Vec3) -> (Vec3, f32) {
        let factor = (self.specular * s).clamp(0.0, 1.0);
        let f0 = (self.ior_f0(ior) * self.specular_color * c).min(Vec3::ONE) * factor;
        (f0, factor)
    }

    /// ((ior − 1) / (ior + 1))², in f64 so that ior 1.5 gives 0.04 exactly as the core model.
    pub fn ior_f0(&self, ior: f32) -> f32 {
        let r = (ior as f64 - 1.0) / (ior as f64 + 1.0);
        (r * r) as f32
    }

    /// The layers at a point, from the texels `read` gives for each texture (white where a
    /// texture is missing).
    pub fn layers(&self, read: impl Fn(&Option<TextureRef>) -> Vec4) -> Layers {
        let coat = (self.clearcoat * read(&self.clearcoat_texture).x).clamp(0.0, 1.0);
        let coat_roughness =
            (self.clearcoat_roughness * read(&self.clearcoat_roughness_texture).y).clamp(0.0, 1.0);
        let coat_alpha = if coat_roughness > 0.0 {
            (coat_roughness * coat_roughness).max(MIN_ALPHA)
        } else {
            0.0
        };
        let sheen_color = (self.sheen_color * read(&self.sheen_color_texture).truncate())
            .clamp(Vec3::ZERO, Vec3::ONE);
        let sheen_roughness = self.sheen_roughness * read(&self.sheen_roughness_texture).w;
        let iridescence = (self.iridescence * read(&self.iridescence_texture).x).clamp(0.0, 1.0);
        let [thin, thick] = self.iridescence_thickness;
        let thickness = match &self.iridescence_thickness_texture {
            Some(_) => thin + (thick - thin) * read(&self.iridescence_thickness_texture).y,
            None => thick,
        };
        Layers {
            coat,
            coat_alpha,
            // The coat's own normal needs the shading frame: `Scene::coat_normal`.
            coat_normal: Vec3::Z,
            sheen_color,
            sheen_roughness: sheen::clamp_roughness(sheen_roughness),
            iridescence,
            iridescence_ior: self.iridescence_ior,
            iridescence_thickness: thickness.max(0.0),
        }
    }
}

impl Default for Material {
    /// The material of primitives without one: glTF 2.0's default (white, metallic 1,
    /// roughness 1).
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color: Vec3::ONE,
            base_alpha: 1.0,
            alpha_mode: AlphaMode::Opaque,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            transmission: 0.0,
            transmission_texture: None,
            ior: 1.5,
            thin_walled: true,
            absorption: Vec3::ZERO,
            emission: Vec3::ZERO,
            emissive_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            double_sided: false,
            extensions: Extensions::default(),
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

    /// Whether the material emits light (any channel of `emission` is positive).
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// A Lambertian base by the team's convention (`crate::bsdf`): metallic 0, roughness 1,
    /// untextured, opaque (layers may lie over it; `KHR_materials_specular` does not apply).
    pub fn is_lambertian(&self) -> bool {
        self.metallic == 0.0
            && self.roughness == 1.0
            && self.metallic_roughness_texture.is_none()
            && self.transmission == 0.0
    }

    /// Whether the extensions change the BSDF: layers over any base; for a base with a
    /// specular layer (not the Lambertian convention's), also `KHR_materials_specular` or an
    /// index of refraction whose F0 is not the core model's 0.04.
    pub fn extended(&self) -> bool {
        self.extensions.layered()
            || !self.is_lambertian()
                && (self.extensions.any() || self.extensions.ior_f0(self.ior) != 0.04)
    }

    /// The material bounds a volume that absorbs (`absorption`): glass with a volume.
    pub fn absorbs(&self) -> bool {
        self.transmission > 0.0 && !self.thin_walled && self.absorption.max_element() > 0.0
    }

    /// The texture a tangent frame is built for: the normal texture, else the coat's own
    /// (where the material has a coat to lay it on).
    pub fn tangent_texture(&self) -> Option<TextureRef> {
        self.normal_texture.or(self.coat_normal_texture())
    }

    /// The coat's own normal texture, where there is a coat.
    pub fn coat_normal_texture(&self) -> Option<TextureRef> {
        let e = &self.extensions;
        e.clearcoat_normal_texture.filter(|_| e.clearcoat > 0.0)
    }

    /// Both sides scatter.
    pub fn two_sided(&self) -> bool {
        self.double_sided || self.transmission > 0.0
    }

    /// The BSDF at a point with base colour `base` (factor × texture × vertex colour),
    /// metallic-roughness texel `mr` and transmission texel `tr` (white where untextured), hit
    /// from the front or not.
    pub fn bsdf(&self, base: Vec3, mr: Vec3, tr: f32, front: bool) -> Bsdf {
        if self.is_lambertian() {
            // The layers over a Lambertian base come from `Extensions::layers`.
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
            transmission: (self.transmission * tr).clamp(0.0, 1.0),
            eta: if front { self.ior } else { 1.0 / self.ior },
            thin: self.thin_walled,
            lambertian: false,
            specular_f0: Vec3::splat(self.extensions.ior_f0(self.ior)),
            ..Bsdf::default()
        }
    }
}

/// glTF's `alphaMode`: how the base colour's alpha (factor × texture × COLOR_0) makes a
/// surface transparent. A transparent point is not there: rays pass it inside the traversal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored.
    Opaque,
    /// Cut out where alpha < `alphaCutoff`.
    Mask(f32),
    /// Stochastic opacity: a ray stops with probability alpha, a random choice per ray and
    /// triangle (`crate::sampling::rng::alpha_coin`), which in expectation is alpha blending.
    Blend,
}

/// A material's use of a texture: which image, which texture coordinates, and
/// `KHR_texture_transform`'s affine map of them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into `Scene::textures`.
    pub texture: u32,
    /// 0: TEXCOORD_0, 1: TEXCOORD_1.
    pub uv_set: u32,
    /// uv' = (r0 · (u, v, 1), r1 · (u, v, 1)): KHR_texture_transform's
    /// translation × rotation × scale, the identity without it.
    pub transform: [[f32; 3]; 2],
}

impl TextureRef {
    /// The identity `transform`.
    pub const IDENTITY: [[f32; 3]; 2] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    /// A reference to texture `texture` reading TEXCOORD_0, untransformed.
    pub fn new(texture: u32) -> TextureRef {
        TextureRef {
            texture,
            uv_set: 0,
            transform: Self::IDENTITY,
        }
    }

    /// KHR_texture_transform's matrix: T(offset) · R(rotation) · S(scale), where the rotation
    /// turns uv by `rotation` radians counter-clockwise in the image (clockwise in uv, whose v
    /// runs down), as the extension's reference code.
    pub fn transform_of(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [[f32; 3]; 2] {
        let (s, c) = rotation.sin_cos();
        [
            [c * scale[0], s * scale[1], offset[0]],
            [-s * scale[0], c * scale[1], offset[1]],
        ]
    }

    /// The texture coordinates this reference reads, of the point's `uv` sets.
    pub fn uv(&self, uv: [Vec2; 2]) -> Vec2 {
        let p = uv[self.uv_set as usize & 1];
        let [r0, r1] = self.transform;
        Vec2::new(
            r0[0] * p.x + r0[1] * p.y + r0[2],
            r1[0] * p.x + r1[1] * p.y + r1[2],
        )
    }
}

/// How texel coordinates outside the image wrap (glTF sampler `wrapS` / `wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMode {
    /// Tile the image.
    Repeat,
    /// Tile the image, mirrored every other time.
    MirroredRepeat,
    /// Clamp to the edge texels.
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

/// An 8-bit RGBA texture as its image stores it, sampled bilinearly. A colour texture's rgb is
/// sRGB-encoded and decoded texel by texel when read (as a GPU's sRGB formats are), so a texel
/// takes 4 bytes on both backends; alpha is always linear.
#[derive(Clone, Debug)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// RGBA8; row 0 is the top of the image (uv v = 0), as in glTF.
    pub texels: Vec<[u8; 4]>,
    /// rgb is sRGB-encoded (colour textures).
    pub srgb: bool,
    /// Wrapping along u (horizontal).
    pub wrap_s: WrapMode,
    /// Wrapping along v (vertical).
    pub wrap_t: WrapMode,
}

/// The sRGB transfer function's inverse for every 8-bit value (IEC 61966-2-1).
static SRGB_TO_LINEAR: LazyLock<[f32; 256]> = LazyLock::new(|| {
    std::array::from_fn(|i| {
        let v = i as f32 / 255.0;
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    })
});

impl Texture {
    /// Texel `i`, decoded: linear rgb and alpha.
    pub fn texel(&self, i: usize) -> Vec4 {
        let [r, g, b, a] = self.texels[i];
        let unorm = |c: u8| c as f32 / 255.0;
        if self.srgb {
            let lut = &*SRGB_TO_LINEAR;
            Vec4::new(lut[r as usize], lut[g as usize], lut[b as usize], unorm(a))
        } else {
            Vec4::new(unorm(r), unorm(g), unorm(b), unorm(a))
        }
    }

    /// The bilinear interpolation of the decoded texels about `uv`: linear rgb and alpha.
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        let (w, h) = (self.width as i64, self.height as i64);
        // Clamped so the integer texel coordinates below cannot overflow.
        let x = (uv.x * w as f32 - 0.5).clamp(-1e9, 1e9);
        let y = (uv.y * h as f32 - 0.5).clamp(-1e9, 1e9);
        if !x.is_finite() || !y.is_finite() {
            return self.texel(0);
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let at = |xi: i64, yi: i64| {
            let xs = self.wrap_s.apply(xi, w);
            let ys = self.wrap_t.apply(yi, h);
            self.texel(ys * self.width as usize + xs)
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

    #[test]
    fn srgb_texels_decode_to_linear() {
        let t = Texture {
            width: 2,
            height: 1,
            texels: vec![[0, 128, 255, 51], [10, 10, 10, 10]],
            srgb: true,
            wrap_s: WrapMode::Repeat,
            wrap_t: WrapMode::Repeat,
        };
        let c = t.texel(0);
        assert_eq!(c.x, 0.0);
        assert!((c.y - 0.21586).abs() < 1e-4, "{c}");
        assert_eq!(c.z, 1.0);
        assert!((c.w - 0.2).abs() < 1e-6, "alpha stays linear: {c}");
        assert!((t.texel(1).x - 10.0 / 255.0 / 12.92).abs() < 1e-7);
    }

    #[test]
    fn texture_transform_follows_the_extension() {
        // KHR_texture_transform's example: offset (0.5, 0), rotation π/2, scale (2, 1).
        let r = TextureRef {
            texture: 0,
            uv_set: 1,
            transform: TextureRef::transform_of(
                [0.5, 0.0],
                std::f32::consts::FRAC_PI_2,
                [2.0, 1.0],
            ),
        };
        let uv = r.uv([Vec2::ZERO, Vec2::new(0.25, 0.5)]);
        // scale: (0.5, 0.5); rotate: (c·x + s·y, −s·x + c·y) = (0.5, −0.5); offset: (1.0, −0.5).
        assert!((uv - Vec2::new(1.0, -0.5)).length() < 1e-6, "{uv}");
        assert_eq!(
            TextureRef::new(3).uv([Vec2::new(0.1, 0.2), Vec2::ZERO]),
            Vec2::new(0.1, 0.2)
        );
    }
}
