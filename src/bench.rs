//! Bench mode: renders a configuration R times after one warm-up and reports the spread of
//! samples per second, where the GPU time goes, and queue occupancy per bounce. The JSON form
//! (`BenchReport`, schema "pathwave-bench/1") is stable, so experiments can be scripted.

use crate::bvh::Bvh;
use crate::gpu::Gpu;
use crate::render::{self, RenderSettings, Rendered};
use crate::scene::Scene;
use crate::wavefront::{self, GpuOptions, GpuStats, Schedule};
use crate::Result;
use serde::Serialize;

pub const SCHEMA: &str = "pathwave-bench/1";

#[derive(Clone, Debug, Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    fn of(mut v: Vec<f64>) -> Spread {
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

#[derive(Clone, Debug, Serialize)]
pub struct StageShare {
    pub name: String,
    /// Mean over the timed renders.
    pub seconds: f64,
    /// Of the sum of all stages.
    pub share: f64,
    pub dispatches: u64,
}

/// One configuration's figures.
#[derive(Clone, Debug, Serialize)]
pub struct Configuration {
    /// null on the CPU.
    pub wavefront_size: Option<u32>,
    pub workgroup_size: Option<u32>,
    pub paths_in_flight: Option<u32>,
    pub path_state_bytes: Option<u64>,
    pub samples_per_second: Spread,
    pub rays_per_second: Spread,
    pub stages: Vec<StageShare>,
    /// Paths still alive (extended) at each bounce in one render; empty on the CPU; one entry,
    /// the total, for the megakernel.
    pub rays_per_bounce: Vec<u64>,
    pub shadow_rays_per_bounce: Vec<u64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub schema: &'static str,
    pub scene: String,
    pub integrator: render::Integrator,
    pub backend: render::Backend,
    pub kernel: Option<Schedule>,
    pub device: String,
    pub spp: u32,
    pub max_depth: u32,
    pub resolution: [u32; 2],
    pub repeat: u32,
    pub configurations: Vec<Configuration>,
}

/// What to measure.
pub struct BenchPlan<'a> {
    pub settings: RenderSettings,
    pub repeat: u32,
    /// None: the CPU reference.
    pub gpu: Option<(&'a Gpu, Schedule)>,
    pub wavefront_sizes: Vec<Option<u32>>,
    pub workgroup_sizes: Vec<Option<u32>>,
}

pub fn run(scene: &Scene, bvh: &Bvh, plan: &BenchPlan) -> Result<BenchReport> {
    let s = plan.settings;
    let warm = RenderSettings { spp: 1, ..s };
    let mut configurations = Vec::new();
    let (backend, kernel, device) = match plan.gpu {
        None => (render::Backend::Cpu, None, "CPU reference".to_string()),
        Some((gpu, k)) => (render::Backend::Vulkan, Some(k), gpu.info.name.clone()),
    };
    match plan.gpu {
        None => {
            render::render_cpu(scene, bvh, &warm, &|_| {})?;
            let runs: Vec<Rendered> = (0..plan.repeat)
                .map(|_| render::render_cpu(scene, bvh, &s, &|_| {}))
                .collect::<Result<_>>()?;
            configurations.push(summarise(None, None, &runs, &[]));
        }
        Some((gpu, schedule)) => {
            for &wavefront_size in &plan.wavefront_sizes {
                for &workgroup_size in &plan.workgroup_sizes {
                    let options = GpuOptions {
                        wavefront_size,
                        workgroup_size,
                        schedule,
                        ..Default::default()
                    };
                    wavefront::render_with(gpu, scene, bvh, &warm, &options, &|_| {})?;
                    let mut runs = Vec::new();
                    let mut stats = Vec::new();
                    for _ in 0..plan.repeat {
                        let (r, st) =
                            wavefront::render_with(gpu, scene, bvh, &s, &options, &|_| {})?;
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
        device,
        spp: s.spp,
        // The GPU traces at most wavefront::MAX_BOUNCES segments.
        max_depth: match plan.gpu {
            Some(_) => s.max_depth.min(wavefront::MAX_BOUNCES),
            None => s.max_depth,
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
                name: st.name.clone(),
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
        samples_per_second: Spread::of(rates(runs, stats, |r| r.samples)),
        rays_per_second: Spread::of(rates(runs, stats, |r| r.rays)),
        stages,
        rays_per_bounce: last.map(|s| s.rays_per_bounce.clone()).unwrap_or_default(),
        shadow_rays_per_bounce: last
            .map(|s| s.shadow_rays_per_bounce.clone())
            .unwrap_or_default(),
    }
}
