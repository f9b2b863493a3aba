//! The time to a first image: the quick compile gives the same bits as the optimised one and
//! caches its kernels apart, the pipeline cache on disk is written and a corrupt one is ignored
//! with a warning, and --stats reports the set-up apart from the render.

mod common;

use pathwave::film::part::Part;
use std::path::Path;
use std::process::Command;

/// Renders the Cornell box (24×24, 2 spp) with `integrator` on Vulkan to `out` with the
/// pipeline cache in `cache`, the Mesa shader cache in `mesa` beside `out`, and `extra`
/// arguments; returns stderr.
fn render(out: &Path, cache: &Path, integrator: &str, extra: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .args(["render", "scenes/cornell.gltf", "--backend", "vulkan"])
        .args(["--integrator", integrator, "--spp", "2"])
        .args(["--width", "24", "--height", "24", "-o"])
        .arg(out)
        .args(extra)
        .env("PATHWAVE_CACHE_DIR", cache)
        // The Mesa shader cache too (a fresh one per test, beside the output), and no flags of
        // the user's.
        .env("MESA_SHADER_CACHE_DIR", out.parent().unwrap().join("mesa"))
        .env_remove("GALLIVM_PERF")
        .env_remove("LP_NATIVE_VECTOR_WIDTH")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run pathwave");
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "render failed: {stderr}");
    stderr
}

fn has_device() -> bool {
    common::gpu().is_some()
}

#[test]
fn quick_and_optimised_kernels_give_the_same_bits() {
    if !has_device() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for integrator in ["path", "light", "bdpt"] {
        let part = |compile: &str| {
            let out = dir.path().join(format!("{integrator}_{compile}.exr"));
            let stats = dir.path().join(format!("{integrator}_{compile}.json"));
            let stats_arg = stats.to_str().unwrap();
            render(
                &out,
                dir.path(),
                integrator,
                &["--compile", compile, "--stats", stats_arg],
            );
            let json: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
            assert_eq!(json["compile"], compile, "{integrator}: the compile said");
            Part::load(&out).unwrap()
        };
        let (quick, optimised) = (part("quick"), part("optimised"));
        assert_eq!(quick.sums, optimised.sums, "{integrator}: the sums differ");
    }
    // The quick kernels (128-bit on lavapipe) have a Mesa cache of their own, never the one
    // of the 256-bit kernels (llvmpipe's cache keys do not hold the vector width).
    let mesa = dir.path().join("mesa");
    if mesa.exists() {
        assert!(
            mesa.join("pathwave-lp128").is_dir(),
            "no separate cache for the quick kernels in {}",
            mesa.display()
        );
    }
}

#[test]
fn the_pipeline_cache_is_written_and_a_corrupt_one_is_ignored() {
    if !has_device() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let (first, second) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
    let stats = dir.path().join("a.json");
    let stderr = render(
        &first,
        &cache,
        "path",
        &["--stats", stats.to_str().unwrap()],
    );
    assert!(!stderr.contains("warning"), "{stderr}");
    let files: Vec<_> = std::fs::read_dir(&cache)
        .expect("the cache folder was made")
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "one cache file: {files:?}");
    let name = files[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.starts_with("pipelines-") && name.ends_with(".bin"),
        "{name}"
    );

    // The set-up's figures, apart from the render's.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    for key in ["startup_seconds", "wall_seconds"] {
        assert!(json[key].as_f64().unwrap() > 0.0, "{key}: {json}");
    }
    for key in ["compile_seconds", "upload_seconds"] {
        assert!(
            json["gpu"][key].as_f64().unwrap() > 0.0,
            "gpu.{key}: {json}"
        );
    }

    // Cut short, then garbage: each time a warning, the same image, and a good file after.
    let bytes = std::fs::read(&files[0]).unwrap();
    for corrupt in [&bytes[..bytes.len() - 1], b"not a cache".as_slice()] {
        std::fs::write(&files[0], corrupt).unwrap();
        let stderr = render(&second, &cache, "path", &[]);
        assert!(
            stderr.contains("warning") && stderr.contains("pipeline cache ignored"),
            "no warning for a corrupt cache: {stderr}"
        );
        let (a, b) = (Part::load(&first).unwrap(), Part::load(&second).unwrap());
        assert_eq!(a.sums, b.sums, "a corrupt cache changed the image");
        let rewritten = std::fs::read(&files[0]).unwrap();
        assert!(
            rewritten.starts_with(b"pathwave pipeline cache") && rewritten.len() >= 58 + 32,
            "the corrupt cache was not written afresh"
        );
    }

    // A cache folder that cannot be made: a warning, and the render goes on.
    let blocked = dir.path().join("file");
    std::fs::write(&blocked, "a file, not a folder").unwrap();
    let stderr = render(&second, &blocked.join("cache"), "path", &[]);
    assert!(
        stderr.contains("cannot write the pipeline cache"),
        "no warning for an unwritable cache: {stderr}"
    );
}
