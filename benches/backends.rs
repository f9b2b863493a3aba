//! Cornell box, 256×256, 64 spp, max depth 8, path and light tracing on the CPU reference and the
//! Vulkan wavefront (and the staged and megakernel schedules, and the wavefront through the
//! device's ray queries where it has them) in one run: samples per second of each, their ratio and each
//! GPU stage's share (`cargo bench --bench backends`). A warm-up render first, so lavapipe's
//! pipeline compilation is not timed; then ROUNDS rounds of one render per backend, back to back,
//! so that a drift in the machine's speed (a shared VM's is ±10–15%) reaches all of a round's
//! renders alike: the ratio is the median of the per-round ratios.
//!
//! Where the `mitsuba` Python package imports, each round also times Mitsuba 3 (`llvm_ad_rgb`,
//! `path` and `ptracer`) on the same scene and settings (benches/mitsuba_render.py, the median
//! of its warm renders), and the wavefront's ratio to it is printed per round. Then the cost
//! against resolution: 1080p at 2 spp and 4K at 1 spp (4.1 M and 8.3 M samples) on both
//! backends, against 480×270 at 32 spp (4.1 M: the same 16:9 view); `cargo bench --bench
//! backends -- resolution` runs these rows alone.

use pathwave::bench::Spread;
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::scene::Scene;
use pathwave::wavefront::{self, GpuOptions, GpuStats, Schedule, Splat, Stage, Traversal};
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
    if std::env::args().any(|a| a == "resolution") {
        let gpu = Gpu::new(None);
        if let Err(e) = &gpu {
            println!("vulkan: skipped ({e})");
        }
        resolution_rows(&scene_path, gpu.as_ref().ok());
        return;
    }
    let scene = Scene::load_sized(&scene_path, 256, 256).expect("scene");
    let bvh = render::build_bvh(&scene);
    let gpu = Gpu::new(None);
    if let Err(e) = &gpu {
        println!("vulkan: skipped ({e})");
    }
    let peer = pathwave::efficiency::peer::available();
    if let Err(e) = &peer {
        println!("mitsuba: skipped ({e})");
    }
    for integrator in [Integrator::Path, Integrator::Light] {
        let settings = RenderJob {
            integrator,
            spp: 64,
            max_depth: 8,
            seed: 0,
            first_sample: 0,
            ..Default::default()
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
        // The device's own traversal, where it has ray queries.
        let ray_query = gpu.info.ray_query.then_some(GpuOptions {
            traversal: Traversal::RayQuery,
            ..Default::default()
        });
        let warm = RenderJob { spp: 1, ..settings };
        for options in [&wave, &staged, &megakernel].into_iter().chain(&ray_query) {
            wavefront::render_with(gpu, &scene, &bvh, &warm, options, &|_| {}).unwrap();
        }
        let (mut cpu, mut vk, mut stg, mut mega, mut ratio) =
            (vec![], vec![], vec![], vec![], vec![]);
        let mut rq = vec![];
        let (mut mi, mut mi_ratio) = (vec![], vec![]);
        let mi_integrator = match integrator {
            Integrator::Light => "ptracer",
            _ => "path",
        };
        let mut stats = None;
        for _ in 0..ROUNDS {
            let c = cpu_run();
            let (v, s) = gpu_run(&wave);
            let (t, _) = gpu_run(&staged);
            let (m, _) = gpu_run(&megakernel);
            if let Some(options) = &ray_query {
                rq.push(gpu_run(options).0);
            }
            if peer.is_ok() {
                match pathwave::bench::mitsuba_samples_per_second(
                    &scene_path,
                    mi_integrator,
                    settings.spp,
                    (256, 256),
                    1,
                ) {
                    Ok(x) => {
                        mi.push(x);
                        mi_ratio.push(v / x);
                    }
                    Err(e) => println!("mitsuba: failed ({e})"),
                }
            }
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
        let rounds = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let r = Spread::of(ratio.clone());
        println!(
            "vulkan / cpu ({integrator:?}): {:.2} (rounds {})",
            r.median,
            rounds(&ratio)
        );
        if !mi.is_empty() {
            println!(
                "mitsuba {integrator:?} (llvm_ad_rgb {mi_integrator}): {:.3} M samples/s ({} M)",
                median(mi.clone()) * 1e-6,
                range(&mi)
            );
            println!(
                "vulkan / mitsuba ({integrator:?}): {:.2} (rounds {})",
                median(mi_ratio.clone()),
                rounds(&mi_ratio)
            );
        }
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
        if !rq.is_empty() {
            println!(
                "vulkan  {integrator:?} ray queries: {:.3} M samples/s ({} M) (bvh / ray-query: {:.2})",
                median(rq.clone()) * 1e-6,
                range(&rq),
                median(vk.iter().zip(&rq).map(|(v, q)| v / q).collect())
            );
        }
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
                    .find(|s| s.name == Stage::Connect)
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
    resolution_rows(&scene_path, gpu.as_ref().ok());
}

/// Samples per second against image size at about the same number of samples, each row's
/// backends back to back, three rounds.
fn resolution_rows(scene_path: &Path, gpu: Option<&Gpu>) {
    // One aspect ratio: a wider view of the box sees more of the empty background.
    const SIZES: [(u32, u32, u32); 3] = [(480, 270, 32), (1920, 1080, 2), (3840, 2160, 1)];
    for integrator in [Integrator::Path, Integrator::Light] {
        let mut rows: Vec<(Vec<f64>, Vec<f64>)> = vec![(vec![], vec![]); SIZES.len()];
        for _ in 0..3 {
            for (i, &(w, h, spp)) in SIZES.iter().enumerate() {
                let scene = Scene::load_sized(scene_path, w, h).expect("scene");
                let bvh = render::build_bvh(&scene);
                let settings = RenderJob {
                    integrator,
                    spp,
                    max_depth: 8,
                    seed: 0,
                    first_sample: 0,
                    ..Default::default()
                };
                let cpu = render::render_cpu(&scene, &bvh, &settings, &|_| {}).unwrap();
                rows[i].0.push(cpu.samples_per_second());
                if let Some(gpu) = gpu {
                    // Over the batches, as above (set-up and the film's read-back apart).
                    let (r, s) =
                        wavefront::render(gpu, &scene, &bvh, &settings, None, &|_| {}).unwrap();
                    rows[i].1.push(r.samples as f64 / s.batch_wall_seconds);
                }
            }
        }
        let base = (median(rows[0].0.clone()), median(rows[0].1.clone()));
        for (&(w, h, spp), (cpu, vk)) in SIZES.iter().zip(&rows) {
            let (c, v) = (median(cpu.clone()), median(vk.clone()));
            let mut line = format!(
                "resolution {integrator:?} {w}x{h} {spp} spp: cpu {:.3} M samples/s ({:.2}x of 480x270)",
                c * 1e-6,
                c / base.0
            );
            if !vk.is_empty() {
                line += &format!(", vulkan {:.3} M ({:.2}x of 480x270)", v * 1e-6, v / base.1);
            }
            println!("{line}");
        }
    }
}
