//! AOVs on the CPU: for each pixel and camera sample, the first hit's albedo, shading normal
//! and distance, summed in fixed point like the image (so parts merge exactly); their means are
//! noise-free images under the box filter for denoisers and compositing.

use crate::bvh::Bvh;
use crate::film::part::AovSums;
use crate::film::sums::fixed_signed;
use crate::reference::{path, Tracer};
use crate::sampling::{SampleStream, Sampler};
use crate::scene::Scene;
use glam::Vec3;
use rayon::prelude::*;
use std::ops::Range;

/// The AOV values of camera sample `rng` through pixel (x, y): albedo, normal, depth (zeros
/// where the ray leaves the scene). The jitter is the path tracer's for the same sample.
pub fn sample(tracer: &Tracer, x: u32, y: u32, rng: SampleStream) -> [f32; 7] {
    let camera = &tracer.scene.camera;
    let jitter = rng.get4(path::dims::CAMERA);
    let dir = camera.ray_direction(x as f32 + jitter[0], y as f32 + jitter[1]);
    match tracer.intersect(camera.position, dir) {
        None => [0.0; 7],
        Some(Some(hit)) => {
            let (a, n) = (hit.bsdf.base_color, hit.ns);
            let depth = (hit.position - camera.position).length();
            [a.x, a.y, a.z, n.x, n.y, n.z, depth]
        }
        // A one-sided back face: black, facing the camera.
        Some(None) => {
            let hit = tracer.closest_hit(&crate::bvh::Ray {
                origin: camera.position,
                dir,
                t_max: f32::INFINITY,
            });
            let (n, depth) = hit.map_or((Vec3::ZERO, 0.0), |h| {
                let scene = tracer.scene;
                let ng = scene.geometric_normal(h.triangle).normalize();
                let p = scene.interpolate(h.triangle, h.b1, h.b2).position;
                let n = if ng.dot(dir) > 0.0 { -ng } else { ng };
                (n, (p - camera.position).length())
            });
            [0.0, 0.0, 0.0, n.x, n.y, n.z, depth]
        }
    }
}

/// The AOV sums of samples `samples` of the pixels `pixels` (None: every pixel), at the
/// camera jitter `sampler` draws (the path tracer's, as the wavefront's AOV stage draws it).
pub fn render(
    scene: &Scene,
    bvh: &Bvh,
    samples: Range<u32>,
    pixels: Option<&[u32]>,
    sampler: &Sampler,
) -> AovSums {
    let tracer = Tracer::new(scene, bvh);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut out = AovSums::new(w, h);
    let mut rendered = vec![pixels.is_none(); w as usize * h as usize];
    for &p in pixels.unwrap_or(&[]) {
        rendered[p as usize] = true;
    }
    out.sums
        .par_chunks_mut(w as usize)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, sums) in row.iter_mut().enumerate() {
                let index = y as u32 * w + x as u32;
                if !rendered[index as usize] {
                    continue;
                }
                for k in samples.clone() {
                    let v = sample(&tracer, x as u32, y as u32, sampler.camera(index, k));
                    for (s, v) in sums.iter_mut().zip(v) {
                        *s = s.wrapping_add(fixed_signed(v));
                    }
                }
            }
        });
    out
}
