//! `EXT_meshopt_compression` (issue 38): scenes of tests/data/scenes compressed here with the
//! `meshopt` crate's encoders load to the uncompressed file's scene and render its image. The
//! lossless codecs (ATTRIBUTES without a filter, TRIANGLES, INDICES) give both bit for bit, as
//! .gltf and .glb, with a fallback buffer that has no data or whose file is missing; the lossy
//! filters (OCTAHEDRAL normals, EXPONENTIAL positions) give them within their quantisation.
//! tests/bad_input.rs has the malformed streams and extension objects.

mod common;

use common::base64;
use pathwave::film::Film;
use pathwave::render::Integrator;
use pathwave::scene::Scene;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const EXT: &str = "EXT_meshopt_compression";

/// How the test compresses one buffer view.
#[derive(Clone, Copy, Debug)]
enum Codec {
    /// ATTRIBUTES, no filter: the bytes as they are.
    Attributes,
    /// TRIANGLES (index data of a triangle list).
    Triangles,
    /// INDICES (any index data).
    Indices,
    /// ATTRIBUTES with the OCTAHEDRAL filter: unit vectors (float VEC3) as `bits`-bit
    /// octahedral coordinates in 8-bit (stride 4) or 16-bit (stride 8) components, normalised.
    Octahedral { bits: i32, stride: usize },
    /// ATTRIBUTES with the EXPONENTIAL filter: floats with `bits`-bit mantissas.
    Exponential { bits: i32 },
}

/// A scene file's JSON and the bytes of its one buffer.
struct Gltf {
    doc: Value,
    bin: Vec<u8>,
}

impl Gltf {
    fn read(rel: &str) -> Gltf {
        let path = common::repo(rel);
        let doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let (_, buffers, _) = gltf::import(&path).unwrap();
        assert_eq!(buffers.len(), 1, "{rel}: the test expects one buffer");
        Gltf {
            doc,
            bin: buffers[0].0.clone(),
        }
    }

    /// The file with its buffer as a data URI.
    fn write(&self, dir: &Path, name: &str) -> PathBuf {
        let mut doc = self.doc.clone();
        doc["buffers"] = json!([{"byteLength": self.bin.len(), "uri": data_uri(&self.bin)}]);
        let path = dir.join(name);
        std::fs::write(&path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
        path
    }
}

fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64(bytes))
}

/// A compressed file: its JSON, buffer 0 the streams (and the views left as they were), buffer
/// 1 the fallback, and the uncompressed file it must load as.
struct Compressed {
    doc: Value,
    streams: Vec<u8>,
    /// The source file, but for the triangles the TRIANGLES codec rotates (it may start a
    /// triangle at another of its corners; the winding stays): their decoded indices.
    reference: Gltf,
}

/// The accessor that reads each buffer view and the use it has ("POSITION", …, "indices").
fn view_uses(doc: &Value) -> BTreeMap<usize, (usize, String)> {
    let mut uses = BTreeMap::new();
    for mesh in doc["meshes"].as_array().unwrap() {
        for prim in mesh["primitives"].as_array().unwrap() {
            let mut accessors: Vec<(usize, String)> = prim["attributes"]
                .as_object()
                .unwrap()
                .iter()
                .map(|(k, v)| (v.as_u64().unwrap() as usize, k.clone()))
                .collect();
            if let Some(i) = prim["indices"].as_u64() {
                accessors.push((i as usize, "indices".into()));
            }
            for (a, semantic) in accessors {
                let acc = &doc["accessors"][a];
                assert_eq!(acc["byteOffset"].as_u64().unwrap_or(0), 0);
                let v = acc["bufferView"].as_u64().unwrap() as usize;
                let old = uses.insert(v, (a, semantic));
                assert!(old.is_none(), "buffer view {v} has two accessors");
            }
        }
    }
    uses
}

