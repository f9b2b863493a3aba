//! Real glTF 2.0 files written by others: every one must load and render (a finite image with a
//! non-zero mean), and every feature it uses that pathwave does not support must be named in a
//! warning.
//!
//! Two corpora: the Khronos sample models in `../shared/gltf-samples` (beside the repository; the
//! tests that need it say they are skipped when it is absent), and the few CC0 / CC-BY-4.0 ones
//! copied with their licences into `tests/data/models`, which always run.

mod common;

use pathwave::film::Film;
use pathwave::render::{self, RenderJob};
use pathwave::scene::Scene;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;

const SIZE: u32 = 64;

/// More triangles than this and a model is rendered with one sample per pixel.
const BIG_MODEL: usize = 100_000;

/// Extensions the loader implements (mirrors `SUPPORTED_EXTENSIONS` in src/scene/gltf_loader.rs).
const SUPPORTED_EXTENSIONS: &[&str] = &[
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
];

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/gltf-samples`, or None (and a line the harness shows) when it is absent;
/// `.ci/run` sets PATHWAVE_REQUIRE_CORPUS, so there it must exist.
fn shared_samples(test: &str) -> Option<PathBuf> {
    let dir = manifest_dir().join("../shared/gltf-samples");
    if dir.is_dir() {
        Some(dir)
    } else {
        common::skip(
            "corpus test",
            &format!(
                "{test}: {} is absent (the shared glTF sample corpus lives beside the repository)",
                dir.display()
            ),
            "PATHWAVE_REQUIRE_CORPUS",
        );
        None
    }
}

fn bundled_models() -> PathBuf {
    manifest_dir().join("tests/data/models")
}

/// Every .gltf and .glb under `root`, sorted.
/// The shared corpus's models that MANIFEST.md lists (the 21 this suite holds pathwave to).
/// The 13 of EXTENDED.md use extensions pathwave does not read yet (issue 38 takes them on).
fn manifest_models(root: &Path) -> Vec<PathBuf> {
    let manifest = std::fs::read_to_string(root.join("MANIFEST.md")).unwrap_or_default();
    // Each row: | model | `file`<br>`file` ... |: the files MANIFEST.md checks.
    let mut listed = Vec::new();
    for row in manifest.lines().filter_map(|l| l.strip_prefix("| ")) {
        let cols: Vec<&str> = row.split(" | ").collect();
        if cols.len() < 2 {
            continue;
        }
        for file in cols[1].split('`').skip(1).step_by(2) {
            listed.push(format!("{}/{file}", cols[0]));
        }
    }
    find_models(root)
        .into_iter()
        .filter(|p| {
            let rel = p.strip_prefix(root).unwrap_or(p);
            listed.contains(&rel.to_string_lossy().replace('\\', "/"))
        })
        .collect()
}

fn find_models(root: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
            {
                found.push(path);
            }
        }
    }
    found.sort();
    found
}

