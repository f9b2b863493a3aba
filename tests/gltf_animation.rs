//! glTF node animation, skins, morph targets and `KHR_mesh_quantization`, on small files made
//! here (each checked against a value computed by hand), then on the shared corpus's Fox,
//! CesiumMan and quantised Avocado.

mod common;

use glam::{Mat4, Quat, Vec3};
use pathwave::render::Integrator;
use pathwave::scene::{LoadOptions, Scene};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use tempfile::TempDir;

// ---------------------------------------------------------------------------------------------
// Building small glTF files
// ---------------------------------------------------------------------------------------------

/// A buffer, its views and accessors, built up one accessor at a time.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    /// An accessor over `bytes` (elements `stride` bytes apart where given); returns its index.
    fn raw(&mut self, bytes: &[u8], component: u32, ty: &str, count: usize, extra: Value) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let start = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut view = json!({"buffer": 0, "byteOffset": start, "byteLength": bytes.len()});
        if let Some(stride) = extra.get("byteStride") {
            view["byteStride"] = stride.clone();
        }
        self.views.push(view);
        let mut acc = json!({"bufferView": self.views.len() - 1, "componentType": component,
                             "count": count, "type": ty});
        if let Some(n) = extra.get("normalized") {
            acc["normalized"] = n.clone();
        }
        for key in ["min", "max"] {
            if let Some(v) = extra.get(key) {
                acc[key] = v.clone();
            }
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// A float accessor of `ty` (SCALAR, VEC3, ...) holding `values`.
    fn floats(&mut self, values: &[f32], ty: &str) -> usize {
        let per = match ty {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => 16,
        };
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let extra = if ty == "VEC3" && per == 3 {
            // POSITION needs min and max.
            let mut min = [f32::MAX; 3];
            let mut max = [f32::MIN; 3];
            for v in values.chunks(3) {
                for i in 0..3 {
                    min[i] = min[i].min(v[i]);
                    max[i] = max[i].max(v[i]);
                }
            }
            json!({"min": min, "max": max})
        } else {
            json!({})
        };
        self.raw(&bytes, 5126, ty, values.len() / per, extra)
    }

    /// The complete document: `doc`'s nodes, meshes, skins and animations, with the buffer.
    fn finish(self, mut doc: Value) -> Value {
        doc["asset"] = json!({"version": "2.0", "generator": "pathwave tests/gltf_animation.rs"});
        doc["accessors"] = json!(self.accessors);
        doc["bufferViews"] = json!(self.views);
        doc["buffers"] = json!([{
            "byteLength": self.bin.len(),
            "uri": format!("data:application/octet-stream;base64,{}", common::base64(&self.bin))
        }]);
        if doc.get("scenes").is_none() {
            doc["scenes"] = json!([{"nodes": [0]}]);
            doc["scene"] = json!(0);
        }
        doc
    }
}

const TRIANGLE: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

/// Writes `doc` and loads it at `time`.
fn load_at(doc: &Value, time: f32) -> Scene {
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("scene.gltf");
    std::fs::write(&path, serde_json::to_string(doc).unwrap()).unwrap();
    let options = LoadOptions {
        time,
        ..Default::default()
    };
    let scene = Scene::load_with(&path, 16, 16, &options).unwrap_or_else(|e| panic!("{e}"));
    for w in &scene.warnings {
        assert!(!w.contains("not supported"), "an unexpected warning: {w}");
    }
    scene
}

/// A triangle at node 0 whose `path` (translation, rotation, scale) one sampler animates.
fn animated_triangle(path: &str, interpolation: &str, times: &[f32], values: &[f32]) -> Value {
    let mut b = Builder::default();
    let position = b.floats(&TRIANGLE, "VEC3");
    let input = b.floats(times, "SCALAR");
    let ty = if path == "rotation" { "VEC4" } else { "VEC3" };
    let output = b.floats(values, ty);
    b.finish(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position}}]}],
        "animations": [{
            "channels": [{"sampler": 0, "target": {"node": 0, "path": path}}],
            "samplers": [{"input": input, "output": output, "interpolation": interpolation}]
        }]
    }))
}

fn assert_close(what: &str, got: Vec3, want: Vec3) {
    assert!(
        (got - want).abs().max_element() < 1e-5,
        "{what}: got {got}, want {want}"
    );
}

