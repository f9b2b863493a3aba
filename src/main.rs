//! The `pathwave` command line.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use pathwave::film::{stats, write_atomically, Film, Tonemap};
use pathwave::gpu::Gpu;
use pathwave::render::{self, Backend, Integrator, RenderSettings, UNBOUNDED};
use pathwave::scene::Scene;
use pathwave::wavefront::{self, GpuStats};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "pathwave",
    version,
    about = "Renders the path integral of light transport"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a glTF 2.0 scene to an EXR or PNG image.
    Render(RenderArgs),
    /// Measure: R renders after a warm-up, per configuration (sweeps of wavefront and workgroup
    /// sizes on the GPU); prints a table and writes JSON (schema pathwave-bench/1).
    Bench(BenchArgs),
    /// List the Vulkan devices with the limits that matter to the wavefront.
    Devices,
    /// Compare an EXR image with a reference, channel by channel: ratio of means, worst 16×16
    /// block-mean error, relative MSE, and a per-pixel z-test where the reference's variance is
    /// known. Exits 0 when every bound given holds, 1 when one does not, 2 on bad input.
    Diff(DiffArgs),
}

#[derive(clap::Args)]
struct DiffArgs {
    /// The image to test (EXR).
    a: PathBuf,
    /// The reference (EXR).
    b: PathBuf,
    /// Per-pixel variance of the reference's mean (default: B_var.exr beside B.exr, if there).
    /// With it the z-test is a bound, at --alpha.
    #[arg(long)]
    reference_variance: Option<PathBuf>,
    /// Per-pixel variance of the candidate's mean (default: A_var.exr beside A.exr, if there).
    #[arg(long)]
    candidate_variance: Option<PathBuf>,
    /// Bound on the largest per-channel relative MSE.
    #[arg(long)]
    max_rel_mse: Option<f64>,
    /// Bound on the largest per-channel |mean ratio - 1|.
    #[arg(long)]
    max_mean_err: Option<f64>,
    /// Bound on the largest per-channel relative error of a 16×16 block mean.
    #[arg(long)]
    max_block_err: Option<f64>,
    /// The z-test's family-wise false-alarm rate (Šidák-corrected over the pixels tested).
    #[arg(long, default_value_t = 0.01)]
    alpha: f64,
    /// Let the z-test pass while at most this fraction of pixel-channels lie outside its bound
    /// (a reference from another renderer differs in a few pixels where surfaces touch).
    #[arg(long)]
    max_outside: Option<f64>,
    /// Write a false-colour picture of the per-pixel error (|z|, or relative error without a
    /// variance) with its scale, as PNG.
    #[arg(long)]
    heatmap: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene (.gltf or .glb).
    scene: PathBuf,
    #[arg(long, value_enum, default_value = "path")]
    integrator: Integrator,
    #[arg(long, value_enum, default_value = "auto")]
    backend: Backend,
    /// Vulkan device: an index from `pathwave devices` or a name substring.
    #[arg(long)]
    device: Option<String>,
    /// Paths in flight on the GPU (default: chosen from the device).
    #[arg(long)]
    wavefront_size: Option<u32>,
    /// GPU schedule: queues between stages (wavefront, or staged with every stage timed apart), or
    /// whole paths per dispatch.
    #[arg(long, value_enum, default_value = "wavefront")]
    kernel: wavefront::Schedule,
    /// How the wavefront's queue stages share out their items (claimed: lavapipe's threads take
    /// chunks as they go; indirect: one invocation per item).
    #[arg(long, value_enum, default_value = "auto")]
    queues: wavefront::Queues,
    /// GPU light tracing: splat accumulation (fixed: exact and deterministic; float: f32 CAS).
    #[arg(long, value_enum, default_value = "fixed")]
    splat: wavefront::Splat,
    /// Samples per pixel (light tracing: light paths per pixel).
    #[arg(long, default_value_t = 16)]
    spp: u32,
    /// Render samples START to END-1 of every pixel instead of 0 to --spp - 1: with the same
    /// seed, sample k draws the same random numbers whatever the range.
    #[arg(long, conflicts_with = "spp", value_parser = parse_sample_range)]
    samples: Option<std::ops::Range<u32>>,
    /// Path segments from the camera: 1 = emitters seen directly, 2 = direct lighting; -1 = unbounded.
    #[arg(long, default_value_t = 8, allow_negative_numbers = true)]
    max_depth: i64,
    #[arg(long, default_value_t = 256)]
    width: u32,
    #[arg(long, default_value_t = 256)]
    height: u32,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Output image; .exr (linear float) or .png (sRGB). Default: the scene's name + .exr.
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// PNG only: scale by 2^exposure before the tone mapping and the sRGB transfer.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// PNG only: how radiance maps to 8 bits (EXR stays linear): Khronos PBR Neutral (base
    /// colours under white light as authored, highlights rolled off), or clip at 1.
    #[arg(long, value_enum, default_value_t = Tonemap::PbrNeutral)]
    tonemap: Tonemap,
    /// Write the render's figures as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// bdpt on the CPU: also write one EXR per strategy (s light vertices, t camera vertices)
    /// into this folder, weighted (they sum to the image) and unweighted.
    #[arg(long)]
    bdpt_strategies: Option<PathBuf>,
    /// Also write the per-pixel variance of the image's mean (EXR), from the spread of
    /// --batches independent batches (seeds derived from --seed); the image is then their mean,
    /// so the render can serve as a reference (`pathwave diff --reference-variance`).
    #[arg(long)]
    variance: Option<PathBuf>,
    /// Independent batches for --variance (spp must be a multiple).
    #[arg(long, default_value_t = 16)]
    batches: u32,
    #[command(flatten)]
    lights: EnvironmentArgs,
}

