//! The command line: render writes the image and its figures; diff prints the statistics.

use std::path::Path;
use std::process::Command;

fn pathwave(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run pathwave")
}

fn render(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "render",
        "scenes/cornell.gltf",
        "--spp",
        "4",
        "--width",
        "32",
        "--height",
        "32",
        "--output",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = pathwave(&args);
    assert!(
        o.status.success(),
        "render failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
fn render_writes_png_exr_and_stats() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("c.png");
    let stats = dir.path().join("c.json");
    let o = render(
        &png,
        &[
            "--stats",
            stats.to_str().unwrap(),
            "--exposure",
            "1",
            "--backend",
            "cpu",
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("samples/s"), "no summary line: {stderr}");
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (32, 32));

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    for key in [
        "scene",
        "integrator",
        "backend",
        "spp",
        "resolution",
        "wall_seconds",
        "samples_per_second",
        "rays_traced",
    ] {
        assert!(json.get(key).is_some(), "stats lack {key}: {json}");
    }
    assert_eq!(json["scene"], "cornell");
    assert_eq!(json["integrator"], "path");
    assert_eq!(json["backend"], "cpu");
    assert_eq!(json["spp"], 4);
    assert_eq!(json["resolution"], serde_json::json!([32, 32]));
    assert!(json["rays_traced"].as_u64().unwrap() >= 32 * 32 * 4);
    assert!(json["samples_per_second"].as_f64().unwrap() > 0.0);

    let exr = dir.path().join("c.exr");
    render(&exr, &["--integrator", "light", "--max-depth", "3"]);
    let film = pathwave::film::Film::load_exr(&exr).unwrap();
    assert_eq!((film.width, film.height), (32, 32));
    assert!(film.mean() > 0.0);
    // Only the outputs asked for, no temporary files left behind.
    let mut names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["c.exr", "c.json", "c.png"]);
}

#[test]
fn same_seed_gives_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a.exr"),
        dir.path().join("b.exr"),
        dir.path().join("c.exr"),
    );
    render(&a, &["--seed", "5", "--backend", "cpu"]);
    render(&b, &["--seed", "5", "--backend", "cpu", "--threads", "1"]);
    render(&c, &["--seed", "6", "--backend", "cpu"]);
    // The parts differ in their wall time alone: compare what they hold.
    let (a, b, c) = (image_and_sums(&a), image_and_sums(&b), image_and_sums(&c));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// An EXR part's image bits and sums (its description holds the wall time, which varies).
fn image_and_sums(path: &Path) -> (Vec<u32>, pathwave::film::sums::FilmSums) {
    let p = pathwave::film::part::Part::load(path).unwrap();
    let bits = p
        .image()
        .pixels
        .iter()
        .flat_map(|v| v.to_array().map(f32::to_bits))
        .collect();
    // The first layer, as a viewer reads it, is that image.
    assert_eq!(pathwave::film::Film::load_exr(path).unwrap(), p.image());
    (bits, p.sums)
}