/// The file `src` with each view `choose` gives a codec (from its use, "POSITION", …,
/// "indices", and its index) compressed.
fn compress(src: &Gltf, choose: impl Fn(&str, usize) -> Option<Codec>) -> Compressed {
    let mut doc = src.doc.clone();
    let mut reference = Gltf {
        doc: src.doc.clone(),
        bin: src.bin.clone(),
    };
    let uses = view_uses(&doc);
    let (mut streams, mut fallback_len) = (Vec::new(), 0usize);
    let mut quantized = false;
    let views = doc["bufferViews"].as_array().unwrap().len();
    for v in 0..views {
        let view = doc["bufferViews"][v].clone();
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let length = view["byteLength"].as_u64().unwrap() as usize;
        let bytes = &src.bin[offset..offset + length];
        let codec = uses.get(&v).and_then(|(_, semantic)| choose(semantic, v));
        let Some(codec) = codec else {
            // Left as it is, in buffer 0.
            doc["bufferViews"][v]["byteOffset"] = json!(streams.len());
            streams.extend_from_slice(bytes);
            pad(&mut streams);
            continue;
        };
        let (a, _) = &uses[&v];
        let acc = doc["accessors"][*a].clone();
        let count = acc["count"].as_u64().unwrap() as usize;
        let (stream, stride, mode, filter) =
            encode(codec, bytes, count, &acc, &mut reference, offset);
        if let Codec::Octahedral { stride, .. } = codec {
            let component = if stride == 4 { 5120 } else { 5122 };
            doc["accessors"][*a]["componentType"] = json!(component);
            doc["accessors"][*a]["normalized"] = json!(true);
            doc["bufferViews"][v]["byteStride"] = json!(stride);
            quantized = true;
        }
        let decoded_len = count * stride;
        doc["bufferViews"][v]["buffer"] = json!(1);
        doc["bufferViews"][v]["byteOffset"] = json!(fallback_len);
        doc["bufferViews"][v]["byteLength"] = json!(decoded_len);
        doc["bufferViews"][v]["extensions"] = json!({EXT: {
            "buffer": 0, "byteOffset": streams.len(), "byteLength": stream.len(),
            "byteStride": stride, "count": count, "mode": mode, "filter": filter
        }});
        fallback_len += decoded_len.next_multiple_of(4);
        streams.extend_from_slice(&stream);
        pad(&mut streams);
    }
    doc["buffers"] = json!([
        {"byteLength": streams.len(), "uri": data_uri(&streams)},
        {"byteLength": fallback_len, "extensions": {EXT: {"fallback": true}}}
    ]);
    let mut used = vec![json!(EXT)];
    if quantized {
        used.push(json!("KHR_mesh_quantization"));
    }
    for list in ["extensionsUsed", "extensionsRequired"] {
        let mut names = doc[list].as_array().cloned().unwrap_or_default();
        names.extend(used.iter().cloned());
        doc[list] = json!(names);
    }
    Compressed {
        doc,
        streams,
        reference,
    }
}

fn pad(bytes: &mut Vec<u8>) {
    bytes.resize(bytes.len().next_multiple_of(4), 0);
}

/// A float VEC2, VEC3 or VEC4 view's bytes as elements of that many words.
fn encode_words(bytes: &[u8], stride: usize) -> Vec<u8> {
    let encode = |level| match stride {
        8 => meshopt::encode_vertex_buffer_level(
            &bytemuck::pod_collect_to_vec::<u8, [u32; 2]>(bytes),
            level,
            Some(0),
        ),
        12 => meshopt::encode_vertex_buffer_level(
            &bytemuck::pod_collect_to_vec::<u8, [u32; 3]>(bytes),
            level,
            Some(0),
        ),
        16 => meshopt::encode_vertex_buffer_level(
            &bytemuck::pod_collect_to_vec::<u8, [u32; 4]>(bytes),
            level,
            Some(0),
        ),
        _ => panic!("no element of {stride} bytes in these scenes"),
    };
    // Version 0, the only one EXT_meshopt_compression allows (meshoptimizer writes 1 by default).
    encode(2).unwrap()
}

