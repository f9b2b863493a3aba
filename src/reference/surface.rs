//! What every integrator needs from the scene: ray casts, surface interactions with their
//! BSDF (`crate::bsdf`) in world space, and ray offsets.

use crate::bsdf::{Bsdf, Mode, Sample};
use crate::bvh::{Bvh, Hit, Ray};
use crate::sampling::warp;
use crate::scene::{Scene, TexCoords};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;
use std::sync::atomic::{AtomicU64, Ordering};

/// A scene with its hierarchy, and counters of the rays cast through it.
pub struct Tracer<'a> {
    /// The scene rays are cast into.
    pub scene: &'a Scene,
    /// Its BVH, over the same triangles.
    pub bvh: &'a Bvh,
    /// Offset of spawned rays from surfaces, scaled to the scene.
    epsilon: f32,
    rays: AtomicU64,
    /// The scene has cut-out or blended surfaces: hits on them are tested.
    alpha: bool,
    /// The scene has absorbing volumes (`Material::absorbs`).
    volumes: bool,
}

/// A ray's hit on the side of a surface that scatters (one-sided back faces give none).
#[derive(Clone, Copy, Debug)]
pub struct Interaction {
    /// The hit point (world space).
    pub position: Vec3,
    /// Unit geometric normal on the side the ray came from.
    pub ng: Vec3,
    /// Unit shading normal, in the same hemisphere as `ng`.
    pub ns: Vec3,
    /// The scene triangle hit.
    pub triangle: u32,
    /// Texture coordinates at the point.
    pub uv: TexCoords,
    /// The material at the point, in the frame of `ns`.
    pub bsdf: Bsdf,
    /// Beer-Lambert transmittance of the segment that reached the point: less than 1 where it
    /// ran inside an absorbing volume (it hit the volume's boundary from behind).
    pub transmittance: Vec3,
}

impl<'a> Tracer<'a> {
    /// A tracer of `scene` through `bvh`, its ray offset scaled to the scene's extent.
    pub fn new(scene: &'a Scene, bvh: &'a Bvh) -> Self {
        let extent = scene.bounds().extent().max_element();
        Tracer {
            scene,
            bvh,
            epsilon: 1e-5 * extent.max(1e-6),
            rays: AtomicU64::new(0),
            alpha: scene.has_alpha(),
            volumes: scene.materials.iter().any(|m| m.absorbs()),
        }
    }

    /// The scene-scaled part of the ray offset (the GPU uses the same).
    pub fn epsilon(&self) -> f32 {
        self.epsilon
    }

