//! `pathwave info SCENE.gltf`: what a glTF file holds and how pathwave reads it, as JSON:
//! variants, materials, extensions (used, required, supported), animations, skins, cameras,
//! and the triangles and warnings of its load.

use anyhow::{Context, Result};
use pathwave::scene::gltf_loader::SUPPORTED_EXTENSIONS;
use pathwave::scene::Scene;
use serde_json::{json, Value};
use std::path::Path;

/// The description of the glTF file at `path`. Read from its JSON without following indices
/// (a file pathwave refuses is still described); the load's outcome is `triangles` and
/// `warnings`, or `error`.
pub fn describe(path: &Path) -> Result<Value> {
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes)
        .with_context(|| format!("{}: cannot read glTF", path.display()))?;
    let root = gltf.document.as_json();
    let names = |n: &Option<String>| n.clone().map_or(Value::Null, Value::from);
    let variants: Vec<&str> = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_materials_variants.as_ref())
        .map(|v| v.variants.iter().map(|v| v.name.as_str()).collect())
        .unwrap_or_default();
    let extensions: Vec<Value> = root
        .extensions_used
        .iter()
        .map(|e| {
            json!({
                "name": e,
                "required": root.extensions_required.contains(e),
                "supported": SUPPORTED_EXTENSIONS.contains(&e.as_str()),
            })
        })
        .collect();
    let cameras: Vec<Value> = root
        .cameras
        .iter()
        .map(|c| {
            let kind = match c.type_ {
                gltf::json::validation::Checked::Valid(t) => format!("{t:?}").to_lowercase(),
                gltf::json::validation::Checked::Invalid => "invalid".into(),
            };
            json!({ "name": names(&c.name), "type": kind })
        })
        .collect();
    let mut info = json!({
        "file": path.display().to_string(),
        "variants": variants,
        "materials": root.materials.iter().map(|m| names(&m.name)).collect::<Vec<_>>(),
        "extensions": extensions,
        "animations": animations(root),
        "skins": root.skins.len(),
        "cameras": cameras,
    });
    match Scene::load_sized(path, 64, 64) {
        Ok(scene) => {
            info["triangles"] = scene.triangle_count().into();
            info["warnings"] = serde_json::to_value(&scene.warnings)?;
        }
        Err(e) => info["error"] = e.to_string().into(),
    }
    Ok(info)
}

/// Each animation's name and duration: the largest `max` of its samplers' input accessors
/// (the spec requires it), null where none gives one.
fn animations(root: &gltf::json::Root) -> Vec<Value> {
    root.animations
        .iter()
        .map(|a| {
            let duration = a
                .samplers
                .iter()
                .filter_map(|s| root.accessors.get(s.input.value()))
                .filter_map(|acc| acc.max.as_ref()?.get(0)?.as_f64())
                .reduce(f64::max);
            json!({
                "name": a.name.clone().map_or(Value::Null, Value::from),
                "duration_s": duration,
            })
        })
        .collect()
}