/// `codec`'s stream of a view's `bytes` (`count` elements of accessor `acc`), its byteStride,
/// mode and filter. The TRIANGLES codec's rotated triangles go into `reference` (its view at
/// `offset`).
fn encode(
    codec: Codec,
    bytes: &[u8],
    count: usize,
    acc: &Value,
    reference: &mut Gltf,
    offset: usize,
) -> (Vec<u8>, usize, &'static str, &'static str) {
    let stride = bytes.len() / count;
    let floats = || bytemuck::pod_collect_to_vec::<u8, f32>(bytes);
    match codec {
        Codec::Attributes => (encode_words(bytes, stride), stride, "ATTRIBUTES", "NONE"),
        Codec::Triangles | Codec::Indices => {
            assert_eq!(acc["componentType"], 5125, "u32 indices in these scenes");
            let indices = bytemuck::pod_collect_to_vec::<u8, u32>(bytes);
            let vertices = *indices.iter().max().unwrap() as usize + 1;
            if let Codec::Indices = codec {
                let stream = meshopt::encode_index_sequence(&indices, vertices).unwrap();
                return (stream, 4, "INDICES", "NONE");
            }
            let stream = meshopt::encode_index_buffer(&indices, vertices).unwrap();
            let decoded = meshopt::decode_index_buffer::<u32>(&stream, indices.len()).unwrap();
            for (t, (d, i)) in decoded.chunks(3).zip(indices.chunks(3)).enumerate() {
                let rotations = [[i[0], i[1], i[2]], [i[1], i[2], i[0]], [i[2], i[0], i[1]]];
                assert!(
                    rotations.contains(&[d[0], d[1], d[2]]),
                    "triangle {t}: {d:?} {i:?}"
                );
            }
            reference.bin[offset..offset + bytes.len()]
                .copy_from_slice(bytemuck::cast_slice(&decoded));
            (stream, 4, "TRIANGLES", "NONE")
        }
        Codec::Octahedral { bits, stride } => {
            let normals: Vec<[f32; 4]> = floats()
                .chunks(3)
                .map(|n| [n[0], n[1], n[2], 0.0])
                .collect();
            let stream = if stride == 4 {
                let encoded = meshopt::encode_filter_oct::<i8>(&normals, bits);
                meshopt::encode_vertex_buffer_level(&encoded, 2, Some(0))
            } else {
                let encoded = meshopt::encode_filter_oct::<i16>(&normals, bits);
                meshopt::encode_vertex_buffer_level(&encoded, 2, Some(0))
            };
            (stream.unwrap(), stride, "ATTRIBUTES", "OCTAHEDRAL")
        }
        Codec::Exponential { bits } => {
            assert_eq!(stride, 12, "float VEC3");
            let values: Vec<[f32; 3]> = floats().chunks(3).map(|v| [v[0], v[1], v[2]]).collect();
            let encoded =
                meshopt::encode_filter_exp(&values, bits, meshopt::EncodeExpMode::Separate);
            let stream = meshopt::encode_vertex_buffer_level(&encoded, 2, Some(0)).unwrap();
            (stream, 12, "ATTRIBUTES", "EXPONENTIAL")
        }
    }
}

/// A GLB of `doc` whose buffer 0 is the BIN chunk, `bin`.
fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut doc = doc.clone();
    doc["buffers"][0] = json!({"byteLength": bin.len()});
    let mut text = serde_json::to_vec(&doc).unwrap();
    text.resize(text.len().next_multiple_of(4), b' ');
    let mut bin = bin.to_vec();
    pad(&mut bin);
    let mut out = b"glTF".to_vec();
    for word in [2, (28 + text.len() + bin.len()) as u32, text.len() as u32] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

const SIZE: u32 = 32;

fn load(path: &Path) -> Scene {
    Scene::load_sized(path, SIZE, SIZE).unwrap_or_else(|e| panic!("{e}"))
}

fn render(scene: &Scene) -> Film {
    common::render(scene, Integrator::Path, 4, 4, 7)
}

/// The bits of every float of `values`.
fn bits<const N: usize, T: Copy + Into<[f32; N]>>(values: &[T]) -> Vec<[u32; N]> {
    values.iter().map(|&v| v.into().map(f32::to_bits)).collect()
}

/// Scene `b` (from `what`) has `a`'s geometry, materials and warnings, bit for bit.
fn assert_same_scene(what: &str, a: &Scene, b: &Scene) {
    assert_eq!(bits(&a.positions), bits(&b.positions), "{what}: positions");
    assert_eq!(bits(&a.normals), bits(&b.normals), "{what}: normals");
    assert_eq!(bits(&a.uvs), bits(&b.uvs), "{what}: uvs");
    assert_eq!(bits(&a.uvs1), bits(&b.uvs1), "{what}: uvs1");
    assert_eq!(bits(&a.colors), bits(&b.colors), "{what}: colours");
    assert_eq!(bits(&a.tangents), bits(&b.tangents), "{what}: tangents");
    assert_eq!(a.triangles, b.triangles, "{what}: triangles");
    assert_eq!(
        a.triangle_material, b.triangle_material,
        "{what}: materials"
    );
    assert_eq!(a.warnings, b.warnings, "{what}: warnings");
}