/// The scene has a vertex at `p` (within 1e-5).
fn assert_has_vertex(what: &str, scene: &Scene, p: Vec3) {
    assert!(
        scene
            .positions
            .iter()
            .any(|q| (*q - p).abs().max_element() < 1e-5),
        "{what}: no vertex at {p}; vertices {:?}",
        scene.positions
    );
}

// ---------------------------------------------------------------------------------------------
// Node animation
// ---------------------------------------------------------------------------------------------

#[test]
fn linear_translation_moves_the_triangle_to_the_interpolated_place() {
    let doc = animated_triangle(
        "translation",
        "LINEAR",
        &[1.0, 3.0],
        &[0., 0., 0., 4., 2., 0.],
    );
    // t = 1.5: a quarter of the way, (1, 0.5, 0).
    let b = load_at(&doc, 1.5).bounds();
    assert_close("min at 1.5 s", b.min, Vec3::new(1.0, 0.5, 0.0));
    assert_close("max at 1.5 s", b.max, Vec3::new(2.0, 1.5, 0.0));
    // Before the first key and after the last, the value is held.
    assert_close("min at 0 s", load_at(&doc, 0.0).bounds().min, Vec3::ZERO);
    assert_close(
        "min at 9 s",
        load_at(&doc, 9.0).bounds().min,
        Vec3::new(4.0, 2.0, 0.0),
    );
}

#[test]
fn step_holds_each_key_until_the_next() {
    let values = [0., 0., 0., 2., 0., 0., 5., 0., 0.];
    let doc = animated_triangle("translation", "STEP", &[0.0, 1.0, 2.0], &values);
    for (t, x) in [
        (0.0, 0.0),
        (0.99, 0.0),
        (1.0, 2.0),
        (1.5, 2.0),
        (2.0, 5.0),
        (7.0, 5.0),
    ] {
        let min = load_at(&doc, t).bounds().min;
        assert_close(&format!("STEP at {t} s"), min, Vec3::new(x, 0.0, 0.0));
    }
}

#[test]
fn cubic_spline_matches_the_hermite_value_by_hand() {
    // Keys at 0 s and 2 s, x only: key 0 value 0, out-tangent 1; key 1 in-tangent −1, value 4.
    // At t = 0.5: s = 0.25, Δt = 2, and p = (s³−2s²+s)·Δt·1 + (−2s³+3s²)·4 + (s³−s²)·Δt·(−1)
    // = 0.140625·2 + 0.15625·4 + 0.046875·2 = 0.28125 + 0.625 + 0.09375 = 1.0.
    let values = [
        9., 9., 9., 0., 0., 0., 1., 0., 0., // key 0: in-tangent (unused), value, out-tangent
        -1., 0., 0., 4., 0., 0., 9., 9., 9., // key 1: in-tangent, value, out-tangent (unused)
    ];
    let doc = animated_triangle("translation", "CUBICSPLINE", &[0.0, 2.0], &values);
    assert_close("t = 0.5", load_at(&doc, 0.5).bounds().min, Vec3::X);
    assert_close("t = 0", load_at(&doc, 0.0).bounds().min, Vec3::ZERO);
    assert_close(
        "t = 2",
        load_at(&doc, 2.0).bounds().min,
        Vec3::new(4.0, 0.0, 0.0),
    );
}

#[test]
fn rotation_slerps_between_unit_quaternions() {
    // From identity to 120° about z over 1 s; at 0.25 s it is 30°.
    let q = Quat::from_rotation_z(120f32.to_radians());
    let doc = animated_triangle(
        "rotation",
        "LINEAR",
        &[0.0, 1.0],
        &[0., 0., 0., 1., q.x, q.y, q.z, q.w],
    );
    let scene = load_at(&doc, 0.25);
    let a = 30f32.to_radians();
    assert_has_vertex(
        "(1, 0, 0) turned 30°",
        &scene,
        Vec3::new(a.cos(), a.sin(), 0.0),
    );
    // A lerp of the quaternions would give 26.3° at a quarter: the slerp is what is checked.
    let lerp_angle = 2.0 * (0.25 * q.z).atan2(0.75 + 0.25 * q.w);
    assert!((lerp_angle.to_degrees() - 30.0).abs() > 1.0);
}

