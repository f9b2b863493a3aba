//! What the loader says of the extensions it does not implement: a required one refuses the
//! file, saying what it needs and what to do; a used one is named in a warning that says what
//! is read instead.
//!
//! Mesh compression: looked for in December 2026 (crates.io, `cargo info`):
//! - `EXT_meshopt_compression` is decoded (`super::meshopt`), with `meshopt` 0.7.0
//!   (gwihlidal/meshopt-rs): it binds the C++ meshoptimizer 1.3, vendored and built with cc
//!   (17 s of the build on the 2 idle cores here, Debian 12's g++ 12), follows upstream, and
//!   has the extension's three codecs (ATTRIBUTES, TRIANGLES, INDICES) and four filters
//!   (NONE, OCTAHEDRAL, QUATERNION, EXPONENTIAL). `meshopt-rs` 0.1.2 (yzsolt) is pure
//!   Rust with the codecs and filters, but at meshoptimizer 0.15's level and without a release
//!   since 2022-11: not well kept.
//! - `KHR_draco_mesh_compression` is not: `draco_decoder` 0.0.31 ("wip", builds Google's C++
//!   Draco with cmake) and `draco-rs` 0.1.3 (C++ bindings, cmake); no pure Rust decoder. A file
//!   that requires it is refused with the tools that decompress it; one that only uses it (with
//!   fallback data) reads the fallback.

use crate::scene::WarningKind;

/// Extensions that hold metadata (authorship, licences), which no image shows.
const METADATA: &[&str] = &["KHR_xmp", "KHR_xmp_json_ld"];

/// Texture extensions whose images pathwave cannot decode, and what those images are.
const TEXTURE_FORMATS: &[(&str, &str)] = &[
    ("KHR_texture_basisu", "KTX2 (Basis Universal)"),
    ("EXT_texture_webp", "WebP"),
    ("EXT_texture_avif", "AVIF"),
];

/// Mesh compression pathwave has no decoder for.
const MESH_COMPRESSION: &[&str] = &["KHR_draco_mesh_compression"];

/// How to get a file pathwave reads from a Draco-compressed one (gltfpack reads no Draco:
/// zeux/meshoptimizer#286).
const DECOMPRESS: &str = "decompress it first, for example with glTF Transform \
                          (gltf-transform.dev) or gltf-pipeline";

/// Refuses a file whose `extensionsRequired` (in its JSON `root`) names one outside
/// `supported`, before the parser meets data it cannot read (a texture whose only image is in
/// an extension has no `source`). The message says why each is needed and what to do.
pub(super) fn check_required(
    root: &serde_json::Value,
    supported: &[&str],
) -> std::result::Result<(), String> {
    let Some(required) = root["extensionsRequired"].as_array() else {
        return Ok(());
    };
    let mut reasons = Vec::new();
    for name in required.iter().filter_map(|e| e.as_str()) {
        if supported.contains(&name) {
            continue;
        }
        let needs = format!("the file requires {name} (extensionsRequired)");
        if let Some((_, format)) = TEXTURE_FORMATS.iter().find(|(e, _)| *e == name) {
            reasons.push(format!(
                "{needs} for the {format} images of {}, which pathwave cannot decode; convert \
                 them to PNG or JPEG (for example with glTF Transform)",
                textures_using(root, name)
            ));
        } else if MESH_COMPRESSION.contains(&name) {
            reasons.push(format!(
                "{needs}: its meshes are compressed, and pathwave has no decoder for \
                 {name}; {DECOMPRESS}"
            ));
        } else {
            reasons.push(format!("{needs}, which pathwave does not support"));
        }
    }
    if reasons.is_empty() {
        Ok(())
    } else {
        Err(reasons.join("; "))
    }
}

/// "texture 0", "textures 1, 4": the textures of `root` with an image in extension `name`.
fn textures_using(root: &serde_json::Value, name: &str) -> String {
    let list: Vec<String> = root["textures"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
        .filter(|(_, t)| t["extensions"].get(name).is_some())
        .map(|(i, _)| i.to_string())
        .collect();
    match list.len() {
        0 => "no texture (yet it is required)".into(),
        1 => format!("texture {}", list[0]),
        _ => format!("textures {}", list.join(", ")),
    }
}

/// The warning for extension `name`, which the file uses (and does not require) and pathwave
/// does not implement; None for a texture format, which each texture names
/// (`texture_fallback`).
pub(super) fn ignored(name: &str) -> Option<(WarningKind, String)> {
    if METADATA.contains(&name) {
        return Some((
            WarningKind::UnusedData,
            format!(
                "extension {name} holds metadata, which does not change the image; it is ignored"
            ),
        ));
    }
    if TEXTURE_FORMATS.iter().any(|(e, _)| *e == name) {
        return None;
    }
    if MESH_COMPRESSION.contains(&name) {
        return Some((
            WarningKind::IgnoredExtension,
            format!(
                "extension {name} is not supported (pathwave has no decoder for it); the file's \
                 uncompressed fallback data is read"
            ),
        ));
    }
    Some((
        WarningKind::IgnoredExtension,
        format!("extension {name} is not supported; it is ignored"),
    ))
}

/// Why texture `tex` reads its `source` image instead of the one in a texture extension
/// pathwave cannot decode, if it does.
pub(super) fn texture_fallback(tex: &gltf::Texture) -> Option<String> {
    let (name, format) = TEXTURE_FORMATS
        .iter()
        .find(|(e, _)| tex.extension_value(e).is_some())?;
    Some(format!(
        "its {name} image ({format}) cannot be decoded; its fallback image {} is used",
        tex.source().index()
    ))
}
