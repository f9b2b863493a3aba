//! The film as a product (issue 17): parts over sample ranges merge into the image of one run
//! bit for bit, a killed render resumes to the image of an uninterrupted one, the AOVs are right
//! where the answer is known, and every bad part is refused with its reason, writing nothing.

mod common;

use pathwave::film::part::Part;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn pathwave<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run pathwave")
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "pathwave failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A failing command, its message, and that it wrote no `output`.
fn refused(o: Output, output: &Path, says: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "accepted; expected: {says}");
    assert!(
        stderr.contains(says),
        "message {stderr:?} does not say {says:?}"
    );
    assert!(!output.exists(), "{} was written", output.display());
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `pathwave render` of the Cornell box at 24×24 (seed 5) with `extra` arguments.
fn render(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["--seed", "5"];
    args.extend_from_slice(extra);
    cornell(out, "24", &args)
}

/// `pathwave render` of the Cornell box, `size` pixels square, with `extra` arguments.
fn cornell(out: &Path, size: &str, extra: &[&str]) -> Output {
    pathwave(&cornell_args(out, size, extra))
}

/// `cornell`'s arguments.
fn cornell_args(out: &Path, size: &str, extra: &[&str]) -> Vec<String> {
    let mut args = vec![
        "render",
        "scenes/cornell.gltf",
        "--width",
        size,
        "--height",
        size,
    ];
    args.extend_from_slice(&["-o", s(out)]);
    args.extend_from_slice(extra);
    args.into_iter().map(String::from).collect()
}

/// The backends to test: the CPU, and Vulkan where a device is (a skip says so).
fn backends() -> Vec<&'static str> {
    let mut b = vec!["cpu"];
    if common::gpu().is_some() {
        b.push("vulkan");
    }
    b
}

/// The image and the sums of two parts are the same bits.
fn assert_same_bits(what: &str, a: &Part, b: &Part) {
    assert_eq!(a.info.samples, b.info.samples, "{what}: sample ranges");
    assert_eq!(a.sums, b.sums, "{what}: sums");
    assert_eq!(a.aovs, b.aovs, "{what}: AOV sums");
    let bits = |p: &Part| -> Vec<u32> {
        p.image()
            .pixels
            .iter()
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .collect()
    };
    assert_eq!(bits(a), bits(b), "{what}: image bits");
}

#[test]
fn three_ranges_merged_are_one_render_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for backend in backends() {
        for integrator in ["path", "light", "bdpt"] {
            let name = |n: &str| d.join(format!("{backend}_{integrator}_{n}.exr"));
            let common = ["--backend", backend, "--integrator", integrator];
            let full = name("full");
            let mut args = common.to_vec();
            args.extend(["--spp", "7", "--aov", "albedo,normal,depth"]);
            ok(render(&full, &args));
            let mut parts = Vec::new();
            for range in ["4..7", "0..3", "3..4"] {
                let p = name(range);
                let mut args = common.to_vec();
                args.extend(["--samples", range, "--aov", "albedo,normal,depth"]);
                ok(render(&p, &args));
                parts.push(p);
            }
            let merged = name("merged");
            let mut args = vec!["merge", "-o", s(&merged)];
            args.extend(parts.iter().map(|p| s(p)));
            ok(pathwave(&args));
            let (f, m) = (Part::load(&full).unwrap(), Part::load(&merged).unwrap());
            assert_same_bits(&format!("{backend} {integrator}"), &f, &m);
            // The image layer a viewer reads is the same image.
            let viewed = pathwave::film::Film::load_exr(&merged).unwrap();
            assert_eq!(viewed, m.image(), "{backend} {integrator}: first layer");
        }
    }
}

#[test]
fn a_merge_across_backends_merges_and_says_so() {
    if common::gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b, out) = (
        dir.path().join("a.exr"),
        dir.path().join("b.exr"),
        dir.path().join("m.exr"),
    );
    ok(render(&a, &["--backend", "cpu", "--samples", "0..2"]));
    ok(render(&b, &["--backend", "vulkan", "--samples", "2..4"]));
    let o = ok(pathwave(&["merge", s(&a), s(&b), "-o", s(&out)]));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("backends differ"), "{stderr}");
    let m = Part::load(&out).unwrap();
    assert_eq!(m.info.samples, [0, 4]);
    assert_eq!(m.info.backends.len(), 2, "{:?}", m.info.backends);
}

