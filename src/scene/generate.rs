//! Scenes made by code for the benches: the Cornell box holding a smooth sphere of a chosen
//! number of triangles (the scene-size and error-per-second benches).

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// A UV sphere of about `n` triangles (radius 0.35, in the middle of the box): positions,
/// normals and indices, counter-clockwise seen from outside.
fn sphere(n: u32) -> (Vec<f32>, Vec<f32>, Vec<u32>) {
    let rings = ((n as f64 / 4.0).sqrt().round() as u32).max(4);
    let segments = 2 * rings;
    let (mut pos, mut nor, mut idx) = (Vec::new(), Vec::new(), Vec::<u32>::new());
    let (center, radius) = ([0.0f32, -0.35, 0.0], 0.35f32);
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            let d = [
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ];
            pos.extend((0..3).map(|k| center[k] + radius * d[k]));
            nor.extend(d);
        }
    }
    for i in 0..rings {
        for j in 0..segments {
            let a = i * (segments + 1) + j;
            let b = a + segments + 1;
            idx.extend([a, a + 1, b, a + 1, b + 1, b]);
        }
    }
    (pos, nor, idx)
}

/// Writes the Cornell box of `cornell` (a .gltf with its .bin beside it) with a smooth UV
/// sphere of about `n` triangles (radius 0.35, in the middle of the box, albedo 0.8) as
/// `dir/sphere_N.gltf` and `dir/sphere_N.bin`, and returns the .gltf's path.
pub fn cornell_with_sphere(cornell: &Path, dir: &Path, n: u32) -> Result<PathBuf> {
    let read = |p: &Path| {
        std::fs::read(p).map_err(|cause| Error::Io {
            path: p.to_path_buf(),
            cause,
        })
    };
    let bad = |message: String| Error::Gltf {
        path: cornell.to_path_buf(),
        message,
    };
    let mut gltf: serde_json::Value =
        serde_json::from_slice(&read(cornell)?).map_err(|e| bad(e.to_string()))?;
    let mut bin = read(&cornell.with_extension("bin"))?;
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let (pos, nor, idx) = sphere(n);
    let mut view = |bytes: &[u8]| {
        let o = bin.len();
        bin.extend_from_slice(bytes);
        serde_json::json!({"buffer": 0, "byteOffset": o, "byteLength": bytes.len()})
    };
    let new_views = [
        view(bytemuck::cast_slice(&pos)),
        view(bytemuck::cast_slice(&nor)),
        view(bytemuck::cast_slice(&idx)),
    ];
    let (lo, hi) = ([-0.35f32, -0.7, -0.35], [0.35f32, 0.0, 0.35]);
    let vertices = pos.len() / 3;
    let array = |g: &mut serde_json::Value, key: &str| -> Result<Vec<serde_json::Value>> {
        match g[key].take() {
            serde_json::Value::Array(a) => Ok(a),
            _ => Err(bad(format!("no \"{key}\" array"))),
        }
    };
    let mut views = array(&mut gltf, "bufferViews")?;
    let first_view = views.len();
    views.extend(new_views);
    let mut accessors = array(&mut gltf, "accessors")?;
    let first = accessors.len();
    accessors.extend([
        serde_json::json!({"bufferView": first_view, "componentType": 5126,
            "count": vertices, "type": "VEC3", "min": lo, "max": hi}),
        serde_json::json!({"bufferView": first_view + 1, "componentType": 5126,
            "count": vertices, "type": "VEC3"}),
        serde_json::json!({"bufferView": first_view + 2, "componentType": 5125,
            "count": idx.len(), "type": "SCALAR"}),
    ]);
    let mut materials = array(&mut gltf, "materials")?;
    materials.push(serde_json::json!({"name": "sphere", "pbrMetallicRoughness":
        {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}));
    let mut meshes = array(&mut gltf, "meshes")?;
    meshes.push(
        serde_json::json!({"name": "sphere", "primitives": [{"attributes":
        {"POSITION": first, "NORMAL": first + 1}, "indices": first + 2,
        "material": materials.len() - 1}]}),
    );
    let mut nodes = array(&mut gltf, "nodes")?;
    nodes.push(serde_json::json!({"name": "sphere", "mesh": meshes.len() - 1}));
    let node = nodes.len() - 1;
    gltf["bufferViews"] = views.into();
    gltf["accessors"] = accessors.into();
    gltf["materials"] = materials.into();
    gltf["meshes"] = meshes.into();
    gltf["nodes"] = nodes.into();
    match gltf["scenes"][0]["nodes"].as_array_mut() {
        Some(roots) => roots.push(node.into()),
        None => return Err(bad("no scene 0 with nodes".into())),
    }
    let name = format!("sphere_{n}");
    gltf["buffers"][0] = serde_json::json!({"uri": format!("{name}.bin"), "byteLength": bin.len()});
    let write = |p: PathBuf, bytes: &[u8]| {
        crate::io::write_atomically(&p, bytes)?;
        Ok::<PathBuf, Error>(p)
    };
    write(dir.join(format!("{name}.bin")), &bin)?;
    let json = serde_json::to_vec(&gltf).map_err(|e| bad(e.to_string()))?;
    write(dir.join(format!("{name}.gltf")), &json)
}
