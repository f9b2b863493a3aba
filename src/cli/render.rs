//! `pathwave render`: the options, their checks, and a render in one go (--variance,
//! --bdpt-strategies); every other render goes in steps (`render_steps`).

use super::options::{parse_part, parse_sample_range, RenderOptions};
use super::report::{progress_bar, report, Timing};
use super::{check_output_path, exit_on_device_fault, has_extension, print_warnings};
use anyhow::{bail, Context, Result};
use pathwave::api::Compile;
use pathwave::film::part::Aov;
use pathwave::film::Tonemap;
use pathwave::wavefront::{self, GpuOptions, Splat};
use pathwave::{Backend, Integrator, RenderSettings, Renderer};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub render: RenderOptions,
    /// Paths in flight on the GPU (default: chosen from the device).
    #[arg(long)]
    pub wavefront_size: Option<u32>,
    /// GPU films: splat accumulation (fixed: exact and deterministic; float: f32 CAS).
    #[arg(long, value_enum, default_value = "fixed")]
    pub splat: Splat,
    /// How lavapipe's LLVM compiles the kernels (the same image either way; other drivers
    /// ignore it).
    #[arg(long, value_enum, default_value = "auto")]
    pub compile: Compile,
    /// Render samples START to END-1 of every pixel instead of 0 to --spp - 1: with the same
    /// seed, sample k draws the same random numbers whatever the range.
    #[arg(long, conflicts_with = "spp", value_parser = parse_sample_range)]
    pub samples: Option<std::ops::Range<u32>>,
    /// Render part INDEX of COUNT of the --spp samples (INDEX from 0): the samples cut into
    /// COUNT ranges as equal as they come, for array jobs (Slurm, Kubernetes Indexed Jobs).
    #[arg(long, conflicts_with = "samples", value_parser = parse_part)]
    pub part: Option<(u32, u32)>,
    /// Output image; .exr (linear float) or .png (sRGB). Default: the scene's name + .exr.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// PNG only: scale by 2^exposure before the tone mapping and the sRGB transfer.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// PNG only: how radiance maps to 8 bits (EXR stays linear): Khronos PBR Neutral (base
    /// colours under white light as authored, highlights rolled off), or clip at 1.
    #[arg(long, value_enum, default_value_t = Tonemap::PbrNeutral)]
    pub tonemap: Tonemap,
    /// Write the render's figures as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// bdpt on the CPU: also write one EXR per strategy (s light vertices, t camera vertices)
    /// into this folder, weighted (they sum to the image) and unweighted.
    #[arg(long)]
    pub bdpt_strategies: Option<PathBuf>,
    /// Also write the per-pixel variance of the image's mean (EXR), from the spread of
    /// --batches independent batches (seeds derived from --seed); the image is then their mean,
    /// so the render can serve as a reference (`pathwave diff --reference-variance`).
    #[arg(long)]
    pub variance: Option<PathBuf>,
    /// Independent batches for --variance (spp must be a multiple).
    #[arg(long, default_value_t = 16)]
    pub batches: u32,
    /// Write the partial film here (an EXR part, atomically) every --checkpoint-every seconds
    /// and at SIGINT or SIGTERM; `--resume` continues from it. Removed when the render ends.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Seconds between checkpoints.
    #[arg(long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Continue the render a checkpoint holds (same scene, settings and build): the image is
    /// the one an uninterrupted run gives, bit for bit.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Stop at the last whole pass that ends within this many seconds of the start (at least
    /// one pass); the EXR records the samples done, a part that merges with the rest.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Extra EXR layers, the means over each pixel's camera samples: first-hit albedo, shading
    /// normal (world space), camera distance.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub aov: Vec<Aov>,
    /// Fail on any warning (exit 1, no output written): a pipeline that must not ship an image
    /// made differently from what the file and the options ask for.
    #[arg(long)]
    pub strict: bool,
}