#[test]
fn zsobol_parts_of_one_budget_merge_into_the_whole_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for backend in backends() {
        for integrator in ["path", "bdpt"] {
            let name = |n: &str| d.join(format!("{backend}_{integrator}_{n}.exr"));
            let common = ["--backend", backend, "--integrator", integrator];
            let common = [&common[..], &["--sampler", "zsobol", "--spp", "6"]].concat();
            let full = name("full");
            ok(render(&full, &common));
            let parts: Vec<PathBuf> = (0..3)
                .map(|i| {
                    let p = name(&format!("part{i}"));
                    let part = format!("{i}/3");
                    ok(render(&p, &[&common[..], &["--part", &part]].concat()));
                    p
                })
                .collect();
            let merged = name("merged");
            let mut args = vec!["merge", "-o", s(&merged)];
            args.extend(parts.iter().map(|p| s(p)));
            ok(pathwave(&args));
            let (f, m) = (Part::load(&full).unwrap(), Part::load(&merged).unwrap());
            assert_same_bits(&format!("{backend} {integrator} zsobol"), &f, &m);
        }
    }
}

#[test]
fn parts_of_another_sampler_or_budget_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let part = |name: &str, sampler: &str, budget: &str, samples: &str| -> PathBuf {
        let p = d.join(name);
        let args = [
            "--backend",
            "cpu",
            "--sampler",
            sampler,
            "--samples",
            samples,
        ];
        ok(render(
            &p,
            &[&args[..], &["--sampler-budget", budget]].concat(),
        ));
        p
    };
    let out = d.join("out.exr");
    let merge = |parts: &[&PathBuf]| {
        let mut args = vec!["merge", "-o", s(&out)];
        args.extend(parts.iter().map(|p| s(p)));
        pathwave(&args)
    };
    let a = part("a.exr", "sobol", "4", "0..2");
    let b = part("b.exr", "independent", "4", "2..4");
    refused(merge(&[&a, &b]), &out, "sampler");
    let (z1, z2) = (
        part("z1.exr", "zsobol", "4", "0..2"),
        part("z2.exr", "zsobol", "8", "2..4"),
    );
    refused(merge(&[&z1, &z2]), &out, "sampler_budget");
    // Budgets that round to one power of two lay the samples out alike, and merge.
    let z3 = part("z3.exr", "zsobol", "3", "2..4");
    ok(merge(&[&z1, &z3]));
}

