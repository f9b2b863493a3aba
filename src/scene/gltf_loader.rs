//! glTF 2.0 loading: the whole node hierarchy flattened into world-space triangles.
//!
//! Supported: indexed and non-indexed triangles (and strips and fans), node transforms, the first
//! perspective camera, `pbrMetallicRoughness` (factors and textures on TEXCOORD_0 or _1, with
//! `KHR_texture_transform`), vertex colours (RGBA), `alphaMode` and `alphaCutoff`,
//! `emissiveFactor` × `KHR_materials_emissive_strength` × `emissiveTexture`,
//! `KHR_materials_transmission` (and its texture) / `_ior` / `_volume` (with attenuation),
//! normal textures (with TANGENT, or tangents generated from the texture coordinates),
//! `doubleSided`, `KHR_lights_punctual` (radiometric; `range` ignored). Everything else the file
//! uses is named in a warning; nothing is dropped silently.

use super::emitters::{EmitterTriangle, Emitters};
use super::environment::Environment;
use super::punctual::{PunctualKind, PunctualLight};
use super::{AlphaMode, Bounds, Camera, Material, Scene, Texture, TextureRef, WrapMode};
use super::{Warning, WarningKind};
use crate::{Error, Result};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use gltf::mesh::Mode;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Extensions whose meaning the loader implements.
const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_materials_emissive_strength",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
    "KHR_texture_transform",
    "KHR_lights_punctual",
];

/// A decoded texture's identity: image, sRGB, wrap_s, wrap_t (GL enums).
type TextureKey = (usize, bool, u32, u32);

/// Deeper than this, a node hierarchy is taken as a cycle.
const MAX_NODE_DEPTH: usize = 256;

struct Loader<'a> {
    path: &'a Path,
    buffers: Vec<gltf::buffer::Data>,
    scene: Scene,
    warnings: BTreeSet<Warning>,
    degenerate: usize,
    camera: Option<Camera>,
    width: u32,
    height: u32,
    /// Some texture reads TEXCOORD_1: every vertex gets one.
    uses_uv1: bool,
    punctual: Vec<PunctualLight>,
    /// Why each image cannot be read, where its JSON says so (the gltf crate would panic).
    unusable_images: Vec<Option<&'static str>>,
}

/// Loads the glTF or GLB file at `path` into a `Scene` for a `width` × `height` image.
pub fn load(path: &Path, width: u32, height: u32) -> Result<Scene> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let gltf_err = |message: String| Error::Gltf {
        path: path.to_path_buf(),
        message,
    };
    check_version(&bytes).map_err(gltf_err)?;
    check_position_accessors(&bytes).map_err(gltf_err)?;
    let gltf::Gltf { document, mut blob } = match gltf::Gltf::from_slice(&bytes) {
        // The gltf crate refuses required extensions it does not itself know, among them
        // KHR_materials_volume, which pathwave reads: where nothing else is wrong, read the file
        // again and let pathwave's own check of extensionsRequired (below) decide.
        Err(gltf::Error::Validation(list))
            if list.iter().all(|(path, e)| {
                required_extension(path, e).is_some_and(|x| SUPPORTED_EXTENSIONS.contains(&x))
            }) =>
        {
            gltf::Gltf::from_slice_without_validation(&bytes)
                .map_err(|e| gltf_err(describe_gltf_error(&e)))?
        }
        other => other.map_err(|e| gltf_err(describe_gltf_error(&e)))?,
    };
    let base = path.parent();
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let name = match buffer.source() {
            gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => {
                format!("buffer {} ('{uri}')", buffer.index())
            }
            _ => format!("buffer {}", buffer.index()),
        };
        let data = gltf::buffer::Data::from_source_and_blob(buffer.source(), base, &mut blob)
            .map_err(|e| gltf_err(format!("{name}: cannot load its data: {e}")))?;
        if data.len() < buffer.length() {
            return Err(gltf_err(format!(
                "{name}: holds {} bytes but declares byteLength {}",
                data.len(),
                buffer.length()
            )));
        }
        buffers.push(data);
    }
    let mut loader = Loader {
        path,
        buffers,
        scene: Scene::default(),
        warnings: BTreeSet::new(),
        degenerate: 0,
        camera: None,
        width,
        height,
        uses_uv1: false,
        punctual: Vec::new(),
        unusable_images: document
            .as_json()
            .images
            .iter()
            .map(|i| match (&i.buffer_view, &i.uri, &i.mime_type) {
                (None, None, _) => Some("it has neither a uri nor a bufferView"),
                (Some(_), _, None) => Some("it is in a bufferView without a mimeType"),
                _ => None,
            })
            .collect(),
    };
    // The spec: a loader must refuse a file that requires an extension it does not support.
    let required: Vec<&str> = document
        .extensions_required()
        .filter(|e| !SUPPORTED_EXTENSIONS.contains(e))
        .collect();
    if !required.is_empty() {
        return Err(gltf_err(format!(
            "the file requires {} (extensionsRequired), which pathwave does not support",
            required.join(", ")
        )));
    }
    loader.warn_ignored(&document);
    loader.load_materials(&document)?;
    let gscene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .ok_or_else(|| gltf_err("the file contains no scene".into()))?;
    loader.scene.name = gscene
        .name()
        .map(str::to_owned)
        .or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_default();
    for node in gscene.nodes() {
        loader.visit(&node, Mat4::IDENTITY, 0)?;
    }
    loader.finish()
}