impl RenderArgs {
    /// The samples of every pixel to render: --samples, part INDEX/COUNT of --spp, or 0..spp.
    pub fn sample_range(&self) -> Result<std::ops::Range<u32>> {
        let spp = self.render.spp;
        if self.variance.is_some() && (self.samples.is_some() || self.part.is_some()) {
            bail!(
                "--variance and --samples or --part do not go together (the batches have seeds of \
                 their own)"
            );
        }
        if let Some((i, n)) = self.part {
            if n > spp {
                bail!("--part {i}/{n}: {spp} samples do not make {n} parts of at least one");
            }
            let cut = |k: u32| (spp as u64 * k as u64 / n as u64) as u32;
            return Ok(cut(i)..cut(i + 1));
        }
        Ok(self.samples.clone().unwrap_or(0..spp))
    }

    /// The output image: --output, or the scene's name + .exr.
    pub fn output_path(&self) -> PathBuf {
        self.output.clone().unwrap_or_else(|| {
            let scene = &self.render.scene;
            let stem = scene.file_stem().unwrap_or_default().to_string_lossy();
            PathBuf::from(format!("{stem}.exr"))
        })
    }

    /// Rendered in one go rather than in steps: the samples are not a part of the seed's render.
    pub fn in_one_go(&self) -> bool {
        self.variance.is_some() || self.bdpt_strategies.is_some()
    }

    /// The API's settings for `samples`.
    fn settings(&self, samples: std::ops::Range<u32>) -> RenderSettings {
        let gpu = GpuOptions {
            wavefront_size: self.wavefront_size,
            splat: self.splat,
            ..Default::default()
        };
        // zsobol's budget: --sampler-budget, else --spp (whole renders and --part), else the
        // end of --samples.
        let budget = match (self.render.sampler_budget, &self.samples) {
            (Some(b), _) => b,
            (None, Some(range)) => range.end,
            (None, None) => self.render.spp,
        };
        self.render
            .settings(gpu)
            .samples(samples)
            .sampler_budget(budget)
            .aovs(!self.aov.is_empty())
            .strict(self.strict)
    }
}

/// Renders as the options say and writes the image (and what else they ask for).
pub fn run(args: RenderArgs) -> Result<()> {
    let start = Instant::now();
    let samples = args.sample_range()?;
    let o = &args.render;
    let spp = samples.end - samples.start;
    // Before any thread or device: lavapipe reads it when it loads.
    let pixels = o.width as u64 * o.height as u64;
    let quick_compile = args.compile.apply(spp as u64 * pixels);
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot start the worker threads")?;
    }
    let output = args.output_path();
    check_args(&args, &output, spp)?;
    let (scene, load_seconds) = o.load()?;
    print_warnings(&scene.warnings);
    let backend = match args.bdpt_strategies {
        Some(_) => Backend::Cpu,
        None => o.backend,
    };
    let renderer = o.renderer(scene, backend)?;
    if renderer.backend() == Backend::Vulkan && o.max_depth.segments() > wavefront::MAX_BOUNCES {
        eprintln!(
            "warning: the Vulkan backend traces at most {} segments; --max-depth is cut to that",
            wavefront::MAX_BOUNCES
        );
    }
    let timing = Timing {
        start,
        load_seconds,
        setup: renderer.setup(),
        quick_compile,
    };
    let settings = args.settings(samples);
    if args.in_one_go() {
        render_in_one_go(&args, renderer, &settings, &output, &timing)
    } else {
        super::render_steps::run(&args, renderer, &settings, &output, &timing)
    }
}