/// What lights the scene from infinity, besides its own emitters.
#[derive(clap::Args)]
struct EnvironmentArgs {
    /// An equirectangular HDR image (.exr or .hdr, Mitsuba 3's mapping) around the scene, or a
    /// number: a uniform white environment of that radiance (0: none). A scene without
    /// emitters gets a white one of radiance 1 unless told otherwise.
    #[arg(long, allow_negative_numbers = true)]
    environment: Option<String>,
    /// Multiplies the environment image's radiance.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    environment_scale: f32,
    /// Turns the environment image about +Y by this many degrees (counter-clockwise seen from
    /// above).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    environment_rotation: f32,
    /// A constant environment of this linear radiance: R,G,B or one number.
    #[arg(long, conflicts_with = "environment", allow_hyphen_values = true)]
    background: Option<String>,
}

impl EnvironmentArgs {
    fn apply(&self, scene: &mut Scene) -> Result<()> {
        if let Some(colour) = &self.background {
            scene.set_environment_radiance(parse_colour(colour)?)?;
        }
        let Some(env) = &self.environment else {
            return Ok(());
        };
        if let Ok(radiance) = env.trim().parse::<f32>() {
            if !(radiance.is_finite() && radiance >= 0.0) {
                bail!("environment radiance {radiance} is not a non-negative number");
            }
            scene.set_environment_radiance(glam::Vec3::splat(radiance))?;
            return Ok(());
        }
        let (map, warning) = pathwave::scene::EnvironmentMap::load(
            std::path::Path::new(env),
            self.environment_scale,
            self.environment_rotation,
        )?;
        scene.warnings.extend(warning);
        scene.set_environment_map(map)?;
        Ok(())
    }
}

/// "R,G,B" or one number, each a finite non-negative radiance.
fn parse_colour(text: &str) -> Result<glam::Vec3> {
    let parts: Vec<Option<f32>> = text
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
        })
        .collect();
    match parts[..] {
        [Some(v)] => Ok(glam::Vec3::splat(v)),
        [Some(r), Some(g), Some(b)] => Ok(glam::Vec3::new(r, g, b)),
        _ => bail!(
            "--background {text:?} is not a colour: give R,G,B or one number, each a \
             non-negative linear radiance"
        ),
    }
}

#[derive(clap::Args)]
struct BenchArgs {
    /// The scene (.gltf or .glb).
    scene: PathBuf,
    #[arg(long, value_enum, default_value = "path")]
    integrator: Integrator,
    #[arg(long, value_enum, default_value = "auto")]
    backend: Backend,
    #[arg(long, value_enum, default_value = "wavefront")]
    kernel: wavefront::Schedule,
    /// How the wavefront's queue stages share out their items (see `render --help`).
    #[arg(long, value_enum, default_value = "auto")]
    queues: wavefront::Queues,
    /// Paths in flight to sweep, comma-separated (GPU; default: the device's choice).
    #[arg(long, value_delimiter = ',')]
    wavefront_size: Vec<u32>,
    /// Threads per workgroup to sweep, comma-separated (GPU; default 64).
    #[arg(long, value_delimiter = ',')]
    workgroup_size: Vec<u32>,
    #[arg(long, default_value_t = 16)]
    spp: u32,
    #[arg(long, default_value_t = 8)]
    max_depth: u32,
    #[arg(long, default_value_t = 256)]
    width: u32,
    #[arg(long, default_value_t = 256)]
    height: u32,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Timed renders per configuration (after one warm-up).
    #[arg(long, default_value_t = 3)]
    repeat: u32,
    #[command(flatten)]
    lights: EnvironmentArgs,
    /// Write the report as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw the stage times per configuration and the occupancy per bounce as a PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[arg(long)]
    device: Option<String>,
}

