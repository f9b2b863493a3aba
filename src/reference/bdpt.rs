//! Bidirectional path tracing: a camera subpath z0 z1 … and a light subpath y0 y1 … per sample,
//! every connection strategy (s light vertices, t camera vertices) evaluated and weighted by the
//! power heuristic over all strategies that could have made the same path (Veach 1997, ch. 10).
//!
//! A strategy (s, t) makes paths of k = s + t - 1 segments, k ≤ `max_depth`:
//! - s = 0: the camera subpath found an emitter (or left the scene into the environment);
//! - s = 1, t ≥ 2: a fresh emitter sample connected to z_{t-1} (next-event estimation);
//! - t = 1: light vertex y_{s-1} connected to the pinhole and splatted where it projects;
//! - s, t ≥ 2: y_{s-1} connected to z_{t-1} by a shadow ray.
//!
//! t = 0 cannot happen (a pinhole is never hit). Each vertex stores the area-measure densities of
//! being sampled from its own side (`pdf_fwd`) and from the other (`pdf_rev`); the weight of
//! (s, t) is 1 / Σ_j (p_j / p_s)², the ratios p_j / p_s built by sweeping along both subpaths.
//! A vertex left along a delta lobe (a mirror, smooth glass) can take no connection: strategies
//! that would connect there leave the sum, and the segment's densities, marked `DELTA`, count
//! as 1 in the ratios (both techniques that can make such a path sample it alike). The environment is a vertex at
//! infinity: densities towards it or from it stay in the solid-angle measure, and light paths
//! from it start on a disk of the scene's radius (as in `light`). A punctual light is a delta
//! emitter (Veach's MIS with pbrt's handling): no direction sample finds it, so its reverse
//! density is 0 and s = 0 is no strategy for its paths; the pinhole cannot see it (no t = 1 at
//! y0); a directional light is at infinity like the environment.
//!
//! The camera subpath draws the path tracer's random numbers (`path::dims`), so with the same seed
//! it is the path `path` traces; the light subpath uses the light tracer's layout shifted by
//! `dims::LIGHT_BASE`, so its numbers are independent of the camera subpath's. Russian roulette
//! is as in those two; the MIS densities leave it out (any weights that sum to 1 keep the
//! estimate unbiased).
//!
//! Every pixel sample adds its own pixel's strategies and splats its t = 1 strategies; the film
//! sums both and is divided by spp once (the splat normalisation of `light`, one light subpath
//! per pixel sample).

use super::watch::{LightStart, LightWatch, PathWatch};
use super::{light, path, roulette, Interaction, Tracer, RR_DEPTH};
use crate::bsdf::{Mode, Sample};
use crate::integrator::emitter_u;
use crate::sampling::{SampleStream, Streams};
use crate::scene::emitters::NOT_EMISSIVE;
use crate::scene::{EmitterSample, Scene};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// Random-number layout of a bdpt sample.
pub use crate::integrator::bdpt_dims as dims;

/// What a subpath vertex is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// z0, the pinhole.
    Camera,
    /// A scattering surface; `emitter` is its area emitter, or `NOT_EMISSIVE`.
    Surface {
        /// The surface's area emitter index (`Emitters::triangles`), or `NOT_EMISSIVE`.
        emitter: u32,
    },
    /// y0 on area emitter `emitter`; the interaction's normal is the triangle's front.
    Emitter {
        /// The area emitter's index (`Emitters::triangles`).
        emitter: u32,
    },
    /// The environment, at infinity; the interaction's position holds the unit direction
    /// towards it.
    Environment,
    /// y0 at a point or spot light (`Emitters::punctual`): a delta in position.
    Point {
        /// The light's index in `Emitters::punctual`.
        light: u32,
    },
    /// y0 at a directional light: at infinity (the position holds the unit direction towards
    /// it), a delta in direction.
    Directional {
        /// The light's index in `Emitters::punctual`.
        light: u32,
    },
}

impl Kind {
    /// The kind's code in the GPU's vertex table (the `KIND_*` constants of the WGSL prelude).
    pub fn code(self) -> u32 {
        match self {
            Kind::Camera => 0,
            Kind::Surface { .. } => 1,
            Kind::Emitter { .. } => 2,
            Kind::Environment => 3,
            Kind::Point { .. } => 4,
            Kind::Directional { .. } => 5,
        }
    }
}

/// A subpath vertex: what it is, where, and its throughput and densities.
#[derive(Clone, Copy, Debug)]
pub struct Vertex {
    /// What the vertex is (camera, surface, emitter, light, environment).
    pub kind: Kind,
    /// Where it is: position, normals and BSDF (at infinity, the position holds the unit
    /// direction towards it).
    pub it: Interaction,
    /// Throughput of the subpath up to and including this vertex: Π f · G / p. For y0 it is
    /// 1 / p(y0) (Le comes in at the connection).
    pub beta: Vec3,
    /// Density of this vertex sampled from its own subpath (area measure; solid angle at infinity).
    pub pdf_fwd: f32,
    /// Density of this vertex sampled from the other side of the path.
    pub pdf_rev: f32,
    /// The subpath left this vertex along a delta lobe: no strategy can connect here.
    pub delta: bool,
}

pub use crate::integrator::DELTA;

/// `DELTA` as 1, for the ratios of `mis_weight`.
pub fn remap_delta(p: f32) -> f32 {
    if p == DELTA {
        1.0
    } else {
        p
    }
}

impl Vertex {
    /// A vertex of `kind` at `position` with normal `normal`, throughput `beta` and density
    /// `pdf_fwd` from its own side.
    pub fn new(kind: Kind, position: Vec3, normal: Vec3, beta: Vec3, pdf_fwd: f32) -> Vertex {
        Vertex {
            kind,
            it: Interaction::at(position, normal),
            beta,
            pdf_fwd,
            pdf_rev: 0.0,
            delta: false,
        }
    }

