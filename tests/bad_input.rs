//! Bad input, one test per kind: every one must end in a clear error (or, for a texture the image
//! decoder cannot read, a warning) that names the file and the element at fault, never a panic;
//! the command line must exit non-zero and leave neither the output image nor a temporary file.
//!
//! The bad files are written by the tests into a temporary directory: small glTF JSON documents
//! with their buffers embedded as base64 `data:` URIs.

mod common;

use pathwave::film::Film;
use pathwave::render::{self, RenderJob};
use pathwave::scene::Scene;
use serde_json::{json, Value};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tempfile::TempDir;

// ---------------------------------------------------------------------------------------------
// Building small glTF files
// ---------------------------------------------------------------------------------------------

/// One mesh with one primitive: POSITION (+ TEXCOORD_0 when `uvs`), optional u16 indices.
struct Prim<'a> {
    positions: &'a [[f32; 3]],
    indices: Option<&'a [u16]>,
    mode: u32,
    uvs: Option<&'a [[f32; 2]]>,
}

const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

impl Prim<'_> {
    fn triangle() -> Prim<'static> {
        Prim {
            positions: &TRIANGLE,
            indices: Some(&[0, 1, 2]),
            mode: 4,
            uvs: None,
        }
    }
}

/// A complete glTF document for `p`: accessor 0 is POSITION, then indices, then TEXCOORD_0.
fn gltf_json(p: &Prim) -> Value {
    gltf_parts(p).0
}

