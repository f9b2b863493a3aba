//! Cornell box, 256×256, 64 spp, max depth 8, path and light tracing on the CPU reference and the
//! Vulkan wavefront in one run: samples per second of each, their ratio and each GPU stage's
//! share (`cargo bench --bench backends`). Median of 3 renders; a warm-up render first, so
//! lavapipe's pipeline compilation is not timed.

use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderSettings};
use pathwave::scene::Scene;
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
        let warm = RenderSettings { spp: 1, ..settings };
        pathwave::wavefront::render(gpu, &scene, &bvh, &warm, None, &|_| {}).unwrap();
        let runs: Vec<_> = (0..REPEATS)
            .map(|_| {
                pathwave::wavefront::render(gpu, &scene, &bvh, &settings, None, &|_| {}).unwrap()
            })
            .collect();
        // Rendering time only (the batches), as the CPU's is: no upload or pipeline creation.
        let rate = |r: &(pathwave::render::Rendered, pathwave::wavefront::GpuStats)| {
            r.0.samples as f64 / r.1.batch_wall_seconds
        };
        let vk = median(runs.iter().map(rate).collect());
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
        if integrator == Integrator::Path {
            let options = pathwave::wavefront::GpuOptions {
                schedule: pathwave::wavefront::Schedule::Megakernel,
                ..Default::default()
            };
            let mega = median(
                (0..REPEATS)
                    .map(|_| {
                        let (r, _) = pathwave::wavefront::render_with(
                            gpu,
                            &scene,
                            &bvh,
                            &settings,
                            &options,
                            &|_| {},
                        )
                        .unwrap();
                        r.samples_per_second()
                    })
                    .collect(),
            );
            println!(
                "vulkan  Path megakernel: {:.3} M samples/s (wavefront / megakernel: {:.2})",
                mega * 1e-6,
                vk / mega
            );
        }
        if integrator == Integrator::Light {
            // The cost of the deterministic splats: connect stage time, fixed point vs f32 CAS.
            for splat in [
                pathwave::wavefront::Splat::Fixed,
                pathwave::wavefront::Splat::Float,
            ] {
                let options = pathwave::wavefront::GpuOptions {
                    splat,
                    ..Default::default()
                };
                let connect: Vec<f64> = (0..REPEATS)
                    .map(|_| {
                        let (_, s) = pathwave::wavefront::render_with(
                            gpu,
                            &scene,
                            &bvh,
                            &settings,
                            &options,
                            &|_| {},
                        )
                        .unwrap();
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