    fn is_environment(&self) -> bool {
        self.kind == Kind::Environment
    }

    /// The environment or a directional light: a vertex at infinity.
    fn is_at_infinity(&self) -> bool {
        matches!(self.kind, Kind::Environment | Kind::Directional { .. })
    }

    /// A punctual light, which no camera subpath can reach (no s = 0 strategy) and the camera
    /// cannot see (no t = 1 strategy at y0).
    pub fn is_delta_light(&self) -> bool {
        matches!(self.kind, Kind::Point { .. } | Kind::Directional { .. })
    }

    /// The area emitter this vertex emits from, if any.
    pub fn emitter(&self) -> Option<u32> {
        match self.kind {
            Kind::Emitter { emitter } => Some(emitter),
            Kind::Surface { emitter } if emitter != NOT_EMISSIVE => Some(emitter),
            _ => None,
        }
    }
}

/// Unit direction from `a` towards `b`, and the squared distance (1 when either is at infinity).
pub fn direction(a: &Vertex, b: &Vertex) -> (Vec3, f32) {
    if b.is_at_infinity() {
        (b.it.position, 1.0)
    } else if a.is_at_infinity() {
        (-a.it.position, 1.0)
    } else {
        let d = b.it.position - a.it.position;
        let d2 = d.length_squared();
        (d / d2.sqrt(), d2)
    }
}

/// A solid-angle density at `from` towards `to`, in the area measure at `to`:
/// p_A = p_ω · |cos θ_to| / d². A camera vertex has no surface (no cosine); at infinity the
/// solid-angle density stays.
pub(super) fn to_area(pdf_dir: f32, from: &Vertex, to: &Vertex) -> f32 {
    let (w, d2) = direction(from, to);
    match to.kind {
        // No direction sample finds a punctual light.
        Kind::Point { .. } | Kind::Directional { .. } => 0.0,
        Kind::Environment => pdf_dir,
        Kind::Camera => pdf_dir / d2,
        _ => pdf_dir * to.it.ng.dot(w).abs() / d2,
    }
}

/// Solid-angle density of the pinhole sampling direction `w` (uniform over the film):
/// 1 / (A cos³θ), and 0 outside the image.
fn camera_pdf_dir(scene: &Scene, w: Vec3) -> f32 {
    let cam = &scene.camera;
    match cam.project(cam.position + w) {
        Some((_, _, cos)) => 1.0 / (cam.image_plane_area() * cos * cos * cos),
        None => 0.0,
    }
}

/// Density of light vertex `light` (an emitter point or the environment) emitting towards `to`,
/// in the area measure at `to`.
pub(super) fn pdf_emit(scene: &Scene, light: &Vertex, to: &Vertex) -> f32 {
    let (w, _) = direction(light, to);
    if let Kind::Point { light: i } = light.kind {
        let pdf_dir = scene.emitters.punctual[i as usize].emission_pdf(w);
        return to_area(pdf_dir, light, to);
    }
    if light.is_at_infinity() {
        // A point on the disk of the scene's radius, perpendicular to the direction.
        let r = scene.emitters.scene_radius;
        let pdf_pos = 1.0 / (PI * r * r);
        return match to.kind {
            Kind::Surface { .. } => pdf_pos * to.it.ng.dot(w).abs(),
            _ => pdf_pos,
        };
    }
    let Some(e) = light.emitter() else { return 0.0 };
    let tri = &scene.emitters.triangles[e as usize];
    let cos = light.it.ng.dot(w);
    let pdf_dir = if tri.two_sided {
        0.5 * cos.abs() * FRAC_1_PI
    } else {
        cos.max(0.0) * FRAC_1_PI
    };
    to_area(pdf_dir, light, to)
}

/// Density of choosing light vertex `v` as y0: p_select / area, or the environment direction's.
pub(super) fn pdf_emitter_origin(scene: &Scene, v: &Vertex) -> f32 {
    let em = &scene.emitters;
    if let Kind::Point { light } | Kind::Directional { light } = v.kind {
        return em.pdf_select_punctual(light);
    }
    if v.is_environment() {
        let env = em.environment.as_ref().expect("environment");
        return em.pdf_select_environment() * env.pdf(v.it.position);
    }
    match v.emitter() {
        Some(e) => em.pdf_select(e) / em.triangles[e as usize].area,
        None => 0.0,
    }
}

/// y0 at punctual light `light`, chosen with probability `pdf_select` (its delta density).
fn punctual_vertex(scene: &Scene, light: u32, pdf_select: f32) -> Vertex {
    let l = &scene.emitters.punctual[light as usize];
    let beta = Vec3::splat(1.0 / pdf_select);
    if l.is_directional() {
        let to_light = -l.direction;
        Vertex::new(
            Kind::Directional { light },
            to_light,
            l.direction,
            beta,
            pdf_select,
        )
    } else {
        Vertex::new(
            Kind::Point { light },
            l.position,
            l.direction,
            beta,
            pdf_select,
        )
    }
}

/// Density of vertex `from` sampling `to` (area measure at `to`): the camera's, the emitter's,
/// or the BSDF's (non-delta lobes) for a surface reached from `prev`.
pub(super) fn pdf(scene: &Scene, prev: Option<&Vertex>, from: &Vertex, to: &Vertex) -> f32 {
    let (w, _) = direction(from, to);
    match from.kind {
        Kind::Camera => to_area(camera_pdf_dir(scene, w), from, to),
        Kind::Emitter { .. }
        | Kind::Environment
        | Kind::Point { .. }
        | Kind::Directional { .. } => pdf_emit(scene, from, to),
        Kind::Surface { .. } => {
            let Some(prev) = prev else { return 0.0 };
            let (wo, _) = direction(from, prev);
            to_area(from.it.bsdf_pdf(wo, w), from, to)
        }
    }
}

