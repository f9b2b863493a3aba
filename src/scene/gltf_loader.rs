//! glTF 2.0 loading: the whole node hierarchy flattened into world-space triangles.
//!
//! Supported: indexed and non-indexed triangles (and strips and fans), node transforms, the first
//! perspective camera, `pbrMetallicRoughness` (factors and textures on TEXCOORD_0 or _1, with
//! `KHR_texture_transform`), vertex colours (RGBA), `alphaMode` and `alphaCutoff`,
//! `emissiveFactor` × `KHR_materials_emissive_strength` × `emissiveTexture`,
//! `KHR_materials_transmission` (and its texture) / `_ior` / `_volume` (with attenuation),
//! normal textures (with TANGENT, or tangents generated from the texture coordinates),
//! `doubleSided`, `KHR_lights_punctual` (radiometric; `range` ignored), `KHR_mesh_quantization`,
//! node animations, skins and morph targets at `LoadOptions::time`, `KHR_materials_variants`
//! (`LoadOptions::variant`), the material extensions `KHR_materials_specular`,
//! `_clearcoat`, `_sheen` and `_iridescence` (`material_extensions`), and compressed buffer
//! views (`EXT_meshopt_compression`, decoded by `meshopt`). Everything else the file uses is
//! named in a warning (`extensions` says what of the extensions); nothing is dropped silently.
//!
//! This module reads the file, its buffers, nodes, cameras and lights; `meshopt` decodes the
//! compressed views; `materials`, `textures`, `primitive`, `morph`, `skin` and `animation` read
//! what their names say.

mod animation;
mod extensions;
mod material_extensions;
mod materials;
mod meshopt;
mod morph;
mod primitive;
mod skin;
mod textures;
mod variants;

use super::emitters::{EmitterTriangle, Emitters};
use super::environment::Environment;
use super::punctual::{PunctualKind, PunctualLight};
use super::{Bounds, Camera, LoadOptions, Scene, TextureRef};
use super::{Warning, WarningKind};
use crate::{Error, Result};
use glam::{Mat4, Vec3};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use textures::TextureKey;

/// Extensions whose meaning the loader implements.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_materials_emissive_strength",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
    "KHR_texture_transform",
    "KHR_lights_punctual",
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_iridescence",
    "KHR_mesh_quantization",
    "KHR_materials_variants",
    "EXT_meshopt_compression",
];

/// Deeper than this, a node hierarchy is taken as a cycle.
const MAX_NODE_DEPTH: usize = 256;

struct Loader<'a> {
    path: &'a Path,
    /// The variant and the time to load.
    options: &'a LoadOptions,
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
    /// Decoded textures by image, sRGB (colour textures are, data ones linear) and wrap modes:
    /// textures that share an image and a sampler's wrapping share the decode.
    decoded: BTreeMap<TextureKey, Option<u32>>,
    /// The nodes' transforms and morph weights at `options.time`.
    pose: animation::Pose,
    /// The file uses `KHR_mesh_quantization`: vertex attributes may be integers.
    quantized: bool,
    /// The material of each primitive the chosen variant maps (`KHR_materials_variants`).
    variant_materials: BTreeMap<variants::PrimitiveId, u32>,
}