#[test]
fn scale_animation_applies_and_several_animations_of_separate_nodes_all_play() {
    let mut b = Builder::default();
    let position = b.floats(&TRIANGLE, "VEC3");
    let input = b.floats(&[0.0, 1.0], "SCALAR");
    let scale = b.floats(&[1., 1., 1., 3., 3., 3.], "VEC3");
    let lift = b.floats(&[0., 0., 0., 0., 0., 10.], "VEC3");
    let doc = b.finish(json!({
        "scenes": [{"nodes": [0, 1]}], "scene": 0,
        "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [5.0, 0.0, 0.0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position}}]}],
        "animations": [
            {"channels": [{"sampler": 0, "target": {"node": 0, "path": "scale"}}],
             "samplers": [{"input": input, "output": scale}]},
            {"channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}],
             "samplers": [{"input": input, "output": lift}]}
        ]
    }));
    let scene = load_at(&doc, 0.5);
    assert_has_vertex("node 0 scaled 2×", &scene, Vec3::new(2.0, 0.0, 0.0));
    assert_has_vertex("node 1 lifted to z = 5", &scene, Vec3::new(0.0, 0.0, 5.0));
}

#[test]
fn a_second_take_of_the_same_node_is_not_shown_and_says_so() {
    let mut b = Builder::default();
    let position = b.floats(&TRIANGLE, "VEC3");
    let input = b.floats(&[0.0, 1.0], "SCALAR");
    let right = b.floats(&[0., 0., 0., 2., 0., 0.], "VEC3");
    let up = b.floats(&[0., 0., 0., 0., 2., 0.], "VEC3");
    let channel = json!([{"sampler": 0, "target": {"node": 0, "path": "translation"}}]);
    let doc = b.finish(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position}}]}],
        "animations": [
            {"name": "Right", "channels": channel, "samplers": [{"input": input, "output": right}]},
            {"name": "Up", "channels": channel, "samplers": [{"input": input, "output": up}]}
        ]
    }));
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("takes.gltf");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    let options = LoadOptions {
        time: 1.0,
        ..Default::default()
    };
    let scene = Scene::load_with(&path, 16, 16, &options).unwrap();
    assert_close(
        "the first take",
        scene.bounds().min,
        Vec3::new(2.0, 0.0, 0.0),
    );
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("animation 1 'Up'") && w.contains("animation 0 'Right'")),
        "{:?}",
        scene.warnings
    );
}

// ---------------------------------------------------------------------------------------------
// Skins and morph targets
// ---------------------------------------------------------------------------------------------

/// Two joints: node 1 at the origin, its child node 2 at (1, 0, 0) turned by `bend` about z.
/// The triangle (0, 1, 0), (1.5, 0, 0), (2, 0, 0) has weights joint 0; half and half; joint 1.
/// The skinned mesh's node is translated by (10, 0, 0), which skinning ignores.
fn skinned(bend: Quat, inverse_bind: bool) -> Value {
    let mut b = Builder::default();
    let position = b.floats(&[0., 1., 0., 1.5, 0., 0., 2., 0., 0.], "VEC3");
    let joints = b.raw(
        &[0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0],
        5121,
        "VEC4",
        3,
        json!({}),
    );
    let weights = b.floats(&[1., 0., 0., 0., 0.5, 0.5, 0., 0., 1., 0., 0., 0.], "VEC4");
    let ibm: Vec<f32> = [Mat4::IDENTITY, Mat4::from_translation(-Vec3::X)]
        .iter()
        .flat_map(|m| m.to_cols_array())
        .collect();
    let ibm = b.floats(&ibm, "MAT4");
    let mut skin = json!({"joints": [1, 2]});
    if inverse_bind {
        skin["inverseBindMatrices"] = json!(ibm);
    }
    b.finish(json!({
        "scenes": [{"nodes": [0, 1]}], "scene": 0,
        "nodes": [
            {"mesh": 0, "skin": 0, "translation": [10.0, 0.0, 0.0]},
            {"children": [2]},
            {"translation": [1.0, 0.0, 0.0], "rotation": bend.to_array()}
        ],
        "meshes": [{"primitives": [{"attributes": {
            "POSITION": position, "JOINTS_0": joints, "WEIGHTS_0": weights}}]}],
        "skins": [skin]
    }))
}

