//! bdpt against path tracing at equal render time (`cargo bench --bench bdpt`): on the lamp
//! scene (a lamp facing the ceiling: light reaches the visible room only after a bounce, where
//! bdpt should win) and on the Cornell box, 128×128, max depth 8. Each integrator renders for
//! about the same time; its relative MSE is measured against a long bdpt reference (another
//! seed). Then samples per second of bdpt on both backends, side by side in the same run.

use pathwave::film::{stats, Film};
use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::scene::Scene;
use pathwave::wavefront;
use std::path::Path;
use std::time::Instant;

const SIZE: u32 = 128;
const MAX_DEPTH: u32 = 8;
const REFERENCE_SPP: u32 = 1024;
/// Render time each integrator gets (seconds).
const BUDGET: f64 = 4.0;

fn settings(integrator: Integrator, spp: u32, seed: u32) -> RenderJob {
    RenderJob {
        integrator,
        spp,
        max_depth: MAX_DEPTH,
        seed,
        first_sample: 0,
        ..Default::default()
    }
}

/// A backend's render: the film and the seconds it took.
type Renderer<'a> = Box<dyn Fn(RenderJob) -> (Film, f64) + 'a>;

/// Renders with `render` for about BUDGET seconds: the spp from a calibration render.
fn equal_time(integrator: Integrator, render: &Renderer) -> (u32, f64, Film) {
    let calibration = 8;
    let (_, t) = render(settings(integrator, calibration, 99));
    let spp = ((BUDGET / t * calibration as f64).round() as u32).max(1);
    let (film, seconds) = render(settings(integrator, spp, 1));
    (spp, seconds, film)
}

fn main() {
    let gpu = Gpu::new(None);
    if let Err(e) = &gpu {
        println!("vulkan: skipped ({e})");
    }
    for name in ["lamp", "cornell"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.gltf"));
        let scene = Scene::load_sized(&path, SIZE, SIZE).expect("scene");
        let bvh = render::build_bvh(&scene);
        let cpu = |s: RenderJob| {
            let r = render::render_cpu(&scene, &bvh, &s, &|_| {}).unwrap();
            (r.film, r.seconds)
        };
        let t = Instant::now();
        let (reference, _) = cpu(settings(Integrator::Bdpt, REFERENCE_SPP, 1000));
        println!(
            "{name}: reference bdpt {REFERENCE_SPP} spp on the CPU in {:.1} s",
            t.elapsed().as_secs_f64()
        );
        let mut backends: Vec<(&str, Renderer)> = vec![("cpu", Box::new(cpu))];
        if let Ok(gpu) = &gpu {
            let (scene, bvh) = (&scene, &bvh);
            backends.push((
                "vulkan",
                Box::new(move |s: RenderJob| {
                    let (r, st) = wavefront::render(gpu, scene, bvh, &s, None, &|_| {}).unwrap();
                    (r.film, st.batch_wall_seconds)
                }),
            ));
        }
        for (backend, render) in &backends {
            // The calibration lands within ~20% of the budget; MSE × time (whose inverse is
            // the efficiency) corrects for the rest, as MSE falls as 1 / time.
            let mut cost = Vec::new();
            for integrator in [Integrator::Path, Integrator::Bdpt] {
                let (spp, seconds, film) = equal_time(integrator, render);
                let c = stats::compare(&film, &reference);
                let samples = spp as f64 * (SIZE * SIZE) as f64;
                println!(
                    "  {backend:6} {integrator:?}: {spp:4} spp in {seconds:5.2} s \
                     ({:.3} M samples/s), relative MSE {:.3e} (× time {:.3e}), mean ratio {:.4?}",
                    samples / seconds * 1e-6,
                    c.relative_mse_overall(),
                    c.relative_mse_overall() * seconds,
                    c.mean_ratio
                );
                cost.push(c.relative_mse_overall() * seconds);
            }
            println!(
                "  {backend:6} relative MSE × time, path / bdpt: {:.2}",
                cost[0] / cost[1]
            );
        }
    }
}
