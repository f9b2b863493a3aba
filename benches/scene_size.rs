//! Cost against scene size (`cargo bench --bench scene_size`): the Cornell box holding one smooth
//! sphere of 10k, 100k, 1M and 4M triangles (generated here as glTF), then the largest model of
//! ../shared/gltf-samples where it is there. For each: load, BVH build and upload seconds, and
//! samples and rays per second of path tracing (256×256, 16 spp, max depth 8) on the CPU
//! reference and the Vulkan wavefront, with Mitsuba 3's `llvm_ad_rgb` on the same glTF where
//! its Python package imports (benches/mitsuba_render.py), and the wavefront through the device's
//! ray queries where it has them (`--traversal ray-query`). Writes the nanoseconds per ray
//! against log(triangles) as target/scene_size.png (`PATHWAVE_PLOT` names another file).

use pathwave::gpu::Gpu;
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::scene::Scene;
use pathwave::wavefront::{self, GpuOptions, Traversal};
mod common;

use common::sphere_scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

const SIZES: [u32; 4] = [10_000, 100_000, 1_000_000, 4_000_000];

/// The sample model of ../shared/gltf-samples with the most triangles, where it is there.
fn largest_sample() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/gltf-samples");
    let mut best: Option<(usize, PathBuf)> = None;
    for model in std::fs::read_dir(dir).ok()?.flatten() {
        let binary = model.path().join("glTF-Binary");
        for file in std::fs::read_dir(binary).into_iter().flatten().flatten() {
            let Ok(scene) = Scene::load_sized(&file.path(), 16, 16) else {
                continue;
            };
            let n = scene.triangle_count();
            if best.as_ref().is_none_or(|(b, _)| n > *b) {
                best = Some((n, file.path()));
            }
        }
    }
    best.map(|(_, p)| p)
}

/// One scene's figures.
struct Row {
    /// One of the generated spheres (the plot's lines), not a sample model.
    generated: bool,
    triangles: usize,
    cpu_ns_per_ray: f64,
    vk_ns_per_ray: Option<f64>,
    /// The wavefront with the device's ray queries (`--traversal ray-query`), where it has them.
    rq_ns_per_ray: Option<f64>,
    /// Mitsuba's seconds per sample × the CPU's rays per sample: its time per ray of ours.
    mi_ns_per_ray: Option<f64>,
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::new(None);
    if let Err(e) = &gpu {
        println!("vulkan: skipped ({e})");
    }
    let mut scenes: Vec<PathBuf> = SIZES.iter().map(|&n| sphere_scene(dir.path(), n)).collect();
    match largest_sample() {
        Some(p) => scenes.push(p),
        None => println!("largest sample model: skipped (no ../shared/gltf-samples)"),
    }
    let settings = RenderJob {
        integrator: Integrator::Path,
        spp: 16,
        max_depth: 8,
        seed: 0,
        first_sample: 0,
        ..Default::default()
    };
    let mut rows = Vec::new();
    for path in &scenes {
        let t = Instant::now();
        let scene = Scene::load_sized(path, 256, 256).expect("scene");
        let load = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let bvh = render::build_bvh(&scene);
        let build = t.elapsed().as_secs_f64();
        let cpu = render::render_cpu(&scene, &bvh, &settings, &|_| {}).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mut line = format!(
            "{name}: {} triangles, load {load:.2} s, BVH {build:.2} s; cpu {:.3} M samples/s, {:.2} M rays/s",
            scene.triangle_count(),
            cpu.samples_per_second() * 1e-6,
            cpu.rays as f64 / cpu.seconds * 1e-6
        );
        let mut row = Row {
            generated: path.starts_with(dir.path()),
            triangles: scene.triangle_count(),
            cpu_ns_per_ray: cpu.seconds / cpu.rays as f64 * 1e9,
            vk_ns_per_ray: None,
            rq_ns_per_ray: None,
            mi_ns_per_ray: None,
        };
        let mut vk_rate = None;
        if let Ok(gpu) = &gpu {
            let mut traversals = vec![Traversal::Bvh];
            if gpu.info.ray_query {
                traversals.push(Traversal::RayQuery);
            }
            for traversal in traversals {
                let options = GpuOptions {
                    traversal,
                    ..Default::default()
                };
                let label = match traversal {
                    Traversal::RayQuery => "vulkan ray-query",
                    _ => "vulkan",
                };
                // A first render compiles (the scene's features pick the kernels); then timed.
                let warm = RenderJob { spp: 1, ..settings };
                match wavefront::render_with(gpu, &scene, &bvh, &warm, &options, &|_| {}) {
                    Ok(_) => {
                        let (r, s) =
                            wavefront::render_with(gpu, &scene, &bvh, &settings, &options, &|_| {})
                                .unwrap();
                        let rate = r.samples as f64 / s.batch_wall_seconds;
                        let ns = Some(s.batch_wall_seconds / r.rays as f64 * 1e9);
                        match traversal {
                            Traversal::RayQuery => row.rq_ns_per_ray = ns,
                            _ => {
                                vk_rate = Some(rate);
                                row.vk_ns_per_ray = ns;
                            }
                        }
                        line += &format!(
                            "; {label} upload {:.2} s, {:.3} M samples/s, {:.2} M rays/s ({:.2}x cpu)",
                            s.upload_seconds,
                            rate * 1e-6,
                            r.rays as f64 / s.batch_wall_seconds * 1e-6,
                            rate / cpu.samples_per_second()
                        );
                    }
                    Err(e) => line += &format!("; {label}: {e}"),
                }
            }
        }
        match pathwave::bench::mitsuba_samples_per_second(path, "path", 16, (256, 256), 2) {
            Ok(rate) => {
                let rays_per_sample = cpu.rays as f64 / cpu.samples as f64;
                row.mi_ns_per_ray = Some(1e9 / (rate * rays_per_sample));
                line += &format!("; mitsuba {:.3} M samples/s", rate * 1e-6);
                if let Some(v) = vk_rate {
                    line += &format!(" (vulkan / mitsuba {:.2})", v / rate);
                }
            }
            Err(e) => line += &format!("; mitsuba: skipped ({e})"),
        }
        println!("{line}");
        rows.push(row);
    }
    let out = std::env::var_os("PATHWAVE_PLOT").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("target/scene_size.png"),
        PathBuf::from,
    );
    match plot(&rows, &out) {
        Ok(()) => println!("plot: {}", out.display()),
        Err(e) => println!("plot: {e}"),
    }
}

