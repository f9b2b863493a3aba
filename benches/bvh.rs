//! BVH build on generated meshes of 10k, 100k and 1M triangles, and CPU closest-hit and shadow-ray
//! throughput (`cargo bench --bench bvh`). Criterion reports time per build and per ray batch.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use pathwave::bvh::{self, Ray};
use pathwave::sampling::rng::{pcg4d, to_unit_float};

fn rand3(i: u32, k: u32) -> Vec3 {
    let u = pcg4d([i, k, 0x5a, 0xb1]).map(to_unit_float);
    Vec3::new(u[0], u[1], u[2])
}

/// A bumpy sphere of about `n` triangles: a closed surface like a scanned model, with the long
/// thin and the small triangles a tessellated mesh has.
fn sphere_mesh(n: u32) -> Vec<[Vec3; 3]> {
    let rings = ((n as f32 / 2.0).sqrt() as u32).max(4);
    let p = |i: u32, j: u32| {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        let phi = std::f32::consts::TAU * j as f32 / rings as f32;
        let r = 1.0 + 0.05 * (7.0 * theta).sin() * (5.0 * phi).cos();
        r * Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        )
    };
    let mut t = Vec::with_capacity((2 * rings * rings) as usize);
    for i in 0..rings {
        for j in 0..rings {
            t.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
            t.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    t
}

fn build(c: &mut Criterion) {
    let mut group = c.benchmark_group("bvh build");
    group.sample_size(10);
    for n in [10_000u32, 100_000, 1_000_000] {
        let mesh = sphere_mesh(n);
        group.throughput(Throughput::Elements(mesh.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &mesh, |b, m| {
            b.iter(|| bvh::build(m))
        });
    }
    group.finish();
}

fn rays(c: &mut Criterion) {
    let mesh = sphere_mesh(100_000);
    let tree = bvh::build(&mesh);
    // Rays from inside the sphere towards random directions (every one hits), and shadow rays
    // of random length (some blocked).
    let batch: Vec<Ray> = (0..4096)
        .map(|i| Ray {
            origin: (rand3(i, 1) - 0.5) * 0.5,
            dir: (rand3(i, 2) - 0.5).normalize(),
            t_max: f32::INFINITY,
        })
        .collect();
    let mut group = c.benchmark_group("cpu rays (100k triangles, one thread)");
    group.throughput(Throughput::Elements(batch.len() as u64));
    group.bench_function("closest hit", |b| {
        b.iter(|| {
            batch
                .iter()
                .filter(|r| tree.closest_hit(r).is_some())
                .count()
        })
    });
    let shadow: Vec<Ray> = batch
        .iter()
        .enumerate()
        .map(|(i, r)| Ray {
            t_max: 2.0 * rand3(i as u32, 3).x,
            ..*r
        })
        .collect();
    group.bench_function("any hit", |b| {
        b.iter(|| shadow.iter().filter(|r| tree.any_hit(r)).count())
    });
    group.finish();
}

criterion_group!(benches, build, rays);
criterion_main!(benches);