#[derive(Serialize)]
struct RenderStats<'a> {
    scene: &'a str,
    scene_file: String,
    integrator: Integrator,
    backend: Backend,
    spp: u32,
    /// The samples rendered, START..END.
    sample_range: [u32; 2],
    max_depth: i64,
    seed: u32,
    resolution: [u32; 2],
    triangles: usize,
    bvh_nodes: usize,
    load_seconds: f64,
    bvh_seconds: f64,
    wall_seconds: f64,
    samples_per_second: f64,
    rays_traced: u64,
    rays_per_second: f64,
    invalid_samples: u64,
    threads: usize,
    warnings: &'a [String],
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu: Option<&'a GpuStats>,
    /// bdpt: contributions per strategy (s, t).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    strategies: &'a [render::StrategyCount],
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Bench(args) => run_bench(args),
        Command::Devices => run_devices(),
        Command::Diff(args) => match run_diff(&args) {
            Ok(true) => Ok(()),
            Ok(false) => std::process::exit(1),
            Err(e) => {
                // 1 means "the images differ": bad input is 2.
                eprintln!("error: {e:#}");
                std::process::exit(2);
            }
        },
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// "START..END" with START < END.
fn parse_sample_range(text: &str) -> std::result::Result<std::ops::Range<u32>, String> {
    let bad = || format!("{text:?} is not a sample range START..END (0 <= START < END)");
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let (a, b) = (a.trim().parse::<u32>(), b.trim().parse::<u32>());
    match (a, b) {
        (Ok(a), Ok(b)) if a < b => Ok(a..b),
        _ => Err(bad()),
    }
}