/// The densities that connection (s, t) changes: of its endpoints and their predecessors when
/// sampled from the other side (area measure; solid angle at infinity). `sampled` replaces y0
/// (s = 1, t ≥ 2: the fresh emitter sample) or z0 (t = 1: the camera vertex of the connection).
#[derive(Clone, Copy, Debug)]
pub struct Endpoints<'a> {
    /// y_{s-1} (None for s = 0).
    pub qs: Option<&'a Vertex>,
    /// z_{t-1}.
    pub pt: &'a Vertex,
    /// Density of z_{t-1} sampled from the light side.
    pub pt_rev: f32,
    /// Density of z_{t-2} sampled from the light side (through z_{t-1}); 0 for t = 1.
    pub pt_minus_rev: f32,
    /// Density of y_{s-1} sampled from the camera side; 0 for s = 0.
    pub qs_rev: f32,
    /// Density of y_{s-2} sampled from the camera side (through y_{s-1}); 0 for s < 2.
    pub qs_minus_rev: f32,
}

impl<'a> Endpoints<'a> {
    /// The endpoints of (s, t) on the subpaths.
    pub fn of(
        scene: &Scene,
        light: &'a [Vertex],
        camera: &'a [Vertex],
        s: usize,
        t: usize,
        sampled: &'a Vertex,
    ) -> Endpoints<'a> {
        let qs = match s {
            0 => None,
            1 if t > 1 => Some(sampled),
            _ => Some(&light[s - 1]),
        };
        let pt = if t == 1 { sampled } else { &camera[t - 1] };
        let qs_minus = (s > 1).then(|| &light[s - 2]);
        let pt_minus = (t > 1).then(|| &camera[t - 2]);
        let pt_rev = match qs {
            Some(q) => pdf(scene, qs_minus, q, pt),
            None => pdf_emitter_origin(scene, pt),
        };
        let pt_minus_rev = pt_minus.map_or(0.0, |pm| match qs {
            Some(q) => pdf(scene, Some(q), pt, pm),
            None => pdf_emit(scene, pt, pm),
        });
        let qs_rev = qs.map_or(0.0, |q| pdf(scene, pt_minus, pt, q));
        let qs_minus_rev = match (qs, qs_minus) {
            (Some(q), Some(qm)) => pdf(scene, Some(pt), q, qm),
            _ => 0.0,
        };
        Endpoints {
            qs,
            pt,
            pt_rev,
            pt_minus_rev,
            qs_rev,
            qs_minus_rev,
        }
    }
}

/// The power-heuristic weight of strategy (s, t). `sampled` replaces y0 (s = 1, t ≥ 2: the fresh
/// emitter sample) or z0 (t = 1: the camera vertex of the connection).
pub fn mis_weight(
    scene: &Scene,
    light: &[Vertex],
    camera: &[Vertex],
    s: usize,
    t: usize,
    sampled: &Vertex,
) -> f32 {
    let Endpoints {
        qs,
        pt_rev,
        pt_minus_rev,
        qs_rev,
        qs_minus_rev,
        ..
    } = Endpoints::of(scene, light, camera, s, t, sampled);
    let ratio = |rev: f32, fwd: f32| {
        let fwd = remap_delta(fwd);
        if fwd > 0.0 {
            remap_delta(rev) / fwd
        } else {
            0.0
        }
    };
    // The connection's endpoints scatter through their non-delta lobes.
    let camera_delta = |i: usize| i + 1 < t && camera[i].delta;
    let light_delta = |i: usize| i + 1 < s && light[i].delta;

    let mut sum = 0.0f32;
    // Strategies with fewer camera vertices: z_i sampled from the light side instead (i ≥ 1:
    // t = 0 is impossible); those that would connect at a delta vertex cannot happen.
    let mut r = 1.0f32;
    for i in (1..t).rev() {
        let rev = if i == t - 1 {
            pt_rev
        } else if i == t - 2 {
            pt_minus_rev
        } else {
            camera[i].pdf_rev
        };
        r *= ratio(rev, camera[i].pdf_fwd);
        if !camera_delta(i) && !camera_delta(i - 1) {
            sum += r * r;
        }
    }
    // Strategies with fewer light vertices, down to s = 0.
    let mut r = 1.0f32;
    for i in (0..s).rev() {
        let (rev, fwd) = if i == s - 1 {
            (qs_rev, qs.expect("s ≥ 1").pdf_fwd)
        } else if i == s - 2 {
            (qs_minus_rev, light[i].pdf_fwd)
        } else {
            (light[i].pdf_rev, light[i].pdf_fwd)
        };
        r *= ratio(rev, fwd);
        // (s = 0 for a punctual light: its reverse density is 0, and so is r.)
        let before_delta = i > 0 && light_delta(i - 1);
        if !light_delta(i) && !before_delta {
            sum += r * r;
        }
    }
    1.0 / (1.0 + sum)
}

/// After sampling `s` at the subpath's last vertex (reached from `wo`): marks a delta sample,
/// and stores the density of that vertex sampling the one before it (from the new direction).
fn store_reverse(out: &mut [Vertex], s: &Sample, wo: Vec3) {
    let n = out.len();
    let (head, tail) = out.split_at_mut(n - 1);
    let (v, prev) = (&mut tail[0], &mut head[n - 2]);
    v.delta = s.delta;
    // No direction finds a punctual light, not even a delta lobe's (`to_area` gives 0 too).
    prev.pdf_rev = if prev.is_delta_light() {
        0.0
    } else if s.delta {
        DELTA
    } else {
        to_area(v.it.bsdf_pdf(s.wi, wo), v, prev)
    };
}

/// The camera subpath z0 … z_n (n ≤ max_depth): the path tracer's walk, keeping its vertices.
/// Returns the rays it cast.
pub fn camera_subpath(
    tracer: &Tracer,
    max_depth: u32,
    px: u32,
    py: u32,
    rng: SampleStream,
    out: &mut Vec<Vertex>,
) -> u64 {
    camera_subpath_watched(tracer, max_depth, (px, py), rng, out, &mut ())
}