/// Loads the glTF or GLB file at `path` into a `Scene` for a `width` × `height` image, with the
/// variant and at the time `options` name.
pub fn load(path: &Path, width: u32, height: u32, options: &LoadOptions) -> Result<Scene> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let gltf_err = |message: String| Error::Gltf {
        path: path.to_path_buf(),
        message,
    };
    let root = json_value(&bytes);
    check_version(root.as_ref()).map_err(gltf_err)?;
    if let Some(root) = &root {
        extensions::check_required(root, SUPPORTED_EXTENSIONS).map_err(gltf_err)?;
    }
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
    let unread = meshopt::unread_buffers(document.as_json()).map_err(gltf_err)?;
    let mut buffers = load_buffers(&document, path, &mut blob, &unread).map_err(gltf_err)?;
    // Compressed views get their decoded bytes before any accessor reads them.
    let document = meshopt::decode_views(document, &mut buffers).map_err(gltf_err)?;
    let mut loader = Loader {
        path,
        options,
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
        decoded: BTreeMap::new(),
        pose: animation::Pose::default(),
        quantized: document
            .extensions_used()
            .any(|e| e == "KHR_mesh_quantization"),
        variant_materials: BTreeMap::new(),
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
    loader.choose_variant(&document)?;
    loader.load_materials(&document)?;
    loader.pose = loader.evaluate_animations(&document)?;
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

/// The data of every buffer of `document` (from files beside `path`, data URIs or the GLB's
/// `blob`); a buffer shorter than its byteLength is an error. A buffer `unread` marks (only
/// compressed views' fallback: `meshopt::unread_buffers`) is left empty, unread.
fn load_buffers(
    document: &gltf::Document,
    path: &Path,
    blob: &mut Option<Vec<u8>>,
    unread: &[bool],
) -> std::result::Result<Vec<gltf::buffer::Data>, String> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        if unread.get(buffer.index()) == Some(&true) {
            // The GLB's BIN chunk stays the first such buffer's, read or not.
            if let gltf::buffer::Source::Bin = buffer.source() {
                blob.take();
            }
            buffers.push(gltf::buffer::Data(Vec::new()));
            continue;
        }
        let name = match buffer.source() {
            gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => {
                format!("buffer {} ('{uri}')", buffer.index())
            }
            _ => format!("buffer {}", buffer.index()),
        };
        let data = gltf::buffer::Data::from_source_and_blob(buffer.source(), path.parent(), blob)
            .map_err(|e| format!("{name}: cannot load its data: {e}"))?;
        if data.len() < buffer.length() {
            return Err(format!(
                "{name}: holds {} bytes but declares byteLength {}",
                data.len(),
                buffer.length()
            ));
        }
        buffers.push(data);
    }
    Ok(buffers)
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

/// The file's JSON (a .gltf, or a .glb's first chunk), where it can be read; a file whose JSON
/// cannot be read is left to the parser's errors.
fn json_value(bytes: &[u8]) -> Option<serde_json::Value> {
    let json = match bytes.strip_prefix(b"glTF") {
        Some(_) if bytes.len() >= 20 => {
            let length = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
            &bytes[20..bytes.len().min(20 + length)]
        }
        Some(_) => return None,
        None => bytes,
    };
    serde_json::from_slice(json).ok()
}

/// Refuses a file that is not glTF 2.x (its `asset.version`, and `asset.minVersion` where
/// given), before the parser meets a layout it does not know.
fn check_version(value: Option<&serde_json::Value>) -> std::result::Result<(), String> {
    let Some(value) = value else { return Ok(()) };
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

/// gltf's own messages already name the JSON line and column or the invalid element.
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

    /// The extensions the file uses that pathwave ignores.
    fn warn_ignored(&mut self, document: &gltf::Document) {
        for ext in document.extensions_used() {
            if SUPPORTED_EXTENSIONS.contains(&ext) {
                continue;
            }
            if let Some((kind, message)) = extensions::ignored(ext) {
                self.warn(kind, message);
            }
        }
    }

    /// The variant `options` names: which material each primitive it maps takes. A name the
    /// file has no variant of is a bad setting (naming the file); a bad mapping, a bad file.
    fn choose_variant(&mut self, document: &gltf::Document) -> Result<()> {
        use variants::VariantError;
        self.variant_materials = variants::variant_materials(
            document,
            self.options.variant.as_deref(),
        )
        .map_err(|e| match e {
            VariantError::Unknown(m) => Error::Settings(format!("{}: {m}", self.path.display())),
            VariantError::Invalid(m) => self.err(m),
        })?;
        Ok(())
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
        // The node's transform at the time (animated or the file's).
        let local = self.pose.local(node);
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
            let weights = self.morph_weights(node, &mesh);
            for prim in mesh.primitives() {
                self.add_primitive(node, &mesh, &prim, (world, &weights))?;
            }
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
