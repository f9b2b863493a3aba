//! `pathwave bench --efficiency` on a tiny scene with a tiny budget: the tables, the skip of a
//! sampler this build lacks, the plot and the JSON of the curves; and its bad input.

use std::process::Command;

fn pathwave(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run pathwave")
}

#[test]
fn efficiency_bench_prints_tables_and_writes_curves_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = pathwave(&[
        "bench",
        "--efficiency",
        "scenes/cornell.gltf",
        "--size",
        "16",
        "--budget",
        "0.05",
        "--backends",
        "cpu",
        "--integrators",
        "path,light",
        "--samplers",
        "independent,zsobol,halton,adaptive",
        "--reference-integrator",
        "path",
        "--reference-spp",
        "64",
        "--no-peer",
        "--plots",
        d,
        "--cache",
        d,
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for want in [
        "SIMD ",
        "log-log interpolation",
        "== cornell (16x16, max depth 8) ==",
        "pathwave path cpu independent",
        "pathwave light cpu zsobol",
        "pathwave path cpu adaptive",
        "light tracing does not own",
        "not available in this build",
        "relMSE floor",
        "reference: pathwave path 64 spp",
    ] {
        assert!(out.contains(want), "no {want:?} in:\n{out}");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("efficiency.json")).unwrap())
            .unwrap();
    assert_eq!(json["schema"], "pathwave-efficiency/1");
    assert!(json["scenes"][0]["reference"]["floor"].as_f64().unwrap() > 0.0);
    let curves = json["scenes"][0]["curves"].as_array().unwrap();
    // {path, light} × {independent, zsobol, halton, adaptive}, the skipped ones too.
    assert_eq!(curves.len(), 8, "{curves:?}");
    let adaptive = &curves[3];
    assert_eq!(adaptive["sampler"], "adaptive");
    assert!(
        adaptive["points"].as_array().unwrap().len() >= 2,
        "{adaptive}"
    );
    assert!(curves[7]["skipped"]
        .as_str()
        .unwrap()
        .contains("light tracing"));
    let path = &curves[0];
    assert_eq!(path["sampler"], "independent");
    let points = path["points"].as_array().unwrap();
    assert!(!points.is_empty());
    assert_eq!(points[0]["spp"], 1);
    assert!(points[0]["rel_mse"].as_f64().unwrap() > 0.0);
    assert_eq!(path["time_to"].as_array().unwrap().len(), 3);
    assert_eq!(curves[1]["sampler"], "zsobol");
    assert!(!curves[1]["points"].as_array().unwrap().is_empty());
    assert!(curves[2]["skipped"].as_str().unwrap().contains("halton"));
    let plot = image::open(dir.path().join("cornell.png")).unwrap();
    assert!(plot.width() > 100);
    // The reference is cached with its settings in its name, with its variance.
    let cached = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with("ref_cornell_16x16_d8_path_64spp_") && n.ends_with(".exr")
        })
        .count();
    assert_eq!(cached, 2, "the reference and its variance");
}

#[test]
fn efficiency_bench_refuses_bad_settings() {
    for (args, want) in [
        (vec!["--budget", "0"], "--budget"),
        (vec!["--budget", "nan"], "--budget"),
        (vec!["--backends", "auto"], "not auto"),
        (vec!["--reference-spp", "10"], "multiple of 16"),
        (vec!["--peer-samplers", "halton"], "halton"),
        (vec!["--scenes", "nowhere"], "nowhere"),
        (vec!["--adaptive", "0.1"], "name `adaptive` in --samplers"),
    ] {
        let mut all = vec!["bench", "--efficiency"];
        all.extend(args.iter());
        let o = pathwave(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} passed");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    // Without --efficiency the scene is still required.
    let o = pathwave(&["bench"]);
    assert!(!o.status.success());
}