/// `camera_subpath`, telling `watch` its walk (`pathwave explain`): the camera ray, each hit
/// or escape, each BSDF sample and each roulette (a subpath finds emitters and samples them
/// in its connections, not on its walk).
pub fn camera_subpath_watched<W: PathWatch>(
    tracer: &Tracer,
    max_depth: u32,
    (px, py): (u32, u32),
    rng: SampleStream,
    out: &mut Vec<Vertex>,
    watch: &mut W,
) -> u64 {
    let scene = tracer.scene;
    let cam = &scene.camera;
    out.clear();
    out.push(Vertex::new(
        Kind::Camera,
        cam.position,
        cam.forward,
        Vec3::ONE,
        1.0,
    ));
    let jitter = rng.get4(path::dims::CAMERA);
    let film = [px as f32 + jitter[0], py as f32 + jitter[1]];
    let mut dir = cam.ray_direction(film[0], film[1]);
    watch.camera(film, dir);
    let mut origin = cam.position;
    let mut pdf_dir = camera_pdf_dir(scene, dir);
    // We · cos / p over the pixel is 1 (box filter), as in `path`.
    let mut beta = Vec3::ONE;
    let mut rr_reference = 1.0; // `radiance_reference`
    let mut rays = 0;
    for depth in 1..=max_depth {
        rays += 1;
        let prev = *out.last().expect("z0");
        let Some(hit) = tracer.intersect(origin, dir) else {
            if scene.emitters.environment.is_some() {
                let pdf_fwd = if prev.delta { DELTA } else { pdf_dir };
                out.push(Vertex::new(Kind::Environment, dir, -dir, beta, pdf_fwd));
            }
            watch.escaped(depth, dir, None);
            break;
        };
        let Some(x) = hit else { break }; // a one-sided back face
        watch.hit(depth, &x);
        beta *= x.transmittance;
        let emitter = scene.emitters.emitter_of_triangle[x.triangle as usize];
        let mut v = Vertex::new(Kind::Surface { emitter }, x.position, x.ng, beta, 0.0);
        v.it = x;
        v.pdf_fwd = if prev.delta {
            DELTA
        } else {
            to_area(pdf_dir, &prev, &v)
        };
        let wo = -dir;
        out.push(v);
        if depth == max_depth {
            break;
        }
        let u = rng.get4(path::dims::emitter(depth));
        let ub = rng.get4(path::dims::bsdf(depth));
        let Some(s) = x.sample_bsdf(wo, [ub[0], ub[1], ub[2]], Mode::Radiance) else {
            break;
        };
        watch.scattered(depth, &s);
        store_reverse(out, &s, wo);
        pdf_dir = s.pdf;
        beta *= s.weight;
        rr_reference = super::radiance_reference(rr_reference, &x, s.wi);
        if depth >= RR_DEPTH {
            if W::WATCHING {
                watch.roulette(depth, super::survival(beta, rr_reference));
            }
            if !roulette(&mut beta, rr_reference, u[3]) {
                break;
            }
        }
        origin = x.offset_towards(tracer, s.wi);
        dir = s.wi;
    }
    rays
}

/// The light subpath y0 … y_n (n < max_depth): the light tracer's walk, keeping its vertices.
/// Returns the rays it cast.
pub fn light_subpath(
    tracer: &Tracer,
    max_depth: u32,
    rng: SampleStream,
    out: &mut Vec<Vertex>,
) -> u64 {
    light_subpath_watched(tracer, max_depth, rng, out, &mut ())
}

/// `light_subpath`, telling `watch` its walk (`pathwave explain`): y0 and its first ray, each
/// hit, each BSDF sample and each roulette (the camera connections are the strategies').
pub fn light_subpath_watched<W: LightWatch>(
    tracer: &Tracer,
    max_depth: u32,
    rng: SampleStream,
    out: &mut Vec<Vertex>,
    watch: &mut W,
) -> u64 {
    let scene = tracer.scene;
    out.clear();
    if scene.emitters.is_empty() {
        return 0;
    }
    let first_ray = light_subpath_origin(tracer, rng, out);
    if W::WATCHING {
        if let Some(y0) = out.first() {
            watch.start(&light_start(y0), first_ray.as_ref());
        }
    }
    let Some(first_ray) = first_ray else {
        return 0;
    };
    let light::Emission {
        mut origin,
        mut dir,
        mut beta,
        mut pdf_dir,
        ..
    } = first_ray;
    let beta0 = beta.max_element();
    let mut rays = 0;
    let mut i = 1u32;
    while i < max_depth {
        rays += 1;
        let Some(Some(y)) = tracer.intersect(origin, dir) else {
            break;
        };
        watch.hit(i, &y);
        beta *= y.transmittance;
        let prev = *out.last().expect("y0");
        let emitter = scene.emitters.emitter_of_triangle[y.triangle as usize];
        let mut v = Vertex::new(Kind::Surface { emitter }, y.position, y.ng, beta, 0.0);
        v.it = y;
        v.pdf_fwd = if prev.is_at_infinity() {
            pdf_emit(scene, &prev, &v)
        } else if prev.delta {
            DELTA
        } else {
            to_area(pdf_dir, &prev, &v)
        };
        let wo = -dir;
        out.push(v);
        if i + 1 >= max_depth {
            break;
        }
        let ub = rng.get4(dims::LIGHT_BASE + light::dims::bsdf(i));
        let Some(s) = y.sample_bsdf(wo, [ub[0], ub[1], ub[3]], Mode::Importance) else {
            break;
        };
        watch.scattered(i, &s);
        store_reverse(out, &s, wo);
        pdf_dir = s.pdf;
        beta *= s.weight;
        if i + 1 >= RR_DEPTH {
            if W::WATCHING {
                watch.roulette(i, super::survival(beta, beta0));
            }
            if !roulette(&mut beta, beta0, ub[2]) {
                break;
            }
        }
        origin = y.offset_towards(tracer, s.wi);
        dir = s.wi;
        i += 1;
    }
    rays
}