#[test]
fn info_describes_a_part_with_checksums() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
    render(&a, &["--seed", "5", "--backend", "cpu", "--threads", "1"]);
    render(&b, &["--seed", "5", "--backend", "cpu"]);
    let info = |p: &Path| -> serde_json::Value {
        let o = pathwave(&["info", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (ia, ib) = (info(&a), info(&b));
    assert_eq!(ia["format"], "pathwave-part/1");
    assert_eq!(ia["samples"], serde_json::json!([0, 4]));
    assert_eq!(ia["settings"]["seed"], 5);
    assert_eq!(ia["backends"], serde_json::json!(["cpu"]));
    assert!(ia["wall_seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(ia["sums_sha256"].as_str().unwrap().len(), 64);
    assert_eq!(ia["sums_sha256"], ib["sums_sha256"]);
    assert_eq!(ia["image_sha256"], ib["image_sha256"]);
    let o = pathwave(&["info", "no-such.exr"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such.exr"));
}

#[test]
fn diff_prints_the_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
    render(&a, &["--seed", "1"]);
    render(&b, &["--seed", "2"]);
    let o = pathwave(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for s in ["relative MSE", "mean ratio", "worst 16x16 block"] {
        assert!(out.contains(s), "diff output lacks {s}: {out}");
    }
    let o = pathwave(&["diff", a.to_str().unwrap(), "no-such.exr"]);
    assert_eq!(o.status.code(), Some(2), "a missing file is bad input");
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such.exr"));
}

/// Renders the smooth-normal scene (CPU, 32×32) with its variance.
fn render_with_variance(out: &Path, var: &Path, spp: &str, seed: &str) {
    let o = pathwave(&[
        "render",
        "tests/data/scenes/smooth_area.gltf",
        "--backend",
        "cpu",
        "--spp",
        spp,
        "--width",
        "32",
        "--height",
        "32",
        "--seed",
        seed,
        "--output",
        out.to_str().unwrap(),
        "--variance",
        var.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "render failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn diff_exits_by_its_bounds_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    render_with_variance(
        Path::new(&p("ref.exr")),
        Path::new(&p("ref_var.exr")),
        "256",
        "1",
    );
    render_with_variance(
        Path::new(&p("a.exr")),
        Path::new(&p("a_var.exr")),
        "64",
        "2",
    );
    // Two independent correct renders: every bound holds, the variances are found beside the
    // images, and the heatmap is written.
    let o = pathwave(&[
        "diff",
        &p("a.exr"),
        &p("ref.exr"),
        "--max-mean-err",
        "0.02",
        "--heatmap",
        &p("error.png"),
    ]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("z-test") && out.contains("16 batches"),
        "{out}"
    );
    assert!(std::fs::metadata(p("error.png")).unwrap().len() > 1000);
    // A bound that noise alone breaks: exit 1.
    let o = pathwave(&["diff", &p("a.exr"), &p("ref.exr"), "--max-rel-mse", "1e-9"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("DIFFERS: relative MSE"));
    // A 20% gain: the z-test sees it (tests/image_stats.rs shows 2% on longer renders).
    let mut film = pathwave::film::Film::load_exr(Path::new(&p("a.exr"))).unwrap();
    film.scale(1.2);
    film.save(Path::new(&p("gain.exr")), 0.0).unwrap();
    let o = pathwave(&[
        "diff",
        &p("gain.exr"),
        &p("ref.exr"),
        "--candidate-variance",
        &p("a_var.exr"),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // Bad input is 2: different sizes, a non-EXR, NaN pixels.
    let small = pathwave::film::Film::new(8, 8);
    small.save(Path::new(&p("small.exr")), 0.0).unwrap();
    std::fs::write(p("text.exr"), "not an image").unwrap();
    let mut nan = pathwave::film::Film::load_exr(Path::new(&p("a.exr"))).unwrap();
    nan.pixels[5].y = f32::NAN;
    nan.save(Path::new(&p("nan.exr")), 0.0).unwrap();
    for (bad, says) in [
        ("small.exr", "sizes differ"),
        ("text.exr", "text.exr"),
        ("nan.exr", "pixel (5, 0) is not finite"),
    ] {
        let o = pathwave(&["diff", &p(bad), &p("ref.exr")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains(says), "{bad}: {err}");
        assert!(!err.contains("panicked"), "{bad}: {err}");
    }
    // --variance needs batches that divide spp.
    let o = pathwave(&[
        "render",
        "tests/data/scenes/smooth_area.gltf",
        "--backend",
        "cpu",
        "--spp",
        "10",
        "--variance",
        &p("v.exr"),
        "--output",
        &p("v_img.exr"),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--batches"));
    assert!(
        !Path::new(&p("v_img.exr")).exists(),
        "no output after a refused render"
    );
}

#[test]
fn without_a_vulkan_device_auto_falls_back_and_vulkan_fails_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.exr");
    let run = |backend: &str| {
        Command::new(env!("CARGO_BIN_EXE_pathwave"))
            .args([
                "render",
                "scenes/cornell.gltf",
                "--spp",
                "1",
                "--width",
                "16",
                "--height",
                "16",
            ])
            .args(["--backend", backend, "--output", out.to_str().unwrap()])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            // The loader finds no driver: as on a machine without any Vulkan device.
            .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
            .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
            .output()
            .unwrap()
    };
    let o = run("auto");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("rendering on the CPU") && stderr.contains("mesa-vulkan-drivers"),
        "{stderr}"
    );
    assert!(out.exists());
    std::fs::remove_file(&out).unwrap();
    let o = run("vulkan");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("Vulkan") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(!out.exists(), "no output after a failed render");
}

#[test]
fn an_unknown_device_fails_cleanly() {
    let o = pathwave(&[
        "render",
        "scenes/cornell.gltf",
        "--backend",
        "vulkan",
        "--device",
        "no-such-device",
        "--output",
        "never-written.exr",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("Vulkan"), "{stderr}");
    assert!(!std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("never-written.exr")
        .exists());
}

#[test]
fn same_seed_gives_identical_files_on_every_backend() {
    // 96 rows make several EXR chunks, whose order in the file must not vary either.
    let dir = tempfile::tempdir().unwrap();
    for integrator in ["path", "light"] {
        for backend in ["cpu", "auto"] {
            let files: Vec<_> = (0..2)
                .map(|i| {
                    let out = dir.path().join(format!("{integrator}-{backend}-{i}.exr"));
                    let o = pathwave(&[
                        "render",
                        "scenes/cornell.gltf",
                        "--integrator",
                        integrator,
                        "--backend",
                        backend,
                        "--spp",
                        "2",
                        "--width",
                        "96",
                        "--height",
                        "96",
                        "--seed",
                        "3",
                        "--output",
                        out.to_str().unwrap(),
                    ]);
                    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                    image_and_sums(&out)
                })
                .collect();
            assert!(
                files[0] == files[1],
                "{integrator} on {backend}: images differ"
            );
        }
    }
}

#[test]
fn bench_writes_the_documented_json() {
    let dir = tempfile::tempdir().unwrap();
    for backend in ["cpu", "auto"] {
        let json = dir.path().join(format!("bench-{backend}.json"));
        let o = pathwave(&[
            "bench",
            "scenes/cornell.gltf",
            "--backend",
            backend,
            "--spp",
            "1",
            "--width",
            "32",
            "--height",
            "32",
            "--repeat",
            "3",
            "--wavefront-size",
            "256,1024",
            "--workgroup-size",
            "32,64",
            "--json",
            json.to_str().unwrap(),
            "--plot",
            dir.path()
                .join(format!("bench-{backend}.png"))
                .to_str()
                .unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("M samples/s"));
        let plot = image::open(dir.path().join(format!("bench-{backend}.png"))).unwrap();
        assert_eq!((plot.width(), plot.height()), (1280, 560));
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(r["schema"], "pathwave-bench/1");
        for key in [
            "scene",
            "integrator",
            "backend",
            "kernel",
            "traversal",
            "device",
            "spp",
            "max_depth",
            "resolution",
            "repeat",
        ] {
            assert!(r.get(key).is_some(), "report lacks {key}");
        }
        let configs = r["configurations"].as_array().unwrap();
        let on_gpu = r["backend"] == "vulkan";
        if backend == "auto" && std::env::var_os("PATHWAVE_REQUIRE_GPU").is_some() {
            assert!(on_gpu, "auto did not pick the Vulkan device");
        }
        if on_gpu {
            assert_eq!(r["kernel"], "wavefront");
            assert!(
                r["traversal"] == "bvh" || r["traversal"] == "ray-query",
                "{}",
                r["traversal"]
            );
        } else {
            assert!(r["traversal"].is_null());
        }
        // The sweep is 2 × 2 on the GPU; the CPU has one configuration.
        assert_eq!(configs.len(), if on_gpu { 4 } else { 1 });
        for c in configs {
            let s = &c["samples_per_second"];
            let (min, med, max) = (
                s["min"].as_f64().unwrap(),
                s["median"].as_f64().unwrap(),
                s["max"].as_f64().unwrap(),
            );
            assert!(0.0 < min && min <= med && med <= max, "{s}");
            assert!(c["rays_per_second"]["median"].as_f64().unwrap() > 0.0);
            if on_gpu {
                let stages = c["stages"].as_array().unwrap();
                let share: f64 = stages.iter().map(|st| st["share"].as_f64().unwrap()).sum();
                assert!((share - 1.0).abs() < 1e-6, "stage shares sum to {share}");
                assert_eq!(
                    c["rays_per_bounce"][0],
                    32 * 32,
                    "every camera ray extended"
                );
                assert!(c["path_state_bytes"].as_u64().unwrap() > 0);
            }
        }
    }
}

#[test]
fn bdpt_strategies_writes_every_strategy_image() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.exr");
    // A folder that does not exist yet: render creates it.
    let strategies = dir.path().join("strategies");
    let stats = dir.path().join("c.json");
    render(
        &out,
        &[
            "--integrator",
            "bdpt",
            "--max-depth",
            "3",
            "--bdpt-strategies",
            strategies.to_str().unwrap(),
            "--stats",
            stats.to_str().unwrap(),
        ],
    );
    // k = 1, 2, 3 segments: k + 1 strategies each, weighted and unweighted.
    let mut names: Vec<String> = std::fs::read_dir(&strategies)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names.len(), 2 * 9, "{names:?}");
    for (s, t) in [(0, 2), (1, 1), (0, 4), (2, 2), (3, 1)] {
        for w in ["weighted", "unweighted"] {
            let name = format!("s{s}_t{t}_{w}.exr");
            assert!(names.contains(&name), "{name} missing: {names:?}");
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["integrator"], "bdpt");
    assert_eq!(json["backend"], "cpu", "strategy images render on the CPU");
    let listed = json["strategies"].as_array().expect("strategies");
    assert!(listed.iter().any(|x| x["s"] == 2 && x["t"] == 2));
}

#[test]
fn bdpt_strategies_needs_bdpt_on_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    for (args, message) in [
        (vec!["--bdpt-strategies", d], "needs --integrator bdpt"),
        (
            vec![
                "--integrator",
                "bdpt",
                "--backend",
                "vulkan",
                "--bdpt-strategies",
                d,
            ],
            "CPU reference only",
        ),
        (
            vec![
                "--integrator",
                "bdpt",
                "--max-depth",
                "40",
                "--bdpt-strategies",
                d,
            ],
            "up to --max-depth 16",
        ),
    ] {
        let out = dir.path().join("x.exr");
        let mut all = vec![
            "render",
            "scenes/cornell.gltf",
            "--spp",
            "1",
            "--width",
            "8",
            "--height",
            "8",
            "--output",
            out.to_str().unwrap(),
        ];
        all.extend(args);
        let o = pathwave(&all);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(message), "{err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "no image after an error");
    }
}

#[test]
fn environment_adds_light_and_refuses_a_bad_radiance() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, lit) = (dir.path().join("plain.exr"), dir.path().join("lit.exr"));
    render(&plain, &["--backend", "cpu"]);
    render(&lit, &["--backend", "cpu", "--environment", "1"]);
    let mean = |p: &Path| pathwave::film::Film::load_exr(p).unwrap().mean();
    // The Cornell box is open at the front: the environment lights it too.
    assert!(
        mean(&lit) > mean(&plain) * 1.01,
        "{} vs {}",
        mean(&lit),
        mean(&plain)
    );
    for (scene, radiance, needle) in [
        ("scenes/cornell.gltf", "-1", "environment radiance -1"),
        (
            "tests/data/models/Box/glTF-Binary/Box.glb",
            "0",
            "nothing that emits light",
        ),
    ] {
        let out = dir.path().join("bad.exr");
        let o = pathwave(&[
            "render",
            scene,
            "--backend",
            "cpu",
            "--environment",
            radiance,
            "--output",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{scene}: {stderr}");
        assert!(stderr.contains(needle), "{scene}: {stderr}");
        assert!(!out.exists(), "{scene}: an image was written");
    }
}

#[test]
fn png_output_is_tone_mapped_and_exr_stays_linear() {
    // One CPU render (deterministic) written as EXR and as PNG with each tone mapper: each PNG
    // pixel is the sRGB encoding of the tone-mapped, exposure-scaled EXR pixel.
    use pathwave::film::{linear_to_srgb, Film, Tonemap};
    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("c.exr");
    render(&exr, &["--backend", "cpu", "--seed", "3"]);
    let film = Film::load_exr(&exr).unwrap();
    for (flag, tonemap) in [
        (None, Tonemap::PbrNeutral),
        (Some("pbr-neutral"), Tonemap::PbrNeutral),
        (Some("clamp"), Tonemap::Clamp),
    ] {
        let png = dir
            .path()
            .join(format!("c-{}.png", flag.unwrap_or("default")));
        let mut extra = vec!["--backend", "cpu", "--seed", "3", "--exposure", "1"];
        if let Some(f) = flag {
            extra.extend(["--tonemap", f]);
        }
        render(&png, &extra);
        let img = image::open(&png).unwrap().to_rgb8();
        let mut worst = 0i32;
        for (i, p) in film.pixels.iter().enumerate() {
            let c = tonemap.apply(*p * 2.0);
            let want = [c.x, c.y, c.z].map(|v| (linear_to_srgb(v) * 255.0 + 0.5) as i32);
            let got = img.get_pixel(i as u32 % 32, i as u32 / 32).0.map(i32::from);
            for k in 0..3 {
                worst = worst.max((want[k] - got[k]).abs());
            }
        }
        assert!(worst <= 1, "{flag:?}: PNG off by {worst} levels");
    }
    // The two mappers differ on this image (its light and bright walls).
    let a = image::open(dir.path().join("c-default.png"))
        .unwrap()
        .to_rgb8();
    let b = image::open(dir.path().join("c-clamp.png"))
        .unwrap()
        .to_rgb8();
    assert_ne!(a, b);
}

#[test]
fn samples_renders_a_sample_range_and_says_so_in_the_stats() {
    let dir = tempfile::tempdir().unwrap();
    let (out, stats) = (dir.path().join("part.exr"), dir.path().join("part.json"));
    let o = pathwave(&[
        "render",
        "scenes/cornell.gltf",
        "--backend",
        "cpu",
        "--width",
        "16",
        "--height",
        "16",
        "--samples",
        "4..10",
        "--stats",
        stats.to_str().unwrap(),
        "--output",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["spp"], 6);
    assert_eq!(json["sample_range"], serde_json::json!([4, 10]));
    for bad in ["10..4", "3", "a..b", "5..5"] {
        let o = pathwave(&["render", "scenes/cornell.gltf", "--samples", bad]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && stderr.contains("sample range"),
            "{bad}: {stderr}"
        );
    }
}

#[test]
fn an_adaptive_render_reports_its_counts_and_writes_them_in_its_part() {
    let dir = tempfile::tempdir().unwrap();
    let (exr, stats) = (dir.path().join("a.exr"), dir.path().join("a.json"));
    let o = pathwave(&[
        "render",
        "scenes/cornell.gltf",
        "--width",
        "32",
        "--height",
        "32",
        "--backend",
        "cpu",
        "--spp",
        "24",
        "--adaptive",
        "0.3",
        "--adaptive-min-spp",
        "4",
        "--output",
        exr.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("24 spp at most"),
        "{err}"
    );
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let a = &s["adaptive"];
    assert_eq!(
        (a["min_spp"].as_u64(), a["most_spp"].as_u64()),
        (Some(4), Some(24))
    );
    let mean = a["mean_spp"].as_f64().unwrap();
    assert!(mean > 4.0 && mean < 24.0, "{a}");
    let part = pathwave::film::part::Part::load(&exr).unwrap();
    let counts = &part.adaptive.as_ref().expect("the part's counts").counts;
    let total: u64 = counts.iter().map(|&n| n as u64).sum();
    assert!((total as f64 / counts.len() as f64 - mean).abs() < 1e-9);
    assert_eq!(part.info.settings.adaptive.unwrap().min_spp, 4);
    // Light tracing owns no pixels: refused, with no file left behind.
    let light = dir.path().join("light.exr");
    let o = pathwave(&[
        "render",
        "scenes/cornell.gltf",
        "--integrator",
        "light",
        "--adaptive",
        "0.1",
        "--output",
        light.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("light tracing"));
    assert!(!light.exists());
}

/// The Cornell box with two material variants (in a temporary folder, beside a copy of its
/// buffer): "red-floor" maps the floor (mesh 1) to the red material, "unmapped" maps nothing.
/// It also uses KHR_xmp, metadata.
fn cornell_with_variants(dir: &Path) -> std::path::PathBuf {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    std::fs::copy(scenes.join("cornell.bin"), dir.join("cornell.bin")).unwrap();
    let text = std::fs::read_to_string(scenes.join("cornell.gltf")).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["extensionsUsed"] = serde_json::json!([
        "KHR_materials_emissive_strength",
        "KHR_materials_variants",
        "KHR_xmp"
    ]);
    doc["extensions"] = serde_json::json!({
        "KHR_materials_variants": { "variants": [{ "name": "red-floor" }, { "name": "unmapped" }] }
    });
    doc["meshes"][1]["primitives"][0]["extensions"] = serde_json::json!({
        "KHR_materials_variants": { "mappings": [{ "material": 2, "variants": [0] }] }
    });
    let path = dir.join("variants.gltf");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    path
}

#[test]
fn info_describes_a_gltf_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = cornell_with_variants(dir.path());
    let o = pathwave(&["info", scene.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        info["variants"],
        serde_json::json!(["red-floor", "unmapped"])
    );
    assert_eq!(
        info["materials"],
        serde_json::json!(["white", "green", "red", "light"])
    );
    let supported = |name: &str| {
        let e = info["extensions"].as_array().unwrap();
        let e = e.iter().find(|e| e["name"] == name).unwrap();
        (
            e["supported"].as_bool().unwrap(),
            e["required"].as_bool().unwrap(),
        )
    };
    assert_eq!(supported("KHR_materials_variants"), (true, false));
    assert_eq!(supported("KHR_xmp"), (false, false));
    assert_eq!(info["triangles"], 36, "{info}");
    assert_eq!(info["skins"], 0);
    assert_eq!(info["animations"], serde_json::json!([]));
    assert_eq!(info["cameras"].as_array().unwrap().len(), 1);
    assert_eq!(info["cameras"][0]["type"], "perspective");
    let warnings = info["warnings"].as_array().unwrap();
    assert!(
        warnings.len() == 1
            && warnings[0]["kind"] == "unused_data"
            && warnings[0]["message"].as_str().unwrap().contains("KHR_xmp"),
        "{info}"
    );
    assert!(info.get("error").is_none(), "{info}");
    // A file pathwave refuses is described, with the load's error.
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    doc["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    let refused = dir.path().join("refused.gltf");
    std::fs::write(&refused, doc.to_string()).unwrap();
    let o = pathwave(&["info", refused.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let error = info["error"].as_str().unwrap_or_default();
    assert!(error.contains("KHR_draco_mesh_compression"), "{info}");
    assert!(info.get("triangles").is_none(), "{info}");
    // Not a file at all: a non-zero exit and a message.
    let o = pathwave(&["info", "no-such.gltf"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such.gltf"));
}

/// --variant picks each mapped primitive's material; a variant that maps nothing renders the
/// default materials, bit for bit.
#[test]
fn render_variant_changes_only_mapped_materials() {
    let dir = tempfile::tempdir().unwrap();
    let scene = cornell_with_variants(dir.path());
    let image = |variant: Option<&str>| {
        let out = dir
            .path()
            .join(format!("{}.exr", variant.unwrap_or("default")));
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "--spp",
            "2",
            "--width",
            "24",
            "--height",
            "24",
            "--backend",
            "cpu",
            "--output",
            out.to_str().unwrap(),
        ];
        if let Some(v) = variant {
            args.extend(["--variant", v]);
        }
        let o = pathwave(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        pathwave::film::part::Part::load(&out)
            .unwrap()
            .image()
            .pixels
    };
    let default = image(None);
    assert_eq!(image(Some("unmapped")), default);
    let red = image(Some("red-floor"));
    assert_ne!(red, default);
    // The floor turned red: less green in the image.
    let green = |p: &[glam::Vec3]| p.iter().map(|v| v.y as f64).sum::<f64>();
    assert!(green(&red) < green(&default));
}

#[test]
fn vcm_writes_its_merge_strategy_images_and_counts_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v.exr");
    let strategies = dir.path().join("strategies");
    let stats = dir.path().join("v.json");
    render(
        &out,
        &[
            "--integrator",
            "vcm",
            "--max-depth",
            "3",
            "--bdpt-strategies",
            strategies.to_str().unwrap(),
            "--stats",
            stats.to_str().unwrap(),
        ],
    );
    // 9 connections and the merges of k = 2 (s2_t2) and k = 3 (s3_t2, s2_t3), each weighted
    // and unweighted.
    let names: Vec<String> = std::fs::read_dir(&strategies)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 2 * (9 + 3), "{names:?}");
    for (s, t) in [(2, 2), (3, 2), (2, 3)] {
        for w in ["weighted", "unweighted"] {
            let name = format!("s{s}_t{t}_merge_{w}.exr");
            assert!(names.contains(&name), "{name} missing: {names:?}");
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["integrator"], "vcm");
    assert_eq!(json["backend"], "cpu");
    let listed = json["strategies"].as_array().expect("strategies");
    assert!(listed
        .iter()
        .any(|x| x["s"] == 2 && x["t"] == 2 && x["merge"] == true));
}

#[test]
fn vertex_merging_refuses_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    for (args, message) in [
        (
            vec!["--integrator", "vcm", "--merge-radius", "0"],
            "--merge-radius must be a positive length",
        ),
        (
            vec!["--integrator", "vcm", "--merge-radius", "-1"],
            "--merge-radius must be a positive length",
        ),
        (
            vec!["--integrator", "bpm", "--merge-radius", "NaN"],
            "--merge-radius must be a positive length",
        ),
        (
            vec!["--integrator", "vcm", "--merge-alpha", "0"],
            "--merge-alpha must be in (0, 1]",
        ),
        (
            vec!["--integrator", "vcm", "--merge-alpha", "1.5"],
            "--merge-alpha must be in (0, 1]",
        ),
        (
            vec!["--integrator", "vcm", "--light-paths", "0"],
            "--light-paths must be at least 1",
        ),
        (
            vec!["--integrator", "vcm", "--adaptive", "0.05"],
            "--adaptive does not go with --integrator vcm",
        ),
    ] {
        let out = dir.path().join("x.exr");
        let mut all = vec![
            "render",
            "scenes/cornell.gltf",
            "--spp",
            "1",
            "--width",
            "8",
            "--height",
            "8",
            "--output",
            out.to_str().unwrap(),
        ];
        all.extend(args);
        let o = pathwave(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "accepted: {err}");
        assert!(err.contains(message), "{err} does not say {message}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "no image after an error");
    }
}

/// `pathwave explain` of the Cornell box at 32² with `extra`.
fn explain(extra: &[&str]) -> std::process::Output {
    let mut args = vec!["explain", "--width", "32", "--height", "32"];
    args.extend_from_slice(extra);
    pathwave(&args)
}

#[test]
fn explain_prints_the_paths_and_writes_json() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("e.json");
    let json_arg = json.to_str().unwrap();
    let o = explain(&[
        "scenes/cornell.gltf",
        "--pixel",
        "16,20",
        "--sample",
        "3",
        "--json",
        json_arg,
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for words in [
        "sample 3 of 16 in pixel (16, 20)",
        "path 1: x0 x1",
        "= f(x̄)",
        "MIS",
    ] {
        assert!(text.contains(words), "no {words:?} in\n{text}");
    }
    let e: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(e["format"], "pathwave-explain/1");
    assert_eq!(e["pixel"], serde_json::json!([16, 20]));
    assert!(!e["paths"].as_array().unwrap().is_empty());
    // Light tracing: the pixel's light path and where its connections splat.
    let o = explain(&[
        "scenes/cornell.gltf",
        "--integrator",
        "light",
        "--pixel",
        "16,20",
        "--sample",
        "1",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("light tracing") && text.contains("y0"),
        "{text}"
    );
    // The drawing: the paths over a quick render of the scene.
    let svg = dir.path().join("e.svg");
    let o = explain(&[
        "scenes/cornell.gltf",
        "--pixel",
        "16,20",
        "--draw",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg") && drawing.contains("data:image/png;base64,"));
    // Bad input: a pixel outside the image, a sample past the count, a scene that is not
    // there; none leaves a JSON file.
    for (args, says) in [
        (vec!["scenes/cornell.gltf", "--pixel", "40,0"], "outside"),
        (
            vec!["scenes/cornell.gltf", "--pixel", "1,1", "--sample", "16"],
            "not one of",
        ),
        (vec!["no/such.gltf", "--pixel", "1,1"], "no/such.gltf"),
        (
            vec!["scenes/cornell.gltf", "--pixel", "1;1"],
            "is not a pixel",
        ),
    ] {
        let bad = dir.path().join("bad.json");
        let mut all = args.clone();
        all.extend(["--json", bad.to_str().unwrap()]);
        let o = explain(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(says), "{all:?}: {err}");
        assert!(!bad.exists(), "{all:?} left {}", bad.display());
    }
}
