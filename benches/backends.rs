//! Cornell box, 256×256, 64 spp, max depth 8, path and light tracing on the CPU reference and the
//! Vulkan wavefront (and the staged and megakernel schedules) in one run: samples per second of each, their ratio and each
//! GPU stage's share (`cargo bench --bench backends`). A warm-up render first, so lavapipe's
//! pipeline compilation is not timed; then ROUNDS rounds of one render per backend, back to back,
//! so that a drift in the machine's speed (a shared VM's is ±10–15%) reaches all of a round's
//! renders alike: the ratio is the median of the per-round ratios.

use pathwave::bench::Spread;
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderSettings};
use pathwave::scene::Scene;
use pathwave::wavefront::{self, GpuOptions, GpuStats, Schedule, Splat};
use std::path::Path;

const ROUNDS: usize = 5;

fn median(v: Vec<f64>) -> f64 {
    Spread::of(v).median
}

fn range(v: &[f64]) -> String {
    let s = Spread::of(v.to_vec());
    format!("{:.3}-{:.3}", s.min * 1e-6, s.max * 1e-6)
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
            first_sample: 0,
        };
        let cpu_run = || {
            render::render_cpu(&scene, &bvh, &settings, &|_| {})
                .unwrap()
                .samples_per_second()
        };
        let Ok(gpu) = &gpu else {
            let cpu: Vec<f64> = (0..ROUNDS).map(|_| cpu_run()).collect();
            println!(
                "cpu     {integrator:?}: {:.3} M samples/s ({} M)",
                median(cpu.clone()) * 1e-6,
                range(&cpu)
            );
            continue;
        };
        // Samples per second over the batches' wall time (rendering only, as the CPU's is: no
        // upload or pipeline creation).
        let gpu_run = |options: &GpuOptions| -> (f64, GpuStats) {
            let (r, s) =
                wavefront::render_with(gpu, &scene, &bvh, &settings, options, &|_| {}).unwrap();
            (r.samples as f64 / s.batch_wall_seconds, s)
        };
        let wave = GpuOptions::default();
        let staged = GpuOptions {
            schedule: Schedule::Staged,
            ..Default::default()
        };
        let megakernel = GpuOptions {
            schedule: Schedule::Megakernel,
            ..Default::default()
        };
        let warm = RenderSettings { spp: 1, ..settings };
        for options in [&wave, &staged, &megakernel] {
            wavefront::render_with(gpu, &scene, &bvh, &warm, options, &|_| {}).unwrap();
        }
        let (mut cpu, mut vk, mut stg, mut mega, mut ratio) =
            (vec![], vec![], vec![], vec![], vec![]);
        let mut stats = None;
        for _ in 0..ROUNDS {
            let c = cpu_run();
            let (v, s) = gpu_run(&wave);
            let (t, _) = gpu_run(&staged);
            let (m, _) = gpu_run(&megakernel);
            cpu.push(c);
            vk.push(v);
            stg.push(t);
            mega.push(m);
            ratio.push(v / c);
            stats = Some(s);
        }
        let stats = stats.unwrap();
        println!(
            "cpu     {integrator:?}: {:.3} M samples/s ({} M)",
            median(cpu.clone()) * 1e-6,
            range(&cpu)
        );
        println!(
            "vulkan  {integrator:?}: {:.3} M samples/s ({} M) on {} ({} paths in flight)",
            median(vk.clone()) * 1e-6,
            range(&vk),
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
        let r = Spread::of(ratio);
        println!(
            "vulkan / cpu ({integrator:?}): {:.2} (rounds {:.2}-{:.2})",
            r.median, r.min, r.max
        );
        println!(
            "vulkan  {integrator:?} staged: {:.3} M samples/s ({} M) (wavefront / staged: {:.2})",
            median(stg.clone()) * 1e-6,
            range(&stg),
            median(vk.iter().zip(&stg).map(|(v, t)| v / t).collect())
        );
        println!(
            "vulkan  {integrator:?} megakernel: {:.3} M samples/s ({} M) (wavefront / megakernel: {:.2})",
            median(mega.clone()) * 1e-6,
            range(&mega),
            median(vk.iter().zip(&mega).map(|(v, m)| v / m).collect())
        );
        if integrator == Integrator::Light {
            // The cost of the deterministic splats: connect stage time, fixed point vs f32 CAS,
            // alternated the same way.
            let fixed = GpuOptions {
                splat: Splat::Fixed,
                ..Default::default()
            };
            let float = GpuOptions {
                splat: Splat::Float,
                ..Default::default()
            };
            let connect = |s: &GpuStats| {
                s.stages
                    .iter()
                    .find(|s| s.name == "connect")
                    .unwrap()
                    .seconds
            };
            wavefront::render_with(gpu, &scene, &bvh, &warm, &float, &|_| {}).unwrap();
            let (mut f, mut g) = (vec![], vec![]);
            for _ in 0..ROUNDS {
                f.push(connect(&gpu_run(&fixed).1));
                g.push(connect(&gpu_run(&float).1));
            }
            println!("        connect with Fixed splats: {:.3} s", median(f));
            println!("        connect with Float splats: {:.3} s", median(g));
        }
    }
}
