//! Bench mode: renders a configuration R times after one warm-up and reports the spread of
//! samples per second, where the GPU time goes, and queue occupancy per bounce. The JSON form
//! (`BenchReport`, schema "pathwave-bench/1") is stable, so experiments can be scripted.

use crate::bvh::Bvh;
use crate::gpu::Gpu;
use crate::render::{self, RenderJob, Rendered};
use crate::scene::Scene;
use crate::wavefront::{self, GpuOptions, GpuStats, Schedule, Stage, Traversal};
use crate::Result;
use serde::Serialize;

/// The `schema` of every `BenchReport` this code writes; it changes when the JSON form does.
pub const SCHEMA: &str = "pathwave-bench/1";

/// The median, minimum and maximum of one figure over the timed renders.
#[derive(Clone, Debug, Serialize)]
pub struct Spread {
    /// Median (of an even count: the mean of the middle two).
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    /// Median (of an even count: the mean of the middle two), min and max of `v`.
    pub fn of(mut v: Vec<f64>) -> Spread {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        Spread {
            median: if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            },
            min: v[0],
            max: v[v.len() - 1],
        }
    }
}

/// One stage's share of a configuration's GPU time.
#[derive(Clone, Debug, Serialize)]
pub struct StageShare {
    /// The stage (in the JSON, its name: `Stage::name`, the kernel's where it has one).
    pub name: Stage,
    /// Mean over the timed renders.
    pub seconds: f64,
    /// Of the sum of all stages.
    pub share: f64,
    /// Dispatches of the stage in one timed render (the first).
    pub dispatches: u64,
}

/// One configuration's figures.
#[derive(Clone, Debug, Serialize)]
pub struct Configuration {
    /// null on the CPU.
    pub wavefront_size: Option<u32>,
    /// Threads per workgroup the render ran with; null on the CPU.
    pub workgroup_size: Option<u32>,
    /// Paths the wavefront held at once; null on the CPU.
    pub paths_in_flight: Option<u32>,
    /// Bytes of path state on the device (rays, queues, subpath vertices); null on the CPU.
    pub path_state_bytes: Option<u64>,
    /// Workgroups per queue stage where the stages claim their items (GpuStats::claim_groups).
    pub claim_groups: Option<u32>,
    /// Camera samples (light tracing: light paths) per second of rendering, over the timed renders.
    pub samples_per_second: Spread,
    /// Rays traced (extension and shadow rays) per second of rendering, over the timed renders.
    pub rays_per_second: Spread,
    /// Each stage's GPU time, in `GpuStats::stages` order; empty on the CPU.
    pub stages: Vec<StageShare>,
    /// Paths still alive (extended) at each bounce in one render; empty on the CPU; one entry,
    /// the total, for the megakernel.
    pub rays_per_bounce: Vec<u64>,
    /// Shadow rays traced at each bounce in one render, as `rays_per_bounce`.
    pub shadow_rays_per_bounce: Vec<u64>,
}

/// What bench mode measured: the render settings and one `Configuration` per size swept.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Always `SCHEMA`.
    pub schema: &'static str,
    /// The scene's name.
    pub scene: String,
    /// The integrator every render used.
    pub integrator: render::Integrator,
    /// The backend every render ran on (`Cpu` or `Vulkan`, never `Auto`).
    pub backend: render::Backend,
    /// The GPU schedule; null on the CPU.
    pub kernel: Option<Schedule>,
    /// How the GPU found its hits (`GpuStats::traversal`; in the JSON "bvh" or "ray-query");
    /// null on the CPU.
    pub traversal: Option<Traversal>,
    /// The Vulkan device's name, or "CPU reference".
    pub device: String,
    /// Samples per pixel of each timed render.
    pub spp: u32,
    /// The sampler every render drew its numbers from.
    pub sampler: crate::sampling::SamplerKind,
    /// Path segments from the camera, cut at `wavefront::MAX_BOUNCES` on the GPU; -1: unbounded.
    pub max_depth: i64,
    /// Image width and height in pixels.
    pub resolution: [u32; 2],
    /// Timed renders per configuration (after one warm-up render of one sample per pixel).
    pub repeat: u32,
    /// One entry per wavefront size and workgroup size swept (one entry on the CPU).
    pub configurations: Vec<Configuration>,
}

/// What to measure.
pub struct BenchPlan<'a> {
    /// The settings of each timed render (the warm-up render takes one sample per pixel).
    pub settings: RenderJob,
    /// Timed renders per configuration, after one warm-up render.
    pub repeat: u32,
    /// None: the CPU reference. The options' wavefront and workgroup sizes are swept.
    pub gpu: Option<(&'a Gpu, GpuOptions)>,
    /// Paths in flight to sweep (None: the device's default); unused on the CPU.
    pub wavefront_sizes: Vec<Option<u32>>,
    /// Threads per workgroup to sweep (None: `WORKGROUP_SIZE`); unused on the CPU.
    pub workgroup_sizes: Vec<Option<u32>>,
}