#[test]
fn a_two_joint_skin_bends_its_vertices_by_their_weights() {
    // In bind pose nothing moves (and the mesh node's translation is ignored).
    let rest = load_at(&skinned(Quat::IDENTITY, true), 0.0);
    for p in [Vec3::Y, Vec3::new(1.5, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0)] {
        assert_has_vertex("bind pose", &rest, p);
    }
    // Joint 1 turned 90° about z at (1, 0, 0): (2, 0, 0) goes to (1, 1, 0); (1.5, 0, 0) to
    // (1, 0.5, 0) by joint 1 and stays by joint 0, so half and half is (1.25, 0.25, 0).
    let bent = load_at(
        &skinned(Quat::from_rotation_z(90f32.to_radians()), true),
        0.0,
    );
    assert_has_vertex("joint 0 only", &bent, Vec3::Y);
    assert_has_vertex("half and half", &bent, Vec3::new(1.25, 0.25, 0.0));
    assert_has_vertex("joint 1 only", &bent, Vec3::new(1.0, 1.0, 0.0));
    // Without inverse bind matrices (identity), joint 1's world transform moves vertex
    // (2, 0, 0) to (1, 2, 0).
    let no_ibm = load_at(
        &skinned(Quat::from_rotation_z(90f32.to_radians()), false),
        0.0,
    );
    assert_has_vertex("identity inverse bind", &no_ibm, Vec3::new(1.0, 2.0, 0.0));
}