/// alpha_screen.gltf has POSITION, NORMAL, TEXCOORD_0 and _1 and COLOR_0 (VEC4), and three
/// primitives: their indices take TRIANGLES, INDICES and TRIANGLES.
#[test]
fn lossless_codecs_load_and_render_as_the_uncompressed_file() {
    let dir = tempfile::tempdir().unwrap();
    let src = Gltf::read("tests/data/scenes/alpha_screen.gltf");
    let c = compress(&src, |semantic, v| match semantic {
        "indices" if v == 8 => Some(Codec::Indices),
        "indices" => Some(Codec::Triangles),
        _ => Some(Codec::Attributes),
    });
    let modes: Vec<&str> = c.doc["bufferViews"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v["extensions"][EXT]["mode"].as_str())
        .collect();
    for mode in ["ATTRIBUTES", "TRIANGLES", "INDICES"] {
        assert!(modes.contains(&mode), "{modes:?}");
    }
    // (The quads are too small to get smaller: each stream ends in a 32-byte tail.)
    let reference = load(&c.reference.write(dir.path(), "reference.gltf"));
    // The rotated triangles are the source's, and so is everything else.
    let source = load(&common::repo("tests/data/scenes/alpha_screen.gltf"));
    assert_eq!(bits(&source.positions), bits(&reference.positions));
    assert_eq!(source.triangles.len(), reference.triangles.len());

    // Required, its fallback buffer a placeholder without data (the spec's example).
    let gltf = write(
        dir.path(),
        "compressed.gltf",
        &serde_json::to_vec(&c.doc).unwrap(),
    );
    // In a GLB: the streams in the BIN chunk, the placeholder not marked as a fallback.
    let mut doc = c.doc.clone();
    doc["buffers"][1] = json!({"byteLength": doc["buffers"][1]["byteLength"]});
    let binary = write(dir.path(), "compressed.glb", &glb(&doc, &c.streams));
    // Used, not required, with a fallback file that is not there: never read.
    let mut doc = c.doc.clone();
    doc.as_object_mut().unwrap().remove("extensionsRequired");
    doc["buffers"][1]["uri"] = json!("fallback-not-there.bin");
    let used = write(dir.path(), "used.gltf", &serde_json::to_vec(&doc).unwrap());

    let image = render(&reference);
    for path in [gltf, binary, used] {
        let what = path.display().to_string();
        let scene = load(&path);
        assert_same_scene(&what, &reference, &scene);
        let other = render(&scene);
        assert!(
            bits(&image.pixels) == bits(&other.pixels),
            "{what}: the image differs from the uncompressed file's"
        );
    }
}

/// smooth_area.gltf (a sphere with interpolated normals under an area light): its normals
/// through the OCTAHEDRAL filter, 12 bits in 16-bit components and 8 bits in 8-bit ones, its
/// positions through EXPONENTIAL with 16-bit mantissas; the indices by TRIANGLES.
#[test]
fn filters_load_within_their_quantisation() {
    let dir = tempfile::tempdir().unwrap();
    let src = Gltf::read("tests/data/scenes/smooth_area.gltf");
    let reference = load(&common::repo("tests/data/scenes/smooth_area.gltf"));
    let image = render(&reference);
    let cases = [(12, 8, "octahedral16.gltf"), (8, 4, "octahedral8.gltf")];
    for (bits_oct, stride, name) in cases {
        let c = compress(&src, |semantic, _| match semantic {
            "NORMAL" => Some(Codec::Octahedral {
                bits: bits_oct,
                stride,
            }),
            "POSITION" => Some(Codec::Exponential { bits: 16 }),
            _ => Some(Codec::Triangles),
        });
        println!(
            "{name}: {} bytes of buffer in {}",
            src.bin.len(),
            c.streams.len()
        );
        assert!(c.streams.len() < src.bin.len() / 2, "{name}");
        let path = write(dir.path(), name, &serde_json::to_vec(&c.doc).unwrap());
        let scene = load(&path);
        let rotated = load(&c.reference.write(dir.path(), "reference.gltf"));
        assert_eq!(scene.triangles, rotated.triangles, "{name}");
        // A 16-bit mantissa: within 2^-15 of each component's magnitude.
        for (i, (p, q)) in reference.positions.iter().zip(&scene.positions).enumerate() {
            let d = (*p - *q).abs();
            let bound = p.abs() * 2f32.powi(-15);
            assert!(d.cmple(bound).all(), "{name}: position {i}: {p} became {q}");
        }
        // K-bit octahedral coordinates step 1/(2^(K-1) - 1), and the output is quantised
        // again to the component's 8 or 16 bits: the unit normal moves by less than 3 steps.
        let step = 1.0 / ((1 << (bits_oct - 1)) - 1) as f32;
        let output = if stride == 4 {
            1.0 / 127.0
        } else {
            1.0 / 32767.0
        };
        let mut worst = 0f32;
        for (i, (n, m)) in reference.normals.iter().zip(&scene.normals).enumerate() {
            let d = (*n - *m).length();
            worst = worst.max(d);
            assert!(
                d < 3.0 * step + 2.0 * output,
                "{name}: normal {i}: {n} became {m}"
            );
        }
        println!("{name}: the worst normal moved {worst:.2e} (step {step:.2e})");
        assert!(worst > 0.0, "{name}: the filter should have been lossy");
        let film = render(&scene);
        common::assert_agree(name, &film, &image, 0.01, 0.05);
    }
}

