//! The commands, one module each, and what they share: the render options (`options`), the
//! output checks and how warnings and errors are told.

pub mod bench;
pub mod devices;
pub mod diff;
pub mod efficiency;
pub mod explain;
pub mod info;
pub mod merge;
pub mod options;
pub mod render;
mod render_steps;
mod report;
mod scene_info;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use pathwave::{Warning, WarningKind};
use std::path::Path;

#[derive(Parser)]
#[command(
    name = "pathwave",
    version,
    about = "Renders the path integral of light transport"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a glTF 2.0 scene to an EXR or PNG image.
    Render(render::RenderArgs),
    /// Measure: R renders after a warm-up, per configuration (sweeps of wavefront and workgroup
    /// sizes on the GPU); prints a table and writes JSON (schema pathwave-bench/1).
    Bench(bench::BenchArgs),
    /// List the Vulkan devices with the limits that matter to the wavefront.
    Devices,
    /// Merge parts of one render (EXRs over disjoint sample ranges) into the image one run over
    /// their union gives, bit for bit.
    Merge(merge::MergeArgs),
    /// Print a part's description (how it was made) as JSON, with SHA-256 checksums of its
    /// image and its sums (equal renders have equal checksums; the files differ in wall time);
    /// or a glTF scene's: its variants, materials, extensions (used, required, supported),
    /// animations, skins, cameras, and its load's triangles and warnings (or error).
    Info(info::InfoArgs),
    /// Compare an EXR image with a reference, channel by channel: ratio of means, worst 16×16
    /// block-mean error, relative MSE, and a per-pixel z-test where the reference's variance is
    /// known. Exits 0 when every bound given holds, 1 when one does not, 2 on bad input.
    Diff(diff::DiffArgs),
    /// Explain one camera sample of a pixel: every path it builds, its vertices, each segment's
    /// density as sampled and in the area measure, f(x̄) and p(x̄) factor by factor, the MIS
    /// weights and the contribution, for every estimator.
    Explain(explain::ExplainArgs),
}

/// An error as the command line tells it: a strict render's names the warning's kind.
pub fn describe(e: &anyhow::Error) -> String {
    match e.downcast_ref::<pathwave::Error>() {
        Some(pathwave::Error::Strict(w)) => format!(
            "--strict: a warning ({}) fails the render: {w}",
            kind_name(w.kind)
        ),
        _ => format!("{e:#}"),
    }
}

/// A warning kind as --stats writes it.
pub fn kind_name(kind: WarningKind) -> String {
    serde_json::to_value(kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Prints each warning on its own line.
pub fn print_warnings(warnings: &[Warning]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// A device that stopped answering with work in flight cannot be torn down (its buffers are
/// in use, and waiting for it may never end): say so and exit at once, leaving no output.
/// Other errors pass through.
pub fn exit_on_device_fault(e: pathwave::Error) -> pathwave::Error {
    if let pathwave::Error::DeviceFault(_) = &e {
        eprintln!("error: {e}");
        // Not std::process::exit: its exit handlers tear down the driver (lavapipe's among
        // them) while the device still runs the batch, which crashed here.
        extern "C" {
            fn _exit(status: i32) -> !;
        }
        // SAFETY: _exit ends the process at once; nothing after it runs, and it takes no
        // pointer.
        unsafe { _exit(1) }
    }
    e
}

/// Refuses an output path whose folder does not exist (before any work is done).
pub fn check_output_path(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!("{}: the output folder does not exist", path.display());
        }
    }
    Ok(())
}

/// Whether `path` ends in `.ext` (any case).
pub fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