/// gltf-json 1.4's validation indexes the POSITION accessor before checking the index, so an
/// out-of-range one would panic there: check it first.
fn check_position_accessors(bytes: &[u8]) -> std::result::Result<(), String> {
    let json: std::borrow::Cow<[u8]> = if bytes.starts_with(b"glTF") {
        match gltf::binary::Glb::from_slice(bytes) {
            Ok(glb) => glb.json,
            Err(_) => return Ok(()), // gltf reports a malformed container itself
        }
    } else {
        bytes.into()
    };
    let Ok(root) = gltf::json::Root::from_slice(&json) else {
        return Ok(()); // gltf reports malformed JSON itself, with line and column
    };
    let count = root.accessors.len();
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &prim.attributes {
                if index.value() >= count {
                    let name = match semantic {
                        gltf::json::validation::Checked::Valid(s) => s.to_string(),
                        gltf::json::validation::Checked::Invalid => "?".into(),
                    };
                    return Err(format!(
                        "invalid glTF: meshes[{mi}].primitives[{pi}].attributes[\"{name}\"]: Index out of bounds ({} of {count} accessors)",
                        index.value()
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The extension a validation error says is required and unknown to the gltf crate.
fn required_extension<'p>(
    path: &'p gltf::json::Path,
    e: &gltf::json::validation::Error,
) -> Option<&'p str> {
    // The path reads `extensionsRequired[i] = "NAME"`.
    let p = path.as_str();
    if !p.starts_with("extensionsRequired[") || *e != gltf::json::validation::Error::Unsupported {
        return None;
    }
    p.split('"').nth(1)
}

/// gltf's own messages already name the JSON line and column or the invalid element.
/// Refuses a file that is not glTF 2.x (its `asset.version`, and `asset.minVersion` where
/// given), before the parser meets a layout it does not know. Read from the JSON (of a .gltf,
/// or a .glb's first chunk); a file whose JSON cannot be read is left to the parser's errors.
fn check_version(bytes: &[u8]) -> std::result::Result<(), String> {
    let json = match bytes.strip_prefix(b"glTF") {
        Some(_) if bytes.len() >= 20 => {
            let length = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
            &bytes[20..bytes.len().min(20 + length)]
        }
        Some(_) => return Ok(()),
        None => bytes,
    };
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(json) else {
        return Ok(());
    };
    let asset = &value["asset"];
    let major = |v: &str| {
        v.split('.')
            .next()
            .and_then(|m| m.trim().parse::<u32>().ok())
    };
    let version = match &asset["version"] {
        serde_json::Value::String(v) => v.clone(),
        serde_json::Value::Null => return Ok(()), // the parser names the missing field
        other => other.to_string(),
    };
    if major(&version) != Some(2) {
        return Err(format!(
            "asset.version is {version:?}: pathwave reads glTF 2.x only (convert a glTF 1.0 \
             file to 2.0 first, for example with gltf-pipeline)"
        ));
    }
    if let Some(min) = asset["minVersion"].as_str() {
        if min.trim() != "2.0" {
            return Err(format!(
                "asset.minVersion is {min:?}: the file needs more than glTF 2.0, which \
                 pathwave reads"
            ));
        }
    }
    Ok(())
}

fn describe_gltf_error(e: &gltf::Error) -> String {
    match e {
        gltf::Error::Deserialize(d) => format!("malformed glTF JSON: {d}"),
        gltf::Error::Validation(list) => {
            let items: Vec<String> = list
                .iter()
                .map(|(path, err)| match required_extension(path, err) {
                    Some(x) => format!(
                        "the file requires {x} (extensionsRequired), which pathwave does not support"
                    ),
                    None => format!("{}: {err}", path.as_str()),
                })
                .collect();
            format!("invalid glTF: {}", items.join("; "))
        }
        other => format!("cannot read glTF: {other}"),
    }
}

impl Loader<'_> {
    fn err(&self, message: String) -> Error {
        Error::Gltf {
            path: self.path.to_path_buf(),
            message,
        }
    }

    fn load_materials(&mut self, doc: &gltf::Document) -> Result<()> {
        // Decoded textures by image, sRGB (colour textures are, data ones linear) and wrap
        // modes: textures that share an image and a sampler's wrapping share the decode.
        let mut slots: BTreeMap<TextureKey, Option<u32>> = BTreeMap::new();
        for (mi, m) in doc.materials().enumerate() {
            let name = m
                .name()
                .map(|n| format!("material {mi} '{n}'"))
                .unwrap_or(format!("material {mi}"));
            let pbr = m.pbr_metallic_roughness();
            let bc = pbr.base_color_factor();
            let mut material = Material {
                name: name.clone(),
                base_color: Vec3::new(bc[0], bc[1], bc[2]),
                metallic: self.unit_factor(&name, "metallicFactor", pbr.metallic_factor()),
                roughness: self.unit_factor(&name, "roughnessFactor", pbr.roughness_factor()),
                emission: Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0),
                double_sided: m.double_sided(),
                ..Material::default()
            };
            let mut texture = |loader: &mut Self,
                               info: Option<gltf::texture::Info>,
                               what: &str,
                               srgb: bool|
             -> Result<Option<TextureRef>> {
                let Some(info) = info else { return Ok(None) };
                let (transform, set) = match info.texture_transform() {
                    Some(t) => (
                        TextureRef::transform_of(t.offset(), t.rotation(), t.scale()),
                        t.tex_coord().unwrap_or(info.tex_coord()),
                    ),
                    None => (TextureRef::IDENTITY, info.tex_coord()),
                };
                loader.texture_ref(
                    &mut slots,
                    &name,
                    what,
                    &info.texture(),
                    srgb,
                    set,
                    transform,
                )
            };
            material.base_color_texture =
                texture(self, pbr.base_color_texture(), "base colour", true)?;
            material.metallic_roughness_texture = texture(
                self,
                pbr.metallic_roughness_texture(),
                "metallic-roughness",
                false,
            )?;
            material.emissive_texture = texture(self, m.emissive_texture(), "emissive", true)?;
            if let Some(t) = m.transmission() {
                material.transmission_texture =
                    texture(self, t.transmission_texture(), "transmission", false)?;
            }
            if let Some(nt) = m.normal_texture() {
                // The crate reads KHR_texture_transform on texture infos only: here it is JSON.
                let (transform, set) = match nt.extension_value("KHR_texture_transform") {
                    Some(v) => transform_from_json(v, nt.tex_coord()),
                    None => (TextureRef::IDENTITY, nt.tex_coord()),
                };
                let slot = self.texture_ref(
                    &mut slots,
                    &name,
                    "normal",
                    &nt.texture(),
                    false,
                    set,
                    transform,
                )?;
                material.normal_texture = slot;
                material.normal_scale = nt.scale();
                if let Some(r) = slot {
                    let t = &self.scene.textures[r.texture as usize];
                    let zero = (0..t.texels.len())
                        .filter(|&i| (2.0 * t.texel(i).truncate() - Vec3::ONE).length() < 1e-3)
                        .count();
                    if zero > 0 {
                        self.warn(WarningKind::InvalidValue, format!(
                            "{name}: {zero} texels of its normal texture decode to zero-length normals; the interpolated normal is used there"
                        ));
                    }
                }
            }
            if let Some(t) = m.transmission() {
                material.transmission =
                    self.unit_factor(&name, "transmissionFactor", t.transmission_factor());
            }
            if let Some(ior) = m.ior() {
                if ior.is_finite() && ior > 0.0 {
                    material.ior = ior;
                } else {
                    self.warn(
                        WarningKind::InvalidValue,
                        format!("{name}: ior {ior} is not a positive number; using 1.5"),
                    );
                }
            }
            if let Some(v) = m.volume() {
                self.read_volume(&name, &v, &mut material);
            }
            if material.transmission > 0.0 && material.thin_walled && material.roughness > 0.0 {
                self.warn(WarningKind::UnsupportedFeature, format!(
                    "{name}: rough thin-walled transmission is not supported yet; it is rendered smooth (add KHR_materials_volume for a rough solid)"
                ));
            }
            if m.occlusion_texture().is_some() {
                self.warn(
                    WarningKind::UnsupportedFeature,
                    format!(
                        "{name}: occlusion textures are ignored (a path tracer computes occlusion)"
                    ),
                );
            }
            material.base_alpha = self.unit_factor(&name, "baseColorFactor alpha", bc[3]);
            material.alpha_mode = match m.alpha_mode() {
                gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
                gltf::material::AlphaMode::Blend => AlphaMode::Blend,
                gltf::material::AlphaMode::Mask => {
                    let cutoff = m.alpha_cutoff().unwrap_or(0.5);
                    if cutoff.is_finite() && cutoff >= 0.0 {
                        AlphaMode::Mask(cutoff)
                    } else {
                        self.warn(
                            WarningKind::InvalidValue,
                            format!(
                            "{name}: alphaCutoff {cutoff} is not a non-negative number; using 0.5"
                        ),
                        );
                        AlphaMode::Mask(0.5)
                    }
                }
            };
            let c = material.base_color.to_array();
            let e = material.emission.to_array();
            if c.iter().chain(e.iter()).any(|x| !x.is_finite() || *x < 0.0) {
                return Err(self.err(format!(
                    "{name}: base colour or emission is negative or not a number"
                )));
            }
            self.scene.materials.push(material);
        }
        // The default material of primitives without one.
        self.scene.materials.push(Material::default());
        Ok(())
    }

    /// Warns of the first TANGENT whose w is not ±1 (its sign is used).
    fn check_tangent_signs(&mut self, label: &str, tangents: Option<&[Vec4]>) {
        let Some(t) = tangents else { return };
        if let Some(i) = t.iter().position(|t| t.w.abs() != 1.0 || !t.is_finite()) {
            self.warn(
                WarningKind::InvalidValue,
                format!(
                    "{label}: TANGENT {i} is {:?}, whose w is not ±1; its sign is used",
                    t[i]
                ),
            );
        }
    }

    /// The extensions and animations the file uses that pathwave ignores.
    fn warn_ignored(&mut self, document: &gltf::Document) {
        for ext in document.extensions_used() {
            if !SUPPORTED_EXTENSIONS.contains(&ext) {
                self.warn(
                    WarningKind::IgnoredExtension,
                    format!("extension {ext} is not supported; it is ignored"),
                );
            }
        }
        let animations = document.animations().count();
        if animations > 0 {
            self.warn(
                WarningKind::UnsupportedFeature,
                format!("{animations} animation(s) are not supported; the scene is rendered in its rest pose"),
            );
        }
    }

    /// KHR_materials_volume: thin-walled or a solid, and its Beer-Lambert absorption.
    fn read_volume(&mut self, name: &str, v: &gltf::material::Volume, material: &mut Material) {
        // A thickness of 0 (or NaN) is thin-walled.
        material.thin_walled = v.thickness_factor().is_nan() || v.thickness_factor() <= 0.0;
        let (distance, color) = (v.attenuation_distance(), v.attenuation_color());
        if distance.is_finite() {
            if distance <= 0.0 {
                self.warn(
                    WarningKind::InvalidValue,
                    format!(
                    "{name}: attenuationDistance {distance} is not positive; the volume is clear"
                ),
                );
            } else if !color.iter().all(|c| c.is_finite() && *c >= 0.0) {
                self.warn(
                    WarningKind::InvalidValue,
                    format!(
                        "{name}: attenuationColor {color:?} is not a colour; the volume is clear"
                    ),
                );
            } else {
                // A colour of 0 absorbs everything: a finite coefficient that does.
                let c = Vec3::from(color).clamp(Vec3::splat(1e-30), Vec3::ONE);
                material.absorption = Vec3::from(c.to_array().map(|x| -x.ln() / distance));
                let c = Vec3::from(color);
                if c.max_element() > 1.0 {
                    self.warn(
                        WarningKind::InvalidValue,
                        format!(
                        "{name}: attenuationColor {color:?} is outside [0, 1]; using it clamped"
                    ),
                    );
                }
            }
        }
    }

    /// A factor the spec bounds to [0, 1]: clamped (NaN read as 0), with a warning.
    fn unit_factor(&mut self, material: &str, what: &str, value: f32) -> f32 {
        if (0.0..=1.0).contains(&value) {
            return value;
        }
        let clamped = if value.is_nan() {
            0.0
        } else {
            value.clamp(0.0, 1.0)
        };
        self.warn(
            WarningKind::InvalidValue,
            format!("{material}: {what} {value} is outside [0, 1]; using {clamped}"),
        );
        clamped
    }

    /// A material's reference to glTF texture `tex` through texture coordinates `set` and
    /// `transform`, decoding the image the first time it is used with this `srgb` (`slots`); a
    /// set other than 0 and 1 is a warning, and so is an image it cannot read.
    #[allow(clippy::too_many_arguments)]
    fn texture_ref(
        &mut self,
        slots: &mut BTreeMap<TextureKey, Option<u32>>,
        material: &str,
        what: &str,
        tex: &gltf::Texture,
        srgb: bool,
        set: u32,
        transform: [[f32; 3]; 2],
    ) -> Result<Option<TextureRef>> {
        if set > 1 {
            self.warn(WarningKind::InvalidValue, format!(
                "{material}: {what} texture uses TEXCOORD_{set}; only TEXCOORD_0 and TEXCOORD_1 are supported, the texture is ignored"
            ));
            return Ok(None);
        }
        if !transform.iter().flatten().all(|x| x.is_finite()) {
            self.warn(
                WarningKind::InvalidValue,
                format!(
                "{material}: {what} texture's KHR_texture_transform is not finite; it is ignored"
            ),
            );
            return Ok(None);
        }
        let sampler = tex.sampler();
        let key = (
            tex.source().index(),
            srgb,
            sampler.wrap_s().as_gl_enum(),
            sampler.wrap_t().as_gl_enum(),
        );
        let slot = match slots.get(&key) {
            Some(slot) => *slot,
            None => {
                let slot = self.load_texture(tex, srgb, what)?;
                slots.insert(key, slot);
                slot
            }
        };
        self.uses_uv1 |= slot.is_some() && set == 1;
        Ok(slot.map(|texture| TextureRef {
            texture,
            uv_set: set,
            transform,
        }))
    }

    /// Reads a texture's image as RGBA8 (`srgb`: its rgb is sRGB-encoded, a colour); an image
    /// it cannot read is a warning.
    fn load_texture(&mut self, tex: &gltf::Texture, srgb: bool, what: &str) -> Result<Option<u32>> {
        let label = format!("texture {} (image {})", tex.index(), tex.source().index());
        if let Some(Some(why)) = self.unusable_images.get(tex.source().index()) {
            self.warn(
                WarningKind::TextureFallback,
                format!("{label}: cannot read the image ({why}); the {what} factor is used alone"),
            );
            return Ok(None);
        }
        let data = match gltf::image::Data::from_source(
            tex.source().source(),
            self.path.parent(),
            &self.buffers,
        ) {
            Ok(d) => d,
            Err(e) => {
                self.warn(
                    WarningKind::TextureFallback,
                    format!(
                        "{label}: cannot read the image ({e}); the {what} factor is used alone"
                    ),
                );
                return Ok(None);
            }
        };
        if data.width == 0 || data.height == 0 {
            return Err(self.err(format!(
                "{label}: image has zero size ({}x{})",
                data.width, data.height
            )));
        }
        use gltf::image::Format as F;
        let (channels, bytes_per_channel) = match data.format {
            F::R8 => (1, 1),
            F::R8G8 => (2, 1),
            F::R8G8B8 => (3, 1),
            F::R8G8B8A8 => (4, 1),
            F::R16 => (1, 2),
            F::R16G16 => (2, 2),
            F::R16G16B16 => (3, 2),
            F::R16G16B16A16 => (4, 2),
            other => {
                self.warn(WarningKind::TextureFallback, format!(
                    "{label}: pixel format {other:?} is not supported; the {what} factor is used alone"
                ));
                return Ok(None);
            }
        };
        let stride = channels * bytes_per_channel;
        let texel_count = (data.width * data.height) as usize;
        if data.pixels.len() < texel_count * stride {
            return Err(self.err(format!("{label}: image data is truncated")));
        }
        // 16-bit channels keep their high byte: the texel store is RGBA8 on both backends.
        let byte = |px: &[u8], c: usize| -> u8 {
            if bytes_per_channel == 1 {
                px[c]
            } else {
                let v = u16::from_le_bytes([px[2 * c], px[2 * c + 1]]);
                ((v as u32 * 255 + 32767) / 65535) as u8
            }
        };
        let texels = data
            .pixels
            .chunks_exact(stride)
            .take(texel_count)
            .map(|px| match channels {
                // Grey, and grey with alpha.
                1 => [byte(px, 0), byte(px, 0), byte(px, 0), 255],
                2 => [byte(px, 0), byte(px, 0), byte(px, 0), byte(px, 1)],
                3 => [byte(px, 0), byte(px, 1), byte(px, 2), 255],
                _ => [byte(px, 0), byte(px, 1), byte(px, 2), byte(px, 3)],
            })
            .collect();
        let sampler = tex.sampler();
        let wrap = |w: gltf::texture::WrappingMode| match w {
            gltf::texture::WrappingMode::Repeat => WrapMode::Repeat,
            gltf::texture::WrappingMode::MirroredRepeat => WrapMode::MirroredRepeat,
            gltf::texture::WrappingMode::ClampToEdge => WrapMode::ClampToEdge,
        };
        self.scene.textures.push(Texture {
            width: data.width,
            height: data.height,
            texels,
            srgb,
            wrap_s: wrap(sampler.wrap_s()),
            wrap_t: wrap(sampler.wrap_t()),
        });
        Ok(Some(self.scene.textures.len() as u32 - 1))
    }

    fn warn(&mut self, kind: WarningKind, message: String) {
        self.warnings.insert(Warning::new(kind, message));
    }

    fn visit(&mut self, node: &gltf::Node, parent: Mat4, depth: usize) -> Result<()> {
        if depth > MAX_NODE_DEPTH {
            return Err(self.err(format!(
                "node {} is nested more than {MAX_NODE_DEPTH} levels deep (a cycle?)",
                node.index()
            )));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        let world = parent * local;
        if !world.is_finite() {
            return Err(self.err(format!("node {}: transform is not finite", node.index())));
        }
        if let Some(cam) = node.camera() {
            self.take_camera(&cam, node, world);
        }
        if let Some(light) = node.light() {
            self.take_light(&light, node, world)?;
        }
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                self.add_primitive(&mesh, &prim, world)?;
            }
        }
        if node.skin().is_some() {
            self.warn(
                WarningKind::UnsupportedFeature,
                format!(
                    "node {}: skinning is not supported; the mesh is rendered in its bind pose",
                    node.index()
                ),
            );
        }
        for child in node.children() {
            self.visit(&child, world, depth + 1)?;
        }
        Ok(())
    }

    /// A `KHR_lights_punctual` light at its node: radiometric, shining along the node's −Z.
    fn take_light(
        &mut self,
        light: &gltf::khr_lights_punctual::Light,
        node: &gltf::Node,
        world: Mat4,
    ) -> Result<()> {
        use gltf::khr_lights_punctual::Kind;
        let name = match light.name() {
            Some(n) => format!("light {} '{n}' (node {})", light.index(), node.index()),
            None => format!("light {} (node {})", light.index(), node.index()),
        };
        let color = Vec3::from(light.color());
        let intensity = light.intensity();
        if !color.is_finite() || color.min_element() < 0.0 {
            return Err(self.err(format!("{name}: color {color} is negative or not finite")));
        }
        if !intensity.is_finite() || intensity < 0.0 {
            return Err(self.err(format!(
                "{name}: intensity {intensity} is negative or not finite"
            )));
        }
        if light.range().is_some() {
            self.warn(
                WarningKind::UnsupportedFeature,
                format!(
                "{name}: range is ignored (light falls off with the inverse square of distance)"
            ),
            );
        }
        let kind = match light.kind() {
            Kind::Point => PunctualKind::Point,
            Kind::Directional => PunctualKind::Directional,
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let half_pi = std::f32::consts::FRAC_PI_2;
                if !(inner_cone_angle >= 0.0
                    && inner_cone_angle <= outer_cone_angle
                    && outer_cone_angle > 0.0
                    && outer_cone_angle <= half_pi)
                {
                    return Err(self.err(format!(
                        "{name}: a spot needs 0 <= innerConeAngle <= outerConeAngle <= π/2, outerConeAngle > 0; \
                         it has {inner_cone_angle} and {outer_cone_angle}"
                    )));
                }
                PunctualKind::Spot {
                    cos_inner: inner_cone_angle.cos(),
                    cos_outer: outer_cone_angle.cos(),
                }
            }
        };
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z);
        let length = direction.length();
        // A point light needs only its position; spots and directional lights their −Z.
        let aimed = kind != PunctualKind::Point;
        if !position.is_finite() || (aimed && !(length.is_finite() && length > 1e-12)) {
            return Err(self.err(format!(
                "{name}: its node's transform is degenerate (no direction for the light's −Z)"
            )));
        }
        self.punctual.push(PunctualLight {
            name,
            kind,
            position,
            direction: if aimed {
                direction / length
            } else {
                Vec3::NEG_Z
            },
            intensity: color * intensity,
        });
        Ok(())
    }

    fn take_camera(&mut self, cam: &gltf::Camera, node: &gltf::Node, world: Mat4) {
        match cam.projection() {
            gltf::camera::Projection::Perspective(p) => {
                if self.camera.is_some() {
                    return;
                }
                let yfov = p.yfov();
                let camera = Camera::from_node_matrix(world, yfov, self.width, self.height);
                let basis_ok = [camera.position, camera.right, camera.up, camera.forward]
                    .iter()
                    .all(|v| v.is_finite());
                if !(yfov > 0.0 && yfov < std::f32::consts::PI && basis_ok) {
                    self.warn(WarningKind::InvalidValue, format!(
                        "node {}: camera {} has a degenerate transform or a yfov of {yfov} outside (0, π); it is skipped",
                        node.index(),
                        cam.index()
                    ));
                    return;
                }
                self.camera = Some(camera);
            }
            gltf::camera::Projection::Orthographic(_) => self.warn(
                WarningKind::UnsupportedFeature,
                format!(
                    "node {}: orthographic camera {} is not supported yet; it is skipped",
                    node.index(),
                    cam.index()
                ),
            ),
        }
    }

    fn add_primitive(
        &mut self,
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
        world: Mat4,
    ) -> Result<()> {
        let label = match mesh.name() {
            Some(n) => format!("mesh {} '{n}' primitive {}", mesh.index(), prim.index()),
            None => format!("mesh {} primitive {}", mesh.index(), prim.index()),
        };
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            return Err(self.err(format!(
                "{label}: primitive mode {mode:?} is not supported (only triangles)"
            )));
        }
        if prim.morph_targets().next().is_some() {
            self.warn(
                WarningKind::UnsupportedFeature,
                format!("{label}: morph targets are not supported; the base shape is used"),
            );
        }
        // Every accessor is checked before the reader trusts it.
        {
            use super::accessors::{self, COLOR, INDICES, NORMAL, POSITION, TANGENT, TEXCOORD};
            use gltf::Semantic;
            let uses = [
                (prim.get(&Semantic::Positions), &POSITION),
                (prim.get(&Semantic::Normals), &NORMAL),
                (prim.get(&Semantic::Tangents), &TANGENT),
                (prim.get(&Semantic::TexCoords(0)), &TEXCOORD),
                (prim.get(&Semantic::TexCoords(1)), &TEXCOORD),
                (prim.get(&Semantic::Colors(0)), &COLOR),
                (prim.indices(), &INDICES),
            ];
            for (acc, usage) in uses {
                if let Some(acc) = acc {
                    accessors::check(&acc, usage, &self.buffers)
                        .map_err(|m| self.err(format!("{label}: {m}")))?;
                }
            }
        }
        let buffers = &self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| self.err(format!("{label}: has no POSITION attribute")))?
            .map(Vec3::from)
            .collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(format!(
                "{label}: vertex {i} has a position that is not a finite number ({:?})",
                positions[i]
            )));
        }
        let vertex_count = positions.len();
        // Non-finite values are dropped, counted in a warning: a normal or tangent becomes 0
        // (the geometric normal is used), a texture coordinate 0, a colour white.
        let mut dropped: Vec<(&str, usize)> = Vec::new();
        let mut finite = |name: &'static str, v: Vec<Vec4>, fallback: Vec4| -> Vec<Vec4> {
            let bad = v.iter().filter(|x| !x.is_finite()).count();
            if bad == 0 {
                return v;
            }
            dropped.push((name, bad));
            v.into_iter()
                .map(|x| if x.is_finite() { x } else { fallback })
                .collect()
        };
        let normals: Option<Vec<Vec3>> = reader.read_normals().map(|it| {
            let v = it.map(|n| Vec3::from(n).extend(0.0)).collect();
            finite("NORMAL", v, Vec4::ZERO)
                .into_iter()
                .map(Vec4::truncate)
                .collect()
        });
        let mut read_uvs = |set: u32, name: &'static str| -> Option<Vec<Vec2>> {
            reader.read_tex_coords(set).map(|it| {
                let v = it
                    .into_f32()
                    .map(|t| Vec4::new(t[0], t[1], 0.0, 0.0))
                    .collect();
                finite(name, v, Vec4::ZERO)
                    .into_iter()
                    .map(|t| t.truncate().truncate())
                    .collect()
            })
        };
        let uvs = read_uvs(0, "TEXCOORD_0");
        let uvs1 = read_uvs(1, "TEXCOORD_1");
        let colors: Option<Vec<Vec4>> = reader.read_colors(0).map(|it| {
            finite(
                "COLOR_0",
                it.into_rgba_f32().map(Vec4::from).collect(),
                Vec4::ONE,
            )
        });
        let tangents: Option<Vec<Vec4>> = reader
            .read_tangents()
            .map(|it| finite("TANGENT", it.map(Vec4::from).collect(), Vec4::ZERO));

        for (name, len) in [
            ("NORMAL", normals.as_ref().map(Vec::len)),
            ("TANGENT", tangents.as_ref().map(Vec::len)),
            ("TEXCOORD_0", uvs.as_ref().map(Vec::len)),
            ("TEXCOORD_1", uvs1.as_ref().map(Vec::len)),
            ("COLOR_0", colors.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len {
                if len != vertex_count {
                    return Err(self.err(format!(
                        "{label}: {name} has {len} entries but POSITION has {vertex_count}"
                    )));
                }
            }
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(it) => it.into_u32().collect(),
            None => (0..vertex_count as u32).collect(),
        };
        if let Some(bad) = indices.iter().find(|&&i| i as usize >= vertex_count) {
            return Err(self.err(format!(
                "{label}: index {bad} is out of range (the primitive has {vertex_count} vertices)"
            )));
        }
        let triangles = assemble_triangles(mode, &indices);
        for (name, n) in dropped {
            self.warn(
                WarningKind::InvalidValue,
                format!("{label}: {n} {name} values are not finite numbers; they are dropped"),
            );
        }

        // World space. Normals use the inverse transpose; a mirroring transform flips winding.
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        let mirrored = Mat3::from_mat4(world).determinant() < 0.0;
        let material_index = prim
            .material()
            .index()
            .unwrap_or(self.scene.materials.len() - 1) as u32;
        // Tangent frames where a normal texture needs them: TANGENT, or generated from the
        // texture coordinates (below). glTF's bitangent is cross(normal, tangent) · w.
        let normal_texture = self.scene.materials[material_index as usize].normal_texture;
        let normal_mapped = normal_texture.is_some();
        let tangent_of = |i: usize| -> Vec4 {
            match (&tangents, normal_mapped) {
                (Some(t), true) => {
                    let t = t[i];
                    let sign = if t.w < 0.0 { -1.0 } else { 1.0 };
                    let xyz = (Mat3::from_mat4(world) * t.truncate()).normalize_or_zero();
                    xyz.extend(if mirrored { -sign } else { sign })
                }
                _ => Vec4::ZERO,
            }
        };
        if normal_mapped {
            self.check_tangent_signs(&label, tangents.as_deref());
        }
        let first_triangle = self.scene.triangles.len();
        let base = self.scene.positions.len() as u32;
        let world_positions: Vec<Vec3> = positions
            .iter()
            .map(|p| world.transform_point3(*p))
            .collect();
        // Without NORMAL the spec asks for flat normals: each triangle gets vertices of its own.
        let flat = normals.is_none();
        if !flat {
            let n = normals.as_ref().unwrap();
            self.scene.positions.extend_from_slice(&world_positions);
            self.scene
                .normals
                .extend(n.iter().map(|n| (normal_matrix * *n).normalize_or_zero()));
            self.scene.uvs.extend(
                uvs.clone()
                    .unwrap_or_else(|| vec![Vec2::ZERO; vertex_count]),
            );
            if self.uses_uv1 {
                self.scene.uvs1.extend(
                    uvs1.clone()
                        .unwrap_or_else(|| vec![Vec2::ZERO; vertex_count]),
                );
            }
            self.scene.colors.extend(
                colors
                    .clone()
                    .unwrap_or_else(|| vec![Vec4::ONE; vertex_count]),
            );
            self.scene
                .tangents
                .extend((0..vertex_count).map(tangent_of));
        }
        for [a, b, c] in triangles {
            let [a, b, c] = if mirrored { [a, c, b] } else { [a, b, c] };
            let (pa, pb, pc) = (
                world_positions[a as usize],
                world_positions[b as usize],
                world_positions[c as usize],
            );
            let ng = (pb - pa).cross(pc - pa);
            let area2 = ng.length();
            let longest2 = (pb - pa).length_squared().max((pc - pa).length_squared());
            if area2.is_nan() || area2 <= 1e-12 * longest2 {
                self.degenerate += 1;
                continue;
            }
            let tri = if flat {
                let v = self.scene.positions.len() as u32;
                let n = ng / area2;
                for i in [a, b, c] {
                    self.scene.positions.push(world_positions[i as usize]);
                    self.scene.normals.push(n);
                    self.scene
                        .uvs
                        .push(uvs.as_ref().map(|u| u[i as usize]).unwrap_or(Vec2::ZERO));
                    if self.uses_uv1 {
                        self.scene
                            .uvs1
                            .push(uvs1.as_ref().map(|u| u[i as usize]).unwrap_or(Vec2::ZERO));
                    }
                    self.scene
                        .colors
                        .push(colors.as_ref().map(|c| c[i as usize]).unwrap_or(Vec4::ONE));
                    self.scene.tangents.push(tangent_of(i as usize));
                }
                [v, v + 1, v + 2]
            } else {
                [base + a, base + b, base + c]
            };
            self.scene.triangles.push(tri);
            self.scene.triangle_material.push(material_index);
        }
        if let (Some(r), None) = (normal_texture, &tangents) {
            generate_tangents(&mut self.scene, first_triangle, &r);
        }
        Ok(())
    }

    fn finish(mut self) -> Result<Scene> {
        let mut scene = std::mem::take(&mut self.scene);
        if self.degenerate > 0 {
            self.warn(
                WarningKind::DegenerateGeometry,
                format!(
                    "skipped {} degenerate triangles (zero area)",
                    self.degenerate
                ),
            );
        }
        if scene.triangles.is_empty() {
            return Err(self.err("the scene has no triangles to render".into()));
        }
        let bounds: Bounds = scene.bounds();
        scene.camera = match self.camera {
            Some(c) => c,
            None => {
                self.warn(
                    WarningKind::DefaultCamera,
                    "the scene has no perspective camera; using one that frames its bounds".into(),
                );
                self.scene.framed = Some(bounds);
                Camera::framing(bounds, self.width, self.height)
            }
        };
        let mut emissive = Vec::new();
        for (t, &m) in scene.triangle_material.iter().enumerate() {
            let m = &scene.materials[m as usize];
            let mean_radiance = match &m.emissive_texture {
                Some(r) if m.is_emissive() => m.emission * mean_over_triangle(&scene, t as u32, r),
                _ => m.emission,
            };
            if m.is_emissive() {
                let area = 0.5 * scene.geometric_normal(t as u32).length();
                if !area.is_finite() {
                    return Err(self.err(format!(
                        "emissive triangle {t} ({}) is too large: its area overflows",
                        m.name
                    )));
                }
                emissive.push(EmitterTriangle {
                    triangle: t as u32,
                    radiance: m.emission,
                    texture: m.emissive_texture,
                    mean_radiance,
                    area,
                    two_sided: m.double_sided,
                });
            }
        }
        // Triangles whose texture reads black everywhere still emit where a path hits them
        // (`mean_over_triangle`), but only the others light the scene.
        let lit = emissive.iter().any(|e| e.mean_radiance.max_element() > 0.0)
            || self
                .punctual
                .iter()
                .any(|l| l.intensity.max_element() > 0.0);
        let environment = if !lit {
            self.warn(
                WarningKind::DefaultLighting, "the scene has no emitters; lighting it with a uniform white environment (radiance 1)"
                    .into(),
            );
            Some(Environment::constant(Vec3::ONE))
        } else {
            None
        };
        let punctual = std::mem::take(&mut self.punctual);
        scene.emitters = Emitters::new(
            emissive,
            punctual,
            environment,
            scene.triangles.len(),
            bounds,
        );
        if scene.emitters.is_empty() {
            return Err(self.err("the emitters' total power is not a finite number".into()));
        }
        scene.warnings = self.warnings.into_iter().collect();
        Ok(scene)
    }
}