/// Where light subpath vertex `y0` started, as the light tracer's watcher is told.
fn light_start(y0: &Vertex) -> LightStart {
    match y0.kind {
        Kind::Environment => LightStart::Environment {
            to_env: y0.it.position,
            pdf_dir: y0.pdf_fwd,
        },
        Kind::Point { light } | Kind::Directional { light } => LightStart::Punctual {
            light,
            pdf_select: y0.pdf_fwd,
        },
        Kind::Emitter { emitter } => LightStart::Area {
            emitter,
            position: y0.it.position,
            normal: y0.it.ng,
            pdf_area: y0.pdf_fwd,
        },
        Kind::Camera | Kind::Surface { .. } => unreachable!("y0 is a light"),
    }
}

/// y0, chosen as the light tracer chooses it and pushed onto `out`, and the first ray from it;
/// None when that ray carries nothing (y0 may be pushed all the same).
fn light_subpath_origin(
    tracer: &Tracer,
    rng: SampleStream,
    out: &mut Vec<Vertex>,
) -> Option<light::Emission> {
    let scene = tracer.scene;
    let u = rng.get4(dims::LIGHT_BASE + light::dims::EMITTER);
    let ud = rng.get4(dims::LIGHT_BASE + light::dims::EMISSION_DIR);
    match scene.sample_emitter(emitter_u(u)) {
        EmitterSample::Area {
            emitter,
            position,
            normal,
            uv,
            pdf_area,
        } => {
            let mut y0 = Vertex::new(
                Kind::Emitter { emitter },
                position,
                normal,
                Vec3::splat(1.0 / pdf_area),
                pdf_area,
            );
            y0.it.triangle = scene.emitters.triangles[emitter as usize].triangle;
            y0.it.uv = uv;
            out.push(y0);
            light::emit(
                tracer,
                emitter,
                position,
                normal,
                uv,
                pdf_area,
                u[3],
                [ud[0], ud[1]],
            )
        }
        EmitterSample::Punctual { light, pdf_select } => {
            out.push(punctual_vertex(scene, light, pdf_select));
            light::emit_punctual(scene, light, pdf_select, [ud[0], ud[1]])
        }
        EmitterSample::Environment { pdf_select } => {
            let e = light::emit_environment(scene, pdf_select, [u[0], u[1]], [ud[0], ud[1]])?;
            out.push(Vertex::new(
                Kind::Environment,
                e.to_env,
                -e.to_env,
                Vec3::splat(1.0 / e.pdf_dir),
                e.pdf_dir,
            ));
            Some(e.ray)
        }
    }
}

/// One evaluated strategy: its unweighted contribution f/p to `pixel` and its MIS weight.
#[derive(Clone, Copy, Debug)]
pub struct Contribution {
    /// Light subpath vertices the strategy uses.
    pub s: u32,
    /// Camera subpath vertices the strategy uses.
    pub t: u32,
    /// The pixel it adds to: the camera subpath's own, or for t = 1 where y_{s-1} projects.
    pub pixel: (u32, u32),
    /// The unweighted contribution f/p (linear RGB).
    pub value: Vec3,
    /// Its MIS weight (power heuristic over the strategies that could make the path).
    pub weight: f32,
    /// A vertex merge (`vcm`) rather than a connection: then s light vertices y0 … y_{s-1}
    /// and t camera vertices z0 … z_{t-1} make a path of s + t − 2 segments (y_{s-1} merged
    /// into z_{t-1}).
    pub merge: bool,
}

/// Strategy (s, t) of the subpaths; `None` when it contributes nothing. Returns the rays cast too.
/// `own` is the pixel of the camera subpath; `rng` the sample's stream (s = 1 draws its emitter
/// sample at z_{t-1} from `path::dims::emitter`, as next-event estimation does).
pub fn connect(
    tracer: &Tracer,
    light: &[Vertex],
    camera: &[Vertex],
    s: usize,
    t: usize,
    own: (u32, u32),
    rng: SampleStream,
) -> (Option<Contribution>, u64) {
    let weigh = |s, t, sampled: &Vertex| mis_weight(tracer.scene, light, camera, s, t, sampled);
    connect_weighted(tracer, light, camera, (s, t), own, rng, &weigh)
}

/// A strategy's MIS weight from (s, t) and the vertex `sampled` that replaces y0 or z0 (as
/// `mis_weight` takes it).
pub type Weigh<'a> = dyn Fn(usize, usize, &Vertex) -> f32 + 'a;

/// `connect` with the weights of `weigh` (vertex connection and merging weighs the same
/// connections against its merges too).
pub fn connect_weighted(
    tracer: &Tracer,
    light: &[Vertex],
    camera: &[Vertex],
    (s, t): (usize, usize),
    own: (u32, u32),
    rng: SampleStream,
    weigh: &Weigh,
) -> (Option<Contribution>, u64) {
    let strategy = Strategy {
        tracer,
        light,
        camera,
        s,
        t,
        weigh,
    };
    if s == 0 {
        return (strategy.camera_found_emitter(own), 0);
    }
    if t == 1 {
        return strategy.seen_by_camera();
    }
    let pt = &camera[t - 1];
    // z_{t-1} must scatter through a non-delta lobe to take a connection.
    if !matches!(pt.kind, Kind::Surface { .. }) || pt.it.is_delta() {
        return (None, 0);
    }
    let (wo_z, _) = direction(pt, &camera[t - 2]);
    if s == 1 {
        strategy.next_event(pt, wo_z, own, rng)
    } else {
        strategy.shadow_ray(pt, wo_z, own)
    }
}