/// A triangle turning about z from 0° to 120° over 1 s (LINEAR), its rotation keys as 16-bit
/// quaternions through the QUATERNION filter (12 bits) and its key times by ATTRIBUTES: at
/// 0.25 s its corner (1, 0, 0) is at 30°, within the filter's precision.
#[test]
fn quaternion_rotation_keys_animate_within_their_quantisation() {
    let q = glam::Quat::from_rotation_z(120f32.to_radians());
    let keys = [[0.0f32, 0.0, 0.0, 1.0], [q.x, q.y, q.z, q.w]];
    let rotations =
        meshopt::encode_vertex_buffer_level(&meshopt::encode_filter_quat(&keys, 12), 2, Some(0))
            .unwrap();
    let times = meshopt::encode_vertex_buffer_level(&[0.0f32, 1.0], 2, Some(0)).unwrap();
    let triangle = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut bin: Vec<u8> = bytemuck::cast_slice(&triangle).to_vec();
    let times_at = bin.len();
    bin.extend_from_slice(&times);
    pad(&mut bin);
    let rotations_at = bin.len();
    bin.extend_from_slice(&rotations);
    let compressed = |at: usize, stream: &[u8], stride: usize, filter: &str| {
        json!({EXT: {"buffer": 0, "byteOffset": at, "byteLength": stream.len(),
                     "byteStride": stride, "count": 2, "mode": "ATTRIBUTES", "filter": filter}})
    };
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": [EXT], "extensionsRequired": [EXT],
        "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "animations": [{
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}],
            "samplers": [{"input": 1, "output": 2, "interpolation": "LINEAR"}]
        }],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 2, "type": "SCALAR",
             "min": [0.0], "max": [1.0]},
            {"bufferView": 2, "componentType": 5122, "normalized": true, "count": 2,
             "type": "VEC4"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteLength": 36},
            {"buffer": 1, "byteLength": 8, "extensions": compressed(times_at, &times, 4, "NONE")},
            {"buffer": 1, "byteOffset": 8, "byteLength": 16,
             "extensions": compressed(rotations_at, &rotations, 8, "QUATERNION")}
        ],
        "buffers": [
            {"byteLength": bin.len(), "uri": data_uri(&bin)},
            {"byteLength": 24, "extensions": {EXT: {"fallback": true}}}
        ]
    });
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "turning.gltf",
        &serde_json::to_vec(&doc).unwrap(),
    );
    let options = pathwave::scene::LoadOptions {
        time: 0.25,
        ..Default::default()
    };
    let scene = Scene::load_with(&path, 16, 16, &options).unwrap_or_else(|e| panic!("{e}"));
    let a = 30f32.to_radians();
    let want = glam::Vec3::new(a.cos(), a.sin(), 0.0);
    // 12-bit components of at most 1/√2 step 1/2047 × 0.71; the rotation moves by about twice
    // a component's error.
    let error = scene
        .positions
        .iter()
        .map(|p| (*p - want).length())
        .fold(f32::INFINITY, f32::min);
    println!("the corner is {error:.1e} from 30°");
    assert!(error < 1e-3, "no vertex near {want}: {:?}", scene.positions);
}