#[test]
fn bad_parts_are_refused_with_their_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let part = |name: &str, extra: &[&str]| -> PathBuf {
        let p = d.join(name);
        ok(render(&p, extra));
        p
    };
    let a = part("a.exr", &["--backend", "cpu", "--samples", "0..2"]);
    let b = part("b.exr", &["--backend", "cpu", "--samples", "2..4"]);
    let c = part("c.exr", &["--backend", "cpu", "--samples", "6..8"]);
    let overlap = part("overlap.exr", &["--backend", "cpu", "--samples", "1..3"]);
    let seed = d.join("seed.exr");
    ok(cornell(
        &seed,
        "24",
        &["--seed", "6", "--backend", "cpu", "--samples", "2..4"],
    ));
    let depth = part(
        "depth.exr",
        &["--backend", "cpu", "--samples", "2..4", "--max-depth", "3"],
    );
    let other_scene = d.join("furnace.exr");
    ok(pathwave(&[
        "render",
        "scenes/furnace.gltf",
        "--width",
        "24",
        "--height",
        "24",
        "--seed",
        "5",
        "--backend",
        "cpu",
        "--samples",
        "2..4",
        "-o",
        s(&other_scene),
    ]));
    // A plain EXR (a PNG's worth of pixels), and a part cut short.
    let foreign = d.join("foreign.exr");
    pathwave::film::Film::new(24, 24)
        .save(&foreign, 0.0)
        .unwrap();
    let truncated = d.join("truncated.exr");
    let bytes = std::fs::read(&a).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let garbage = d.join("garbage.exr");
    std::fs::write(&garbage, b"not an image at all").unwrap();

    let out = d.join("out.exr");
    let merge = |parts: &[&PathBuf]| {
        let mut args = vec!["merge", "-o", s(&out)];
        args.extend(parts.iter().map(|p| s(p)));
        pathwave(&args)
    };
    refused(merge(&[&a, &c]), &out, "samples 2..6 are missing");
    refused(merge(&[&a, &overlap]), &out, "overlap");
    refused(
        merge(&[&a, &overlap]),
        &out,
        "samples 1..2 would count twice",
    );
    refused(merge(&[&a, &seed]), &out, "seed 6 (not 5)");
    refused(merge(&[&a, &depth]), &out, "max_depth 3 (not 8)");
    refused(merge(&[&a, &other_scene]), &out, "another scene");
    refused(merge(&[&a, &foreign]), &out, "not a pathwave part");
    refused(merge(&[&a, &truncated]), &out, "truncated.exr");
    refused(merge(&[&a, &garbage]), &out, "not a readable EXR");
    refused(merge(&[&a, &d.join("missing.exr")]), &out, "missing.exr");
    // The file names the culprit.
    refused(merge(&[&a, &b, &seed]), &out, "seed.exr");
    ok(merge(&[&b, &a]));
    assert_eq!(Part::load(&out).unwrap().info.samples, [0, 4]);

    // A description that claims another size than its layers (no film of that size is made).
    std::fs::remove_file(&out).unwrap();
    let mut p = Part::load(&a).unwrap();
    p.info.settings.width = 100_000;
    p.info.settings.height = 100_000;
    let forged = d.join("forged.exr");
    p.save(&forged).unwrap();
    refused(merge(&[&forged, &b]), &out, "is 24x24, not 100000x100000");

    // Another format version, and a checkpoint from another build.
    let mut p = Part::load(&a).unwrap();
    p.info.format = "pathwave-part/0".into();
    let old = d.join("old.exr");
    p.save(&old).unwrap();
    refused(merge(&[&old, &b]), &out, "part format");
    let mut p = Part::load(&a).unwrap();
    p.info.build = "0123456789abcdef".into();
    p.info.requested = [0, 4];
    let ckpt = d.join("ckpt.exr");
    p.save(&ckpt).unwrap();
    let resumed = d.join("resumed.exr");
    refused(
        render(
            &resumed,
            &["--backend", "cpu", "--spp", "4", "--resume", s(&ckpt)],
        ),
        &resumed,
        "another build",
    );
    // A checkpoint of other settings.
    let mut p = Part::load(&seed).unwrap();
    p.info.samples = [0, 2];
    p.info.requested = [0, 4];
    p.save(&ckpt).unwrap();
    refused(
        render(
            &resumed,
            &["--backend", "cpu", "--spp", "4", "--resume", s(&ckpt)],
        ),
        &resumed,
        "seed 6 (not 5)",
    );
    if common::gpu().is_some() {
        // f32 splats depend on their order: such parts do not merge.
        let float = part(
            "float.exr",
            &[
                "--backend",
                "vulkan",
                "--integrator",
                "light",
                "--splat",
                "float",
                "--samples",
                "0..2",
            ],
        );
        let f2 = part(
            "float2.exr",
            &[
                "--backend",
                "vulkan",
                "--integrator",
                "light",
                "--splat",
                "float",
                "--samples",
                "2..4",
            ],
        );
        std::fs::remove_file(&out).ok();
        refused(merge(&[&float, &f2]), &out, "not exact");
    }
}

