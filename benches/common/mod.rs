//! What the benches share: the generated scenes.

use std::path::{Path, PathBuf};

/// Writes the Cornell box with a smooth UV sphere of about `n` triangles (radius 0.35, in the
/// middle of the box, albedo 0.8) as `dir/sphere_N.gltf`.
pub fn sphere_scene(dir: &Path, n: u32) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut gltf: serde_json::Value =
        serde_json::from_slice(&std::fs::read(root.join("cornell.gltf")).unwrap()).unwrap();
    let mut bin = std::fs::read(root.join("cornell.bin")).unwrap();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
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
            // Counter-clockwise seen from outside.
            idx.extend([a, a + 1, b, a + 1, b + 1, b]);
        }
    }
    let offset = |bin: &Vec<u8>| bin.len();
    let view = |bin: &mut Vec<u8>, bytes: &[u8]| {
        let o = offset(bin);
        bin.extend_from_slice(bytes);
        serde_json::json!({"buffer": 0, "byteOffset": o, "byteLength": bytes.len()})
    };
    let views = gltf["bufferViews"].as_array_mut().unwrap();
    let first_view = views.len();
    let (lo, hi) = (
        [center[0] - radius, center[1] - radius, center[2] - radius],
        [center[0] + radius, center[1] + radius, center[2] + radius],
    );
    views.push(view(&mut bin, bytemuck::cast_slice(&pos)));
    views.push(view(&mut bin, bytemuck::cast_slice(&nor)));
    views.push(view(&mut bin, bytemuck::cast_slice(&idx)));
    let accessors = gltf["accessors"].as_array_mut().unwrap();
    let first_accessor = accessors.len();
    let vertices = pos.len() / 3;
    accessors.push(
        serde_json::json!({"bufferView": first_view, "componentType": 5126,
        "count": vertices, "type": "VEC3", "min": lo, "max": hi}),
    );
    accessors.push(
        serde_json::json!({"bufferView": first_view + 1, "componentType": 5126,
        "count": vertices, "type": "VEC3"}),
    );
    accessors.push(
        serde_json::json!({"bufferView": first_view + 2, "componentType": 5125,
        "count": idx.len(), "type": "SCALAR"}),
    );
    let materials = gltf["materials"].as_array_mut().unwrap();
    materials.push(serde_json::json!({"name": "sphere", "pbrMetallicRoughness":
        {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}));
    let material = materials.len() - 1;
    let meshes = gltf["meshes"].as_array_mut().unwrap();
    meshes.push(
        serde_json::json!({"name": "sphere", "primitives": [{"attributes":
        {"POSITION": first_accessor, "NORMAL": first_accessor + 1},
        "indices": first_accessor + 2, "material": material}]}),
    );
    let mesh = meshes.len() - 1;
    let nodes = gltf["nodes"].as_array_mut().unwrap();
    nodes.push(serde_json::json!({"name": "sphere", "mesh": mesh}));
    let node = nodes.len() - 1;
    gltf["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(node.into());
    let name = format!("sphere_{n}");
    gltf["buffers"][0] = serde_json::json!({"uri": format!("{name}.bin"), "byteLength": bin.len()});
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    path
}
