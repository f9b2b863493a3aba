//! Cornell box, 256×256, 64 spp, max depth 8, on the CPU reference and the Vulkan wavefront in one
//! run: samples per second of each and their ratio (`cargo bench --bench backends`).
//! A warm-up render first, so lavapipe's pipeline compilation is not timed.

use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderSettings};
use pathwave::scene::Scene;
use std::path::Path;

fn main() {
    let scene_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf");
    let scene = Scene::load(&scene_path, 256, 256).expect("scene");
    let bvh = render::build_bvh(&scene);
    let settings = RenderSettings {
        integrator: Integrator::Path,
        spp: 64,
        max_depth: 8,
        seed: 0,
    };
    let repeats = 3;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let cpu: Vec<f64> = (0..repeats)
        .map(|_| {
            render::render_cpu(&scene, &bvh, &settings, &|_| {})
                .unwrap()
                .samples_per_second()
        })
        .collect();
    let cpu = median(cpu);
    println!("cpu     path: {:.3} M samples/s", cpu * 1e-6);
    let gpu = match Gpu::new(None) {
        Ok(g) => g,
        Err(e) => {
            println!("vulkan  path: skipped ({e})");
            return;
        }
    };
    let warm = RenderSettings { spp: 1, ..settings };
    pathwave::wavefront::render_path(&gpu, &scene, &bvh, &warm, None, &|_| {}).unwrap();
    let runs: Vec<(f64, pathwave::wavefront::GpuStats)> = (0..repeats)
        .map(|_| {
            let (r, s) =
                pathwave::wavefront::render_path(&gpu, &scene, &bvh, &settings, None, &|_| {})
                    .unwrap();
            (r.samples_per_second(), s)
        })
        .collect();
    let vk = median(runs.iter().map(|r| r.0).collect());
    let stats = &runs.last().unwrap().1;
    println!(
        "vulkan  path: {:.3} M samples/s on {} ({} paths in flight)",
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
    println!("vulkan / cpu: {:.2}", vk / cpu);
}