#[test]
fn an_animated_joint_moves_the_skin_at_the_time() {
    let mut doc = skinned(Quat::IDENTITY, true);
    let q = Quat::from_rotation_z(90f32.to_radians());
    // Append a rotation animation of joint 1 (node 2): identity at 0 s, 90° at 2 s.
    let mut bin = Vec::new();
    for v in [0f32, 2.0, 0.0, 0.0, 0.0, 1.0, q.x, q.y, q.z, q.w] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let accessors = doc["accessors"].as_array().unwrap().len();
    let views = doc["bufferViews"].as_array().unwrap().len();
    doc["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": bin.len(),
        "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin))}));
    let v = doc["bufferViews"].as_array_mut().unwrap();
    v.push(json!({"buffer": 1, "byteOffset": 0, "byteLength": 8}));
    v.push(json!({"buffer": 1, "byteOffset": 8, "byteLength": 32}));
    let a = doc["accessors"].as_array_mut().unwrap();
    a.push(json!({"bufferView": views, "componentType": 5126, "count": 2, "type": "SCALAR"}));
    a.push(json!({"bufferView": views + 1, "componentType": 5126, "count": 2, "type": "VEC4"}));
    doc["animations"] = json!([{
        "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}],
        "samplers": [{"input": accessors, "output": accessors + 1}]
    }]);
    assert_has_vertex(
        "t = 0: bind pose",
        &load_at(&doc, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
    );
    assert_has_vertex("t = 2: bent", &load_at(&doc, 2.0), Vec3::new(1.0, 1.0, 0.0));
    let s = 45f32.to_radians();
    let half = Vec3::new(1.0 + s.cos(), s.sin(), 0.0);
    assert_has_vertex("t = 1: half way", &load_at(&doc, 1.0), half);
}

/// A triangle with one morph target that lifts every vertex by (0, 0, 2); `weights` on the mesh.
fn morphed(weights: Option<f32>, animated: bool) -> Value {
    let mut b = Builder::default();
    let position = b.floats(&TRIANGLE, "VEC3");
    let lift = b.floats(&[0., 0., 2., 0., 0., 2., 0., 0., 2.], "VEC3");
    let input = b.floats(&[0.0, 1.0], "SCALAR");
    let output = b.floats(&[0.0, 1.0], "SCALAR");
    let mut mesh = json!({"primitives": [{"attributes": {"POSITION": position},
                                          "targets": [{"POSITION": lift}]}]});
    if let Some(w) = weights {
        mesh["weights"] = json!([w]);
    }
    let mut doc = json!({"nodes": [{"mesh": 0}], "meshes": [mesh]});
    if animated {
        doc["animations"] = json!([{
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
            "samplers": [{"input": input, "output": output}]
        }]);
    }
    b.finish(doc)
}

#[test]
fn a_morph_target_at_weight_one_half_moves_half_way() {
    let z = |doc: &Value, t: f32| load_at(doc, t).bounds().min.z;
    assert!((z(&morphed(Some(0.5), false), 0.0) - 1.0).abs() < 1e-6);
    assert!(
        (z(&morphed(None, false), 0.0)).abs() < 1e-6,
        "default weights are 0"
    );
    // Animated weights override the mesh's: 0.25 at 0.25 s.
    assert!((z(&morphed(Some(0.5), true), 0.25) - 0.5).abs() < 1e-6);
}

// ---------------------------------------------------------------------------------------------
// KHR_mesh_quantization
// ---------------------------------------------------------------------------------------------

/// A normal-mapped triangle with NORMAL, TANGENT and TEXCOORD_0 as floats, or quantised:
/// positions as normalised i16 that the node's scale dequantises, normals and tangents as
/// normalised i8, texture coordinates as normalised u16.
fn quantised_twin(quantised: bool) -> Value {
    let mut b = Builder::default();
    let material = json!({"normalTexture": {"index": 0}});
    let (position, normal, tangent, uv, node) = if quantised {
        let i16s = |v: &[i16]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        // Padded to 8 bytes per element: vertex attributes are 4-byte aligned.
        let p = i16s(&[0, 0, 0, 0, 32767, 0, 0, 0, 0, -32767, 16384, 0]);
        let stride = json!({"byteStride": 8, "normalized": true,
                            "min": [0, -32767, 0], "max": [32767, 0, 16384]});
        let position = b.raw(&p, 5122, "VEC3", 3, stride);
        let n: Vec<u8> = [0i8, 0, 127, 0, 0, 0, -127, 0, 0, 0, 127, 0]
            .iter()
            .map(|x| *x as u8)
            .collect();
        let normal = b.raw(
            &n,
            5120,
            "VEC3",
            3,
            json!({"byteStride": 4, "normalized": true}),
        );
        let t: Vec<u8> = [127i8, 0, 0, 127, 127, 0, 0, -127, 0, 127, 0, 127]
            .iter()
            .map(|x| *x as u8)
            .collect();
        let tangent = b.raw(&t, 5120, "VEC4", 3, json!({"normalized": true}));
        let u: Vec<u8> = [0u16, 0, 65535, 0, 0, 32768]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let uv = b.raw(&u, 5123, "VEC2", 3, json!({"normalized": true}));
        (
            position,
            normal,
            tangent,
            uv,
            json!({"mesh": 0, "scale": [2.0, 2.0, 2.0]}),
        )
    } else {
        let position = b.floats(
            &[0., 0., 0., 2., 0., 0., 0., -2., 2. * 16384. / 32767.],
            "VEC3",
        );
        let normal = b.floats(&[0., 0., 1., 0., 0., -1., 0., 0., 1.], "VEC3");
        let tangent = b.floats(&[1., 0., 0., 1., 1., 0., 0., -1., 0., 1., 0., 1.], "VEC4");
        let uv = b.floats(&[0., 0., 1., 0., 0., 32768. / 65535.], "VEC2");
        (position, normal, tangent, uv, json!({"mesh": 0}))
    };
    let mut doc = json!({
        "nodes": [node],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position, "NORMAL": normal,
            "TANGENT": tangent, "TEXCOORD_0": uv}, "material": 0}]}],
        "materials": [material],
        "textures": [{"source": 0}],
        "images": [{"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNk+M9QDwADhgGAWjR9awAAAABJRU5ErkJggg=="}]
    });
    if quantised {
        doc["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
        doc["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    }
    b.finish(doc)
}

#[test]
fn a_quantised_mesh_equals_its_float_twin() {
    let q = load_at(&quantised_twin(true), 0.0);
    let f = load_at(&quantised_twin(false), 0.0);
    assert_eq!(q.positions.len(), f.positions.len());
    assert_eq!(q.triangles, f.triangles);
    for i in 0..q.positions.len() {
        assert_close("position", q.positions[i], f.positions[i]);
        assert_close("normal", q.normals[i], f.normals[i]);
        assert_close(
            "tangent",
            q.tangents[i].truncate(),
            f.tangents[i].truncate(),
        );
        assert_eq!(q.tangents[i].w, f.tangents[i].w);
        assert!((q.uvs[i] - f.uvs[i]).abs().max_element() < 1e-6);
    }
    assert!(
        q.tangents.iter().all(|t| t.w.abs() == 1.0),
        "tangents are read"
    );
    // Normalised i8 −127 is exactly −1 (max(c / 127, −1)).
    assert!(q.normals.iter().any(|n| n.z == -1.0));
}

// ---------------------------------------------------------------------------------------------
// The shared corpus
// ---------------------------------------------------------------------------------------------

/// `../shared/gltf-samples/REL`, or None (and a NOT RUN line) where the corpus is absent.
fn corpus(rel: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/gltf-samples");
    if dir.is_dir() {
        Some(dir.join(rel))
    } else {
        common::skip(
            "corpus test",
            &format!("{} is absent", dir.display()),
            "PATHWAVE_REQUIRE_CORPUS",
        );
        None
    }
}

fn load_corpus(path: &Path, time: f32) -> Scene {
    let options = LoadOptions {
        time,
        ..Default::default()
    };
    let scene = Scene::load_with(path, 32, 32, &options).unwrap_or_else(|e| panic!("{e}"));
    let b = scene.bounds();
    println!(
        "{} at {time} s: {} triangles, bounds {} .. {}",
        path.display(),
        scene.triangle_count(),
        b.min,
        b.max
    );
    for w in &scene.warnings {
        println!("    warning: {w}");
        let w = w.to_lowercase();
        assert!(
            !w.contains("skinning") && !w.contains("animation(s)") && !w.contains("morph"),
            "{}: {w}",
            path.display()
        );
    }
    scene
}

#[test]
fn fox_and_cesium_man_are_posed_at_the_time() {
    let Some(fox) = corpus("Fox/glTF-Binary/Fox.glb") else {
        return;
    };
    let man = corpus("CesiumMan/glTF-Binary/CesiumMan.glb").unwrap();
    for (path, height) in [(&fox, 30.0..200.0), (&man, 1.0..2.0)] {
        let t0 = load_corpus(path, 0.0);
        let t1 = load_corpus(path, 1.0);
        let (b0, b1) = (t0.bounds(), t1.bounds());
        let size0 = b0.max - b0.min;
        let size1 = b1.max - b1.min;
        // A posed figure keeps its size (no joint flung away), and it moves between 0 and 1 s.
        assert!(
            height.contains(&size0.max_element()),
            "{}: size {size0} at 0 s",
            path.display()
        );
        assert!(
            (size1 - size0).abs().max_element() < 0.5 * size0.max_element(),
            "{}: size {size0} at 0 s, {size1} at 1 s",
            path.display()
        );
        let moved = t0
            .positions
            .iter()
            .zip(&t1.positions)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f32::max);
        assert!(
            moved > 0.01 * size0.max_element(),
            "{}: moved {moved}",
            path.display()
        );
        assert!(t1.positions.iter().all(|p| p.is_finite()));
        assert!(t1.normals.iter().all(|n| n.is_finite()));
    }
}

#[test]
fn quantised_avocado_looks_like_the_float_one() {
    let Some(quantised) = corpus("Avocado/glTF-Quantized/Avocado.gltf") else {
        return;
    };
    let plain = corpus("Avocado/glTF/Avocado.gltf").unwrap();
    let q = load_corpus(&quantised, 0.0);
    let f = load_corpus(&plain, 0.0);
    assert_eq!(q.triangle_count(), f.triangle_count());
    let (bq, bf) = (q.bounds(), f.bounds());
    let size = (bf.max - bf.min).max_element();
    assert!(
        (bq.min - bf.min).abs().max_element() < 1e-3 * size
            && (bq.max - bf.max).abs().max_element() < 1e-3 * size,
        "bounds {bq:?} against {bf:?}"
    );
    let mq = common::render(&q, Integrator::Path, 16, 4, 1).mean();
    let mf = common::render(&f, Integrator::Path, 16, 4, 1).mean();
    println!("Avocado render means: quantised {mq:.5}, float {mf:.5}");
    assert!((mq / mf - 1.0).abs() < 0.03, "means {mq} and {mf}");
}