/// `gltf_json`'s document and the bytes of its one buffer.
fn gltf_parts(p: &Prim) -> (Value, Vec<u8>) {
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut attributes = serde_json::Map::new();

    // POSITION; min and max over the finite values (JSON has no NaN).
    let start = bin.len();
    for v in p.positions {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let (mut min, mut max) = ([f32::MAX; 3], [f32::MIN; 3]);
    for v in p.positions {
        for i in 0..3 {
            if v[i].is_finite() {
                min[i] = min[i].min(v[i]);
                max[i] = max[i].max(v[i]);
            }
        }
    }
    views.push(
        json!({"buffer": 0, "byteOffset": start, "byteLength": bin.len() - start, "target": 34962}),
    );
    accessors.push(json!({
        "bufferView": views.len() - 1, "componentType": 5126, "count": p.positions.len(),
        "type": "VEC3", "min": min, "max": max
    }));
    attributes.insert("POSITION".into(), json!(accessors.len() - 1));

    let mut indices = None;
    if let Some(idx) = p.indices {
        let start = bin.len();
        for i in idx {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        views.push(json!({"buffer": 0, "byteOffset": start, "byteLength": bin.len() - start, "target": 34963}));
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        accessors.push(json!({
            "bufferView": views.len() - 1, "componentType": 5123, "count": idx.len(), "type": "SCALAR"
        }));
        indices = Some(accessors.len() - 1);
    }

    if let Some(uvs) = p.uvs {
        let start = bin.len();
        for uv in uvs {
            for c in uv {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        views.push(json!({"buffer": 0, "byteOffset": start, "byteLength": bin.len() - start, "target": 34962}));
        accessors.push(json!({
            "bufferView": views.len() - 1, "componentType": 5126, "count": uvs.len(), "type": "VEC2"
        }));
        attributes.insert("TEXCOORD_0".into(), json!(accessors.len() - 1));
    }

    let mut primitive = json!({"attributes": attributes, "mode": p.mode});
    if let Some(i) = indices {
        primitive["indices"] = json!(i);
    }
    let doc = json!({
        "asset": {"version": "2.0", "generator": "pathwave tests/bad_input.rs"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [primitive]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{
            "byteLength": bin.len(),
            "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin))
        }]
    });
    (doc, bin)
}

/// A GLB container of `doc` (its buffer 0 the BIN chunk, `bin`), chunk lengths as given.
fn glb(doc: &Value, bin: &[u8], json_len: Option<u32>, bin_len: Option<u32>) -> Vec<u8> {
    let mut doc = doc.clone();
    doc["buffers"] = json!([{"byteLength": bin.len()}]);
    let mut text = serde_json::to_vec(&doc).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&json_len.unwrap_or(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&bin_len.unwrap_or(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

fn write_json(dir: &Path, name: &str, doc: &Value) -> PathBuf {
    write_text(dir, name, &serde_json::to_string_pretty(doc).unwrap())
}

fn write_text(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A PNG file of the given size with no pixel data at all (enough for 0x0; CRCs are valid).
fn png_without_pixels(width: u32, height: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = 0xffff_ffffu32;
        for &b in bytes {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    0xedb8_8320 ^ (crc >> 1)
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    }
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8-bit RGB, deflate, no filter, no interlace
    chunk(&mut png, b"IHDR", &ihdr);
    // An empty zlib stream: no scanlines.
    chunk(
        &mut png,
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    );
    chunk(&mut png, b"IEND", &[]);
    png
}

// ---------------------------------------------------------------------------------------------
// Checking errors
// ---------------------------------------------------------------------------------------------

/// `Scene::load` must fail without panicking; returns the error's Display text.
fn load_error(path: &Path) -> String {
    match catch_unwind(AssertUnwindSafe(|| Scene::load_sized(path, 16, 16))) {
        Err(_) => panic!("Scene::load panicked on {}", path.display()),
        Ok(Ok(_)) => panic!("Scene::load accepted {}", path.display()),
        Ok(Err(e)) => e.to_string(),
    }
}

fn assert_mentions(what: &str, message: &str, needles: &[&str]) {
    for n in needles {
        assert!(
            message.contains(n),
            "{what}: the message should mention {n:?}; it is:\n{message}"
        );
    }
}

/// The error names the file and each of `needles` (the element at fault).
fn assert_load_error(path: &Path, needles: &[&str]) -> String {
    let message = load_error(path);
    println!("Scene::load: {message}");
    let file = path.display().to_string();
    assert_mentions("Scene::load", &message, &[&file]);
    assert_mentions("Scene::load", &message, needles);
    message
}

/// Runs `pathwave render <scene> -o <out>` at a tiny size with one sample per pixel.
fn cli_render(scene: &Path, out: &Path, width: u32, height: u32) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .arg("render")
        .arg(scene)
        .args([
            "--width",
            &width.to_string(),
            "--height",
            &height.to_string(),
        ])
        .args(["--spp", "1", "--max-depth", "2", "--threads", "1"])
        .arg("-o")
        .arg(out)
        .output()
        .expect("cannot run the pathwave binary")
}

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The command exits with status 1 (not a panic's 101, not a signal), stderr carries an
/// `error:` line naming each of `needles`, and the output directory is still empty (no output,
/// no temporary file).
fn assert_cli_fails(output: &Output, out_dir: &Path, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    println!("pathwave stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "pathwave panicked:\n{stderr}");
    assert_eq!(
        output.status.code(),
        Some(1),
        "pathwave should exit with status 1; stderr:\n{stderr}"
    );
    assert_mentions("pathwave", &stderr, &["error: "]);
    assert_mentions("pathwave", &stderr, needles);
    assert_eq!(
        dir_entries(out_dir),
        Vec::<String>::new(),
        "a failed render must leave nothing in the output directory"
    );
    stderr
}

/// A temporary directory with the scene files at its root and an empty `out/` for images.
fn workspace() -> (TempDir, PathBuf) {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    (dir, out)
}

/// Both the library and the command line reject `scene`, naming it and each of `needles`.
fn assert_rejected(scene: &Path, out_dir: &Path, needles: &[&str]) {
    assert_load_error(scene, needles);
    let file = scene.display().to_string();
    let output = cli_render(scene, &out_dir.join("image.exr"), 16, 16);
    let mut all = vec![file.as_str()];
    all.extend_from_slice(needles);
    assert_cli_fails(&output, out_dir, &all);
}

// ---------------------------------------------------------------------------------------------
// The tests
// ---------------------------------------------------------------------------------------------

#[test]
fn missing_file() {
    let (dir, out) = workspace();
    let scene = dir.path().join("no-such-scene.gltf");
    let message = assert_load_error(&scene, &["cannot read"]);
    assert!(
        matches!(
            Scene::load_sized(&scene, 16, 16),
            Err(pathwave::Error::Io { ref cause, .. }) if cause.kind() == std::io::ErrorKind::NotFound
        ),
        "expected an I/O error of kind NotFound, got {message}"
    );
    assert_rejected(&scene, &out, &["cannot read"]);
}

#[test]
fn malformed_json_truncated_gltf() {
    let (dir, out) = workspace();
    let text = serde_json::to_string_pretty(&gltf_json(&Prim::triangle())).unwrap();
    // Cut the document in the middle of a line: the parser reaches the end of the file there.
    let lines: Vec<&str> = text.lines().collect();
    let keep = lines.len() / 2;
    let truncated = lines[..keep].join("\n");
    let scene = write_text(dir.path(), "truncated.gltf", &truncated);
    // serde_json reports where it stopped: the last line, which is `keep`.
    let position = format!("line {keep}");
    assert_rejected(&scene, &out, &["malformed glTF JSON", "EOF", &position]);

    // Not JSON at all, and an empty file.
    let scene = write_text(dir.path(), "garbage.gltf", "this is not { JSON");
    assert_rejected(&scene, &out, &["malformed glTF JSON", "line 1 column"]);
    let scene = write_text(dir.path(), "empty.gltf", "");
    assert_rejected(&scene, &out, &["malformed glTF JSON"]);
}

/// gltf-json 1.4.1 indexes `root.accessors` with the POSITION attribute's index in its own
/// validation hook (`primitive_validate_hook`, gltf-json src/mesh.rs:151) before the range
/// check, so the loader checks that index first: an error, not a panic inside gltf.
#[test]
fn position_accessor_index_out_of_range() {
    let (dir, out) = workspace();
    // POSITION names accessor 9; the file has two.
    let mut doc = gltf_json(&Prim::triangle());
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(9);
    let scene = write_json(dir.path(), "position_accessor.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &[
            "invalid glTF",
            "meshes[0].primitives[0].attributes[\"POSITION\"]",
            "Index out of bounds",
        ],
    );
}

#[test]
fn accessor_index_out_of_range() {
    let (dir, out) = workspace();
    // Another attribute's accessor is out of range (only POSITION's panics in gltf-json).
    let mut doc = gltf_json(&Prim::triangle());
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(4);
    let scene = write_json(dir.path(), "normal_accessor.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &[
            "invalid glTF",
            "meshes[0].primitives[0].attributes[\"NORMAL\"]",
            "Index out of bounds",
        ],
    );

    // The index accessor is out of range.
    let mut doc = gltf_json(&Prim::triangle());
    doc["meshes"][0]["primitives"][0]["indices"] = json!(5);
    let scene = write_json(dir.path(), "indices_accessor.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &["meshes[0].primitives[0].indices", "Index out of bounds"],
    );

    // An accessor names buffer view 7; the file has two.
    let mut doc = gltf_json(&Prim::triangle());
    doc["accessors"][0]["bufferView"] = json!(7);
    let scene = write_json(dir.path(), "buffer_view.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &["accessors[0].bufferView", "Index out of bounds"],
    );

    // A node names mesh 3; the file has one.
    let mut doc = gltf_json(&Prim::triangle());
    doc["nodes"][0]["mesh"] = json!(3);
    let scene = write_json(dir.path(), "node_mesh.gltf", &doc);
    assert_rejected(&scene, &out, &["nodes[0].mesh", "Index out of bounds"]);
}

#[test]
fn index_value_beyond_vertex_count() {
    // Valid glTF (gltf does not read the index data), caught by the loader's own check.
    let (dir, out) = workspace();
    let doc = gltf_json(&Prim {
        indices: Some(&[0, 1, 7]),
        ..Prim::triangle()
    });
    let scene = write_json(dir.path(), "index_value.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &[
            "mesh 0 primitive 0",
            "index 7 is out of range",
            "3 vertices",
        ],
    );

    // A triangle strip whose last index is one past the end.
    let doc = gltf_json(&Prim {
        indices: Some(&[0, 1, 2, 3]),
        mode: 5,
        ..Prim::triangle()
    });
    let scene = write_json(dir.path(), "strip_index_value.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &["mesh 0 primitive 0", "index 3 is out of range"],
    );
}

#[test]
fn nan_position() {
    let (dir, out) = workspace();
    let positions = [[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let doc = gltf_json(&Prim {
        positions: &positions,
        ..Prim::triangle()
    });
    let scene = write_json(dir.path(), "nan.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &["mesh 0 primitive 0", "vertex 1", "not a finite number"],
    );

    // Infinity too, without indices.
    let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, f32::INFINITY, 0.0]];
    let doc = gltf_json(&Prim {
        positions: &positions,
        indices: None,
        ..Prim::triangle()
    });
    let scene = write_json(dir.path(), "inf.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &["mesh 0 primitive 0", "vertex 2", "not a finite number"],
    );
}

#[test]
fn unsupported_primitive_modes() {
    let (dir, out) = workspace();
    let line_indices: &[u16] = &[0, 1, 1, 2];
    for (mode, name) in [
        (0, "Points"),
        (1, "Lines"),
        (2, "LineLoop"),
        (3, "LineStrip"),
    ] {
        let doc = gltf_json(&Prim {
            indices: Some(if mode == 1 { line_indices } else { &[0, 1, 2] }),
            mode,
            ..Prim::triangle()
        });
        let scene = write_json(dir.path(), &format!("mode{mode}.gltf"), &doc);
        let element = format!("primitive mode {name} is not supported");
        assert_rejected(&scene, &out, &["mesh 0 primitive 0", &element]);
    }
}

#[test]
fn zero_size_output_image() {
    let (dir, out) = workspace();
    let scene = write_json(dir.path(), "ok.gltf", &gltf_json(&Prim::triangle()));
    // The library refuses a zero-sized image before it reads the file.
    for (w, h) in [(0, 16), (16, 0), (0, 0)] {
        let message = match catch_unwind(|| Scene::load_sized(&scene, w, h)) {
            Err(_) => panic!("Scene::load panicked on a {w}x{h} image"),
            Ok(Ok(_)) => panic!("Scene::load accepted a {w}x{h} image"),
            Ok(Err(e)) => e.to_string(),
        };
        let size = format!("image size {w}x{h}");
        assert_mentions("Scene::load", &message, &[&size, "no pixels"]);
    }
    for (w, h) in [(0, 16), (16, 0)] {
        let output = cli_render(&scene, &out.join("image.exr"), w, h);
        let size = format!("image size {w}x{h}");
        assert_cli_fails(&output, &out, &[&size, "no pixels"]);
        let output = cli_render(&scene, &out.join("image.png"), w, h);
        assert_cli_fails(&output, &out, &[&size]);
    }
}

#[test]
fn bad_output_extension() {
    let (dir, out) = workspace();
    let scene = write_json(dir.path(), "ok.gltf", &gltf_json(&Prim::triangle()));
    for name in ["image.jpg", "image.JPEG", "image"] {
        let target = out.join(name);
        let output = cli_render(&scene, &target, 16, 16);
        let file = target.display().to_string();
        assert_cli_fails(&output, &out, &[&file, "output must end in .exr or .png"]);
    }
    // The library's writer refuses it too, and writes nothing.
    let target = out.join("image.jpg");
    let message = match Film::new(4, 4).save(&target, 0.0) {
        Ok(()) => panic!("Film::save wrote a .jpg"),
        Err(e) => e.to_string(),
    };
    let file = target.display().to_string();
    assert_mentions("Film::save", &message, &[&file, ".exr or .png"]);
    assert_eq!(dir_entries(&out), Vec::<String>::new());
}

/// One triangle with texture coordinates and material 0 (which the caller defines).
fn textured_triangle() -> Value {
    let mut doc = gltf_json(&Prim {
        uvs: Some(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
        ..Prim::triangle()
    });
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    doc
}

#[test]
fn an_image_whose_buffer_view_runs_past_its_buffer_is_an_error() {
    let (dir, out) = workspace();
    let mut doc = textured_triangle();
    doc["materials"] = json!([{
        "name": "textured",
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}
    }]);
    let views = doc["bufferViews"].as_array_mut().unwrap();
    views.push(json!({"buffer": 0, "byteOffset": 0, "byteLength": 1_000_000}));
    let view = views.len() - 1;
    doc["textures"] = json!([{"source": 0}]);
    doc["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    let path = write_json(dir.path(), "image_view_past_buffer.gltf", &doc);
    let needles = [
        "texture 0 (image 0)",
        &format!("buffer view {view}"),
        "spans bytes 0..1000000",
    ];
    assert_load_error(&path, &needles);
    let output = cli_render(&path, &out.join("image.exr"), 16, 16);
    assert_cli_fails(&output, &out, &needles);
}

#[test]
fn zero_size_texture_image() {
    let (dir, out) = workspace();
    let png = png_without_pixels(0, 0);
    let mut doc = textured_triangle();
    doc["materials"] = json!([{
        "name": "textured",
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}
    }]);
    doc["textures"] = json!([{"source": 0}]);
    doc["images"] = json!([{"uri": format!("data:image/png;base64,{}", common::base64(&png))}]);
    let scene_path = write_json(dir.path(), "zero_texture.gltf", &doc);

    let loaded = catch_unwind(|| Scene::load_sized(&scene_path, 16, 16))
        .unwrap_or_else(|_| panic!("Scene::load panicked on a 0x0 texture"));
    match loaded {
        // A decoder that accepted 0x0 would meet the loader's own check: an error.
        Err(e) => {
            let message = e.to_string();
            let file = scene_path.display().to_string();
            assert_mentions(
                "Scene::load",
                &message,
                &[&file, "texture 0 (image 0)", "zero size"],
            );
            let output = cli_render(&scene_path, &out.join("image.exr"), 16, 16);
            assert_cli_fails(&output, &out, &[&file, "texture 0 (image 0)"]);
        }
        // The png decoder refuses a 0x0 image: a warning, and the factor alone is used.
        Ok(scene) => {
            println!("warnings: {:?}", scene.warnings);
            let warning = scene
                .warnings
                .iter()
                .find(|w| w.contains("texture 0 (image 0)"))
                .unwrap_or_else(|| {
                    panic!("no warning names texture 0 (image 0): {:?}", scene.warnings)
                });
            assert_mentions(
                "warning",
                warning,
                &["cannot read the image", "base colour factor is used alone"],
            );
            assert!(scene.textures.is_empty(), "no texture should be kept");
            assert_eq!(scene.materials[0].base_color_texture, None);

            let bvh = render::build_bvh(&scene);
            let settings = RenderJob {
                spp: 1,
                max_depth: 2,
                ..RenderJob::default()
            };
            let r = render::render_cpu(&scene, &bvh, &settings, &|_| {}).expect("render");
            assert_eq!(r.invalid_samples, 0);
            assert!(r.film.pixels.iter().all(|p| p.is_finite()));
            assert!(r.film.mean() > 0.0, "the image is black");

            // The command line prints the warning and writes the image.
            let target = out.join("image.exr");
            let output = cli_render(&scene_path, &target, 16, 16);
            let stderr = String::from_utf8_lossy(&output.stderr);
            println!("pathwave stderr: {stderr}");
            assert!(output.status.success(), "pathwave failed:\n{stderr}");
            assert_mentions(
                "pathwave",
                &stderr,
                &["warning: texture 0 (image 0): cannot read the image"],
            );
            assert_eq!(dir_entries(&out), vec!["image.exr".to_string()]);
            let film = Film::load_exr(&target).unwrap();
            assert_eq!((film.width, film.height), (16, 16));
        }
    }
}

/// `main` prints the error with `{e:#}` (the anyhow chain): an I/O cause that were both in the
/// message and its `source()` would come out twice.
#[test]
fn missing_file_cli_message_is_not_repeated() {
    let (dir, out) = workspace();
    let scene = dir.path().join("no-such-scene.gltf");
    let output = cli_render(&scene, &out.join("image.exr"), 16, 16);
    let stderr = assert_cli_fails(&output, &out, &["cannot read"]);
    // The OS error (ENOENT) appears once: "cannot read X: No such file or directory (os error 2)".
    assert_eq!(
        stderr.matches("(os error 2)").count(),
        1,
        "the cause should be printed once:\n{stderr}"
    );
}

/// A .gltf whose buffer is an external file that does not exist.
fn gltf_with_missing_buffer(dir: &Path) -> PathBuf {
    let mut doc = gltf_json(&Prim::triangle());
    doc["buffers"][0]["uri"] = json!("missing-data.bin");
    write_json(dir, "missing_buffer.gltf", &doc)
}

/// The error names the .gltf, the buffer and the file it could not read.
#[test]
fn missing_buffer_file() {
    let (dir, out) = workspace();
    let scene = gltf_with_missing_buffer(dir.path());
    assert_rejected(
        &scene,
        &out,
        &["buffer 0", "missing-data.bin", "cannot load"],
    );
}

/// The image cannot be written (its directory is missing; its name is taken by a directory):
/// the error names the output, and neither it nor a temporary file stays behind.
#[test]
fn unwritable_output() {
    let (dir, out) = workspace();
    let scene = write_json(dir.path(), "ok.gltf", &gltf_json(&Prim::triangle()));

    let target = out.join("no-such-dir").join("image.exr");
    let output = cli_render(&scene, &target, 16, 16);
    let file = target.display().to_string();
    assert_cli_fails(&output, &out, &[&file]);

    let target = out.join("taken.png");
    std::fs::create_dir(&target).unwrap();
    let output = cli_render(&scene, &target, 16, 16);
    let stderr = String::from_utf8_lossy(&output.stderr);
    println!("pathwave stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "pathwave panicked:\n{stderr}");
    assert_eq!(output.status.code(), Some(1), "stderr:\n{stderr}");
    let file = target.display().to_string();
    assert_mentions("pathwave", &stderr, &["error: ", &file]);
    assert_eq!(dir_entries(&out), vec!["taken.png".to_string()]);
    assert_eq!(dir_entries(&target), Vec::<String>::new());
}

/// A failed write says "cannot write {path}" (for example when the output name is taken by a
/// directory), not "cannot read".
#[test]
fn unwritable_output_says_write() {
    let (dir, out) = workspace();
    let scene = write_json(dir.path(), "ok.gltf", &gltf_json(&Prim::triangle()));
    let target = out.join("taken.png");
    std::fs::create_dir(&target).unwrap();
    let output = cli_render(&scene, &target, 16, 16);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "stderr:\n{stderr}");
    let file = target.display().to_string();
    assert_mentions("pathwave", &stderr, &[&file, "write"]);
    assert!(
        !stderr.contains("cannot read"),
        "a write failure is not a read failure:\n{stderr}"
    );
}

/// A triangle with material `material` (glTF JSON) and the extensions it names: loads with a
/// warning containing every needle, and renders finite.
fn assert_material_warns(name: &str, material: Value, needles: &[&str]) {
    let (dir, _out) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    if let Some(ext) = material.get("extensions").and_then(Value::as_object) {
        doc["extensionsUsed"] = json!(ext.keys().collect::<Vec<_>>());
    }
    doc["materials"] = json!([material]);
    let path = write_json(dir.path(), &format!("{name}.gltf"), &doc);
    let scene = catch_unwind(|| Scene::load_sized(&path, 16, 16))
        .unwrap_or_else(|_| panic!("{name}: Scene::load panicked"))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    println!("{name}: {:?}", scene.warnings);
    let found = scene
        .warnings
        .iter()
        .any(|w| needles.iter().all(|n| w.contains(n)));
    assert!(
        found,
        "{name}: no warning contains all of {needles:?}: {:?}",
        scene.warnings
    );
    let bvh = render::build_bvh(&scene);
    for integrator in [
        pathwave::render::Integrator::Path,
        pathwave::render::Integrator::Light,
        pathwave::render::Integrator::Bdpt,
    ] {
        let settings = RenderJob {
            integrator,
            spp: 4,
            max_depth: 4,
            ..RenderJob::default()
        };
        let r = render::render_cpu(&scene, &bvh, &settings, &|_| {}).expect("render");
        assert_eq!(r.invalid_samples, 0, "{name}: {integrator:?}");
        assert!(r.film.pixels.iter().all(|p| p.is_finite()), "{name}");
    }
}

#[test]
fn material_factors_out_of_range_are_clamped_with_a_warning() {
    assert_material_warns(
        "roughness_above_one",
        json!({"name": "rough", "pbrMetallicRoughness": {"roughnessFactor": 2.5}}),
        &["material 0 'rough'", "roughnessFactor 2.5", "using 1"],
    );
    assert_material_warns(
        "negative_metallic",
        json!({"name": "metal", "pbrMetallicRoughness": {"metallicFactor": -0.5}}),
        &["material 0 'metal'", "metallicFactor -0.5", "using 0"],
    );
    assert_material_warns(
        "transmission_above_one",
        json!({"name": "glass", "pbrMetallicRoughness": {"roughnessFactor": 0.0},
               "extensions": {"KHR_materials_transmission": {"transmissionFactor": 3.0}}}),
        &["material 0 'glass'", "transmissionFactor 3", "using 1"],
    );
}

#[test]
fn an_ior_that_is_not_positive_is_replaced_with_a_warning() {
    for (name, ior) in [("ior_zero", 0.0), ("ior_negative", -1.5)] {
        assert_material_warns(
            name,
            json!({"name": "glass", "pbrMetallicRoughness": {"roughnessFactor": 0.0},
                   "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                                  "KHR_materials_ior": {"ior": ior}}}),
            &["material 0 'glass'", &format!("ior {ior}"), "using 1.5"],
        );
    }
}

#[test]
fn a_negative_attenuation_distance_is_ignored_with_a_warning() {
    assert_material_warns(
        "negative_attenuation",
        json!({"name": "tinted", "pbrMetallicRoughness": {"roughnessFactor": 0.0},
               "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                              "KHR_materials_volume": {"thicknessFactor": 1.0,
                                                       "attenuationDistance": -2.0}}}),
        &["material 0 'tinted'", "attenuation"],
    );
}

#[test]
fn a_texture_index_that_does_not_exist_is_a_clear_error() {
    let (dir, out) = workspace();
    let mut doc = textured_triangle();
    doc["materials"] = json!([{
        "name": "metal",
        "pbrMetallicRoughness": {"metallicRoughnessTexture": {"index": 4}}
    }]);
    let path = write_json(dir.path(), "missing_texture.gltf", &doc);
    assert_rejected(&path, &out, &["metallicRoughnessTexture", "out of bounds"]);
}

#[test]
fn a_negative_alpha_cutoff_is_replaced_with_a_warning() {
    assert_material_warns(
        "negative_cutoff",
        json!({"name": "leaf", "alphaMode": "MASK", "alphaCutoff": -0.5}),
        &["material 0 'leaf'", "alphaCutoff -0.5", "0.5"],
    );
}

#[test]
fn a_negative_attenuation_colour_is_ignored_with_a_warning() {
    assert_material_warns(
        "negative_attenuation_colour",
        json!({"name": "ink", "pbrMetallicRoughness": {"roughnessFactor": 0.0},
               "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                              "KHR_materials_volume": {"thicknessFactor": 1.0,
                                                       "attenuationDistance": 1.0,
                                                       "attenuationColor": [0.5, -1.0, 0.5]}}}),
        &["material 0 'ink'", "attenuationColor", "clear"],
    );
}

#[test]
fn textures_on_a_third_coordinate_set_or_with_a_broken_transform_are_ignored_with_a_warning() {
    let (dir, _out) = workspace();
    let mut doc = textured_triangle();
    doc["extensionsUsed"] = json!(["KHR_texture_transform"]);
    let png = format!(
        "data:image/png;base64,{}",
        common::base64(&png_without_pixels(1, 1))
    );
    doc["images"] = json!([{ "uri": png }]);
    doc["textures"] = json!([{ "source": 0 }]);
    doc["materials"] = json!([{
        "name": "decal",
        "pbrMetallicRoughness": {
            "baseColorTexture": {"index": 0, "texCoord": 3},
            "metallicRoughnessTexture": {"index": 0, "extensions": {
                "KHR_texture_transform": {"scale": [1e39, 1.0]}}}
        }
    }]);
    let path = write_json(dir.path(), "decal.gltf", &doc);
    let scene = Scene::load_sized(&path, 8, 8).expect("loads");
    println!("{:?}", scene.warnings);
    for needles in [
        &["material 0 'decal'", "base colour", "TEXCOORD_3"][..],
        &[
            "material 0 'decal'",
            "metallic-roughness",
            "KHR_texture_transform",
            "not finite",
        ],
    ] {
        assert!(
            scene
                .warnings
                .iter()
                .any(|w| needles.iter().all(|n| w.contains(n))),
            "no warning contains all of {needles:?}: {:?}",
            scene.warnings
        );
    }
    assert!(scene.materials[0].base_color_texture.is_none());
    assert!(scene.materials[0].metallic_roughness_texture.is_none());
}

// ---------------------------------------------------------------------------------------------
// Punctual lights and environment maps
// ---------------------------------------------------------------------------------------------

/// The triangle scene with one `KHR_lights_punctual` light `light` on a node of its own with
/// `node` fields (translation, rotation, scale).
fn gltf_with_light(dir: &Path, name: &str, light: Value, node: Value) -> PathBuf {
    let mut doc = gltf_json(&Prim::triangle());
    let mut n = node;
    n["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    doc["nodes"].as_array_mut().unwrap().push(n);
    doc["scenes"][0]["nodes"] = json!([0, 1]);
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [light]}});
    write_json(dir, &format!("{name}.gltf"), &doc)
}

#[test]
fn bad_punctual_lights_are_refused_with_the_light_and_its_value() {
    let cases = [
        (
            "negative_intensity",
            json!({"name": "lamp", "type": "point", "intensity": -2.0}),
            json!({}),
            &["light 0 'lamp' (node 1)", "intensity -2"][..],
        ),
        (
            "negative_colour",
            json!({"type": "directional", "color": [1.0, -0.5, 1.0]}),
            json!({}),
            &["light 0 (node 1)", "color", "-0.5"][..],
        ),
        (
            "huge_intensity",
            json!({"type": "point", "intensity": 1e39}),
            json!({}),
            &["light 0", "intensity inf", "not finite"][..],
        ),
        (
            "inverted_cones",
            json!({"type": "spot", "spot": {"innerConeAngle": 0.6, "outerConeAngle": 0.3}}),
            json!({}),
            &["light 0", "innerConeAngle", "0.6", "0.3"][..],
        ),
        (
            "cone_beyond_a_hemisphere",
            json!({"type": "spot", "spot": {"outerConeAngle": 2.0}}),
            json!({}),
            &["light 0", "outerConeAngle", "π/2", "2"][..],
        ),
        (
            "degenerate_light_node",
            json!({"type": "directional"}),
            json!({"scale": [0.0, 0.0, 0.0]}),
            &["light 0 (node 1)", "degenerate"][..],
        ),
    ];
    for (name, light, node, needles) in cases {
        let (dir, out) = workspace();
        let scene = gltf_with_light(dir.path(), name, light, node);
        assert_rejected(&scene, &out, needles);
    }
}

#[test]
fn a_lights_range_is_ignored_with_a_warning() {
    let (dir, _out) = workspace();
    let scene = gltf_with_light(
        dir.path(),
        "ranged",
        json!({"name": "bulb", "type": "point", "intensity": 3.0, "range": 2.0}),
        json!({"translation": [0.2, 0.2, 1.0]}),
    );
    let scene = Scene::load_sized(&scene, 8, 8).expect("loads");
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("light 0 'bulb'") && w.contains("range is ignored")),
        "{:?}",
        scene.warnings
    );
    assert_eq!(scene.emitters.punctual.len(), 1);
}

