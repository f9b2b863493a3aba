//! Cornell box, 256×256, 64 spp, max depth 8, path and light tracing on the CPU reference and the
//! Vulkan wavefront in one run: samples per second of each, their ratio and each GPU stage's
//! share (`cargo bench --bench backends`). Median of 3 renders; a warm-up render first, so
//! lavapipe's pipeline compilation is not timed.

use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderSettings};
use pathwave::scene::Scene;
use pathwave::wavefront::{self, GpuOptions, GpuStats, Schedule, Splat};
use std::path::Path;

const REPEATS: usize = 3;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let scene_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf");
    let scene = Scene::load(&scene_path, 256, 256).expect("scene");
    let bvh = render::build_bvh(&scene);
    let gpu = Gpu::new(None);
    if let Err(e) = &gpu {
        println!("vulkan: skipped ({e})");
    }
    for integrator in [Integrator::Path, Integrator::Light] {
        let settings = RenderSettings {
            integrator,
            spp: 64,
            max_depth: 8,
            seed: 0,
        };
        let cpu = median(
            (0..REPEATS)
                .map(|_| {
                    render::render_cpu(&scene, &bvh, &settings, &|_| {})
                        .unwrap()
                        .samples_per_second()
                })
                .collect(),
        );
        println!("cpu     {integrator:?}: {:.3} M samples/s", cpu * 1e-6);
        let Ok(gpu) = &gpu else { continue };
        // REPEATS renders after a warm-up, each with its samples per second over the batches'
        // wall time (rendering only, as the CPU's is: no upload or pipeline creation).
        let gpu_runs = |options: GpuOptions| -> Vec<(f64, GpuStats)> {
            let warm = RenderSettings { spp: 1, ..settings };
            wavefront::render_with(gpu, &scene, &bvh, &warm, &options, &|_| {}).unwrap();
            (0..REPEATS)
                .map(|_| {
                    let (r, s) =
                        wavefront::render_with(gpu, &scene, &bvh, &settings, &options, &|_| {})
                            .unwrap();
                    (r.samples as f64 / s.batch_wall_seconds, s)
                })
                .collect()
        };
        let runs = gpu_runs(GpuOptions::default());
        let vk = median(runs.iter().map(|r| r.0).collect());
        let stats = &runs.last().unwrap().1;
        println!(
            "vulkan  {integrator:?}: {:.3} M samples/s on {} ({} paths in flight)",
            vk * 1e-6,
            stats.device,
            stats.paths_in_flight
        );
        for s in &stats.stages {
            println!(
                "        {:<15} {:>8.3} s {:>5.1}% {:>6} dispatches",
                s.name,
                s.seconds,
                100.0 * s.seconds / stats.gpu_seconds,
                s.dispatches
            );
        }
        println!("vulkan / cpu ({integrator:?}): {:.2}", vk / cpu);
        let mega = median(
            gpu_runs(GpuOptions {
                schedule: Schedule::Megakernel,
                ..Default::default()
            })
            .iter()
            .map(|r| r.0)
            .collect(),
        );
        println!(
            "vulkan  {integrator:?} megakernel: {:.3} M samples/s (wavefront / megakernel: {:.2})",
            mega * 1e-6,
            vk / mega
        );
        if integrator == Integrator::Light {
            // The cost of the deterministic splats: connect stage time, fixed point vs f32 CAS.
            for splat in [Splat::Fixed, Splat::Float] {
                let connect = gpu_runs(GpuOptions {
                    splat,
                    ..Default::default()
                })
                .iter()
                .map(|(_, s)| {
                    s.stages
                        .iter()
                        .find(|s| s.name == "connect")
                        .unwrap()
                        .seconds
                })
                .collect();
                println!(
                    "        connect with {splat:?} splats: {:.3} s",
                    median(connect)
                );
            }
        }
    }
}