/// Nanoseconds per ray (all rays: extension and shadow) against log10(triangles), of the
/// generated scenes.
fn plot(rows: &[Row], path: &Path) -> Result<(), String> {
    use plotters::prelude::*;
    let rows: Vec<&Row> = rows.iter().filter(|r| r.generated).collect();
    let (w, h) = (900u32, 520u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    pathwave::plot::register_font()?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let xs: Vec<f64> = rows.iter().map(|r| (r.triangles as f64).log10()).collect();
        let top = rows
            .iter()
            .flat_map(|r| {
                [
                    Some(r.cpu_ns_per_ray),
                    r.vk_ns_per_ray,
                    r.rq_ns_per_ray,
                    r.mi_ns_per_ray,
                ]
            })
            .flatten()
            .fold(1.0, f64::max);
        let (x0, x1) = xs
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Cornell box + sphere, path tracing 256², 16 spp: ns per ray",
                ("sans-serif", 18),
            )
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d((x0 - 0.2)..(x1 + 0.2), 0f64..top * 1.15)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("log10(triangles)")
            .y_desc("ns per ray (2 cores)")
            .draw()
            .map_err(|e| e.to_string())?;
        type Value = fn(&&Row) -> Option<f64>;
        let series: [(&str, RGBColor, Value); 4] = [
            ("cpu reference", BLUE, |r| Some(r.cpu_ns_per_ray)),
            ("vulkan (lavapipe)", RED, |r| r.vk_ns_per_ray),
            ("vulkan, lavapipe's ray queries", MAGENTA, |r| {
                r.rq_ns_per_ray
            }),
            ("mitsuba llvm_ad_rgb", GREEN, |r| r.mi_ns_per_ray),
        ];
        for (label, color, value) in series {
            let points: Vec<(f64, f64)> = xs
                .iter()
                .zip(&rows)
                .filter_map(|(&x, r)| value(r).map(|v| (x, v)))
                .collect();
            if points.is_empty() {
                continue;
            }
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                });
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    pathwave::film::write_rgb8_png(path, &rgb, w, h).map_err(|e| e.to_string())
}