fn run_render(mut args: RenderArgs) -> Result<()> {
    // A sample range renders END - START samples from START.
    let first_sample = match &args.samples {
        Some(r) => {
            if args.variance.is_some() {
                bail!("--variance and --samples do not go together (the batches have seeds of their own)");
            }
            args.spp = r.end - r.start;
            r.start
        }
        None => 0,
    };
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot start the worker threads")?;
    }
    let output = args.output.clone().unwrap_or_else(|| {
        let stem = args.scene.file_stem().unwrap_or_default().to_string_lossy();
        PathBuf::from(format!("{stem}.exr"))
    });
    let ext = output.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !ext.eq_ignore_ascii_case("exr") && !ext.eq_ignore_ascii_case("png") {
        bail!("{}: output must end in .exr or .png", output.display());
    }
    check_output_path(&output)?;
    let max_depth = match args.max_depth {
        d if d < 0 => UNBOUNDED,
        0 => bail!("--max-depth must be at least 1 (or -1 for unbounded)"),
        d => u32::try_from(d).unwrap_or(UNBOUNDED),
    };

    let t0 = Instant::now();
    let mut scene = Scene::load(&args.scene, args.width, args.height)?;
    args.lights.apply(&mut scene)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let load_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let bvh = render::build_bvh(&scene);
    let bvh_seconds = t1.elapsed().as_secs_f64();

    let settings = RenderSettings {
        integrator: args.integrator,
        spp: args.spp,
        max_depth,
        seed: args.seed,
        first_sample,
    };
    let total = args.spp as u64 * args.width as u64 * args.height as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{spinner} {elapsed_precise} [{bar:40}] {percent}% ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    if let Some(dir) = &args.bdpt_strategies {
        if args.integrator != Integrator::Bdpt {
            bail!("--bdpt-strategies needs --integrator bdpt");
        }
        if args.backend == Backend::Vulkan {
            bail!("--bdpt-strategies runs on the CPU reference only: use --backend cpu (or auto)");
        }
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    check_variance_args(&args)?;
    let backend = if args.bdpt_strategies.is_some() {
        Chosen::Cpu
    } else {
        choose_backend(args.backend, args.device.as_deref())?
    };
    let options = wavefront::GpuOptions {
        wavefront_size: args.wavefront_size,
        splat: args.splat,
        schedule: args.kernel,
        queues: args.queues,
        workgroup_size: None,
    };
    let mut strategy_films = None;
    if let Chosen::Vulkan(_) = &backend {
        if max_depth > wavefront::MAX_BOUNCES {
            eprintln!(
                "warning: the Vulkan backend traces at most {} segments; --max-depth is cut to that",
                wavefront::MAX_BOUNCES
            );
        }
    }
    let render_once = |settings: &RenderSettings| -> Result<(render::Rendered, Option<GpuStats>)> {
        Ok(match &backend {
            Chosen::Cpu => (
                render::render_cpu(&scene, &bvh, settings, &|n| bar.inc(n))?,
                None,
            ),
            Chosen::Vulkan(gpu) => {
                let (r, s) =
                    wavefront::render_with(gpu, &scene, &bvh, settings, &options, &|n| bar.inc(n))?;
                (r, Some(s))
            }
        })
    };
    let mut variance = None;
    let (rendered, gpu_stats) = match &backend {
        Chosen::Cpu if args.bdpt_strategies.is_some() => {
            let (r, films) =
                render::render_cpu_strategies(&scene, &bvh, &settings, &|n| bar.inc(n))?;
            strategy_films = Some(films);
            (r, None)
        }
        _ if args.variance.is_some() => {
            let (r, s, v) = render::render_batches(&settings, args.batches, render_once)?;
            variance = Some(v);
            (r, s)
        }
        _ => render_once(&settings)?,
    };
    let backend_used = match backend {
        Chosen::Cpu => Backend::Cpu,
        Chosen::Vulkan(_) => Backend::Vulkan,
    };
    bar.finish_and_clear();
    if rendered.invalid_samples > 0 {
        eprintln!(
            "warning: {} samples gave a non-finite value and were dropped",
            rendered.invalid_samples
        );
    }
    rendered
        .film
        .save_with(&output, args.exposure, args.tonemap)?;
    if let (Some(path), Some(v)) = (&args.variance, &variance) {
        v.film.save_variance(path, args.batches)?;
    }
    if let (Some(dir), Some(films)) = (&args.bdpt_strategies, &strategy_films) {
        for (s, t, weighted, unweighted) in films.iter() {
            weighted.save(&dir.join(format!("s{s}_t{t}_weighted.exr")), 0.0)?;
            unweighted.save(&dir.join(format!("s{s}_t{t}_unweighted.exr")), 0.0)?;
        }
        eprintln!(
            "{} strategy images -> {}",
            2 * pathwave::reference::bdpt::strategy_count(settings.max_depth),
            dir.display()
        );
    }
    eprintln!(
        "{}: {}x{}, {} spp, {:?}, {:?}: {:.2} s, {:.3} M samples/s, {:.2} M rays/s -> {}",
        scene.name,
        args.width,
        args.height,
        args.spp,
        args.integrator,
        backend_used,
        rendered.seconds,
        rendered.samples_per_second() * 1e-6,
        rendered.rays_per_second() * 1e-6,
        output.display()
    );
    if let Some(path) = &args.stats {
        let stats = RenderStats {
            scene: &scene.name,
            scene_file: args.scene.display().to_string(),
            integrator: args.integrator,
            backend: backend_used,
            spp: args.spp,
            sample_range: [first_sample, first_sample + args.spp],
            max_depth: if max_depth == UNBOUNDED {
                -1
            } else {
                max_depth as i64
            },
            seed: args.seed,
            resolution: [args.width, args.height],
            triangles: scene.triangle_count(),
            bvh_nodes: bvh.nodes.len(),
            load_seconds,
            bvh_seconds,
            wall_seconds: rendered.seconds,
            samples_per_second: rendered.samples_per_second(),
            rays_traced: rendered.rays,
            rays_per_second: rendered.rays_per_second(),
            invalid_samples: rendered.invalid_samples,
            threads: rayon::current_num_threads(),
            warnings: &scene.warnings,
            gpu: gpu_stats.as_ref(),
            strategies: &rendered.strategies,
        };
        let json = serde_json::to_string_pretty(&stats)?;
        write_atomically(path, json.as_bytes())?;
    }
    Ok(())
}

