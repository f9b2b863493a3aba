//! Ray order against the cost of traversal (`cargo bench --bench ray_order`): would sorting a
//! bounce's rays before they are traced pay on the wavefront? For the Cornell box and the box
//! holding a smooth sphere of 10k and 1M triangles (benches/common), 65,536 camera paths bounce
//! diffusely on the CPU (cosine about the geometric normal) for six bounces. The rays of bounces
//! 1 and 3, in the path slots they would have in the wavefront, are then traced on the Vulkan
//! device (our BVH, closest hits only: shaders/bvh_order.wgsl) in three orders:
//!
//! - the paths' order, as shade's queue appends them;
//! - sorted by direction octant, then by the Morton code of the origin's cell in the scene's box
//!   (3 bits per axis), the rays staying in their slots (a sorted queue of slots);
//! - the same order with the rays moved into it (slots in sorted order: what sorting the path
//!   state with the rays would give, before the cost of moving it).
//!
//! It prints nanoseconds per ray, rounds alternated, and for the first two orders how evenly the
//! SIMD lanes' traversals end: the mean iterations of closest_hit's loop per ray, and the mean
//! over groups of one subgroup's width of consecutive queue items (lavapipe's lanes of one SIMD
//! vector, which loop until the last of them is done) of their most, with the ratio of the two
//! (the lanes' efficiency). The counts come from the device (bvh_order with COUNT_ITERATIONS).
//! Beside them, the same figure with each claim's items (a subgroup's 8 rounds of consecutive
//! items) sorted by their own counts: the most that reordering or refilling lanes within a claim
//! could give (the orders known before tracing that were tried reach much less of it:
//! BENCHMARKS.md).

mod common;

use glam::Vec3;
use pathwave::bvh::{Bvh, Ray};
use pathwave::gpu::Gpu;
use pathwave::scene::{Bounds, Scene};
use pathwave::wavefront::bvh_check::OrderedRays;
use pathwave::wavefront::prelude::CLAIM_CHUNK;

const PATHS: usize = 65_536;
const BOUNCES: usize = 6;
const TIMED: [usize; 2] = [1, 3];
const ROUNDS: usize = 3;