/// Tangents of the vertices of triangles `first..` from their texture coordinates (the
/// per-triangle ∂p/∂u accumulated at each vertex, made orthogonal to its normal; w the
/// handedness of −∂p/∂v). Not MikkTSpace, which the mikktspace crate would give but which is not
/// among the crates this build can fetch: on a smooth mesh with continuous coordinates the two
/// differ little, at UV seams they may.
fn generate_tangents(scene: &mut Scene, first: usize, normal_texture: &TextureRef) {
    let mut dp_du = std::collections::HashMap::<u32, (Vec3, Vec3)>::new();
    // The coordinates the normal texture reads, transform included.
    let uv = |v: usize| {
        let uv1 = if scene.uses_uv1() {
            scene.uvs1[v]
        } else {
            Vec2::ZERO
        };
        normal_texture.uv([scene.uvs[v], uv1])
    };
    for tri in &scene.triangles[first..] {
        let [a, b, c] = tri.map(|i| i as usize);
        let (e1, e2) = (
            scene.positions[b] - scene.positions[a],
            scene.positions[c] - scene.positions[a],
        );
        let (d1, d2) = (uv(b) - uv(a), uv(c) - uv(a));
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-20 || !det.is_finite() {
            continue; // degenerate coordinates: no direction to follow
        }
        let t = (e1 * d2.y - e2 * d1.y) / det;
        let bt = (e2 * d1.x - e1 * d2.x) / det;
        for v in *tri {
            let e = dp_du.entry(v).or_insert((Vec3::ZERO, Vec3::ZERO));
            e.0 += t;
            e.1 += bt;
        }
    }
    for (v, (t, bt)) in dp_du {
        let n = scene.normals[v as usize];
        let mut tangent = (t - n * n.dot(t)).normalize_or_zero();
        if tangent == Vec3::ZERO {
            tangent = crate::sampling::warp::Frame::new(n).t;
        }
        // glTF's texture v runs down the image and its normal textures' +y up it: the bitangent
        // cross(n, t) · w points along −∂p/∂v.
        let w = if n.cross(tangent).dot(bt) > 0.0 {
            -1.0
        } else {
            1.0
        };
        scene.tangents[v as usize] = tangent.extend(w);
    }
}