/// Runs `pathwave render` on the bundled Cornell box with `args` at 8×8, one sample.
fn cli_render_with(out: &Path, args: &[&str]) -> Output {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf");
    cli_render_scene_with(&scene, out, args)
}

/// Runs `pathwave render SCENE` with `args` at 8×8, one sample, into `out`/image.exr.
fn cli_render_scene_with(scene: &Path, out: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .arg("render")
        .arg(scene)
        .args([
            "--width",
            "8",
            "--height",
            "8",
            "--spp",
            "1",
            "--threads",
            "1",
        ])
        .args(args)
        .arg("-o")
        .arg(out.join("image.exr"))
        .output()
        .expect("cannot run the pathwave binary")
}

/// An EXR of `width` × `height` texels of `texel(x, y)`.
fn write_exr(path: &Path, width: u32, height: u32, texel: impl Fn(u32, u32) -> [f32; 3]) {
    let mut film = Film::new(width, height);
    for y in 0..height {
        for x in 0..width {
            film.pixels[(y * width + x) as usize] = glam::Vec3::from(texel(x, y));
        }
    }
    film.save(path, 0.0).unwrap();
}

#[test]
fn bad_environment_maps_are_refused_with_the_file_and_why() {
    let (dir, out) = workspace();
    let garbage = write_text(dir.path(), "sky.exr", "not an image");
    let tiny = dir.path().join("tiny.exr");
    write_exr(&tiny, 1, 1, |_, _| [1.0; 3]);
    let black = dir.path().join("black.exr");
    write_exr(&black, 8, 4, |_, _| [0.0; 3]);
    let png = dir.path().join("sky.png");
    std::fs::write(&png, png_without_pixels(4, 4)).unwrap();
    let missing = dir.path().join("no-such-sky.exr");
    // A small EXR whose header claims 10000 × 10000 texels (more than 2^26): refused from the
    // header, before any texel is read.
    let huge = dir.path().join("huge.exr");
    write_exr(&huge, 4, 4, |_, _| [1.0; 3]);
    let mut bytes = std::fs::read(&huge).unwrap();
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = bytes
            .windows(name.len())
            .position(|w| w == name)
            .expect("the attribute")
            + name.len()
            + 4; // its size
        for (k, v) in [0i32, 0, 9999, 9999].iter().enumerate() {
            bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(&huge, bytes).unwrap();
    let path = |p: &Path| p.display().to_string();
    let cases: Vec<(Vec<String>, Vec<String>)> = vec![
        (
            vec![path(&missing)],
            vec![path(&missing), "cannot read".into()],
        ),
        (
            vec![path(&garbage)],
            vec![path(&garbage), "cannot read EXR".into()],
        ),
        (
            vec![path(&tiny)],
            vec![path(&tiny), "1x1".into(), "at least 2x2".into()],
        ),
        (
            vec![path(&black)],
            vec![path(&black), "black everywhere".into()],
        ),
        (
            vec![path(&png)],
            vec![path(&png), ".exr".into(), ".hdr".into()],
        ),
        (
            vec![path(&huge)],
            vec![path(&huge), "10000x10000".into(), "at most".into()],
        ),
    ];
    for (env, needles) in cases {
        let mut args = vec!["--environment".to_string()];
        args.extend(env);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let output = cli_render_with(&out, &args);
        let needles: Vec<&str> = needles.iter().map(String::as_str).collect();
        assert_cli_fails(&output, &out, &needles);
    }
    // Settings that make no sense are refused before anything is read.
    let good = dir.path().join("good.exr");
    write_exr(&good, 8, 4, |_, _| [1.0; 3]);
    for (args, needles) in [
        (
            vec![
                "--environment",
                good.to_str().unwrap(),
                "--environment-scale",
                "-1",
            ],
            &["--environment-scale -1", "positive"][..],
        ),
        (
            vec![
                "--environment",
                good.to_str().unwrap(),
                "--environment-rotation",
                "inf",
            ],
            &["--environment-rotation"][..],
        ),
        (
            vec!["--background", "0.5,zero,1"],
            &["--background \"0.5,zero,1\"", "not a colour"][..],
        ),
        (
            vec!["--background", "-1"],
            &["--background \"-1\"", "non-negative"][..],
        ),
        (
            vec!["--background", "1,2"],
            &["--background \"1,2\"", "R,G,B"][..],
        ),
    ] {
        assert_cli_fails(&cli_render_with(&out, &args), &out, needles);
    }
}

#[test]
fn an_environment_maps_bad_texels_become_zero_with_a_warning_that_counts_them() {
    let (dir, out) = workspace();
    let sky = dir.path().join("holes.exr");
    write_exr(&sky, 8, 4, |x, y| match (x, y) {
        (1, 1) => [f32::NAN, 1.0, 1.0],
        (2, 1) => [1.0, -3.0, 1.0],
        (3, 2) => [f32::INFINITY, 1.0, 1.0],
        _ => [0.5, 0.6, 0.7],
    });
    let (map, warning) = pathwave::scene::EnvironmentMap::load(&sky, 2.0, 0.0).unwrap();
    let warning = warning.expect("a warning");
    assert!(
        warning.contains("3 texels") && warning.contains("holes.exr"),
        "{warning}"
    );
    assert_eq!(map.texels[8 + 1], glam::Vec3::ZERO);
    assert_eq!(map.texels[0], glam::Vec3::new(1.0, 1.2, 1.4), "scaled by 2");
    let output = cli_render_with(&out, &["--environment", sky.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning:") && stderr.contains("3 texels"),
        "{stderr}"
    );
    let image = Film::load_exr(&out.join("image.exr")).unwrap();
    assert!(image.pixels.iter().all(|p| p.is_finite()));
}

// ---------------------------------------------------------------------------------------------
// Accessors, containers and required extensions (issue 18)
// ---------------------------------------------------------------------------------------------

/// The triangle with `edit` applied to its document is refused, naming each of `needles`.
fn assert_edit_rejected(name: &str, edit: impl FnOnce(&mut Value), needles: &[&str]) {
    let (dir, out) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    edit(&mut doc);
    let scene = write_json(dir.path(), name, &doc);
    assert_rejected(&scene, &out, needles);
}

#[test]
fn accessors_of_the_wrong_type_component_or_normalisation() {
    assert_edit_rejected(
        "position_vec2.gltf",
        |d| d["accessors"][0]["type"] = json!("VEC2"),
        &["POSITION (accessor 0)", "type Vec2 is not allowed"],
    );
    assert_edit_rejected(
        "position_u16.gltf",
        |d| d["accessors"][0]["componentType"] = json!(5123),
        &["POSITION (accessor 0)", "component type U16 is not allowed"],
    );
    assert_edit_rejected(
        "position_normalized.gltf",
        |d| d["accessors"][0]["normalized"] = json!(true),
        &["POSITION", "must not be normalized"],
    );
    assert_edit_rejected(
        "indices_float.gltf",
        |d| d["accessors"][1]["componentType"] = json!(5126),
        &["indices (accessor 1)", "component type F32 is not allowed"],
    );
    // Texture coordinates as unsigned bytes must be normalized.
    assert_edit_rejected(
        "uv_u8.gltf",
        |d| {
            d["accessors"]
                .as_array_mut()
                .unwrap()
                .push(json!({"bufferView": 0, "componentType": 5121, "count": 3, "type": "VEC2"}));
            d["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(2);
        },
        &["TEXCOORD", "U8 components must be normalized"],
    );
}

#[test]
fn accessors_that_overrun_their_view_or_buffer() {
    assert_edit_rejected(
        "count_too_large.gltf",
        |d| d["accessors"][0]["count"] = json!(100),
        &[
            "POSITION (accessor 0)",
            "100 elements",
            "buffer view 0 has 36",
        ],
    );
    assert_edit_rejected(
        "count_zero.gltf",
        |d| d["accessors"][0]["count"] = json!(0),
        &["POSITION", "count 0"],
    );
    assert_edit_rejected(
        "offset_past_view.gltf",
        |d| d["accessors"][0]["byteOffset"] = json!(8),
        &["POSITION", "from byteOffset 8", "buffer view 0 has 36"],
    );
    assert_edit_rejected(
        "offset_misaligned.gltf",
        |d| d["accessors"][0]["byteOffset"] = json!(2),
        &[
            "POSITION",
            "byteOffset 2 is not a multiple of its component size 4",
        ],
    );
    assert_edit_rejected(
        "view_past_buffer.gltf",
        |d| d["bufferViews"][0]["byteLength"] = json!(4000),
        &["buffer view 0 spans bytes 0..4000 of buffer 0"],
    );
    assert_edit_rejected(
        "stride_too_small.gltf",
        |d| d["bufferViews"][0]["byteStride"] = json!(8),
        &["byteStride 8 of buffer view 0"],
    );
    assert_edit_rejected(
        "stride_past_view.gltf",
        |d| d["bufferViews"][0]["byteStride"] = json!(16),
        &["stride 16", "buffer view 0 has 36"],
    );
    assert_edit_rejected(
        "indices_strided.gltf",
        |d| d["bufferViews"][1]["byteStride"] = json!(4),
        &["indices", "byteStride, which index data may not have"],
    );
}

#[test]
fn sparse_accessors_are_checked() {
    // A sparse POSITION accessor over the triangle, its indices and values in view 1 (the
    // u16 index data 0, 1, 2) and view 0 (the positions).
    let sparse = |count: usize, index_offset: usize| {
        json!({"count": count,
               "indices": {"bufferView": 1, "byteOffset": index_offset, "componentType": 5123},
               "values": {"bufferView": 0}})
    };
    assert_edit_rejected(
        "sparse_count.gltf",
        |d| d["accessors"][0]["sparse"] = sparse(4, 0),
        &[
            "POSITION",
            "sparse count 4 is not between 1 and the accessor's 3",
        ],
    );
    assert_edit_rejected(
        "sparse_indices_overrun.gltf",
        |d| d["accessors"][0]["sparse"] = sparse(3, 2),
        &[
            "POSITION",
            "3 sparse indices of 2 bytes from byteOffset 2 overrun buffer view 1",
        ],
    );
    assert_edit_rejected(
        "sparse_index_past_count.gltf",
        |d| {
            d["accessors"][0]["count"] = json!(2);
            d["accessors"][0]["sparse"] = sparse(2, 2);
        },
        &[
            "POSITION",
            "sparse index 2 (entry 1) is past the accessor's 2 elements",
        ],
    );
    // A good sparse accessor still loads.
    let (dir, _) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    doc["accessors"][0]["sparse"] = sparse(3, 0);
    let scene = write_json(dir.path(), "sparse_ok.gltf", &doc);
    Scene::load_sized(&scene, 8, 8).expect("a valid sparse accessor");
}

#[test]
fn a_required_extension_pathwave_lacks_is_refused() {
    assert_edit_rejected(
        "draco.gltf",
        |d| {
            d["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
            d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
        },
        &["requires KHR_draco_mesh_compression (extensionsRequired)"],
    );
    // One the gltf crate knows and pathwave does not.
    assert_edit_rejected(
        "unlit.gltf",
        |d| {
            d["extensionsUsed"] = json!(["KHR_materials_unlit"]);
            d["extensionsRequired"] = json!(["KHR_materials_unlit"]);
        },
        &["requires KHR_materials_unlit (extensionsRequired)"],
    );
    // One pathwave reads and the gltf crate does not list: accepted.
    let (dir, _) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    doc["extensionsUsed"] = json!(["KHR_materials_volume", "KHR_materials_transmission"]);
    doc["extensionsRequired"] = json!(["KHR_materials_volume", "KHR_materials_transmission"]);
    let scene = write_json(dir.path(), "volume_required.gltf", &doc);
    Scene::load_sized(&scene, 8, 8).expect("KHR_materials_volume is supported");
    // Used but not required: a warning, and the scene loads.
    let (dir, _) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    doc["extensionsUsed"] = json!(["EXT_unknown_thing"]);
    let scene = write_json(dir.path(), "used.gltf", &doc);
    let s = Scene::load_sized(&scene, 8, 8).unwrap();
    assert!(
        s.warnings.iter().any(|w| w.contains("EXT_unknown_thing")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn non_finite_attributes_are_dropped_with_a_count() {
    let (dir, out) = workspace();
    let uvs = [[f32::NAN, 0.0], [1.0, f32::INFINITY], [0.0, 1.0]];
    let (mut doc, mut bin) = gltf_parts(&Prim {
        uvs: Some(&uvs),
        ..Prim::triangle()
    });
    // NORMAL: one NaN of three.
    let start = bin.len();
    for n in [[0.0f32, 0.0, 1.0], [f32::NAN, 0.0, 1.0], [0.0, 0.0, 1.0]] {
        for c in n {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    doc["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": start, "byteLength": 36}));
    doc["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC3"}));
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(3);
    doc["buffers"] = json!([{
        "byteLength": bin.len(),
        "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin))
    }]);
    let scene = write_json(dir.path(), "nan_attributes.gltf", &doc);
    let s = Scene::load_sized(&scene, 8, 8).unwrap();
    let said = |needle: &str| s.warnings.iter().any(|w| w.contains(needle));
    assert!(said("1 NORMAL values are not finite"), "{:?}", s.warnings);
    assert!(
        said("2 TEXCOORD_0 values are not finite"),
        "{:?}",
        s.warnings
    );
    assert!(s.normals.iter().all(|n| n.is_finite()));
    assert!(s.uvs.iter().all(|u| u.is_finite()));
    // And it renders a finite image, with the warning on the command line.
    let o = cli_render(&scene, &out.join("nan.exr"), 8, 8);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("NORMAL values are not finite"));
    let film = pathwave::film::Film::load_exr(&out.join("nan.exr")).unwrap();
    assert!(film.pixels.iter().all(|p| p.is_finite()));
}

#[test]
fn glb_containers_with_bad_chunk_lengths_and_bad_data_uris() {
    let (dir, out) = workspace();
    let (doc, bin) = gltf_parts(&Prim::triangle());
    let good = dir.path().join("good.glb");
    std::fs::write(&good, glb(&doc, &bin, None, None)).unwrap();
    Scene::load_sized(&good, 8, 8).expect("a well-formed GLB");

    let cases: [(&str, Vec<u8>); 4] = [
        (
            "json_chunk_too_long.glb",
            glb(&doc, &bin, Some(1 << 20), None),
        ),
        (
            "bin_chunk_too_long.glb",
            glb(&doc, &bin, None, Some(1 << 20)),
        ),
        ("truncated.glb", {
            let g = glb(&doc, &bin, None, None);
            g[..g.len() - 20].to_vec()
        }),
        ("header_only.glb", b"glTF\x02\0\0\0\x0c\0\0\0".to_vec()),
    ];
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let message = load_error(&path);
        println!("{name}: {message}");
        assert!(message.contains(name), "{name}: {message}");
        let o = cli_render(&path, &out.join("x.exr"), 8, 8);
        assert_cli_fails(&o, &out, &[name]);
    }

    // A data URI that is not base64, and one of another media type.
    let mut d = doc.clone();
    d["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@not base64@@@");
    let path = write_json(dir.path(), "bad_base64.gltf", &d);
    assert_rejected(&path, &out, &["buffer 0", "cannot load its data"]);
    let mut d = doc.clone();
    d["buffers"][0]["uri"] = json!("data:text/plain,hello");
    let path = write_json(dir.path(), "not_a_buffer_uri.gltf", &d);
    assert_rejected(&path, &out, &["buffer 0"]);
}

#[test]
fn node_cycles_and_deep_hierarchies_are_refused() {
    assert_edit_rejected(
        "cycle.gltf",
        |d| d["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]),
        &["a cycle?"],
    );
    // A chain 300 deep (no cycle) passes the depth the loader takes as one.
    assert_edit_rejected(
        "deep.gltf",
        |d| {
            let mut nodes: Vec<Value> = (0..300).map(|i| json!({"children": [i + 1]})).collect();
            nodes.push(json!({"mesh": 0}));
            d["nodes"] = json!(nodes);
        },
        &["nested more than 256 levels"],
    );
}

// ---------------------------------------------------------------------------------------------
// Quantised accessors, skins and animations (issue 38)
// ---------------------------------------------------------------------------------------------

/// Appends to `doc` a buffer of `bytes` with a view and an accessor over it (`fields` added to
/// the accessor; a `byteStride` among them goes to the view); returns the accessor's index.
fn push_accessor(doc: &mut Value, bytes: &[u8], fields: Value) -> usize {
    let buffers = doc["buffers"].as_array_mut().unwrap();
    buffers.push(json!({"byteLength": bytes.len(),
        "uri": format!("data:application/octet-stream;base64,{}", common::base64(bytes))}));
    let buffer = buffers.len() - 1;
    let views = doc["bufferViews"].as_array_mut().unwrap();
    let mut view = json!({"buffer": buffer, "byteLength": bytes.len()});
    let mut accessor = fields;
    if let Some(stride) = accessor.as_object_mut().unwrap().remove("byteStride") {
        view["byteStride"] = stride;
    }
    views.push(view);
    accessor["bufferView"] = json!(views.len() - 1);
    let accessors = doc["accessors"].as_array_mut().unwrap();
    accessors.push(accessor);
    accessors.len() - 1
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[test]
fn a_quantised_normal_without_its_normalized_flag_is_refused() {
    let (dir, out) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    doc["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
    doc["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    // Signed bytes (0, 0, 127), padded to 4: KHR_mesh_quantization allows them normalised only.
    let normals = [0u8, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0];
    let fields = json!({"componentType": 5120, "count": 3, "type": "VEC3", "byteStride": 4});
    let n = push_accessor(&mut doc, &normals, fields);
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(n);
    let scene = write_json(dir.path(), "quantised_normal.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &["NORMAL (accessor 2)", "I8 components must be normalized"],
    );
    // With the flag it loads, and the normals read as (0, 0, 1).
    doc["accessors"][n]["normalized"] = json!(true);
    let scene = write_json(dir.path(), "quantised_normal_ok.gltf", &doc);
    let s = Scene::load_sized(&scene, 8, 8).expect("normalised bytes are allowed");
    assert!(
        s.normals.iter().all(|n| *n == glam::Vec3::Z),
        "{:?}",
        s.normals
    );
}

/// The triangle skinned to node 1 (the one joint), with JOINTS_0 `joints` and WEIGHTS_0
/// `weights` for its three vertices.
fn skinned_triangle(joints: [u8; 12], weights: [f32; 12]) -> Value {
    let mut doc = gltf_json(&Prim::triangle());
    let j = push_accessor(
        &mut doc,
        &joints,
        json!({"componentType": 5121, "count": 3, "type": "VEC4"}),
    );
    let w = push_accessor(
        &mut doc,
        &f32_bytes(&weights),
        json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
    );
    let attributes = &mut doc["meshes"][0]["primitives"][0]["attributes"];
    attributes["JOINTS_0"] = json!(j);
    attributes["WEIGHTS_0"] = json!(w);
    doc["nodes"] = json!([{"mesh": 0, "skin": 0}, {"translation": [0.0, 0.0, 1.0]}]);
    doc["scenes"] = json!([{"nodes": [0, 1]}]);
    doc["skins"] = json!([{"joints": [1]}]);
    doc
}

#[test]
fn a_joint_index_past_the_skins_joints_is_refused() {
    let (dir, out) = workspace();
    let one = [1.0, 0.0, 0.0, 0.0];
    let doc = skinned_triangle(
        [0, 0, 0, 0, 5, 0, 0, 0, 0, 0, 0, 0],
        [one, one, one].concat().try_into().unwrap(),
    );
    let scene = write_json(dir.path(), "joint_past_skin.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &[
            "JOINTS_0 (accessor 2)",
            "vertex 1 names joint 5",
            "past the 1 joints of skin 0",
        ],
    );
}

#[test]
fn skin_weights_that_sum_to_zero_fall_back_to_the_node_with_a_warning() {
    let (dir, out) = workspace();
    let one = [1.0, 0.0, 0.0, 0.0];
    let weights = [one, [0.0; 4], one].concat().try_into().unwrap();
    let doc = skinned_triangle([0; 12], weights);
    let scene = write_json(dir.path(), "weights_zero.gltf", &doc);
    let s = Scene::load_sized(&scene, 8, 8).expect("a warning, not an error");
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("1 vertices have skin weights") && w.contains("sum to 0")),
        "{:?}",
        s.warnings
    );
    // Vertices 0 and 2 follow the joint (z = 1); vertex 1 its node (z = 0); nothing is NaN.
    assert!(s.positions.iter().all(|p| p.is_finite()));
    let z: Vec<f32> = s.positions.iter().map(|p| p.z).collect();
    assert!(z.contains(&0.0) && z.contains(&1.0), "{z:?}");
    let o = cli_render(&scene, &out.join("weights.exr"), 8, 8);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sum to 0"));
}

#[test]
fn an_animation_sampler_whose_input_does_not_increase_is_refused() {
    let (dir, out) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    let input = push_accessor(
        &mut doc,
        &f32_bytes(&[0.0, 1.0, 1.0]),
        json!({"componentType": 5126, "count": 3, "type": "SCALAR"}),
    );
    let output = push_accessor(
        &mut doc,
        &f32_bytes(&[0.0; 9]),
        json!({"componentType": 5126, "count": 3, "type": "VEC3"}),
    );
    doc["animations"] = json!([{"name": "wobble",
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
        "samplers": [{"input": input, "output": output}]}]);
    let scene = write_json(dir.path(), "sampler_not_increasing.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &[
            "animation 0 'wobble' sampler 0",
            "input times must increase",
            "key 2 at 1 s follows 1 s",
        ],
    );
}

#[test]
fn a_time_that_is_nan_or_negative_is_refused() {
    for time in ["NaN", "-1", "inf"] {
        let (_dir, out) = workspace();
        let arg = format!("--time={time}");
        let o = cli_render_with(&out, &[&arg]);
        assert_cli_fails(&o, &out, &["time", "not a finite, non-negative number"]);
        let options = pathwave::scene::LoadOptions {
            time: time.parse().unwrap(),
            ..Default::default()
        };
        let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf");
        let e = Scene::load_with(&scene, 8, 8, &options).expect_err("a bad time");
        assert!(e.to_string().contains("time"), "{e}");
    }
}

/// The triangle with one material and the variants `names` (KHR_materials_variants), its
/// primitive mapped by `mappings`.
fn with_variants(d: &mut Value, names: &[&str], mappings: Value) {
    d["materials"] = json!([{ "name": "grey" }]);
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    d["extensionsUsed"] = json!(["KHR_materials_variants"]);
    let variants: Vec<Value> = names.iter().map(|n| json!({ "name": n })).collect();
    d["extensions"] = json!({ "KHR_materials_variants": { "variants": variants } });
    d["meshes"][0]["primitives"][0]["extensions"] =
        json!({ "KHR_materials_variants": { "mappings": mappings } });
}

#[test]
fn a_variant_that_names_no_material() {
    assert_edit_rejected(
        "variant_material_past_the_end.gltf",
        |d| with_variants(d, &["red"], json!([{ "material": 5, "variants": [0] }])),
        &[
            "mesh 0 primitive 0",
            "KHR_materials_variants mapping 0",
            "names material 5",
            "1 materials",
        ],
    );
    // The mapping is checked whichever variant is rendered: here the default.
    assert_edit_rejected(
        "variant_past_the_end.gltf",
        |d| with_variants(d, &["red"], json!([{ "material": 0, "variants": [0, 3] }])),
        &["mesh 0 primitive 0", "names variant 3", "1 variants"],
    );
}

/// `pathwave render SCENE --variant NAME` at 8×8, one sample.
fn cli_render_variant(scene: &Path, out: &Path, variant: &str) -> Output {
    cli_render_scene_with(scene, out, &["--variant", variant])
}

#[test]
fn an_unknown_variant_name() {
    let (dir, out) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    with_variants(
        &mut doc,
        &["red", "blue"],
        json!([{ "material": 0, "variants": [0, 1] }]),
    );
    let scene = write_json(dir.path(), "variants.gltf", &doc);
    let options = |v: &str| pathwave::scene::LoadOptions {
        variant: Some(v.into()),
        time: 0.0,
    };
    Scene::load_with(&scene, 8, 8, &options("blue")).expect("a variant the file has");
    let needles = [
        "no variant 'green'",
        "the file's variants are 'red', 'blue'",
    ];
    // The setting is at fault, not the file: an Error::Settings that names the file.
    let error = Scene::load_with(&scene, 8, 8, &options("green")).unwrap_err();
    assert!(matches!(error, pathwave::Error::Settings(_)), "{error:?}");
    let message = error.to_string();
    assert_mentions("Scene::load_with", &message, &needles);
    assert_mentions(
        "Scene::load_with",
        &message,
        &[&scene.display().to_string()],
    );
    assert_cli_fails(&cli_render_variant(&scene, &out, "green"), &out, &needles);
    // A file without variants says so.
    let plain = write_json(dir.path(), "plain.gltf", &gltf_json(&Prim::triangle()));
    let o = cli_render_variant(&plain, &out, "red");
    assert_cli_fails(&o, &out, &["no variant 'red'", "no material variants"]);
}

#[test]
fn a_required_basisu_texture() {
    let basisu = |d: &mut Value, required: bool| {
        d["materials"] =
            json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
        d["meshes"][0]["primitives"][0]["material"] = json!(0);
        d["images"] = json!([{ "uri": "colour.ktx2" }, { "uri": "missing.png" }]);
        d["extensionsUsed"] = json!(["KHR_texture_basisu"]);
        if required {
            // Required: the texture has no `source` to fall back on.
            d["textures"] = json!([{ "extensions": { "KHR_texture_basisu": { "source": 0 } } }]);
            d["extensionsRequired"] = json!(["KHR_texture_basisu"]);
        } else {
            d["textures"] =
                json!([{ "source": 1, "extensions": { "KHR_texture_basisu": { "source": 0 } } }]);
        }
    };
    assert_edit_rejected(
        "basisu_required.gltf",
        |d| basisu(d, true),
        &[
            "requires KHR_texture_basisu",
            "for the KTX2 (Basis Universal) images of texture 0",
            "PNG or JPEG",
        ],
    );
    // Used, not required: the texture's `source` is read instead, and the warning says so.
    let (dir, _out) = workspace();
    let mut doc = gltf_json(&Prim::triangle());
    basisu(&mut doc, false);
    let scene = Scene::load_sized(&write_json(dir.path(), "basisu_used.gltf", &doc), 8, 8)
        .expect("a used KHR_texture_basisu has a fallback");
    let said = |needle: &str| scene.warnings.iter().any(|w| w.contains(needle));
    assert!(
        said("texture 0 (image 1): its KHR_texture_basisu image (KTX2 (Basis Universal)) cannot be decoded; its fallback image 1 is used"),
        "{:#?}",
        scene.warnings
    );
    assert!(said("cannot read the image"), "{:#?}", scene.warnings);
}

#[test]
fn required_draco_compression_is_refused_with_what_to_do() {
    let ext = "KHR_draco_mesh_compression";
    assert_edit_rejected(
        &format!("{ext}.gltf"),
        |d| {
            d["extensionsUsed"] = json!([ext]);
            d["extensionsRequired"] = json!([ext]);
        },
        &[
            &format!("requires {ext}"),
            "no decoder",
            "decompress it first",
        ],
    );
}

/// The triangle with its positions (buffer view 0) compressed by `EXT_meshopt_compression`
/// (ATTRIBUTES, version 0 as the extension requires): the stream after the indices in buffer
/// 0, the view's own buffer a placeholder without data marked as the fallback.
fn meshopt_triangle() -> Value {
    let (mut doc, mut bin) = gltf_parts(&Prim::triangle());
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let stream = meshopt::encode_vertex_buffer_level(&TRIANGLE[..], 2, Some(0)).unwrap();
    let start = bin.len();
    bin.extend_from_slice(&stream);
    doc["buffers"] = json!([
        {"byteLength": bin.len(),
         "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin))},
        {"byteLength": 36, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}
    ]);
    doc["bufferViews"][0]["buffer"] = json!(1);
    doc["bufferViews"][0]["extensions"] = json!({"EXT_meshopt_compression": {
        "buffer": 0, "byteOffset": start, "byteLength": stream.len(), "byteStride": 12,
        "count": 3, "mode": "ATTRIBUTES"
    }});
    doc["extensionsUsed"] = json!(["EXT_meshopt_compression"]);
    doc["extensionsRequired"] = json!(["EXT_meshopt_compression"]);
    doc
}

/// `meshopt_triangle` with `edit` applied is refused, naming buffer view 0 and `needles`.
fn assert_meshopt_rejected(name: &str, edit: impl FnOnce(&mut Value), needles: &[&str]) {
    let (dir, out) = workspace();
    let mut doc = meshopt_triangle();
    edit(&mut doc);
    let scene = write_json(dir.path(), name, &doc);
    let mut all = vec!["buffer view 0: EXT_meshopt_compression"];
    all.extend_from_slice(needles);
    assert_rejected(&scene, &out, &all);
}

#[test]
fn malformed_meshopt_compression_is_refused_with_the_buffer_view() {
    // The good one loads, with the triangle's positions.
    let (dir, _) = workspace();
    let scene = write_json(dir.path(), "meshopt.gltf", &meshopt_triangle());
    let s = Scene::load_sized(&scene, 8, 8).expect("a valid compressed view");
    assert_eq!(s.positions.len(), 3);
    let stream = |d: &Value| {
        let e = &d["bufferViews"][0]["extensions"]["EXT_meshopt_compression"];
        (
            e["byteOffset"].as_u64().unwrap() as usize,
            e["byteLength"].as_u64().unwrap() as usize,
        )
    };
    // A corrupt stream: its bytes past the header changed, then cut short.
    let rewrite = |d: &mut Value, f: &dyn Fn(&mut Vec<u8>, usize, usize)| {
        let (start, len) = stream(d);
        let uri = d["buffers"][0]["uri"].as_str().unwrap().to_owned();
        let mut bin = data_uri_bytes(&uri);
        f(&mut bin, start, len);
        d["buffers"][0]["uri"] = json!(format!(
            "data:application/octet-stream;base64,{}",
            common::base64(&bin)
        ));
        d["buffers"][0]["byteLength"] = json!(bin.len());
    };
    assert_meshopt_rejected(
        "meshopt_corrupt.gltf",
        |d| rewrite(d, &|bin, start, len| bin[start + 1..start + len].fill(0xff)),
        &[
            "ATTRIBUTES stream of",
            "does not decode to 3 elements of 12 bytes",
        ],
    );
    assert_meshopt_rejected(
        "meshopt_truncated.gltf",
        |d| {
            let (_, len) = stream(d);
            ext(d)["byteLength"] = json!(len - 8);
        },
        &[
            "does not decode",
            "a byteLength that does not match the stream",
        ],
    );
    assert_meshopt_rejected(
        "meshopt_version_1.gltf",
        |d| rewrite(d, &|bin, start, _| bin[start] = 0xa1),
        &["stream begins with byte 0xa1, not 0xa0"],
    );
    assert_meshopt_rejected(
        "meshopt_unknown_filter.gltf",
        |d| ext(d)["filter"] = json!("COLOR"),
        &["filter \"COLOR\" is not one of"],
    );
    assert_meshopt_rejected(
        "meshopt_unknown_mode.gltf",
        |d| ext(d)["mode"] = json!("POINTS"),
        &["mode \"POINTS\" is not one of"],
    );
    assert_meshopt_rejected(
        "meshopt_past_buffer.gltf",
        |d| ext(d)["byteOffset"] = json!(1000),
        &["is not inside buffer 0"],
    );
    assert_meshopt_rejected(
        "meshopt_no_such_buffer.gltf",
        |d| ext(d)["buffer"] = json!(7),
        &["buffer 7, and the file has 2 buffers"],
    );
    assert_meshopt_rejected(
        "meshopt_overflow.gltf",
        |d| ext(d)["count"] = json!(u64::MAX / 4),
        &["overflows"],
    );
    assert_meshopt_rejected(
        "meshopt_stride_for_mode.gltf",
        |d| {
            ext(d)["mode"] = json!("TRIANGLES");
        },
        &["byteStride 12 is not 2 or 4, as TRIANGLES needs"],
    );
    assert_meshopt_rejected(
        "meshopt_stride_for_filter.gltf",
        |d| ext(d)["filter"] = json!("OCTAHEDRAL"),
        &["byteStride 12 is not 4 or 8, as the OCTAHEDRAL filter needs"],
    );
    assert_meshopt_rejected(
        "meshopt_size.gltf",
        |d| ext(d)["count"] = json!(2),
        &["count 2 × byteStride 12 is 24 bytes, but the buffer view's byteLength is 36"],
    );
    assert_meshopt_rejected(
        "meshopt_no_stride.gltf",
        |d| {
            ext(d).as_object_mut().unwrap().remove("byteStride");
        },
        &["no byteStride, which is required"],
    );
    // A fallback buffer holds no data for uncompressed views.
    let (dir, out) = workspace();
    let mut doc = meshopt_triangle();
    doc["bufferViews"][1]["buffer"] = json!(1);
    let scene = write_json(dir.path(), "meshopt_fallback_read.gltf", &doc);
    assert_rejected(
        &scene,
        &out,
        &[
            "buffer view 1 is not compressed, yet it reads buffer 1",
            "fallback",
        ],
    );
}

/// The `EXT_meshopt_compression` object of buffer view 0 of `d`.
fn ext(d: &mut Value) -> &mut Value {
    &mut d["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]
}

/// The bytes of a base64 `data:` URI.
fn data_uri_bytes(uri: &str) -> Vec<u8> {
    let text = uri.split_once(',').unwrap().1.trim_end_matches('=');
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        _ => 63,
    };
    let mut out = Vec::new();
    let (mut acc, mut nbits) = (0u32, 0);
    for c in text.bytes() {
        acc = acc << 6 | value(c) as u32;
        nbits += 6;
        if nbits >= 8 {
            nbits -= 8;
            out.push((acc >> nbits) as u8);
        }
    }
    out
}

#[test]
fn material_extension_values_out_of_range_are_replaced_with_a_warning() {
    // Issue 38's bad inputs: each loads with a warning that names the material and the value,
    // and renders finite with every estimator.
    assert_material_warns(
        "huge_coat",
        json!({"name": "lacquer",
               "extensions": {"KHR_materials_clearcoat": {"clearcoatFactor": 1e30}}}),
        &["material 0 'lacquer'", "clearcoatFactor", "using 1"],
    );
    assert_material_warns(
        "negative_sheen_roughness",
        json!({"name": "velvet",
               "extensions": {"KHR_materials_sheen": {"sheenColorFactor": [1.0, 0.5, 0.5],
                                                      "sheenRoughnessFactor": -1.0}}}),
        &["material 0 'velvet'", "sheenRoughnessFactor -1", "using 0"],
    );
    assert_material_warns(
        "backwards_thickness",
        json!({"name": "film",
               "extensions": {"KHR_materials_iridescence": {"iridescenceFactor": 1.0,
                   "iridescenceThicknessMinimum": 500.0, "iridescenceThicknessMaximum": 100.0}}}),
        &["material 0 'film'", "thickness range", "runs backwards"],
    );
    assert_material_warns(
        "sheen_colour_not_a_colour",
        json!({"name": "cloth",
               "extensions": {"KHR_materials_sheen": {"sheenColorFactor": [2.0, -1.0, 0.5]}}}),
        &[
            "material 0 'cloth'",
            "sheenColorFactor",
            "not a colour in [0, 1]",
        ],
    );
}

#[test]
fn a_material_extension_texture_past_the_files_textures_is_refused() {
    let (dir, _out) = workspace();
    for (key, what) in [
        ("clearcoatTexture", "clearcoat texture"),
        ("clearcoatNormalTexture", "clearcoat normal texture"),
    ] {
        let mut doc = gltf_json(&Prim::triangle());
        doc["meshes"][0]["primitives"][0]["material"] = json!(0);
        doc["extensionsUsed"] = json!(["KHR_materials_clearcoat"]);
        doc["materials"] = json!([{"name": "lacquer", "extensions": {"KHR_materials_clearcoat": {
            "clearcoatFactor": 1.0, key: {"index": 7}}}}]);
        let path = write_json(dir.path(), &format!("{key}.gltf"), &doc);
        assert_load_error(&path, &["material 0 'lacquer'", what, "index 7"]);
    }
}