/// Everything the options can get wrong, before any work is done.
fn check_args(args: &RenderArgs, output: &Path, spp: u32) -> Result<()> {
    if !has_extension(output, "exr") && !has_extension(output, "png") {
        bail!("{}: output must end in .exr or .png", output.display());
    }
    check_output_path(output)?;
    check_step_args(args, has_extension(output, "exr"))?;
    if let Some(dir) = &args.bdpt_strategies {
        if !matches!(args.render.integrator, Integrator::Bdpt | Integrator::Vcm) {
            bail!("--bdpt-strategies needs --integrator bdpt or vcm");
        }
        if args.render.backend == Backend::Vulkan {
            bail!("--bdpt-strategies runs on the CPU reference only: use --backend cpu (or auto)");
        }
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    check_variance_args(args, spp)
}

/// The options of a render in steps: EXR parts, positive times, and not with --variance or
/// --bdpt-strategies (those render in one go).
fn check_step_args(args: &RenderArgs, exr: bool) -> Result<()> {
    let stepped = [
        (args.checkpoint.is_some(), "--checkpoint"),
        (args.resume.is_some(), "--resume"),
        (args.time_limit.is_some(), "--time-limit"),
        (!args.aov.is_empty(), "--aov"),
    ];
    for (given, name) in stepped {
        if given && args.in_one_go() {
            bail!("{name} does not go with --variance or --bdpt-strategies");
        }
        if given && !exr {
            bail!("{name} needs an .exr output (a part holds the sums)");
        }
    }
    if let Some(c) = &args.checkpoint {
        check_output_path(c)?;
        if !has_extension(c, "exr") {
            bail!("{}: --checkpoint must end in .exr", c.display());
        }
    }
    if !(args.checkpoint_every.is_finite() && args.checkpoint_every > 0.0) {
        bail!("--checkpoint-every must be a positive number of seconds");
    }
    if let Some(t) = args.time_limit {
        if !(t.is_finite() && t > 0.0) {
            bail!("--time-limit must be a positive number of seconds");
        }
    }
    Ok(())
}

/// `--variance` needs an EXR path, batches that divide spp, and no strategy images.
fn check_variance_args(args: &RenderArgs, spp: u32) -> Result<()> {
    let Some(v) = &args.variance else {
        return Ok(());
    };
    check_output_path(v)?;
    if !has_extension(v, "exr") {
        bail!("{}: --variance must end in .exr", v.display());
    }
    if args.batches < 2 || !spp.is_multiple_of(args.batches) {
        bail!(
            "--variance needs --batches of at least 2 that divides --spp ({spp} spp, {} batches)",
            args.batches
        );
    }
    if args.bdpt_strategies.is_some() {
        bail!("--variance and --bdpt-strategies do not go together");
    }
    Ok(())
}

/// A --variance render (batches of their own seeds) or one with --bdpt-strategies: rendered in
/// one go, and written as a plain EXR (their samples are not a part of the seed's render).
fn render_in_one_go(
    args: &RenderArgs,
    mut renderer: Renderer,
    settings: &RenderSettings,
    output: &Path,
    timing: &Timing,
) -> Result<()> {
    let o = &args.render;
    let bar = progress_bar(
        settings.sample_count() as u64 * o.width as u64 * o.height as u64,
        None,
    );
    let progress = |n| bar.inc(n);
    let heard = renderer.scene().warnings.len();
    let (render, variance, strategies) = match &args.bdpt_strategies {
        Some(_) => {
            let (r, films) = renderer.render_strategies(settings, &progress)?;
            (r, None, Some(films))
        }
        None => {
            let (r, v) = renderer
                .render_batches(settings, args.batches, &progress)
                .map_err(exit_on_device_fault)?;
            (r, Some(v), None)
        }
    };
    bar.finish_and_clear();
    print_warnings(&render.warnings[heard..]);
    render.film.save_with(output, args.exposure, args.tonemap)?;
    if let (Some(path), Some(v)) = (&args.variance, &variance) {
        v.film.save_variance(path, args.batches)?;
    }
    if let (Some(dir), Some(films)) = (&args.bdpt_strategies, &strategies) {
        let mut images = 0;
        for (s, t, weighted, unweighted) in films.iter() {
            weighted.save(&dir.join(format!("s{s}_t{t}_weighted.exr")), 0.0)?;
            unweighted.save(&dir.join(format!("s{s}_t{t}_unweighted.exr")), 0.0)?;
            images += 2;
        }
        for (s, t, weighted, unweighted) in films.merges() {
            weighted.save(&dir.join(format!("s{s}_t{t}_merge_weighted.exr")), 0.0)?;
            unweighted.save(&dir.join(format!("s{s}_t{t}_merge_unweighted.exr")), 0.0)?;
            images += 2;
        }
        eprintln!("{images} strategy images -> {}", dir.display());
    }
    report(args, &renderer, timing, output, &render, settings)
}
