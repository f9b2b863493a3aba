//! The scene model every backend shares: flattened triangles, materials, emitters, a camera.

mod accessors;
pub mod camera;
pub mod emitters;
pub mod environment;
mod fingerprint;
pub mod generate;
pub mod gltf_loader;
pub mod material;
pub mod punctual;

pub use crate::warning::{Warning, WarningKind};
pub use camera::Camera;
pub use emitters::{EmitterSample, Emitters};
pub use environment::{Environment, EnvironmentMap};
pub use material::{AlphaMode, Extensions, Material, Texture, TextureRef, WrapMode};

use crate::bsdf::Bsdf;
use crate::{Error, Result};
use glam::{Vec2, Vec3, Vec4};
use std::path::Path;

pub use crate::io::MAX_PIXELS;

/// A point's two sets of texture coordinates, TEXCOORD_0 and TEXCOORD_1 (zero where a mesh has
/// none); a `TextureRef` says which one a texture reads.
pub type TexCoords = [Vec2; 2];

/// How a glTF file is read: which of its material variants, and when in its animations.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// `KHR_materials_variants`: the variant's name; `None` is the file's default materials.
    pub variant: Option<String>,
    /// Seconds into the file's animations (node animations, skins and morph targets); 0 is the
    /// pose a viewer shows first.
    pub time: f32,
}

impl LoadOptions {
    /// A time that is NaN, infinite or negative is refused.
    pub fn check(&self) -> Result<()> {
        if !self.time.is_finite() || self.time < 0.0 {
            return Err(Error::Settings(format!(
                "time {} s is not a finite, non-negative number of seconds",
                self.time
            )));
        }
        Ok(())
    }
}

/// Triangle meshes flattened into world-space arrays, one material per triangle.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// World-space vertex positions.
    pub positions: Vec<Vec3>,
    /// Shading normals, unit length, one per vertex.
    pub normals: Vec<Vec3>,
    /// TEXCOORD_0 of each vertex (zero where the mesh has none).
    pub uvs: Vec<Vec2>,
    /// TEXCOORD_1 where a texture reads it (`uses_uv1`), else empty.
    pub uvs1: Vec<Vec2>,
    /// Linear RGBA vertex colours (COLOR_0), opaque white where the mesh has none.
    pub colors: Vec<Vec4>,
    /// Tangents (xyz, w = handedness of the bitangent) where a normal texture needs them,
    /// zero elsewhere.
    pub tangents: Vec<Vec4>,
    /// Vertex indices of each triangle, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Index into `materials` of each triangle's material.
    pub triangle_material: Vec<u32>,
    /// The scene's materials.
    pub materials: Vec<Material>,
    /// The scene's textures, indexed by `TextureRef::texture`.
    pub textures: Vec<Texture>,
    /// The lights: emissive triangles, punctual lights and the environment.
    pub emitters: Emitters,
    /// The camera the image is rendered from.
    pub camera: Camera,
    /// The bounds the camera frames, where the file has no camera (the framing follows the
    /// image's aspect ratio: `set_resolution`).
    pub framed: Option<Bounds>,
    /// Features the loader met and does not support, and other things the user should hear.
    pub warnings: Vec<Warning>,
    /// The scene's name (glTF scene name, or the file stem).
    pub name: String,
}