/// A texture's mean over a triangle's texture coordinates, from a fixed lattice of points (a
/// weight for choosing emitters by power: any positive estimate keeps the estimators unbiased,
/// and a triangle it reads as black is still found by paths that hit it).
fn mean_over_triangle(scene: &Scene, tri: u32, texture: &TextureRef) -> Vec3 {
    const N: u32 = 8;
    let mut sum = Vec3::ZERO;
    let mut count = 0;
    for i in 0..N {
        for j in 0..N - i {
            let b1 = (i as f32 + 1.0 / 3.0) / N as f32;
            let b2 = (j as f32 + 1.0 / 3.0) / N as f32;
            sum += scene
                .texel(texture, scene.tex_coords(tri, b1, b2))
                .truncate();
            count += 1;
        }
    }
    sum / count as f32
}

/// Triangle lists from triangles, strips or fans (strips alternate winding to keep it CCW).
fn assemble_triangles(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (2..idx.len())
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..idx.len())
            .map(|i| [idx[0], idx[i - 1], idx[i]])
            .collect(),
        _ => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}

/// KHR_texture_transform's matrix and texture coordinate set from its JSON (on a normal
/// texture, where the crate does not read it); `set` where it names none.
fn transform_from_json(v: &gltf::json::Value, set: u32) -> ([[f32; 3]; 2], u32) {
    let pair = |key: &str, default: [f32; 2]| -> [f32; 2] {
        match v.get(key).and_then(|a| a.as_array()) {
            Some(a) if a.len() == 2 => [0, 1].map(|i| a[i].as_f64().map_or(f32::NAN, |x| x as f32)),
            Some(_) => [f32::NAN; 2],
            None => default,
        }
    };
    let rotation = v
        .get("rotation")
        .map_or(0.0, |r| r.as_f64().map_or(f32::NAN, |x| x as f32));
    let set = v
        .get("texCoord")
        .and_then(|t| t.as_u64())
        .map_or(set, |t| t.min(u32::MAX as u64) as u32);
    (
        TextureRef::transform_of(pair("offset", [0.0; 2]), rotation, pair("scale", [1.0; 2])),
        set,
    )
}