enum Chosen {
    Cpu,
    Vulkan(Box<Gpu>),
}

/// The backend to render on; `auto` falls back to the CPU with a one-line warning.
fn choose_backend(backend: Backend, device: Option<&str>) -> Result<Chosen> {
    match backend {
        Backend::Cpu => Ok(Chosen::Cpu),
        Backend::Vulkan => Ok(Chosen::Vulkan(Box::new(Gpu::new(device)?))),
        Backend::Auto => match Gpu::new(device) {
            Ok(gpu) => Ok(Chosen::Vulkan(Box::new(gpu))),
            Err(e) => {
                eprintln!(
                    "warning: {e}; rendering on the CPU (for Vulkan on the CPU: apt-get install mesa-vulkan-drivers)"
                );
                Ok(Chosen::Cpu)
            }
        },
    }
}

fn run_bench(args: BenchArgs) -> Result<()> {
    if args.repeat == 0 {
        bail!("--repeat must be at least 1");
    }
    let mut scene = Scene::load(&args.scene, args.width, args.height)?;
    args.lights.apply(&mut scene)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let bvh = render::build_bvh(&scene);
    let backend = choose_backend(args.backend, args.device.as_deref())?;
    let sweep = |v: &[u32]| -> Vec<Option<u32>> {
        if v.is_empty() {
            vec![None]
        } else {
            v.iter().map(|&x| Some(x)).collect()
        }
    };
    let plan = pathwave::bench::BenchPlan {
        settings: RenderSettings {
            integrator: args.integrator,
            spp: args.spp,
            max_depth: args.max_depth,
            seed: args.seed,
            first_sample: 0,
        },
        repeat: args.repeat,
        gpu: match &backend {
            Chosen::Cpu => None,
            Chosen::Vulkan(g) => Some((
                g.as_ref(),
                wavefront::GpuOptions {
                    schedule: args.kernel,
                    queues: args.queues,
                    ..Default::default()
                },
            )),
        },
        wavefront_sizes: sweep(&args.wavefront_size),
        workgroup_sizes: sweep(&args.workgroup_size),
    };
    let report = pathwave::bench::run(&scene, &bvh, &plan)?;
    println!(
        "{} {:?} on {} ({:?}{}), {}x{}, {} spp, max depth {}, {} renders each",
        report.scene,
        report.integrator,
        report.device,
        report.backend,
        report
            .kernel
            .map(|k| format!(", {k:?}"))
            .unwrap_or_default(),
        args.width,
        args.height,
        args.spp,
        args.max_depth,
        args.repeat
    );
    for c in &report.configurations {
        let s = &c.samples_per_second;
        print!(
            "  paths {:>8}  workgroup {:>4}:  {:.3} M samples/s (min {:.3}, max {:.3}), {:.2} M rays/s",
            c.paths_in_flight.map_or("-".into(), |p| p.to_string()),
            c.workgroup_size.map_or("-".into(), |p| p.to_string()),
            s.median * 1e-6,
            s.min * 1e-6,
            s.max * 1e-6,
            c.rays_per_second.median * 1e-6
        );
        if let Some(bytes) = c.path_state_bytes {
            print!(", path state {:.1} MiB", bytes as f64 / (1 << 20) as f64);
        }
        if let Some(groups) = c.claim_groups {
            print!(", queues claimed by {groups} workgroups");
        }
        println!();
        for st in &c.stages {
            println!(
                "      {:<15} {:>9.4} s {:>5.1}% {:>7} dispatches",
                st.name,
                st.seconds,
                100.0 * st.share,
                st.dispatches
            );
        }
        if !c.rays_per_bounce.is_empty() {
            println!("      paths alive per bounce: {:?}", c.rays_per_bounce);
        }
    }
    if let Some(path) = &args.json {
        write_atomically(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    if let Some(path) = &args.plot {
        pathwave::bench::plot(&report, path)?;
    }
    Ok(())
}

fn run_devices() -> Result<()> {
    for d in pathwave::gpu::list_devices()? {
        println!(
            "{}: {} ({}, {}, Vulkan {})",
            d.index, d.name, d.device_type, d.driver, d.api_version
        );
        println!(
            "   max storage buffer range {} bytes, subgroup size {} (reductions in compute: {}), shared memory {} bytes, max workgroups {}, 64-bit buffer atomics {}",
            d.max_storage_buffer_range,
            d.subgroup_size,
            d.subgroup_reductions,
            d.max_compute_shared_memory,
            d.max_compute_workgroup_count_x,
            d.shader_buffer_int64_atomics
        );
    }
    Ok(())
}

/// `--variance` needs an EXR path, batches that divide spp, and no strategy images.
fn check_variance_args(args: &RenderArgs) -> Result<()> {
    let Some(v) = &args.variance else {
        return Ok(());
    };
    check_output_path(v)?;
    if !v.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        bail!("{}: --variance must end in .exr", v.display());
    }
    if args.batches < 2 || !args.spp.is_multiple_of(args.batches) {
        bail!(
            "--variance needs --batches of at least 2 that divides --spp ({} spp, {} batches)",
            args.spp,
            args.batches
        );
    }
    if args.bdpt_strategies.is_some() {
        bail!("--variance and --bdpt-strategies do not go together");
    }
    Ok(())
}

fn check_output_path(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!("{}: the output folder does not exist", path.display());
        }
    }
    Ok(())
}