/// The model's folder name: the first component of `path` under `root`.
fn model_name(root: &Path, path: &Path) -> String {
    path.strip_prefix(root)
        .ok()
        .and_then(|p| p.components().next())
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// A feature the file uses that pathwave does not support, and how its warning is recognised:
/// a warning about `subject` (a prefix such as "material 3", or "" for any) containing `text`.
#[derive(Debug)]
struct Unsupported {
    subject: String,
    text: String,
}

impl Unsupported {
    fn new(subject: impl Into<String>, text: impl Into<String>) -> Self {
        Unsupported {
            subject: subject.into(),
            text: text.into(),
        }
    }

    /// "material 1" must not match "material 12 …": the subject ends at ':' or ' '.
    fn is_named_by(&self, warning: &str) -> bool {
        let about_subject = self.subject.is_empty()
            || warning
                .strip_prefix(self.subject.as_str())
                .is_some_and(|rest| rest.starts_with(':') || rest.starts_with(' '));
        about_subject && warning.contains(&self.text)
    }
}

/// What the glTF document uses that the loader does not support, read from the document itself
/// (not from the loader), with the words its warning must contain.
fn unsupported_features(path: &Path) -> Vec<Unsupported> {
    let gltf = gltf::Gltf::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = &gltf.document;
    let mut features = Vec::new();
    for ext in doc.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            features.push(Unsupported::new("extension", ext));
        }
    }
    // Animations are evaluated; of several that animate the same node and property
    // (alternative takes, as Fox's), the first is shown and a warning says so.
    let mut targets = std::collections::BTreeSet::new();
    let mut alternatives = false;
    for a in doc.animations() {
        let mine: std::collections::BTreeSet<_> = a
            .channels()
            .map(|c| {
                (
                    c.target().node().index(),
                    format!("{:?}", c.target().property()),
                )
            })
            .collect();
        alternatives |= !mine.is_disjoint(&targets);
        targets.extend(mine);
    }
    if alternatives {
        features.push(Unsupported::new("", "alternative takes"));
    }
    for (i, m) in doc.materials().enumerate() {
        let subject = format!("material {i}");
        let pbr = m.pbr_metallic_roughness();
        if let Some(n) = m.normal_texture() {
            if n.tex_coord() > 1 {
                features.push(Unsupported::new(&subject, "TEXCOORD_"));
            }
        }
        if m.occlusion_texture().is_some() {
            // Said once per file, of no material.
            features.push(Unsupported::new("", "occlusion textures are ignored"));
        }
        let textures = [
            pbr.base_color_texture(),
            pbr.metallic_roughness_texture(),
            m.emissive_texture(),
            m.transmission().and_then(|t| t.transmission_texture()),
        ];
        for t in textures.into_iter().flatten() {
            let set = t
                .texture_transform()
                .and_then(|x| x.tex_coord())
                .unwrap_or(t.tex_coord());
            if set > 1 {
                features.push(Unsupported::new(&subject, "TEXCOORD_"));
            }
        }
        if let Some(v) = m.volume() {
            if v.attenuation_distance().is_finite() {
                features.push(Unsupported::new(&subject, "volume attenuation"));
            }
        }
    }
    // Nodes of the scene that is rendered.
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let mut stack: Vec<gltf::Node> = scene.into_iter().flat_map(|s| s.nodes()).collect();
    while let Some(node) = stack.pop() {
        if let Some(cam) = node.camera() {
            if let gltf::camera::Projection::Orthographic(_) = cam.projection() {
                features.push(Unsupported::new(
                    format!("node {}", node.index()),
                    "orthographic camera",
                ));
            }
        }
        stack.extend(node.children());
    }
    features
}

/// What one model gave.
struct Outcome {
    scene: Scene,
    film: Film,
    spp: u32,
    seconds: f64,
}