/// Strategy (s, t) of one sample's subpaths, as `connect` evaluates it.
struct Strategy<'a> {
    tracer: &'a Tracer<'a>,
    light: &'a [Vertex],
    camera: &'a [Vertex],
    s: usize,
    t: usize,
    weigh: &'a Weigh<'a>,
}

impl Strategy<'_> {
    /// The strategy's unweighted `value` for `pixel` with its MIS weight (`sampled` as
    /// `mis_weight` takes it).
    fn contribution(&self, pixel: (u32, u32), value: Vec3, sampled: &Vertex) -> Contribution {
        let weight = (self.weigh)(self.s, self.t, sampled);
        Contribution {
            s: self.s as u32,
            t: self.t as u32,
            pixel,
            value,
            weight,
            merge: false,
        }
    }

    /// s = 0: the camera subpath's last vertex is the emitter (or the environment).
    fn camera_found_emitter(&self, own: (u32, u32)) -> Option<Contribution> {
        let scene = self.tracer.scene;
        let pt = &self.camera[self.t - 1];
        let le = match (pt.kind, pt.emitter()) {
            (Kind::Environment, _) => scene
                .emitters
                .environment
                .as_ref()
                .expect("env")
                .radiance_from(pt.it.position),
            (_, Some(e)) => {
                let (w, _) = direction(pt, &self.camera[self.t - 2]);
                scene.emitted(e, pt.it.ng, w, pt.it.uv)
            }
            _ => return None,
        };
        if le == Vec3::ZERO {
            return None;
        }
        Some(self.contribution(own, pt.beta * le, pt))
    }

    /// t = 1: y_{s-1} seen by the pinhole: We · (what arrives at the camera), splatted where it
    /// projects.
    fn seen_by_camera(&self) -> (Option<Contribution>, u64) {
        let cam = &self.tracer.scene.camera;
        let qs = &self.light[self.s - 1];
        if qs.is_delta_light() {
            return (None, 0); // the pinhole cannot see a punctual light
        }
        let z0 = Vertex::new(Kind::Camera, cam.position, cam.forward, Vec3::ONE, 1.0);
        if qs.is_environment() {
            self.environment_seen_by_camera(qs, &z0)
        } else {
            self.point_seen_by_camera(qs, &z0)
        }
    }

    /// t = 1 with y0 at the environment: the camera looks along its direction.
    fn environment_seen_by_camera(&self, qs: &Vertex, z0: &Vertex) -> (Option<Contribution>, u64) {
        let tracer = self.tracer;
        let cam = &tracer.scene.camera;
        let to_env = qs.it.position;
        let Some((px, py, cos_c)) = cam.project(cam.position + to_env) else {
            return (None, 0);
        };
        if !tracer.escapes(cam.position, to_env) {
            return (None, 1);
        }
        let env = tracer.scene.emitters.environment.as_ref().expect("env");
        let value = env.radiance_from(to_env) * cam.importance(cos_c) * cos_c * qs.beta;
        (Some(self.contribution((px, py), value, z0)), 1)
    }

    /// t = 1 with y_{s-1} on a surface or an area emitter, joined to the pinhole by a shadow ray.
    fn point_seen_by_camera(&self, qs: &Vertex, z0: &Vertex) -> (Option<Contribution>, u64) {
        let tracer = self.tracer;
        let scene = tracer.scene;
        let cam = &scene.camera;
        let Some((px, py, cos_c)) = cam.project(qs.it.position) else {
            return (None, 0);
        };
        let to_cam = cam.position - qs.it.position;
        let d2 = to_cam.length_squared();
        let wc = to_cam / d2.sqrt();
        let (f, cos_q, side) = match qs.kind {
            Kind::Emitter { emitter } => {
                let n = qs.it.ng;
                let side = if n.dot(wc) > 0.0 { n } else { -n };
                (
                    scene.emitted(emitter, n, wc, qs.it.uv),
                    n.dot(wc).abs(),
                    side,
                )
            }
            _ => {
                // Adjoint BSDF: fs · |wo·ns| |wc·ng| / (|wo·ng| |wc·ns|); times |wc·ns| from G.
                let (wo, _) = direction(qs, &self.light[self.s - 2]);
                let y = &qs.it;
                if y.is_delta() {
                    return (None, 0);
                }
                let cos = wo.dot(y.ns).abs() * wc.dot(y.ng).abs() / wo.dot(y.ng).abs();
                let side = if wc.dot(y.ng) > 0.0 { y.ng } else { -y.ng };
                (y.bsdf(wo, wc, Mode::Importance), cos, side)
            }
        };
        if f == Vec3::ZERO {
            return (None, 0);
        }
        if !tracer.visible(tracer.offset(qs.it.position, side), cam.position) {
            return (None, 1);
        }
        let g = cos_q * cos_c / d2;
        let value = qs.beta * f * g * cam.importance(cos_c);
        (Some(self.contribution((px, py), value, z0)), 1)
    }

    /// s = 1: next-event estimation, a fresh emitter sample y connected to z_{t-1} (reached
    /// from `wo_z`) in place of y0.
    fn next_event(
        &self,
        pt: &Vertex,
        wo_z: Vec3,
        own: (u32, u32),
        rng: SampleStream,
    ) -> (Option<Contribution>, u64) {
        let u = rng.get4(path::dims::emitter(self.t as u32 - 1));
        let (c, rays) = path::connect_emitter(self.tracer, &pt.it, wo_z, emitter_u(u));
        let Some(c) = c else { return (None, rays) };
        let sampled = emitter_sample_vertex(self.tracer.scene, c.point, c.pdf_emitter);
        (
            Some(self.contribution(own, pt.beta * c.value, &sampled)),
            rays,
        )
    }

    /// s, t ≥ 2: y_{s-1} and z_{t-1} (reached from `wo_z`) joined by a shadow ray.
    fn shadow_ray(&self, pt: &Vertex, wo_z: Vec3, own: (u32, u32)) -> (Option<Contribution>, u64) {
        let tracer = self.tracer;
        let z = &pt.it;
        let qs = &self.light[self.s - 1];
        let y = &qs.it;
        if y.is_delta() {
            return (None, 0);
        }
        let d = y.position - z.position;
        let d2 = d.length_squared();
        let w = d / d2.sqrt(); // z → y
        let (wo_y, _) = direction(qs, &self.light[self.s - 2]);
        let fs_z = z.bsdf(wo_z, w, Mode::Radiance);
        let fs_y = y.bsdf(wo_y, -w, Mode::Importance);
        let cos_z = w.dot(z.ns).abs();
        if fs_z == Vec3::ZERO || fs_y == Vec3::ZERO || d2 <= 0.0 {
            return (None, 0);
        }
        // The light side in importance mode: adjoint correction times |w·ns| from G.
        let cos_y = wo_y.dot(y.ns).abs() * w.dot(y.ng).abs() / wo_y.dot(y.ng).abs();
        if !tracer.visible(z.offset_towards(tracer, w), y.offset_towards(tracer, -w)) {
            return (None, 1);
        }
        let g = cos_z * cos_y / d2;
        let value = qs.beta * fs_y * g * fs_z * pt.beta * tracer.transmittance_between(z, y);
        (Some(self.contribution(own, value, pt)), 1)
    }
}