    /// Rays counted so far (`count_rays`).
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
        let hit = self.closest_hit(&Ray {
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
        // The coat's normal turns with the shading normal.
        let mut coat_side = 1.0;
        if ns.dot(ng) < 0.0 {
            // Normals that disagree with the winding: the winding decides the front.
            ns = -ns;
            coat_side = -1.0;
        }
        let front = dir.dot(ng) <= 0.0;
        if !front {
            if !scene.material_of(hit.triangle).two_sided() {
                return Some(None); // a one-sided back face: black, but it blocks the ray
            }
            ng = -ng;
            ns = -ns;
            coat_side = -coat_side;
        }
        let transmittance = match scene.material_of(hit.triangle) {
            m if self.volumes && !front && m.absorbs() => {
                beer_lambert(m.absorption, hit.t * dir.length())
            }
            _ => Vec3::ONE,
        };
        let mut bsdf = scene.bsdf(hit.triangle, &attrs, front);
        if let Some(c) = attrs.coat_normal {
            bsdf.layers.coat_normal = coat_in_frame(ns, c * coat_side);
        }
        Some(Some(Interaction {
            position: attrs.position,
            ng,
            ns,
            triangle: hit.triangle,
            uv: attrs.uv,
            bsdf,
            transmittance,
        }))
    }

    /// Whether the segment from `a` to `b` is free of surfaces (endpoints already offset).
    pub fn visible(&self, a: Vec3, b: Vec3) -> bool {
        !self.any_hit(&Ray {
            origin: a,
            dir: b - a,
            t_max: 1.0,
        })
    }

    /// Whether a ray from `a` along `dir` leaves the scene.
    pub fn escapes(&self, a: Vec3, dir: Vec3) -> bool {
        !self.any_hit(&Ray {
            origin: a,
            dir,
            t_max: f32::INFINITY,
        })
    }

    /// Beer-Lambert transmittance between two surface points a connection joins: less than 1
    /// where the segment leaves either point into its absorbing volume (the back side of its
    /// surface, as `intersect` decides).
    pub fn transmittance_between(&self, a: &Interaction, b: &Interaction) -> Vec3 {
        let d = b.position - a.position;
        for (x, towards) in [(a, d), (b, -d)] {
            let m = self.scene.material_of(x.triangle);
            if m.absorbs() && towards.dot(self.scene.geometric_normal(x.triangle)) < 0.0 {
                return beer_lambert(m.absorption, d.length());
            }
        }
        Vec3::ONE
    }

    /// The closest hit the ray does not pass (`Scene::passes`: cut-out and blended surfaces).
    pub(crate) fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        if !self.alpha {
            return self.bvh.closest_hit(ray);
        }
        self.bvh.closest_hit_with(ray, |h| self.passes(ray, h))
    }

    fn any_hit(&self, ray: &Ray) -> bool {
        if !self.alpha {
            return self.bvh.any_hit(ray);
        }
        self.bvh.any_hit_with(ray, |h| self.passes(ray, h))
    }

    fn passes(&self, ray: &Ray, h: &Hit) -> bool {
        let coin = crate::sampling::rng::alpha_coin(h.triangle, ray.origin, ray.dir);
        self.scene.passes(h.triangle, h.b1, h.b2, coin)
    }
}

/// The coat's unit normal `coat` (world space) in the frame of the shading normal `ns`, for
/// `Layers::coat_normal`: +z where it is degenerate or not above the shading horizon (a coat
/// facing away from its base's normal has no light to reflect).
pub fn coat_in_frame(ns: Vec3, coat: Vec3) -> Vec3 {
    let c = warp::Frame::new(ns).to_local(coat).normalize_or_zero();
    if c.z > 1e-4 && c.is_finite() {
        c
    } else {
        Vec3::Z
    }
}

/// exp(−σ d) per channel; 1 where σ is 0, whatever d.
fn beer_lambert(sigma: Vec3, distance: f32) -> Vec3 {
    Vec3::select(
        sigma.cmpgt(Vec3::ZERO),
        (-sigma * distance).exp(),
        Vec3::ONE,
    )
}

impl Interaction {
    /// A point with no surface behind it (the camera, an emitter sample) in bdpt's vertices.
    pub fn at(position: Vec3, normal: Vec3) -> Interaction {
        Interaction {
            position,
            ng: normal,
            ns: normal,
            triangle: 0,
            uv: [Vec2::ZERO; 2],
            bsdf: Bsdf::lambertian(Vec3::ZERO),
            transmittance: Vec3::ONE,
        }
    }

    /// Whether `w` lies on the same side of both normals: directions between the shading and
    /// geometric horizons get no scattering at all. That keeps fs symmetric, so that path and
    /// light tracing integrate the same BSDF, and lets no light leak through a surface whose
    /// shading normal leans over (tests/data/scenes/smooth_white_sphere.gltf: a Lambertian with
    /// shading normals then loses the light between the horizons, as in Mitsuba).
    #[inline]
    fn agrees(&self, w: Vec3) -> bool {
        let (g, s) = (w.dot(self.ng), w.dot(self.ns));
        (g > 0.0 && s > 0.0) || (g < 0.0 && s < 0.0)
    }