/// Loads at 64x64 and renders with the path integrator; any failure is returned as text.
fn load_and_render(path: &Path) -> Result<Outcome, String> {
    let start = Instant::now();
    let scene = catch_unwind(|| Scene::load_sized(path, SIZE, SIZE))
        .map_err(|_| "Scene::load panicked".to_string())?
        .map_err(|e| format!("cannot load: {e}"))?;
    let spp = if scene.triangle_count() > BIG_MODEL {
        1
    } else {
        2
    };
    let settings = RenderJob {
        spp,
        max_depth: 4,
        ..RenderJob::default()
    };
    let rendered = catch_unwind(AssertUnwindSafe(|| {
        let bvh = render::build_bvh(&scene);
        render::render_cpu(&scene, &bvh, &settings, &|_| {})
    }))
    .map_err(|_| "rendering panicked".to_string())?
    .map_err(|e| format!("cannot render: {e}"))?;
    let film = rendered.film;
    if (film.width, film.height) != (SIZE, SIZE) {
        return Err(format!(
            "the image is {}x{}, not {SIZE}x{SIZE}",
            film.width, film.height
        ));
    }
    if rendered.invalid_samples > 0 {
        return Err(format!(
            "{} samples were not finite",
            rendered.invalid_samples
        ));
    }
    if let Some(i) = film.pixels.iter().position(|p| !p.is_finite()) {
        return Err(format!("pixel {i} is not finite: {:?}", film.pixels[i]));
    }
    let mean = film.mean();
    if !mean.is_finite() || mean <= 0.0 {
        return Err(format!("the image is black (mean {mean})"));
    }
    Ok(Outcome {
        scene,
        film,
        spp,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Renders every model under `root`, checks its warnings name every unsupported feature it uses
/// (and that a model using none has no "not supported" warning); panics listing all failures.
fn check_all(root: &Path, models: &[PathBuf]) {
    let mut failures = Vec::new();
    for path in models {
        let rel = path
            .strip_prefix(root)
            .unwrap_or(path)
            .display()
            .to_string();
        let outcome = match load_and_render(path) {
            Ok(o) => o,
            Err(e) => {
                failures.push(format!("{rel}: {e}"));
                continue;
            }
        };
        let warnings = &outcome.scene.warnings;
        println!(
            "{rel}: {} triangles, {} spp, mean {:.4}, {:.2} s, {} warnings",
            outcome.scene.triangle_count(),
            outcome.spp,
            outcome.film.mean(),
            outcome.seconds,
            warnings.len()
        );
        for w in warnings {
            println!("    warning: {w}");
        }
        let features = unsupported_features(path);
        for f in &features {
            if !warnings.iter().any(|w| f.is_named_by(w)) {
                failures.push(format!(
                    "{rel}: no warning about {:?} ({:?}); warnings: {warnings:#?}",
                    f.text, f.subject
                ));
            }
        }
        if features.is_empty() {
            for w in warnings.iter().filter(|w| w.contains("not supported")) {
                failures.push(format!("{rel}: uses nothing unsupported, yet warns: {w}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} models failed:\n{}",
        failures.len(),
        models.len(),
        failures.join("\n")
    );
}

/// Model files the table of `manifest` (MANIFEST.md or EXTENDED.md) names (backquoted
/// .gltf/.glb paths after the model name).
fn manifest_files(root: &Path, manifest: &str) -> Vec<PathBuf> {
    let text = std::fs::read_to_string(root.join(manifest)).unwrap_or_default();
    let mut files = Vec::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 3 || cells[1].is_empty() || cells[1] == "model" || cells[1] == "---" {
            continue;
        }
        let model = cells[1];
        for (i, piece) in cells[2].split('`').enumerate() {
            let is_model_file = piece.ends_with(".gltf") || piece.ends_with(".glb");
            if i % 2 == 1 && is_model_file && piece.contains('/') {
                files.push(root.join(model).join(piece));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_shared_sample_loads_renders_and_warns() {
    let Some(root) = shared_samples("every_shared_sample_loads_renders_and_warns") else {
        return;
    };
    let start = Instant::now();
    let models = manifest_models(&root);
    assert!(
        !models.is_empty(),
        "no .gltf or .glb under {}",
        root.display()
    );
    // The walk finds at least every file the manifest lists (both glTF-Binary and -Embedded).
    let listed = manifest_files(&root, "MANIFEST.md");
    assert!(!listed.is_empty(), "cannot read the manifest's table");
    for f in &listed {
        assert!(
            models.contains(f),
            "{} is listed but was not found",
            f.display()
        );
    }
    check_all(&root, &models);
    println!(
        "{} models from {} in {:.1} s",
        models.len(),
        root.display(),
        start.elapsed().as_secs_f64()
    );
}

/// Named expectations, written by hand from the files (independent of `unsupported_features`).
#[test]
fn shared_samples_name_their_unsupported_features() {
    let Some(root) = shared_samples("shared_samples_name_their_unsupported_features") else {
        return;
    };
    let expected: &[(&str, &[&str])] = &[
        ("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf", &[]),
        (
            "TransmissionRoughnessTest/glTF-Binary/TransmissionRoughnessTest.glb",
            &[],
        ),
        (
            "Cameras/glTF-Embedded/Cameras.gltf",
            &["orthographic camera"],
        ),
        (
            "MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb",
            &[],
        ),
        ("Avocado/glTF/Avocado.gltf", &[]),
        ("Avocado/glTF-Quantized/Avocado.gltf", &[]),
        ("CesiumMan/glTF-Binary/CesiumMan.glb", &[]),
        (
            "Fox/glTF-Binary/Fox.glb",
            &["animation 1 'Walk', animation 2 'Run' animate what animation 0 'Survey' animates"],
        ),
        (
            "DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
            &["occlusion textures"],
        ),
        (
            "NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
            &["occlusion textures"],
        ),
        ("Suzanne/glTF/Suzanne.gltf", &[]),
        (
            "EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb",
            &[],
        ),
        ("Box/glTF-Binary/Box.glb", &[]),
        ("BoxTextured/glTF-Embedded/BoxTextured.gltf", &[]),
    ];
    let mut failures = Vec::new();
    for (rel, needles) in expected {
        let path = root.join(rel);
        let scene = match Scene::load_sized(&path, SIZE, SIZE) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{rel}: {e}"));
                continue;
            }
        };
        for n in *needles {
            if !scene.warnings.iter().any(|w| w.contains(n)) {
                failures.push(format!(
                    "{rel}: no warning contains {n:?}; warnings: {:#?}",
                    scene.warnings
                ));
            }
        }
        if needles.is_empty() {
            for w in scene
                .warnings
                .iter()
                .filter(|w| w.contains("not supported"))
            {
                failures.push(format!("{rel}: unexpected warning: {w}"));
            }
        }
    }
    // KHR_lights_punctual is implemented: the lamp's five point lights are read, radiometric.
    let path = root.join("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf");
    if let Ok(scene) = Scene::load_sized(&path, SIZE, SIZE) {
        let lights = &scene.emitters.punctual;
        let intensities: Vec<f32> = lights.iter().map(|l| l.intensity.max_element()).collect();
        let expected = [15.0, 1.5, 80.0 * 0.590619, 80.0 * 0.590619, 180.0];
        let same = intensities.len() == 5
            && intensities
                .iter()
                .zip(expected)
                .all(|(a, b)| (a - b).abs() < 1e-3);
        if !same {
            failures.push(format!("LightsPunctualLamp: lights read as {lights:?}"));
        }
    }
    // The emissive-strength extension is implemented: the test model has emitters.
    let path = root.join("EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb");
    if let Ok(scene) = Scene::load_sized(&path, SIZE, SIZE) {
        if scene.warnings.iter().any(|w| w.contains("no emitters")) {
            failures.push("EmissiveStrengthTest: its emissive materials were not found".into());
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// CesiumMilkTruck has an animation (its wheels turn): the loader evaluates it at the time, so
/// its vertices move between 0 and 1 s, and no warning calls animation unsupported.
#[test]
fn animations_are_evaluated_at_the_time() {
    let Some(root) = shared_samples("animations_are_evaluated_at_the_time") else {
        return;
    };
    let mut failures = Vec::new();
    let mut animated = 0;
    for path in manifest_models(&root) {
        let gltf = gltf::Gltf::open(&path).unwrap();
        if gltf.document.animations().next().is_none() {
            continue;
        }
        animated += 1;
        let at = |time: f32| {
            let options = pathwave::scene::LoadOptions {
                time,
                ..Default::default()
            };
            Scene::load_with(&path, SIZE, SIZE, &options).unwrap()
        };
        let (t0, t1) = (at(0.0), at(1.0));
        if let Some(w) = t0.warnings.iter().find(|w| w.contains("not supported")) {
            failures.push(format!("{}: {w}", path.display()));
        }
        if t0.positions == t1.positions {
            failures.push(format!("{}: nothing moves from 0 s to 1 s", path.display()));
        }
    }
    assert!(animated > 0, "no animated model in the corpus");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The models copied into tests/data/models (CC0 or CC-BY-4.0, each with its LICENSE.md and
/// README.md): the same checks, without ../shared.
#[test]
fn bundled_models_load_renders_and_warns() {
    let root = bundled_models();
    let start = Instant::now();
    let models = find_models(&root);
    let mut names: Vec<String> = models.iter().map(|p| model_name(&root, p)).collect();
    names.dedup();
    for expected in [
        "Box",
        "BoxVertexColors",
        "Cameras",
        "OrientationTest",
        "SimpleMeshes",
        "Triangle",
        "TriangleWithoutIndices",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "tests/data/models/{expected} is missing"
        );
    }
    for name in &names {
        for file in ["LICENSE.md", "README.md"] {
            assert!(
                root.join(name).join(file).is_file(),
                "tests/data/models/{name} has no {file}"
            );
        }
    }
    check_all(&root, &models);

    // The one bundled model with an unsupported feature.
    let cameras =
        Scene::load_sized(&root.join("Cameras/glTF-Embedded/Cameras.gltf"), SIZE, SIZE).unwrap();
    assert!(
        cameras
            .warnings
            .iter()
            .any(|w| w.contains("orthographic camera")),
        "Cameras: {:?}",
        cameras.warnings
    );
    // Its perspective camera is used: no framing camera was made up.
    assert!(
        !cameras
            .warnings
            .iter()
            .any(|w| w.contains("no perspective camera")),
        "Cameras: {:?}",
        cameras.warnings
    );
    println!(
        "{} bundled models in {:.1} s",
        models.len(),
        start.elapsed().as_secs_f64()
    );
}

/// Corpus models on which light tracing and bdpt run on the GPU too: between them every material feature the
/// corpus has (textures, normal maps, emission, alpha, transmission, rough glass). bdpt's
/// kernels take lavapipe about 20 s to compile per set of scene features, and each model has
/// its own; its vertex encoding is also checked on the same-seed scenes (tests/gpu_bdpt.rs).
const BDPT_MODELS: &[&str] = &[
    "DamagedHelmet.glb",
    "LightsPunctualLamp.gltf",
    "TransmissionRoughnessTest.glb",
];

/// The GPU backends against the CPU reference on every real model (textures, vertex colours,
/// double-sided materials, environment light, big meshes): with the same seed path tracing
/// (and light tracing and bdpt, on the bundled models and BDPT_MODELS) must trace the same
/// paths. Light tracing and bdpt read the same material code as path tracing (shared/
/// surface.wgsl, bsdf.wgsl), which every model checks; on three models more their own stages,
/// since each model's kernels cost a cold compile (tests/gpu_light.rs and gpu_bdpt.rs hold them
/// to the CPU on the test scenes). Skipped without a Vulkan device (or ../shared, for the
/// corpus).
#[test]
fn every_model_renders_the_same_on_the_gpu() {
    let Some(gpu) = common::gpu() else { return };
    let bundled = find_models(&bundled_models());
    let mut models = bundled.clone();
    if let Some(root) = shared_samples("every_model_renders_the_same_on_the_gpu") {
        models.extend(manifest_models(&root));
    }
    let mut failures = Vec::new();
    for path in &models {
        let scene = pathwave::scene::Scene::load_sized(path, 32, 32).unwrap();
        let bvh = pathwave::render::build_bvh(&scene);
        let name = path.file_name().unwrap().to_string_lossy();
        let every_integrator = bundled.contains(path) || BDPT_MODELS.contains(&name.as_ref());
        for integrator in [
            pathwave::render::Integrator::Path,
            pathwave::render::Integrator::Light,
            pathwave::render::Integrator::Bdpt,
        ] {
            if integrator != pathwave::render::Integrator::Path && !every_integrator {
                continue;
            }
            let s = pathwave::render::RenderJob {
                integrator,
                spp: 2,
                max_depth: 4,
                seed: 5,
                first_sample: 0,
                ..Default::default()
            };
            let cpu = pathwave::render::render_cpu(&scene, &bvh, &s, &|_| {})
                .unwrap()
                .film;
            let gpu_film = match pathwave::wavefront::render(&gpu, &scene, &bvh, &s, None, &|_| {})
            {
                Ok((r, _)) => r.film,
                Err(e) => {
                    failures.push(format!("{}: {integrator:?}: {e}", path.display()));
                    continue;
                }
            };
            let within = pathwave::film::stats::fraction_within(&gpu_film, &cpu, 1e-3);
            println!(
                "{} {integrator:?}: {:.1}% of pixels within 1e-3",
                path.display(),
                100.0 * within
            );
            // At most 1% of pixels off by more than 1e-3.
            if within < 0.99 {
                failures.push(format!(
                    "{} {integrator:?}: only {:.1}% of pixels agree",
                    path.display(),
                    100.0 * within
                ));
            }
        }
    }
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// The 13 models of EXTENDED.md (issue 38): what each lacks, one warning a line. A warning that
// appears or disappears fails the test.
/// Fox's Walk and Run animate what Survey does: a viewer shows one take at a time.
const TAKES: &str = "alternative takes, of which pathwave shows the first";
/// Not a missing feature (issue 38 item 9): stays.
const OCCLUSION: &str = "occlusion textures are ignored: a path tracer computes ambient occlusion";
/// Metadata, which no image shows: stays.
const XMP: &str = "extension KHR_xmp holds metadata";

/// Each model of EXTENDED.md and every warning of its load (each a substring of exactly one
/// warning, besides the framing camera and the white environment, which say what the file
/// lacks, not pathwave).
const EXTENDED: &[(&str, &[&str])] = &[
    ("ToyCar/glTF/ToyCar.gltf", &[OCCLUSION]),
    ("SheenChair/glTF/SheenChair.gltf", &[OCCLUSION]),
    (
        "GlamVelvetSofa/glTF-Binary/GlamVelvetSofa.glb",
        &[OCCLUSION],
    ),
    ("SheenCloth/glTF/SheenCloth.gltf", &[OCCLUSION]),
    ("ClearCoatTest/glTF-Binary/ClearCoatTest.glb", &[]),
    ("SpecularTest/glTF-Binary/SpecularTest.glb", &[]),
    ("TransmissionTest/glTF-Binary/TransmissionTest.glb", &[XMP]),
    ("AttenuationTest/glTF-Binary/AttenuationTest.glb", &[]),
    ("IridescenceLamp/glTF/IridescenceLamp.gltf", &[OCCLUSION]),
    ("StainedGlassLamp/glTF/StainedGlassLamp.gltf", &[OCCLUSION]),
    ("Avocado/glTF-Quantized/Avocado.gltf", &[]),
    ("Fox/glTF-Binary/Fox.glb", &[TAKES]),
    ("CesiumMan/glTF-Binary/CesiumMan.glb", &[]),
];

/// Why `warnings` are not exactly `expected`, if they are not.
fn unexpected_warnings(warnings: &[pathwave::Warning], expected: &[&str]) -> Option<String> {
    use pathwave::WarningKind::{DefaultCamera, DefaultLighting};
    let counted: Vec<&pathwave::Warning> = warnings
        .iter()
        .filter(|w| !matches!(w.kind, DefaultCamera | DefaultLighting))
        .collect();
    let mut why = Vec::new();
    for e in expected {
        let n = counted.iter().filter(|w| w.contains(e)).count();
        if n != 1 {
            why.push(format!("{n} warnings (not 1) contain {e:?}"));
        }
    }
    for w in &counted {
        if !expected.iter().any(|e| w.contains(e)) {
            why.push(format!("unexpected warning: {}", w.message));
        }
    }
    (!why.is_empty()).then(|| why.join("\n    "))
}

/// Each model of EXTENDED.md loads and renders (as the 21 of MANIFEST.md do) and warns of
/// exactly what it lacks; a model with material variants loads
/// its last one too, with the same warnings and materials other than its defaults.
#[test]
fn extended_samples_warn_exactly_what_they_lack() {
    let Some(root) = shared_samples("extended_samples_warn_exactly_what_they_lack") else {
        return;
    };
    let start = Instant::now();
    let listed = manifest_files(&root, "EXTENDED.md");
    let mut tabled: Vec<PathBuf> = EXTENDED.iter().map(|(f, _)| root.join(f)).collect();
    tabled.sort();
    assert_eq!(
        listed, tabled,
        "EXTENDED.md's files and this test's table differ"
    );
    let mut failures = Vec::new();
    for (rel, expected) in EXTENDED {
        let path = root.join(rel);
        match load_and_render(&path) {
            Ok(o) => {
                let list = *expected;
                println!(
                    "{rel}: {} triangles, {} spp, mean {:.4}, {:.2} s",
                    o.scene.triangle_count(),
                    o.spp,
                    o.film.mean(),
                    o.seconds
                );
                if let Some(why) = unexpected_warnings(&o.scene.warnings, list) {
                    failures.push(format!("{rel}:\n    {why}"));
                }
                if let Some(why) = last_variant_differs(&path, &o.scene, list) {
                    failures.push(format!("{rel}: {why}"));
                }
            }
            Err(e) => failures.push(format!("{rel}: {e}")),
        }
    }
    println!(
        "{} extended models in {:.1} s",
        EXTENDED.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Why the last material variant of the model at `path` (if it has variants) does not load
/// with the `expected` warnings and materials other than `default`'s on some triangles. (Its
/// lighting may differ: StainedGlassLamp's "Lamp off" has no emitters.)
fn last_variant_differs(path: &Path, default: &Scene, expected: &[&str]) -> Option<String> {
    // Without validation: the gltf crate refuses required extensions it does not know.
    let gltf = gltf::Gltf::from_slice_without_validation(&std::fs::read(path).unwrap()).unwrap();
    let last = gltf.document.variants()?.last()?.name().to_owned();
    let options = pathwave::scene::LoadOptions {
        variant: Some(last.clone()),
        time: 0.0,
    };
    let scene = match Scene::load_with(path, SIZE, SIZE, &options) {
        Ok(s) => s,
        Err(e) => return Some(format!("variant {last:?}: {e}")),
    };
    println!("    variant {last:?} loads");
    if let Some(why) = unexpected_warnings(&scene.warnings, expected) {
        return Some(format!("variant {last:?}:\n    {why}"));
    }
    (scene.triangle_material == default.triangle_material)
        .then(|| format!("variant {last:?} has the default materials"))
}