/// The light vertex of next-event estimation's emitter sample `point`, drawn with density
/// `pdf_emitter`: what y0 would have been.
pub fn emitter_sample_vertex(scene: &Scene, point: path::EmitterPoint, pdf_emitter: f32) -> Vertex {
    let beta = Vec3::splat(1.0 / pdf_emitter);
    match point {
        path::EmitterPoint::Area {
            emitter,
            position,
            normal,
        } => Vertex::new(
            Kind::Emitter { emitter },
            position,
            normal,
            beta,
            pdf_emitter,
        ),
        path::EmitterPoint::Environment { dir } => {
            Vertex::new(Kind::Environment, dir, -dir, beta, pdf_emitter)
        }
        path::EmitterPoint::Punctual { light } => punctual_vertex(scene, light, pdf_emitter),
    }
}

/// Receives the strategies of each sample.
pub trait StrategyTarget {
    /// Takes one evaluated strategy of the sample.
    fn add(&mut self, c: &Contribution);
}

pub use crate::integrator::{strategy_count, strategy_index};

/// Scratch space for one thread's samples.
#[derive(Default)]
pub struct Subpaths {
    /// The camera subpath z0 z1 … of the sample last traced.
    pub camera: Vec<Vertex>,
    /// The light subpath y0 y1 … of the sample last traced.
    pub light: Vec<Vertex>,
}

