//! What `render` tells while and when it is done: the progress bar, the summary line, and the
//! --stats JSON.

use super::render::RenderArgs;
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use pathwave::api::{Compile, Ending, SetUp};
use pathwave::film::write_atomically;
use pathwave::render::StrategyCount;
use pathwave::wavefront::GpuStats;
use pathwave::{Backend, Integrator, Render, Renderer, SamplerKind, Warning};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

#[derive(Serialize)]
struct RenderStats<'a> {
    scene: &'a str,
    scene_file: String,
    integrator: Integrator,
    backend: Backend,
    spp: u32,
    /// The samples rendered, START..END.
    sample_range: [u32; 2],
    /// Why the render stopped: finished, or at the time limit.
    ending: Ending,
    max_depth: i64,
    seed: u32,
    sampler: SamplerKind,
    /// Adaptive sampling: its threshold, the mean samples per pixel and the pixels' least and
    /// most.
    #[serde(skip_serializing_if = "Option::is_none")]
    adaptive: Option<AdaptiveStats>,
    resolution: [u32; 2],
    triangles: usize,
    bvh_nodes: usize,
    load_seconds: f64,
    bvh_seconds: f64,
    /// Opening the Vulkan device (0 on the CPU); the kernels' compile and the scene's upload
    /// are `gpu.compile_seconds` and `gpu.upload_seconds`.
    startup_seconds: f64,
    /// How lavapipe compiled the kernels (Vulkan only).
    #[serde(skip_serializing_if = "Option::is_none")]
    compile: Option<Compile>,
    /// The render itself, after the set-up.
    wall_seconds: f64,
    samples_per_second: f64,
    rays_traced: u64,
    rays_per_second: f64,
    invalid_samples: u64,
    /// Film adds past the fixed-point range (film::sums), clamped or wrapped.
    saturated: u64,
    threads: usize,
    /// Everything the load, the device and the render warned of, each with its kind.
    warnings: &'a [Warning],
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu: Option<&'a GpuStats>,
    /// bdpt: contributions per strategy (s, t).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    strategies: &'a [StrategyCount],
    /// Vertex merging: its options, with the first radius as the render took it.
    #[serde(skip_serializing_if = "Option::is_none")]
    merging: Option<pathwave::Merging>,
}

#[derive(Serialize)]
struct AdaptiveStats {
    threshold: f32,
    min_spp: u32,
    mean_spp: f64,
    least_spp: u32,
    most_spp: u32,
}

impl AdaptiveStats {
    fn of(r: &Render, settings: Option<pathwave::film::adaptive::Adaptive>) -> Option<Self> {
        let (a, counts) = (settings?, &r.adaptive.as_ref()?.counts);
        let total: u64 = counts.iter().map(|&n| n as u64).sum();
        Some(AdaptiveStats {
            threshold: a.threshold,
            min_spp: a.min_spp,
            mean_spp: total as f64 / counts.len().max(1) as f64,
            least_spp: counts.iter().copied().min().unwrap_or(0),
            most_spp: counts.iter().copied().max().unwrap_or(0),
        })
    }
}

/// The set-up of a render, before its first sample.
#[derive(Clone, Copy)]
pub struct Timing {
    /// When the command started.
    pub start: Instant,
    pub load_seconds: f64,
    pub setup: SetUp,
    pub quick_compile: bool,
}

/// The summary line, and the --stats JSON when asked for.
pub fn report(
    args: &RenderArgs,
    renderer: &Renderer,
    timing: &Timing,
    output: &Path,
    r: &Render,
    settings: &pathwave::RenderSettings,
) -> Result<()> {
    let o = &args.render;
    let scene = renderer.scene();
    let spp = r.sample_range.end - r.sample_range.start;
    let per_second = |n: u64| n as f64 / r.seconds.max(1e-9);
    let adaptive = AdaptiveStats::of(r, settings.resolved_adaptive());
    let spp_text = match &adaptive {
        Some(a) => format!("{spp} spp at most, {:.1} on average", a.mean_spp),
        None => format!("{spp} spp"),
    };
    eprintln!(
        "{}: {}x{}, {}, {:?}, {:?}: {:.2} s, {:.3} M samples/s, {:.2} M rays/s -> {}",
        scene.name,
        o.width,
        o.height,
        spp_text,
        o.integrator,
        r.backend,
        r.seconds,
        per_second(r.samples) * 1e-6,
        per_second(r.rays) * 1e-6,
        output.display()
    );
    let Some(path) = &args.stats else {
        return Ok(());
    };
    let stats = RenderStats {
        scene: &scene.name,
        scene_file: o.scene.display().to_string(),
        integrator: o.integrator,
        backend: r.backend,
        spp,
        sample_range: [r.sample_range.start, r.sample_range.end],
        ending: r.ending,
        max_depth: o.max_depth.signed(),
        seed: o.seed,
        sampler: o.sampler,
        adaptive,
        resolution: [o.width, o.height],
        triangles: scene.triangle_count(),
        bvh_nodes: renderer.bvh_nodes(),
        load_seconds: timing.load_seconds,
        bvh_seconds: timing.setup.bvh_seconds,
        startup_seconds: timing.setup.startup_seconds,
        compile: (r.backend == Backend::Vulkan).then_some(if timing.quick_compile {
            Compile::Quick
        } else {
            Compile::Optimised
        }),
        wall_seconds: r.seconds,
        samples_per_second: per_second(r.samples),
        rays_traced: r.rays,
        rays_per_second: per_second(r.rays),
        invalid_samples: r.invalid_samples,
        saturated: r.saturated,
        threads: rayon::current_num_threads(),
        warnings: &r.warnings,
        gpu: r.gpu.as_ref(),
        strategies: &r.strategies,
        merging: o.integrator.merges().then(|| pathwave::Merging {
            radius: Some(pathwave::render::merge_first_radius(
                scene,
                &settings.merging,
            )),
            ..settings.merging
        }),
    };
    write_atomically(path, serde_json::to_string_pretty(&stats)?.as_bytes())?;
    Ok(())
}

/// The bar: samples done of the total, samples per second, and the time left (to the end, or
/// to the time limit `(start, seconds)` when that comes first).
pub fn progress_bar(total: u64, limit: Option<(Instant, f64)>) -> ProgressBar {
    let style = ProgressStyle::with_template(
        "{spinner} {elapsed_precise} [{bar:40}] {human_pos}/{human_len} samples, {rate}, {left} left",
    )
    .expect("valid template")
    .progress_chars("=> ")
    .with_key(
        "rate",
        |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.2} M samples/s", state.per_sec() * 1e-6);
        },
    )
    .with_key(
        "left",
        move |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let mut left = state.eta().as_secs_f64();
            if let Some((start, seconds)) = limit {
                left = left.min((seconds - start.elapsed().as_secs_f64()).max(0.0));
            }
            let _ = write!(w, "{:.0} s", left);
        },
    );
    ProgressBar::new(total).with_style(style)
}