/// Renders every configuration of `plan` once to warm up, then `plan.repeat` times, and reports
/// the spread of its rates and where its GPU time went.
pub fn run(scene: &Scene, bvh: &Bvh, plan: &BenchPlan) -> Result<BenchReport> {
    let s = plan.settings;
    let warm = RenderJob { spp: 1, ..s };
    let mut configurations = Vec::new();
    let (backend, kernel, device) = match plan.gpu {
        None => (render::Backend::Cpu, None, "CPU reference".to_string()),
        Some((gpu, o)) => (
            render::Backend::Vulkan,
            Some(o.schedule),
            gpu.info.name.clone(),
        ),
    };
    let mut traversal = None;
    match plan.gpu {
        None => {
            render::render_cpu(scene, bvh, &warm, &|_| {})?;
            let runs: Vec<Rendered> = (0..plan.repeat)
                .map(|_| render::render_cpu(scene, bvh, &s, &|_| {}))
                .collect::<Result<_>>()?;
            configurations.push(summarise(None, None, &runs, &[]));
        }
        Some((gpu, base)) => {
            for &wavefront_size in &plan.wavefront_sizes {
                for &workgroup_size in &plan.workgroup_sizes {
                    let options = GpuOptions {
                        wavefront_size,
                        workgroup_size,
                        ..base
                    };
                    wavefront::render_with(gpu, scene, bvh, &warm, &options, &|_| {})?;
                    let mut runs = Vec::new();
                    let mut stats = Vec::new();
                    for _ in 0..plan.repeat {
                        let (r, st) =
                            wavefront::render_with(gpu, scene, bvh, &s, &options, &|_| {})?;
                        traversal = Some(st.traversal);
                        runs.push(r);
                        stats.push(st);
                    }
                    configurations.push(summarise(wavefront_size, workgroup_size, &runs, &stats));
                }
            }
        }
    }
    let cam = &scene.camera;
    Ok(BenchReport {
        schema: SCHEMA,
        scene: scene.name.clone(),
        integrator: s.integrator,
        backend,
        kernel,
        traversal,
        device,
        spp: s.spp,
        sampler: s.sampler,
        // The GPU traces at most wavefront::MAX_BOUNCES segments.
        max_depth: match plan.gpu {
            Some(_) => s.max_depth.min(wavefront::MAX_BOUNCES) as i64,
            None => crate::integrator::MaxDepth::from_segments(s.max_depth).signed(),
        },
        resolution: [cam.width, cam.height],
        repeat: plan.repeat,
        configurations,
    })
}

/// Per-second rates of each run: on the GPU over the batches' wall time (rendering only, as the
/// CPU's time is), without the scene upload and pipeline creation.
fn rates(runs: &[Rendered], stats: &[GpuStats], count: impl Fn(&Rendered) -> u64) -> Vec<f64> {
    runs.iter()
        .enumerate()
        .map(|(i, r)| {
            let seconds = stats.get(i).map_or(r.seconds, |s| s.batch_wall_seconds);
            count(r) as f64 / seconds.max(1e-9)
        })
        .collect()
}

fn summarise(
    wavefront_size: Option<u32>,
    workgroup_size: Option<u32>,
    runs: &[Rendered],
    stats: &[GpuStats],
) -> Configuration {
    let mut stages: Vec<StageShare> = Vec::new();
    if let Some(first) = stats.first() {
        let total: f64 = stats.iter().map(|s| s.gpu_seconds).sum::<f64>() / stats.len() as f64;
        for st in &first.stages {
            let seconds = stats
                .iter()
                .flat_map(|s| s.stages.iter().filter(|x| x.name == st.name))
                .map(|x| x.seconds)
                .sum::<f64>()
                / stats.len() as f64;
            stages.push(StageShare {
                name: st.name,
                seconds,
                share: seconds / total.max(1e-12),
                dispatches: st.dispatches,
            });
        }
    }
    let last = stats.last();
    Configuration {
        wavefront_size,
        workgroup_size: last.map(|s| s.workgroup_size).or(workgroup_size),
        paths_in_flight: last.map(|s| s.paths_in_flight),
        path_state_bytes: last.map(|s| s.path_state_bytes),
        claim_groups: last.and_then(|s| s.claim_groups),
        samples_per_second: Spread::of(rates(runs, stats, |r| r.samples)),
        rays_per_second: Spread::of(rates(runs, stats, |r| r.rays)),
        stages,
        rays_per_bounce: last.map(|s| s.rays_per_bounce.clone()).unwrap_or_default(),
        shadow_rays_per_bounce: last
            .map(|s| s.shadow_rays_per_bounce.clone())
            .unwrap_or_default(),
    }
}