/// A variance image given, or found as NAME_var.exr beside NAME.exr.
fn variance_for(image: &Path, given: Option<&Path>) -> Result<Option<stats::Variance>> {
    let path = match given {
        Some(p) => p.to_path_buf(),
        None => {
            let stem = image.file_stem().unwrap_or_default().to_string_lossy();
            let beside = image.with_file_name(format!("{stem}_var.exr"));
            if !beside.is_file() {
                return Ok(None);
            }
            beside
        }
    };
    Ok(Some(stats::Variance::load(&path)?))
}

/// Refuses an image with a non-finite pixel, saying where.
fn check_finite(film: &Film, path: &Path) -> Result<()> {
    if let Some(i) = film.pixels.iter().position(|p| !p.is_finite()) {
        bail!(
            "{}: pixel ({}, {}) is not finite ({:?})",
            path.display(),
            i as u32 % film.width,
            i as u32 / film.width,
            film.pixels[i]
        );
    }
    Ok(())
}

/// `pathwave diff`: true when every bound given holds.
fn run_diff(args: &DiffArgs) -> Result<bool> {
    let (a, b) = (&args.a, &args.b);
    let fa = Film::load_exr(a)?;
    let fb = Film::load_exr(b)?;
    check_finite(&fa, a)?;
    check_finite(&fb, b)?;
    if (fa.width, fa.height) != (fb.width, fb.height) {
        bail!(
            "image sizes differ: {} is {}x{}, {} is {}x{}",
            a.display(),
            fa.width,
            fa.height,
            b.display(),
            fb.width,
            fb.height
        );
    }
    if !(args.alpha > 0.0 && args.alpha < 1.0) {
        bail!("--alpha must lie between 0 and 1 (got {})", args.alpha);
    }
    let var_b = variance_for(b, args.reference_variance.as_deref())?;
    let var_a = variance_for(a, args.candidate_variance.as_deref())?;
    for (v, of) in [(&var_a, a), (&var_b, b)] {
        if let Some(v) = v {
            if (v.film.width, v.film.height) != (fa.width, fa.height) {
                bail!(
                    "the variance image of {} is {}x{}, the image {}x{}",
                    of.display(),
                    v.film.width,
                    v.film.height,
                    fa.width,
                    fa.height
                );
            }
        }
    }
    let c = stats::compare_with(&fa, &fb, var_a.as_ref(), var_b.as_ref(), args.alpha);
    println!("{}", c.report());
    if let Some(v) = &var_b {
        println!(
            "reference variance  {} batches{}",
            v.batches.map_or("unknown".to_string(), |n| n.to_string()),
            if v.batches.is_none() {
                " (treated as exact: the normal distribution)"
            } else {
                ""
            }
        );
    }
    if let Some(path) = &args.heatmap {
        check_output_path(path)?;
        pathwave::film::heatmap::write(path, &fa, &fb, var_a.as_ref(), var_b.as_ref(), &c)?;
    }
    let bounds = stats::Bounds {
        max_rel_mse: args.max_rel_mse,
        max_mean_err: args.max_mean_err,
        max_block_err: args.max_block_err,
        alpha: var_b.as_ref().map(|_| args.alpha),
        max_outside: args.max_outside,
    };
    let failures = c.failures(&bounds);
    for f in &failures {
        println!("DIFFERS: {f}");
    }
    if failures.is_empty() {
        println!("agree: every bound given holds");
    }
    Ok(failures.is_empty())
}
