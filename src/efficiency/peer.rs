//! The peer: Mitsuba 3 (`llvm_ad_rgb`, `path` and `ptracer`) rendered at doubling samples per
//! pixel by benches/mitsuba_efficiency.py, its images read back and measured against our
//! reference, so both renderers are held to the same image.

use super::curve::{rel_mse, Point};
use crate::film::Film;
use std::path::Path;
use std::process::Command;

/// The peer's samplers the bench times by default.
pub const SAMPLERS: [&str; 4] = ["independent", "stratified", "multijitter", "ldsampler"];

/// One sampler's curve from the peer, or why it has none.
#[derive(Clone, Debug)]
pub struct PeerCurve {
    /// The sampler's name.
    pub sampler: String,
    /// Its checkpoints.
    pub points: Vec<Point>,
    /// Why it failed, where it did.
    pub error: Option<String>,
}

/// What a run of the peer gave: the curves, or why it could not run at all ("not comparable
/// (reason)" where the translator refuses the scene, "failed (reason)" otherwise).
pub type PeerRun = std::result::Result<Vec<PeerCurve>, String>;

/// Whether the peer runs here: python3 with the `mitsuba` package.
pub fn available() -> std::result::Result<(), String> {
    let o = Command::new("python3")
        .args(["-c", "import mitsuba"])
        .output()
        .map_err(|e| format!("cannot run python3: {e}"))?;
    if o.status.success() {
        Ok(())
    } else {
        Err("the mitsuba Python package does not import (pip install mitsuba)".into())
    }
}

/// The settings of one run of the peer.
pub struct PeerPlan<'a> {
    /// The repository, for benches/mitsuba_efficiency.py.
    pub root: &'a Path,
    /// The glTF scene.
    pub scene: &'a Path,
    /// "path" or "ptracer".
    pub integrator: &'a str,
    /// The samplers to time.
    pub samplers: &'a [String],
    /// Image width and height.
    pub size: u32,
    /// Path segments from the camera (-1: unbounded).
    pub max_depth: i64,
    /// The longest timed render of a curve.
    pub budget: f64,
    /// Where its images go (removed after they are read).
    pub out: &'a Path,
}

/// Runs the peer on `plan` and measures each image against `reference`.
pub fn run(plan: &PeerPlan, reference: &Film) -> PeerRun {
    let script = plan.root.join("benches/mitsuba_efficiency.py");
    let size = plan.size.to_string();
    let o = Command::new("python3")
        .arg(&script)
        .arg(plan.scene)
        .args(["--integrator", plan.integrator])
        .args(["--samplers", &plan.samplers.join(",")])
        .args(["--width", &size, "--height", &size])
        .args(["--max-depth", &plan.max_depth.to_string()])
        .args(["--budget", &plan.budget.to_string()])
        .arg("--out")
        .arg(plan.out)
        .output()
        .map_err(|e| format!("failed (cannot run python3 {}: {e})", script.display()))?;
    let result = read_output(&o, reference);
    // Its images were read: they are no longer needed.
    let _ = std::fs::remove_dir_all(plan.out);
    result
}

/// The curves in the script's JSON line, each image measured against `reference`.
fn read_output(o: &std::process::Output, reference: &Film) -> PeerRun {
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        let why = err
            .lines()
            .last()
            .unwrap_or("no message")
            .trim()
            .to_string();
        return Err(match o.status.code() {
            Some(3) => format!("not comparable ({why})"),
            _ => format!("failed ({why})"),
        });
    }
    // Mitsuba's warnings go to stdout too, with colour codes that may precede the JSON on
    // its line: the JSON is the last line's text from `{"variant"` on.
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .rev()
        .find_map(|l| l.find("{\"variant\"").map(|i| &l[i..]))
        .unwrap_or_default();
    let v: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("failed (unreadable output: {e})"))?;
    let curves = v["curves"]
        .as_array()
        .ok_or("failed (no curves in its output)")?;
    Ok(curves.iter().map(|c| read_curve(c, reference)).collect())
}

fn read_curve(c: &serde_json::Value, reference: &Film) -> PeerCurve {
    let sampler = c["sampler"].as_str().unwrap_or("?").to_string();
    let mut error = c["error"].as_str().map(str::to_string);
    let mut points = Vec::new();
    for p in c["points"].as_array().into_iter().flatten() {
        let (Some(spp), Some(seconds), Some(file)) =
            (p["spp"].as_u64(), p["seconds"].as_f64(), p["file"].as_str())
        else {
            error = Some("a checkpoint without spp, seconds or file".into());
            break;
        };
        let measured = Film::load_exr(Path::new(file))
            .map_err(|e| e.to_string())
            .and_then(|film| rel_mse(&film, reference).map_err(|e| e.to_string()));
        match measured {
            Ok(rel_mse) => points.push(Point {
                spp: spp.min(u32::MAX as u64) as u32,
                seconds,
                rel_mse,
            }),
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    PeerCurve {
        sampler,
        points,
        error,
    }
}