/// Mitsuba 3's samples per second on `scene` (benches/mitsuba_render.py: `integrator` path or
/// ptracer, the median of `repeat` warm renders), or why it did not run; for the benches, which
/// time the peer beside us.
pub fn mitsuba_samples_per_second(
    scene: &std::path::Path,
    integrator: &str,
    spp: u32,
    (width, height): (u32, u32),
    repeat: u32,
) -> std::result::Result<f64, String> {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/mitsuba_render.py");
    let number = |n: u32| n.to_string();
    let o = std::process::Command::new("python3")
        .arg(script)
        .arg(scene)
        .args(["--integrator", integrator, "--spp", &number(spp)])
        .args(["--width", &number(width), "--height", &number(height)])
        .args(["--repeat", &number(repeat)])
        .output()
        .map_err(|e| format!("cannot run python3: {e}"))?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        return Err(err.lines().last().unwrap_or("failed").to_string());
    }
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).map_err(|e| e.to_string())?;
    out["samples_per_second"]
        .as_f64()
        .ok_or_else(|| "no samples_per_second".into())
}

/// A PNG of the report: each configuration's stage times stacked (left) and the paths alive at
/// each bounce (right). Written under a temporary name, then renamed.
#[cfg(feature = "cli")]
pub fn plot(report: &BenchReport, path: &std::path::Path) -> Result<()> {
    use plotters::prelude::*;
    let fail = |e: String| crate::Error::Image {
        path: path.to_path_buf(),
        message: format!("cannot draw the plot: {e}"),
    };
    crate::plot::register_font().map_err(fail)?;
    let (w, h) = (1280u32, 560u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let (left, right) = root.split_horizontally(720);
        draw_stage_times(&left, report).map_err(fail)?;
        draw_occupancy(&right, &report.configurations).map_err(fail)?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    crate::film::write_rgb8_png(path, &rgb, w, h)
}

/// A part of the plot's bitmap.
#[cfg(feature = "cli")]
type PlotArea<'a> =
    plotters::drawing::DrawingArea<plotters::prelude::BitMapBackend<'a>, plotters::coord::Shift>;

/// How the plot names a configuration: paths in flight / workgroup size, or "cpu".
#[cfg(feature = "cli")]
fn config_label(c: &Configuration) -> String {
    match (c.paths_in_flight, c.workgroup_size) {
        (Some(p), Some(g)) => format!("{p}/{g}"),
        _ => "cpu".into(),
    }
}

/// Each configuration's stage seconds as a stacked bar, with the stages in a legend.
#[cfg(feature = "cli")]
fn draw_stage_times(area: &PlotArea, report: &BenchReport) -> std::result::Result<(), String> {
    use plotters::prelude::*;
    let configs = &report.configurations;
    let stages: Vec<Stage> = configs
        .first()
        .map(|c| c.stages.iter().map(|s| s.name).collect())
        .unwrap_or_default();
    let top = configs
        .iter()
        .map(|c| c.stages.iter().map(|s| s.seconds).sum::<f64>())
        .fold(1e-9, f64::max);
    let caption = format!(
        "{} {:?} on {}: stage seconds per render",
        report.scene, report.integrator, report.device
    );
    let n = configs.len().max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5f64..n - 0.5, 0f64..top * 1.6)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(configs.len().max(1))
        .x_label_formatter(&|x| {
            let i = x.round() as usize;
            configs.get(i).map(config_label).unwrap_or_default()
        })
        .x_desc("paths in flight / workgroup size")
        .y_desc("seconds")
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, stage) in stages.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let bars = configs.iter().enumerate().map(|(i, c)| {
            let below: f64 = c.stages[..k.min(c.stages.len())]
                .iter()
                .map(|s| s.seconds)
                .sum();
            let own = c.stages.get(k).map_or(0.0, |s| s.seconds);
            let x = i as f64;
            Rectangle::new([(x - 0.35, below), (x + 0.35, below + own)], color.filled())
        });
        chart
            .draw_series(bars)
            .map_err(|e| e.to_string())?
            .label(stage.name())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], color.filled()));
    }
    // Room above the bars for the legend.
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// The paths alive at each bounce, a line per configuration.
#[cfg(feature = "cli")]
fn draw_occupancy(area: &PlotArea, configs: &[Configuration]) -> std::result::Result<(), String> {
    use plotters::prelude::*;
    let bounces = configs
        .iter()
        .map(|c| c.rays_per_bounce.len())
        .max()
        .unwrap_or(0)
        .max(1);
    let most = configs
        .iter()
        .flat_map(|c| c.rays_per_bounce.iter().copied())
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let mut occupancy = ChartBuilder::on(area)
        .caption("paths alive per bounce", ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..(bounces as f64 - 1.0).max(1.0), 0f64..most * 1.05)
        .map_err(|e| e.to_string())?;
    occupancy
        .configure_mesh()
        .x_desc("bounce")
        .y_desc("paths")
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, c) in configs.iter().enumerate() {
        let color = Palette99::pick(i + 3).to_rgba();
        let points = c
            .rays_per_bounce
            .iter()
            .enumerate()
            .map(|(b, &v)| (b as f64, v as f64));
        occupancy
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(config_label(c))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color));
    }
    occupancy
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}