    /// Whether every lobe is a delta lobe: no emitter sample or connection reaches it.
    #[inline]
    pub fn is_delta(&self) -> bool {
        self.bsdf.is_delta()
    }

    fn frame(&self) -> warp::Frame {
        warp::Frame::new(self.ns)
    }

    /// Whether the BSDF can take wo to wi: both agree with both normals, and wo is on the side
    /// the path arrived from unless the surface transmits (then a density from the other side,
    /// which bdpt asks for, is the material's seen from there).
    #[inline]
    fn scatters(&self, wo: Vec3, wi: Vec3) -> bool {
        self.agrees(wo) && self.agrees(wi) && (wo.dot(self.ng) > 0.0 || self.bsdf.transmits())
    }

    /// fs(wo, wi) without its delta lobes: wo towards where the path came from (the camera side
    /// in radiance mode, the light side in importance mode, where this is the adjoint BSDF).
    #[inline]
    pub fn bsdf(&self, wo: Vec3, wi: Vec3, mode: Mode) -> Vec3 {
        if !self.scatters(wo, wi) {
            return Vec3::ZERO;
        }
        if self.bsdf.is_pure_lambertian() {
            // No frame needed: wi is above both horizons iff it reflects.
            return if wi.dot(self.ng) > 0.0 {
                self.bsdf.base_color * FRAC_1_PI
            } else {
                Vec3::ZERO
            };
        }
        let f = self.frame();
        self.bsdf.eval(f.to_local(wo), f.to_local(wi), mode)
    }

    /// Solid-angle density of `sample_bsdf` drawing wi from wo (its non-delta lobes).
    #[inline]
    pub fn bsdf_pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if !self.scatters(wo, wi) {
            return 0.0;
        }
        if self.bsdf.is_pure_lambertian() {
            return if wi.dot(self.ng) > 0.0 {
                wi.dot(self.ns) * FRAC_1_PI
            } else {
                0.0
            };
        }
        let f = self.frame();
        self.bsdf.pdf(f.to_local(wo), f.to_local(wi))
    }

    /// Samples wi from wo; the sample's weight is the throughput factor fs · |wi·ns| / p, in
    /// importance mode with the adjoint shading-normal correction
    /// |wo·ns| |wi·ng| / (|wo·ng| |wi·ns|) (Veach 1997, §5.3). `None` where nothing scatters.
    #[inline]
    pub fn sample_bsdf(&self, wo: Vec3, u: [f32; 3], mode: Mode) -> Option<Sample> {
        if wo.dot(self.ng) <= 0.0 || !self.agrees(wo) {
            return None;
        }
        let f = self.frame();
        let mut s = if self.bsdf.is_pure_lambertian() {
            // Bsdf::sample's Lambertian case, without taking wo into the frame.
            let wi = f.to_world(warp::cosine_hemisphere([u[0], u[1]]));
            let pdf = wi.dot(self.ns) * FRAC_1_PI;
            if pdf <= 0.0 {
                return None;
            }
            Sample {
                wi,
                weight: self.bsdf.base_color,
                pdf,
                delta: false,
            }
        } else {
            let mut s = self.bsdf.sample(f.to_local(wo), u, mode)?;
            s.wi = f.to_world(s.wi);
            s
        };
        if !self.agrees(s.wi) {
            return None;
        }
        if mode == Mode::Importance {
            let (ns, ng) = (self.ns, self.ng);
            s.weight *=
                wo.dot(ns).abs() * s.wi.dot(ng).abs() / (wo.dot(ng).abs() * s.wi.dot(ns).abs());
        }
        Some(s)
    }

    /// The point a ray leaving along `w` starts from: off the surface on `w`'s side.
    #[inline]
    pub fn offset_towards(&self, tracer: &Tracer, w: Vec3) -> Vec3 {
        let n = if w.dot(self.ng) >= 0.0 {
            self.ng
        } else {
            -self.ng
        };
        tracer.offset(self.position, n)
    }
}