/// A small deterministic generator for the kill times (the test's randomness, seeded by the
/// clock and printed so a failure can be rerun).
fn next(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn a_render_killed_at_random_times_resumes_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut rng = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    eprintln!("kill-time seed {rng}");
    for backend in backends() {
        for integrator in ["path", "light", "bdpt"] {
            let spp = if integrator == "bdpt" { "300" } else { "2000" };
            let common = [
                "--backend",
                backend,
                "--integrator",
                integrator,
                "--spp",
                spp,
                "--aov",
                "normal,depth",
            ];
            let whole = d.join(format!("{backend}_{integrator}_whole.exr"));
            ok(render(&whole, &common));
            let out = d.join(format!("{backend}_{integrator}_out.exr"));
            let ckpt = d.join(format!("{backend}_{integrator}_ckpt.exr"));
            let mut args = common.to_vec();
            args.extend(["--checkpoint", s(&ckpt), "--checkpoint-every", "0.05"]);
            let (mut kills, mut resume) = (0, false);
            loop {
                let mut a = cornell_args(&out, "24", &[&["--seed", "5"], &args[..]].concat());
                if resume {
                    a.extend(["--resume".to_string(), s(&ckpt).to_string()]);
                }
                let mut child = Command::new(env!("CARGO_BIN_EXE_pathwave"))
                    .args(&a)
                    .current_dir(env!("CARGO_MANIFEST_DIR"))
                    .stderr(std::process::Stdio::null())
                    .spawn()
                    .unwrap();
                if kills < 3 {
                    // Wait for a checkpoint to exist, then kill at a random moment.
                    let t = std::time::Instant::now();
                    while !ckpt.exists() && t.elapsed().as_secs() < 60 {
                        if child.try_wait().unwrap().is_some() {
                            break;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(5));
                    }
                    std::thread::sleep(std::time::Duration::from_secs_f64(0.3 * next(&mut rng)));
                    let _ = child.kill(); // SIGKILL
                    let status = child.wait().unwrap();
                    kills += 1;
                    if status.success() {
                        break; // it finished first
                    }
                    assert!(
                        ckpt.exists(),
                        "{backend} {integrator}: no checkpoint to resume"
                    );
                    resume = true;
                } else {
                    assert!(
                        child.wait().unwrap().success(),
                        "{backend} {integrator}: resume failed"
                    );
                    break;
                }
            }
            assert!(!ckpt.exists(), "the checkpoint outlived the render");
            let (w, o) = (Part::load(&whole).unwrap(), Part::load(&out).unwrap());
            assert_same_bits(
                &format!("{backend} {integrator} after {kills} kills"),
                &w,
                &o,
            );
        }
    }
}

#[test]
fn sigterm_checkpoints_and_a_time_limit_leaves_a_part() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (out, ckpt) = (d.join("out.exr"), d.join("ckpt.exr"));
    let child = Command::new(env!("CARGO_BIN_EXE_pathwave"))
        .args([
            "render",
            "scenes/cornell.gltf",
            "--backend",
            "cpu",
            "--width",
            "24",
            "--height",
            "24",
            "--spp",
            "100000",
            "-o",
            s(&out),
            "--checkpoint",
            s(&ckpt),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("continue with --resume"), "{stderr}");
    assert!(!out.exists(), "an interrupted render wrote its output");
    let p = Part::load(&ckpt).unwrap();
    assert!(
        p.info.samples[1] > 0 && p.info.samples[1] < 100000,
        "{:?}",
        p.info.samples
    );
    assert_eq!(p.info.requested, [0, 100000]);

    // A time limit stops early with a part that merges with the rest, or that --resume continues.
    let limited = d.join("limited.exr");
    let spp = "4000";
    let o = ok(render(
        &limited,
        &["--backend", "cpu", "--spp", spp, "--time-limit", "1"],
    ));
    assert!(String::from_utf8_lossy(&o.stderr).contains("time limit"));
    let p = Part::load(&limited).unwrap();
    let done = p.info.samples[1];
    assert!(done > 0 && done < 4000, "{:?}", p.info.samples);
    assert_eq!(p.info.requested, [0, 4000]);
    let rest = d.join("rest.exr");
    let range = format!("{done}..4000");
    ok(render(&rest, &["--backend", "cpu", "--samples", &range]));
    let whole = d.join("whole.exr");
    ok(render(&whole, &["--backend", "cpu", "--spp", spp]));
    let merged = d.join("merged.exr");
    ok(pathwave(&[
        "merge",
        s(&limited),
        s(&rest),
        "-o",
        s(&merged),
    ]));
    let whole = Part::load(&whole).unwrap();
    assert_same_bits(
        "time-limited part + the rest",
        &whole,
        &Part::load(&merged).unwrap(),
    );
    let continued = d.join("continued.exr");
    ok(render(
        &continued,
        &["--backend", "cpu", "--spp", spp, "--resume", s(&limited)],
    ));
    assert_same_bits(
        "time-limited part resumed",
        &whole,
        &Part::load(&continued).unwrap(),
    );
}