/// One bdpt sample of pixel (px, py): both subpaths and every strategy; returns the rays cast.
pub fn sample_pixel(
    tracer: &Tracer,
    max_depth: u32,
    px: u32,
    py: u32,
    streams: Streams,
    paths: &mut Subpaths,
    target: &mut impl StrategyTarget,
) -> u64 {
    let rng = streams.camera;
    let mut rays = camera_subpath(tracer, max_depth, px, py, rng, &mut paths.camera);
    rays += light_subpath(tracer, max_depth, streams.light, &mut paths.light);
    let (camera, light) = (&paths.camera, &paths.light);
    for t in 1..=camera.len() {
        for s in 0..=light.len() {
            let k = s + t - 1;
            if k == 0 || k as u64 > max_depth as u64 {
                continue;
            }
            let (c, r) = connect(tracer, light, camera, s, t, (px, py), rng);
            rays += r;
            if let Some(c) = c {
                target.add(&c);
            }
        }
    }
    rays
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::build_for_scene as build_bvh;

    #[test]
    fn strategy_indices_are_dense() {
        let d = 6;
        let mut seen = vec![false; strategy_count(d)];
        for k in 1..=d {
            for s in 0..=k {
                let i = strategy_index(s, k + 1 - s);
                assert!(!seen[i]);
                seen[i] = true;
            }
        }
        assert!(seen.iter().all(|&x| x));
    }

    /// The stored densities of sampled subpaths equal the density functions the weights use:
    /// each vertex's pdf_fwd is what its sampler drew it with, so `pdf`, `pdf_emit` and
    /// `pdf_emitter_origin` must reproduce it (this catches a density that is merely
    /// consistent, which the weights' sum to 1 cannot).
    fn check_densities_on(scene: &Scene, file: &str) {
        let bvh = build_bvh(scene);
        let tracer = Tracer::new(scene, &bvh);
        // Not exact: the stored densities use the sampled direction, from the offset origin,
        // which matters on short segments, and more in a narrow glossy lobe, whose density
        // changes fast with the direction (within 1% there: at most 0.2% off measured); a wrong
        // density is wrong everywhere.
        let lambertian =
            (0..scene.triangle_count() as u32).all(|t| scene.material_of(t).is_lambertian());
        let tolerance = if lambertian { 1e-3 } else { 1e-2 };
        let (mut checked, mut off) = (0u32, Vec::new());
        let mut check = |what: &str, stored: f32, recomputed: f32| {
            if stored == DELTA {
                return;
            }
            checked += 1;
            if (stored - recomputed).abs() > tolerance * stored.abs().max(recomputed.abs()) {
                off.push(format!("{what}: stored {stored}, recomputed {recomputed}"));
            }
        };
        let (mut camera, mut light) = (Vec::new(), Vec::new());
        for i in 0..4000u32 {
            let rng = SampleStream::new(i % 1024, i / 1024, 5);
            camera_subpath(&tracer, 6, i % 32, (i / 32) % 32, rng, &mut camera);
            light_subpath(&tracer, 6, rng, &mut light);
            for (i, w) in camera.windows(2).enumerate() {
                let before = i.checked_sub(1).map(|j| &camera[j]);
                check(
                    "camera pdf_fwd",
                    w[1].pdf_fwd,
                    pdf(scene, before, &w[0], &w[1]),
                );
            }
            for w in camera.windows(3) {
                check(
                    "camera pdf_rev",
                    w[0].pdf_rev,
                    pdf(scene, Some(&w[2]), &w[1], &w[0]),
                );
            }
            if let Some(y0) = light.first() {
                check("y0 pdf_fwd", y0.pdf_fwd, pdf_emitter_origin(scene, y0));
            }
            for (i, w) in light.windows(2).enumerate() {
                let before = i.checked_sub(1).map(|j| &light[j]);
                check(
                    "light pdf_fwd",
                    w[1].pdf_fwd,
                    pdf(scene, before, &w[0], &w[1]),
                );
            }
            for w in light.windows(3) {
                check(
                    "light pdf_rev",
                    w[0].pdf_rev,
                    pdf(scene, Some(&w[2]), &w[1], &w[0]),
                );
            }
        }
        assert!(checked > 5000, "{file}: only {checked} densities");
        assert!(
            off.len() as f64 <= 0.01 * checked as f64,
            "{file}: {} of {checked} densities disagree, e.g. {:?}",
            off.len(),
            &off[..off.len().min(5)]
        );
    }

    /// The densities of the whole path x0 … xk under strategy s, computed directly as the product
    /// of each vertex's density from its own side (not by the ratio sweep).
    fn path_pdf(scene: &Scene, x: &[Vertex], s: usize) -> f64 {
        let k = x.len() - 1;
        let t = k + 1 - s;
        let mut p = 1.0f64;
        // Camera side: x1 … x_{t-1}, each sampled from its predecessor.
        for i in 1..t {
            let before = i.checked_sub(2).map(|j| &x[j]);
            p *= pdf(scene, before, &x[i - 1], &x[i]) as f64;
        }
        // Light side: x_k is y0, then x_{k-1} … x_t.
        if s >= 1 {
            p *= pdf_emitter_origin(scene, &x[k]) as f64;
        }
        for j in 1..s {
            let (from, to) = (&x[k - j + 1], &x[k - j]);
            // y0 emits; later light vertices scatter.
            let p_j = if j == 1 {
                pdf_emit(scene, from, to)
            } else {
                pdf(scene, Some(&x[k - j + 2]), from, to)
            };
            p *= p_j as f64;
        }
        p
    }

    #[test]
    fn mis_weights_equal_the_direct_power_heuristic_and_densities_match_the_samplers() {
        // Full paths from camera subpaths that found an emitter, split every possible way.
        // Cornell (one-sided area emitters), a model lit by the environment only, and the lamp
        // scene with its materials made double-sided (so its emitter is).
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = tempfile::tempdir().unwrap();
        let text = std::fs::read_to_string(root.join("scenes/lamp.gltf")).unwrap();
        let mut lamp: serde_json::Value = serde_json::from_str(&text).unwrap();
        for m in lamp["materials"].as_array_mut().unwrap() {
            m["doubleSided"] = true.into();
        }
        let two_sided = dir.path().join("lamp_two_sided.gltf");
        std::fs::write(&two_sided, lamp.to_string()).unwrap();
        // And the material scene: rough metal, plastics, rough glass (transmission, whose
        // densities from the far side the reverse sweep asks for) and a normal-mapped wall.
        for file in [
            root.join("scenes/cornell.gltf"),
            root.join("tests/data/models/Box/glTF-Binary/Box.glb"),
            two_sided,
            root.join("tests/data/scenes/materials.gltf"),
        ] {
            check_weights_on(&file);
        }
    }

    fn check_weights_on(path: &std::path::Path) {
        let file = path.display();
        let scene = Scene::load_sized(path, 32, 32).unwrap();
        check_densities_on(&scene, &file.to_string());
        let bvh = build_bvh(&scene);
        let tracer = Tracer::new(&scene, &bvh);
        let mut checked = 0;
        let mut camera = Vec::new();
        for i in 0..80_000u32 {
            let rng = SampleStream::new(i % 1024, i / 1024, 77);
            camera_subpath(&tracer, 6, i % 32, (i / 32) % 32, rng, &mut camera);
            let Some(last) = camera.last() else { continue };
            if (last.emitter().is_none() && !last.is_environment()) || camera.len() < 3 {
                continue;
            }
            // The same path as a sequence of vertices x0 … xk, with xk re-labelled as y0.
            let x = camera.clone();
            let k = x.len() - 1;
            let direct: Vec<f64> = (0..=k).map(|s| path_pdf(&scene, &x, s)).collect();
            let norm: f64 = direct.iter().map(|p| p * p).sum();
            let mut sum = 0.0f64;
            // Split: light subpath y_j = x_{k-j}, camera subpath x0 … x_{t-1}, each vertex with
            // its densities from both sides (the paths here scatter through no delta lobe, so
            // every strategy makes them).
            let splits = crate::reference::split::connections(&scene, &x);
            assert_eq!(splits.len(), k + 1, "{file}, path {i}: a strategy missing");
            for c in splits {
                let w = mis_weight(&scene, &c.light, &c.camera, c.s, c.t, c.sampled()) as f64;
                let exact = direct[c.s] * direct[c.s] / norm;
                let s = c.s;
                assert!(
                    (w - exact).abs() < 1e-3 * exact.max(1e-3),
                    "{file}, path {i}, k = {k}, s = {s}: sweep {w} vs direct {exact}"
                );
                sum += w;
            }
            assert!((sum - 1.0).abs() < 1e-4, "path {i}: weights sum to {sum}");
            checked += 1;
        }
        assert!(
            checked > 200,
            "{file}: only {checked} paths reached an emitter"
        );
    }
}