/// A small generator (a 64-bit LCG): the bench needs no particular stream.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// The rays of each bounce as (path, origin, direction), in path order.
fn bounce_rays(scene: &Scene, bvh: &Bvh) -> Vec<Vec<(usize, Vec3, Vec3)>> {
    let mut rng = Lcg(1);
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    let mut rays: Vec<(usize, Vec3, Vec3)> = (0..PATHS)
        .map(|p| {
            let (px, py) = (
                (p % w) as f32 + rng.next(),
                ((p / w) % h) as f32 + rng.next(),
            );
            (p, scene.camera.position, scene.camera.ray_direction(px, py))
        })
        .collect();
    let mut out = Vec::new();
    for _ in 0..BOUNCES {
        let mut next = Vec::new();
        for &(p, o, d) in &rays {
            let Some(hit) = bvh.closest_hit(&Ray {
                origin: o,
                dir: d,
                t_max: f32::INFINITY,
            }) else {
                continue;
            };
            let mut n = scene.geometric_normal(hit.triangle);
            if n.dot(d) > 0.0 {
                n = -n;
            }
            let (u1, u2) = (rng.next(), rng.next());
            let a = if n.x.abs() > 0.9 { Vec3::Y } else { Vec3::X };
            let t = n.cross(a).normalize();
            let b = n.cross(t);
            let (r, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
            let wi = t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt();
            next.push((p, o + d * hit.t + n * 1e-4, wi.normalize()));
        }
        out.push(rays);
        rays = next;
    }
    out
}

/// The mean of `counts`, and the mean over the lanes of groups of `width` consecutive items of
/// each group's largest (what a SIMD vector of `width` lanes runs for).
fn lane_efficiency(counts: &[u32], width: u32) -> (f64, f64) {
    let n = counts.len().max(1) as f64;
    let mean = counts.iter().map(|&c| c as f64).sum::<f64>() / n;
    let lanes = counts
        .chunks(width as usize)
        .map(|g| *g.iter().max().unwrap() as f64 * width as f64)
        .sum::<f64>()
        / n;
    (mean, lanes.max(1e-9))
}

/// Direction octant, then the Morton code of the origin's cell (3 bits per axis) in bounds `b`.
fn sort_key(b: &Bounds, o: Vec3, d: Vec3) -> u32 {
    let q = ((o - b.min) / b.extent().max(Vec3::splat(1e-9))).clamp(Vec3::ZERO, Vec3::splat(0.999));
    let cell = (q * 8.0).as_uvec3();
    let mut morton = 0;
    for bit in 0..3 {
        for axis in 0..3 {
            morton |= ((cell[axis] >> bit) & 1) << (3 * bit + axis);
        }
    }
    let octant = (d.x < 0.0) as u32 | ((d.y < 0.0) as u32) << 1 | ((d.z < 0.0) as u32) << 2;
    octant << 9 | morton
}

fn main() {
    let gpu = match Gpu::new(None) {
        Ok(g) => g,
        Err(e) => {
            println!("ray_order: skipped (no Vulkan device: {e})");
            return;
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenes = [
        root.join("scenes/cornell.gltf"),
        common::sphere_scene(dir.path(), 10_000),
        common::sphere_scene(dir.path(), 1_000_000),
    ];
    for path in &scenes {
        let scene = Scene::load_sized(path, 256, 256).expect("scene");
        let bvh = pathwave::render::build_bvh(&scene);
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let bounces = bounce_rays(&scene, &bvh);
        for &b in &TIMED {
            let rays = &bounces[b];
            // In their paths' slots, as the wavefront holds them.
            let (mut origins, mut dirs) = (vec![[0.0f32; 4]; PATHS], vec![[0.0f32; 4]; PATHS]);
            for &(p, o, d) in rays {
                origins[p] = [o.x, o.y, o.z, 0.0];
                dirs[p] = [d.x, d.y, d.z, 0.0];
            }
            let path_order: Vec<u32> = rays.iter().map(|r| r.0 as u32).collect();
            let bounds = scene.bounds();
            let mut sorted = path_order.clone();
            sorted.sort_by_cached_key(|&p| {
                let p = p as usize;
                let (o, d) = (&origins[p], &dirs[p]);
                sort_key(&bounds, Vec3::from_slice(o), Vec3::from_slice(d))
            });
            // The rays moved into the sorted order: slot i holds the i-th sorted ray.
            let moved_o: Vec<[f32; 4]> = sorted.iter().map(|&p| origins[p as usize]).collect();
            let moved_d: Vec<[f32; 4]> = sorted.iter().map(|&p| dirs[p as usize]).collect();
            let identity: Vec<u32> = (0..sorted.len() as u32).collect();
            let ns = |origins: &[[f32; 4]], dirs: &[[f32; 4]], queue: &[u32]| {
                let rays = OrderedRays {
                    origins,
                    dirs,
                    queue,
                };
                rays.time(&gpu, &scene, &bvh, 20).expect("trace") / queue.len() as f64 * 1e9
            };
            for (order, queue) in [("path order", &path_order), ("sorted queue", &sorted)] {
                let rays = OrderedRays {
                    origins: &origins,
                    dirs: &dirs,
                    queue,
                };
                let counts = rays.iterations(&gpu, &scene, &bvh).expect("count");
                let width = gpu.info.subgroup_size.max(1);
                let (mean, lanes) = lane_efficiency(&counts, width);
                // The bound on reordering within a claim: its items sorted by their own counts.
                let mut by_count = counts.clone();
                for claim in by_count.chunks_mut(CLAIM_CHUNK as usize) {
                    claim.sort_unstable_by(|a, b| b.cmp(a));
                }
                let (_, bound) = lane_efficiency(&by_count, width);
                println!(
                    "{name}, bounce {b}, {order}: {mean:.1} iterations per ray, {lanes:.1} per lane of a subgroup (efficiency {:.2}); sorted by count within each claim: {bound:.1} ({:.2})",
                    mean / lanes,
                    mean / bound
                );
            }
            let mut line = format!(
                "{name}, bounce {b} ({} rays), ns per ray, path order / sorted queue / sorted and moved:",
                rays.len()
            );
            for _ in 0..ROUNDS {
                let a = ns(&origins, &dirs, &path_order);
                let s = ns(&origins, &dirs, &sorted);
                let m = ns(&moved_o, &moved_d, &identity);
                line += &format!("  {a:.1} / {s:.1} / {m:.1}");
            }
            println!("{line}");
        }
    }
}