/// The Cornell box's back wall: where the pixel's footprint lies on it, the albedo is the
/// wall's base colour, the normal +Z, and the depth the distance to the plane along the ray.
#[test]
fn aovs_are_right_on_the_cornell_back_wall() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (32u32, 32u32);
    let scene = common::load("scenes/cornell.gltf", w, h);
    let z_wall = scene
        .positions
        .iter()
        .map(|p| p.z)
        .fold(f32::INFINITY, f32::min);
    let cam = scene.camera;
    let bvh = pathwave::render::build_bvh(&scene);
    // The ray through film position (fx, fy) ends on the back wall, not on a box before it.
    let on_back_wall = |fx: f32, fy: f32| {
        let dir = cam.ray_direction(fx, fy);
        let ray = pathwave::bvh::Ray {
            origin: cam.position,
            dir,
            t_max: f32::INFINITY,
        };
        bvh.closest_hit(&ray)
            .is_some_and(|hit| ((cam.position + dir * hit.t).z - z_wall).abs() < 1e-4)
    };
    for backend in backends() {
        let out = dir.path().join(format!("{backend}.exr"));
        let aovs = ["--aov", "albedo,normal,depth"];
        ok(cornell(
            &out,
            "32",
            &[&["--spp", "16", "--backend", backend], &aovs[..]].concat(),
        ));
        let p = Part::load(&out).unwrap();
        let layers = p.aov_layers();
        let names: Vec<&str> = layers.iter().map(|l| l.name).collect();
        assert_eq!(names, ["albedo", "normal", "depth"]);
        let (albedo, normal, depth) = (&layers[0].data, &layers[1].data, &layers[2].data);
        let white = [0.885809f32, 0.698859, 0.666422];
        let mut checked = 0;
        for py in 0..h {
            for px in 0..w {
                let i = (py * w + px) as usize;
                // The pixel's corners and centre all see the back wall.
                let points = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)];
                let seen = points
                    .iter()
                    .all(|(dx, dy)| on_back_wall(px as f32 + dx, py as f32 + dy));
                if !seen {
                    continue;
                }
                checked += 1;
                for c in 0..3 {
                    assert!(
                        (albedo[c][i] - white[c]).abs() < 1e-5,
                        "{backend} albedo at {px},{py}"
                    );
                }
                assert!(
                    normal[0][i].abs() < 1e-5 && normal[1][i].abs() < 1e-5,
                    "{backend} normal"
                );
                assert!(
                    (normal[2][i] - 1.0).abs() < 1e-5,
                    "{backend} normal z {}",
                    normal[2][i]
                );
                let d = cam.ray_direction(px as f32 + 0.5, py as f32 + 0.5);
                let expected = (z_wall - cam.position.z) / d.z;
                assert!(
                    (depth[0][i] / expected - 1.0).abs() < 1e-3,
                    "{backend} depth at {px},{py}: {} against {expected}",
                    depth[0][i]
                );
            }
        }
        assert!(checked > 100, "only {checked} pixels on the back wall");
        // The first layer is still the image; the AOVs do not change it.
        let plain = dir.path().join(format!("{backend}_plain.exr"));
        ok(cornell(
            &plain,
            "32",
            &["--spp", "16", "--backend", backend],
        ));
        assert_eq!(
            Part::load(&plain).unwrap().sums,
            p.sums,
            "{backend}: AOVs changed the image"
        );
    }
    if backends().len() == 2 {
        // The two backends' AOVs agree (same camera samples, same first hits).
        let (c, g) = (
            Part::load(&dir.path().join("cpu.exr")).unwrap(),
            Part::load(&dir.path().join("vulkan.exr")).unwrap(),
        );
        for (a, b) in c.aov_layers().iter().zip(&g.aov_layers()) {
            for (ca, cb) in a.data.iter().zip(&b.data) {
                let worst = ca
                    .iter()
                    .zip(cb)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0f32, f32::max);
                assert!(worst < 1e-3, "CPU and GPU AOVs differ by {worst}");
            }
        }
    }
}