/// Axis-aligned bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Bounds {
    /// Bounds that hold nothing (`grow` and `union` start from it).
    pub const EMPTY: Bounds = Bounds {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// Grows the bounds to hold `p`.
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// The smallest bounds holding both `self` and `o`.
    pub fn union(self, o: Bounds) -> Bounds {
        Bounds {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Whether the bounds hold no point.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    /// The centre point.
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// Size along each axis (zero when empty).
    pub fn extent(&self) -> Vec3 {
        (self.max - self.min).max(Vec3::ZERO)
    }

    /// Half the surface area of the box (for the surface area heuristic).
    pub fn half_area(&self) -> f32 {
        let e = self.extent();
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

impl Scene {
    /// Loads a glTF 2.0 file (`.gltf` or `.glb`). Its camera renders 256×256 until
    /// `set_resolution` says otherwise (`Renderer` sets the resolution of each render).
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        Scene::load_sized(path.as_ref(), 256, 256)
    }

    /// Loads a glTF 2.0 file (`.gltf` or `.glb`) for rendering at the given resolution.
    pub fn load_sized(path: &Path, width: u32, height: u32) -> Result<Scene> {
        Scene::load_with(path, width, height, &LoadOptions::default())
    }

    /// Loads a glTF 2.0 file as `options` say (a material variant, a time in its animations)
    /// for rendering at the given resolution.
    pub fn load_with(path: &Path, width: u32, height: u32, options: &LoadOptions) -> Result<Scene> {
        check_resolution(width, height)?;
        options.check()?;
        gltf_loader::load(path, width, height, options)
    }

    /// Renders at `width` × `height` from now on: a camera that frames the scene (the file has
    /// none) is framed again for the new aspect ratio, as a load at that size would.
    pub fn set_resolution(&mut self, width: u32, height: u32) -> Result<()> {
        check_resolution(width, height)?;
        self.camera = match self.framed {
            Some(bounds) => Camera::framing(bounds, width, height),
            None => Camera {
                width,
                height,
                ..self.camera
            },
        };
        Ok(())
    }

    /// Replaces the environment with a constant one of `radiance` (zero removes it), keeping
    /// the area emitters.
    pub fn set_environment_radiance(&mut self, radiance: Vec3) -> Result<()> {
        if !radiance.is_finite() || radiance.min_element() < 0.0 {
            return Err(Error::Settings(format!(
                "environment radiance {radiance} is not a non-negative colour"
            )));
        }
        let environment = (radiance.max_element() > 0.0).then(|| Environment::constant(radiance));
        self.replace_environment(environment)
    }

    /// Replaces the environment with `map`, keeping the area emitters.
    pub fn set_environment_map(&mut self, map: EnvironmentMap) -> Result<()> {
        let environment = Environment::of_map(map);
        self.replace_environment(Some(environment))
    }

    fn replace_environment(&mut self, environment: Option<Environment>) -> Result<()> {
        let triangles = std::mem::take(&mut self.emitters.triangles);
        let punctual = std::mem::take(&mut self.emitters.punctual);
        let bounds = self.bounds();
        self.emitters = Emitters::new(
            triangles,
            punctual,
            environment,
            self.triangles.len(),
            bounds,
        );
        self.warnings
            .retain(|w| w.kind != WarningKind::DefaultLighting);
        if self.emitters.is_empty() {
            return Err(Error::Settings(
                "with no environment the scene has nothing that emits light".into(),
            ));
        }
        Ok(())
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Bounds of all vertex positions.
    pub fn bounds(&self) -> Bounds {
        let mut b = Bounds::EMPTY;
        for p in &self.positions {
            b.grow(*p);
        }
        b
    }

    /// World-space positions of triangle `tri`'s three vertices.
    pub fn vertices(&self, tri: u32) -> [Vec3; 3] {
        // Indexed one by one: `array::map` with a closure is not always inlined, and this is on
        // every emitter sample.
        let [a, b, c] = self.triangles[tri as usize];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Unnormalised geometric normal: its direction is the front side, its length twice the area.
    pub fn geometric_normal(&self, tri: u32) -> Vec3 {
        let [a, b, c] = self.vertices(tri);
        (b - a).cross(c - a)
    }

    /// The material of triangle `tri`.
    pub fn material_of(&self, tri: u32) -> &Material {
        &self.materials[self.triangle_material[tri as usize] as usize]
    }

    /// Some material is cut out or blended by its alpha (`AlphaMode`).
    pub fn has_alpha(&self) -> bool {
        self.materials
            .iter()
            .any(|m| m.alpha_mode != AlphaMode::Opaque)
    }

    /// Some texture reads TEXCOORD_1.
    pub fn uses_uv1(&self) -> bool {
        !self.uvs1.is_empty()
    }

    /// Both texture coordinate sets at barycentrics (b1, b2) of a triangle.
    pub fn tex_coords(&self, tri: u32, b1: f32, b2: f32) -> TexCoords {
        self.tex_coords_at(self.vertex_indices(tri), b1, b2)
    }

    #[inline]
    fn vertex_indices(&self, tri: u32) -> [usize; 3] {
        let [a, b, c] = self.triangles[tri as usize];
        [a as usize, b as usize, c as usize]
    }

    #[inline]
    fn tex_coords_at(&self, [i0, i1, i2]: [usize; 3], b1: f32, b2: f32) -> TexCoords {
        let b0 = 1.0 - b1 - b2;
        let uv0 = b0 * self.uvs[i0] + b1 * self.uvs[i1] + b2 * self.uvs[i2];
        if !self.uses_uv1() {
            return [uv0, Vec2::ZERO];
        }
        [
            uv0,
            b0 * self.uvs1[i0] + b1 * self.uvs1[i1] + b2 * self.uvs1[i2],
        ]
    }

    /// The texel `r` reads at texture coordinates `uv`: linear rgb and alpha.
    pub fn texel(&self, r: &TextureRef, uv: TexCoords) -> Vec4 {
        self.textures[r.texture as usize].sample(r.uv(uv))
    }

    /// Shading attributes at barycentrics (b1, b2) of a triangle.
    pub fn interpolate(&self, tri: u32, b1: f32, b2: f32) -> SurfaceAttributes {
        let [i0, i1, i2] = self.vertex_indices(tri);
        let b0 = 1.0 - b1 - b2;
        let p = b0 * self.positions[i0] + b1 * self.positions[i1] + b2 * self.positions[i2];
        let n = b0 * self.normals[i0] + b1 * self.normals[i1] + b2 * self.normals[i2];
        let uv = self.tex_coords_at([i0, i1, i2], b1, b2);
        let color = b0 * self.colors[i0] + b1 * self.colors[i1] + b2 * self.colors[i2];
        let n = n.normalize_or_zero();
        let m = self.material_of(tri);
        let tangent = || b0 * self.tangents[i0] + b1 * self.tangents[i1] + b2 * self.tangents[i2];
        let mapped = |r: &TextureRef, scale: f32| {
            normal_mapped(n, tangent(), self.texel(r, uv).truncate(), scale)
        };
        let shading_normal = m
            .normal_texture
            .as_ref()
            .map_or(n, |r| mapped(r, m.normal_scale));
        let coat_normal = m
            .coat_normal_texture()
            .map(|r| mapped(&r, m.extensions.clearcoat_normal_scale));
        SurfaceAttributes {
            position: p,
            shading_normal,
            coat_normal,
            uv,
            color: color.truncate(),
        }
    }

    /// The base colour's alpha at barycentrics (b1, b2) of a triangle: factor × texture × COLOR_0.
    pub fn alpha(&self, tri: u32, b1: f32, b2: f32) -> f32 {
        let m = self.material_of(tri);
        let [i0, i1, i2] = self.vertex_indices(tri);
        let b0 = 1.0 - b1 - b2;
        let mut alpha = m.base_alpha
            * (b0 * self.colors[i0].w + b1 * self.colors[i1].w + b2 * self.colors[i2].w);
        if let Some(r) = &m.base_color_texture {
            alpha *= self.texel(r, self.tex_coords(tri, b1, b2)).w;
        }
        alpha
    }

    /// Whether a ray passes triangle `tri` at barycentrics (b1, b2): cut out (MASK), or not
    /// stopped by the blend's random choice `coin` in [0, 1) (BLEND).
    pub fn passes(&self, tri: u32, b1: f32, b2: f32, coin: f32) -> bool {
        match self.material_of(tri).alpha_mode {
            AlphaMode::Opaque => false,
            AlphaMode::Mask(cutoff) => self.alpha(tri, b1, b2) < cutoff,
            AlphaMode::Blend => coin >= self.alpha(tri, b1, b2),
        }
    }

    /// The BSDF of a triangle at a point, hit from its front or back: base colour = factor ×
    /// texture × vertex colour; metallic, roughness and transmission = factors × their texture.
    pub fn bsdf(&self, tri: u32, attrs: &SurfaceAttributes, front: bool) -> Bsdf {
        let m = self.material_of(tri);
        let mut base = m.base_color * attrs.color;
        if let Some(r) = &m.base_color_texture {
            base *= self.texel(r, attrs.uv).truncate();
        }
        let mr = match &m.metallic_roughness_texture {
            Some(r) => self.texel(r, attrs.uv).truncate(),
            None => Vec3::ONE,
        };
        let tr = m
            .transmission_texture
            .as_ref()
            .map_or(1.0, |r| self.texel(r, attrs.uv).x);
        let mut bsdf = m.bsdf(base, mr, tr, front);
        let ext = &m.extensions;
        if m.extended() {
            let read =
                |r: &Option<TextureRef>| r.as_ref().map_or(Vec4::ONE, |r| self.texel(r, attrs.uv));
            if !bsdf.lambertian {
                let s = read(&ext.specular_texture).w;
                let c = read(&ext.specular_color_texture).truncate();
                (bsdf.specular_f0, bsdf.specular_f90) = ext.specular_fresnel(m.ior, s, c);
            }
            if ext.layered() {
                bsdf.layers = ext.layers(read);
            }
        }
        bsdf
    }

    /// Radiance leaving area emitter `emitter` (unit normal `n`) towards `w`, at texture
    /// coordinates `uv`.
    pub fn emitted(&self, emitter: u32, n: Vec3, w: Vec3, uv: TexCoords) -> Vec3 {
        let le = self.emitters.radiance(emitter, n, w);
        match &self.emitters.triangles[emitter as usize].texture {
            Some(r) if le != Vec3::ZERO => le * self.texel(r, uv).truncate(),
            _ => le,
        }
    }

    /// Chooses an emitter point (`Emitters::sample`).
    pub fn sample_emitter(&self, u: [f32; 3]) -> EmitterSample {
        self.emitters.sample(
            u,
            |t| self.vertices(t),
            |t, b1, b2| self.tex_coords(t, b1, b2),
        )
    }
}

/// The shading normal that a tangent-space normal texel (linear, [0, 1]) gives about normal `n`
/// with tangent `t` (w: the bitangent's handedness): (2 texel − 1) with x, y scaled by `scale`,
/// in the frame (t, cross(n, t) w, n). `n` itself where the frame or the texel is degenerate.
pub fn normal_mapped(n: Vec3, t: Vec4, texel: Vec3, scale: f32) -> Vec3 {
    let tangent = (t.truncate() - n * n.dot(t.truncate())).normalize_or_zero();
    let m = 2.0 * texel - Vec3::ONE;
    let m = Vec3::new(m.x * scale, m.y * scale, m.z);
    if tangent == Vec3::ZERO || n == Vec3::ZERO || m.length_squared() < 1e-6 || !m.is_finite() {
        return n;
    }
    let bitangent = n.cross(tangent) * if t.w < 0.0 { -1.0 } else { 1.0 };
    (tangent * m.x + bitangent * m.y + n * m.z).normalize_or(n)
}

/// Attributes of a surface point, interpolated at barycentrics: `Scene::interpolate`.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceAttributes {
    /// World-space position.
    pub position: Vec3,
    /// Unit shading normal (interpolated, and normal-mapped where the material says).
    pub shading_normal: Vec3,
    /// The clearcoat's own unit normal (the interpolated normal mapped by the coat's normal
    /// texture), where the material has one; the tracer flips it with `shading_normal`.
    pub coat_normal: Option<Vec3>,
    /// Both sets of texture coordinates.
    pub uv: TexCoords,
    /// COLOR_0's rgb.
    pub color: Vec3,
}

/// An image size has pixels, and at most `MAX_PIXELS`.
fn check_resolution(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::Settings(format!(
            "image size {width}x{height} (width x height) has no pixels"
        )));
    }
    if width as u64 * height as u64 > MAX_PIXELS {
        return Err(Error::Settings(format!(
            "image size {width}x{height} is more than {MAX_PIXELS} pixels"
        )));
    }
    Ok(())
}
