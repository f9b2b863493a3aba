//! What both integrators need from the scene: ray casts, surface interactions, the Lambertian
//! BSDF and ray offsets.

use crate::bvh::{Bvh, Ray};
use crate::sampling::warp;
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;
use std::sync::atomic::{AtomicU64, Ordering};

/// A scene with its hierarchy, and counters of the rays cast through it.
pub struct Tracer<'a> {
    pub scene: &'a Scene,
    pub bvh: &'a Bvh,
    /// Offset of spawned rays from surfaces, scaled to the scene.
    epsilon: f32,
    rays: AtomicU64,
}

/// A ray's hit on the side of a surface that scatters (one-sided back faces give none).
#[derive(Clone, Copy, Debug)]
pub struct Interaction {
    pub position: Vec3,
    /// Unit geometric normal on the side the ray came from.
    pub ng: Vec3,
    /// Unit shading normal, in the same hemisphere as `ng`.
    pub ns: Vec3,
    pub triangle: u32,
    pub albedo: Vec3,
}

impl<'a> Tracer<'a> {
    pub fn new(scene: &'a Scene, bvh: &'a Bvh) -> Self {
        let extent = scene.bounds().extent().max_element();
        Tracer {
            scene,
            bvh,
            epsilon: 1e-5 * extent.max(1e-6),
            rays: AtomicU64::new(0),
        }
    }

    /// The scene-scaled part of the ray offset (the GPU uses the same).
    pub fn epsilon(&self) -> f32 {
        self.epsilon
    }

    pub fn rays_traced(&self) -> u64 {
        self.rays.load(Ordering::Relaxed)
    }

    /// Adds `n` to the ray count (callers count locally and add once per chunk of work).
    pub fn count_rays(&self, n: u64) {
        self.rays.fetch_add(n, Ordering::Relaxed);
    }

    /// A point just off the surface at `p` on the side of `n`, so spawned rays miss it.
    #[inline]
    pub fn offset(&self, p: Vec3, n: Vec3) -> Vec3 {
        p + n * (self.epsilon + 1e-6 * p.abs().max_element())
    }

    /// The closest surface along a ray from `origin` in direction `dir`; `None` when it leaves
    /// the scene. The outer option is "hit anything"; the inner is "hit a scattering side".
    pub fn intersect(&self, origin: Vec3, dir: Vec3) -> Option<Option<Interaction>> {
        let hit = self.bvh.closest_hit(&Ray {
            origin,
            dir,
            t_max: f32::INFINITY,
        })?;
        let scene = self.scene;
        let mut ng = scene.geometric_normal(hit.triangle).normalize();
        let attrs = scene.interpolate(hit.triangle, hit.b1, hit.b2);
        let mut ns = attrs.shading_normal;
        if !ns.is_finite() || ns == Vec3::ZERO {
            ns = ng;
        }
        if ns.dot(ng) < 0.0 {
            // Normals that disagree with the winding: the winding decides the front.
            ns = -ns;
        }
        if dir.dot(ng) > 0.0 {
            if !scene.material_of(hit.triangle).double_sided {
                return Some(None); // a one-sided back face: black, but it blocks the ray
            }
            ng = -ng;
            ns = -ns;
        }
        // Seen from below its shading horizon (a grazing ray near a smooth silhouette), the
        // surface reflects nothing: fs needs both directions above both horizons, so that it is
        // symmetric and path and light tracing integrate the same BSDF (`bsdf`).
        let albedo = if dir.dot(ns) < 0.0 {
            scene.albedo(hit.triangle, &attrs)
        } else {
            Vec3::ZERO
        };
        Some(Some(Interaction {
            position: attrs.position,
            ng,
            ns,
            triangle: hit.triangle,
            albedo,
        }))
    }

    /// Whether the segment from `a` to `b` is free of surfaces (endpoints already offset).
    pub fn visible(&self, a: Vec3, b: Vec3) -> bool {
        !self.bvh.any_hit(&Ray {
            origin: a,
            dir: b - a,
            t_max: 1.0,
        })
    }

    /// Whether a ray from `a` along `dir` leaves the scene.
    pub fn escapes(&self, a: Vec3, dir: Vec3) -> bool {
        !self.bvh.any_hit(&Ray {
            origin: a,
            dir,
            t_max: f32::INFINITY,
        })
    }
}

impl Interaction {
    /// Lambertian fs(wo, wi) = albedo / π for reflection into the side the ray arrived from,
    /// above the shading horizon too (the arriving direction's test is in `albedo`, see
    /// `Tracer::intersect`). With shading normals this Lambertian loses the light between the two
    /// horizons; every estimator loses the same (tests/data/scenes/smooth_white_sphere.gltf).
    #[inline]
    pub fn bsdf(&self, wi: Vec3) -> Vec3 {
        if wi.dot(self.ng) > 0.0 && wi.dot(self.ns) > 0.0 {
            self.albedo * FRAC_1_PI
        } else {
            Vec3::ZERO
        }
    }

    /// Samples wi ∝ cos θ about the shading normal (radiance mode): wi, its solid-angle pdf and
    /// the throughput factor fs · cos θ / p; `None` below the geometric surface.
    #[inline]
    pub fn sample_bsdf(&self, u: [f32; 2]) -> Option<(Vec3, f32, Vec3)> {
        let wi = warp::Frame::new(self.ns).to_world(warp::cosine_hemisphere(u));
        let pdf_dir = self.bsdf_pdf(wi);
        let fs = self.bsdf(wi);
        if pdf_dir <= 0.0 || fs == Vec3::ZERO {
            return None;
        }
        Some((wi, pdf_dir, fs * wi.dot(self.ns) / pdf_dir))
    }

    /// The same in importance mode, for light leaving towards `wo`'s side: the factor is the
    /// adjoint BSDF, fs · |wo·ns| |wi·ng| / (|wo·ng| |wi·ns|) (Veach 1997, §5.3), times |wi·ns| / p.
    #[inline]
    pub fn sample_bsdf_adjoint(&self, wo: Vec3, u: [f32; 2]) -> Option<(Vec3, f32, Vec3)> {
        let wi = warp::Frame::new(self.ns).to_world(warp::cosine_hemisphere(u));
        let pdf_dir = self.bsdf_pdf(wi);
        let fs = self.bsdf(wi);
        if pdf_dir <= 0.0 || fs == Vec3::ZERO {
            return None;
        }
        let (ns, ng) = (self.ns, self.ng);
        let correction =
            wo.dot(ns).abs() * wi.dot(ng).abs() / (wo.dot(ng).abs() * wi.dot(ns).abs());
        let factor = fs * correction * wi.dot(ns).abs() / pdf_dir;
        Some((wi, pdf_dir, factor))
    }

    /// Solid-angle pdf of the cosine-weighted BSDF sampling about the shading normal.
    #[inline]
    pub fn bsdf_pdf(&self, wi: Vec3) -> f32 {
        if wi.dot(self.ng) > 0.0 {
            wi.dot(self.ns).max(0.0) * FRAC_1_PI
        } else {
            0.0
        }
    }
}
