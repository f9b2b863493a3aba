//! Light tracing: paths start on the emitters and every vertex is connected to the pinhole
//! camera and splatted onto the film where it projects.
//!
//! A light subpath y0 (emitter) y1 … is sampled with y0 uniform by area on an emitter chosen by
//! power and directions cosine-weighted (emission) or by the BSDF (scattering, in importance mode
//! with Veach's adjoint shading-normal correction). Connecting y_i to the camera makes a path of
//! i + 1 segments; i = 0 is emission seen directly by the camera, so `light` estimates the same
//! image as `path`.
//!
//! Splat normalisation (the classic light-tracer bug; this is its one place): pixel j measures
//! I_j = ∫ W_j L, with W_j = N_pixels · We on the directions through pixel j and We = 1/(A cos⁴θ)
//! the sensor-wide pinhole importance (`Camera::importance`). One light path per pixel sample, so
//! N_paths = spp · N_pixels, and I_j ≈ (1/N_paths) Σ N_pixels · We · (β fs G)/p
//! = (1/spp) Σ We · (β fs G)/p: each connection adds its We-weighted value, and the film is
//! divided by spp once at the end (`splat_scale`).

use super::watch::{CameraConnection, LightStart, LightWatch};
use super::{roulette, survival, Tracer, RR_DEPTH};
use crate::bsdf::Mode;
use crate::integrator::emitter_u;
use crate::sampling::{warp, SampleStream};
use crate::scene::punctual::disk_origin;
use crate::scene::EmitterSample;
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// Random-number layout of a light path (groups of four, `SampleStream::get4`).
pub use crate::integrator::light_dims as dims;

/// The factor that turns the summed splats into pixel values (see the module comment).
pub fn splat_scale(spp: u32) -> f32 {
    1.0 / spp as f32
}

/// Receives a splat: pixel (x, y) and its value.
pub trait SplatTarget {
    /// Adds `value` (linear RGB, before `splat_scale`) to pixel (x, y), row 0 at the top.
    fn splat(&mut self, x: u32, y: u32, value: Vec3);
}

/// The first ray of a light path from area emitter point y0.
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    /// Where the ray starts: y0 offset from the surface towards the emitting side (from
    /// `emit_punctual`: the light's position, or a point on a directional light's disk).
    pub origin: Vec3,
    /// The ray's unit direction.
    pub dir: Vec3,
    /// Le · cos / (p_A(y0) · p_ω(dir)).
    pub beta: Vec3,
    /// p_ω(dir), including the choice of side.
    pub pdf_dir: f32,
    /// What y0 emits along `dir`: radiance (area emitters, the environment), intensity (point
    /// and spot lights) or irradiance (directional lights).
    pub le: Vec3,
}

/// A direction from y0 (on `emitter`, front normal `normal`, texture coordinates `uv`, chosen
/// with density `pdf_area`): cosine-weighted from the front, or from either side of a two-sided
/// emitter (`u_side` picks). bdpt's light subpaths start the same way.
#[allow(clippy::too_many_arguments)]
pub fn emit(
    tracer: &Tracer,
    emitter: u32,
    y0: Vec3,
    normal: Vec3,
    uv: crate::scene::TexCoords,
    pdf_area: f32,
    u_side: f32,
    u_dir: [f32; 2],
) -> Option<Emission> {
    let scene = tracer.scene;
    let two_sided = scene.emitters.triangles[emitter as usize].two_sided;
    let (side, side_pdf) = match (two_sided, u_side < 0.5) {
        (false, _) => (normal, 1.0),
        (true, true) => (normal, 0.5),
        (true, false) => (-normal, 0.5),
    };
    let local = warp::cosine_hemisphere(u_dir);
    let dir = warp::Frame::new(side).to_world(local);
    let pdf_dir = side_pdf * local.z * FRAC_1_PI;
    if pdf_dir <= 0.0 {
        return None;
    }
    let le = scene.emitted(emitter, side, dir, uv);
    Some(Emission {
        origin: tracer.offset(y0, side),
        dir,
        beta: le * local.z / (pdf_area * pdf_dir),
        pdf_dir,
        le,
    })
}

/// A light path's start at punctual light `light` (chosen with probability `pdf_select`): from
/// a point or spot light's position in a sampled direction, or for a directional light along it
/// from a disk that covers the scene (as the environment's: its density 1 / (π r²) per area,
/// and `pdf_dir` 0, a delta). bdpt's light subpaths start the same way.
pub fn emit_punctual(
    scene: &crate::scene::Scene,
    light: u32,
    pdf_select: f32,
    u_dir: [f32; 2],
) -> Option<Emission> {
    let em = &scene.emitters;
    let l = &em.punctual[light as usize];
    if l.is_directional() {
        let r = em.scene_radius;
        let origin = disk_origin(em.scene_center, r, -l.direction, u_dir);
        let pdf_pos = 1.0 / (PI * r * r);
        return Some(Emission {
            origin,
            dir: l.direction,
            beta: l.intensity / (pdf_select * pdf_pos),
            pdf_dir: 0.0,
            le: l.intensity,
        });
    }
    let (dir, pdf_dir) = l.sample_emission(u_dir);
    let i = l.intensity_towards(dir);
    if pdf_dir <= 0.0 || i == Vec3::ZERO {
        return None;
    }
    Some(Emission {
        origin: l.position,
        dir,
        beta: i / (pdf_select * pdf_dir),
        pdf_dir,
        le: i,
    })
}

/// A light path's start at the environment (`emit_environment`).
pub struct EnvironmentEmission {
    /// The unit direction towards the environment that the light arrives from.
    pub to_env: Vec3,
    /// The radiance arriving from `to_env`.
    pub le: Vec3,
    /// The density of `to_env` per solid angle, the choice of the environment included.
    pub pdf_dir: f32,
    /// The ray into the scene, against `to_env`; its `pdf_dir` is 0 (the disk's density is
    /// per area: bdpt's `pdf_emit` gives the first hit its density).
    pub ray: Emission,
}

/// A light path's start at the environment (chosen with probability `pdf_select`): the
/// "vertex" is a direction by the environment's sampling (`u_dir`), and the ray comes from a
/// disk of the scene's radius perpendicular to it (`u_disk`). None where no light arrives. bdpt's
/// light subpaths start the same way.
pub fn emit_environment(
    scene: &crate::scene::Scene,
    pdf_select: f32,
    u_dir: [f32; 2],
    u_disk: [f32; 2],
) -> Option<EnvironmentEmission> {
    let emitters = &scene.emitters;
    let env = emitters.environment.as_ref().expect("environment sampled");
    let (to_env, pdf_env) = env.sample(u_dir);
    let pdf_dir = pdf_select * pdf_env;
    let le = env.radiance_from(to_env);
    if le == Vec3::ZERO || pdf_dir <= 0.0 {
        return None;
    }
    let r = emitters.scene_radius;
    let pdf_pos = 1.0 / (PI * r * r);
    let origin = disk_origin(emitters.scene_center, r, to_env, u_disk);
    Some(EnvironmentEmission {
        to_env,
        le,
        pdf_dir,
        ray: Emission {
            origin,
            dir: -to_env,
            beta: le / (pdf_pos * pdf_dir),
            pdf_dir: 0.0,
            le,
        },
    })
}

/// Traces one light path and splats its camera connections; returns the rays it cast.
pub fn trace_light_path(
    tracer: &Tracer,
    max_depth: u32,
    rng: SampleStream,
    film: &mut impl SplatTarget,
) -> u64 {
    trace_light_path_watched(tracer, max_depth, rng, film, &mut ())
}

/// `trace_light_path`, telling `watch` each step (`pathwave explain`).
pub fn trace_light_path_watched<W: LightWatch>(
    tracer: &Tracer,
    max_depth: u32,
    rng: SampleStream,
    film: &mut impl SplatTarget,
    watch: &mut W,
) -> u64 {
    if tracer.scene.emitters.is_empty() || max_depth == 0 {
        return 0;
    }
    let mut path = LightPath {
        tracer,
        film,
        watch,
        rays: 0,
    };
    // y0 and the first direction, with β = Le · cos / (p_A(y0) · p_ω(dir)).
    let Some(Emission {
        mut origin,
        mut dir,
        mut beta,
        ..
    }) = path.start(rng)
    else {
        return path.rays;
    };

    // Roulette compares the throughput with where it started (β carries Le/p, not just albedos).
    let beta0 = beta.max_element();
    // y_i for i ≥ 1; connecting y_i to the camera gives i + 1 segments.
    let mut i = 1u32;
    while i < max_depth {
        path.rays += 1;
        let Some(Some(y)) = tracer.intersect(origin, dir) else {
            break; // left the scene, or a one-sided back face
        };
        path.watch.hit(i, &y);
        beta *= y.transmittance;
        let wo = -dir; // towards the previous vertex (the light side)
        path.splat_surface_seen(i, &y, wo, beta);
        if i + 1 >= max_depth {
            break; // y_{i+1} would make a path longer than max_depth
        }

        // Extend: β *= adjoint fs · |wi·ns| / p_ω, with the shading-normal correction.
        let ub = rng.get4(dims::bsdf(i));
        let Some(s) = y.sample_bsdf(wo, [ub[0], ub[1], ub[3]], Mode::Importance) else {
            break;
        };
        path.watch.scattered(i, &s);
        beta *= s.weight;

        if i + 1 >= RR_DEPTH {
            if W::WATCHING {
                path.watch.roulette(i, survival(beta, beta0));
            }
            if !roulette(&mut beta, beta0, ub[2]) {
                break;
            }
        }
        origin = y.offset_towards(tracer, s.wi);
        dir = s.wi;
        i += 1;
    }
    path.rays
}

/// A light path being traced: where its camera connections splat, who watches, and the rays
/// it has cast.
struct LightPath<'a, F, W> {
    tracer: &'a Tracer<'a>,
    film: &'a mut F,
    watch: &'a mut W,
    rays: u64,
}

impl<F: SplatTarget, W: LightWatch> LightPath<'_, F, W> {
    /// Chooses y0 (splatting it where the camera sees it) and returns the first ray from it;
    /// None when that ray carries nothing.
    fn start(&mut self, rng: SampleStream) -> Option<Emission> {
        let scene = self.tracer.scene;
        let u = rng.get4(dims::EMITTER);
        let ud = rng.get4(dims::EMISSION_DIR);
        match scene.sample_emitter(emitter_u(u)) {
            EmitterSample::Area {
                emitter,
                position: y0,
                normal,
                uv,
                pdf_area,
            } => {
                let start = LightStart::Area {
                    emitter,
                    position: y0,
                    normal,
                    pdf_area,
                };
                self.splat_emitter_seen(emitter, y0, normal, uv, pdf_area);
                let e = emit(
                    self.tracer,
                    emitter,
                    y0,
                    normal,
                    uv,
                    pdf_area,
                    u[3],
                    [ud[0], ud[1]],
                );
                self.watch.start(&start, e.as_ref());
                e
            }
            EmitterSample::Environment { pdf_select } => {
                let e = emit_environment(scene, pdf_select, [u[0], u[1]], [ud[0], ud[1]])?;
                let start = LightStart::Environment {
                    to_env: e.to_env,
                    pdf_dir: e.pdf_dir,
                };
                self.splat_environment_seen(e.to_env, e.le, e.pdf_dir);
                self.watch.start(&start, Some(&e.ray));
                Some(e.ray)
            }
            // A delta emitter: the camera cannot see it (no s = 1, t = 1), as path tracing cannot.
            EmitterSample::Punctual { light, pdf_select } => {
                let e = emit_punctual(scene, light, pdf_select, [ud[0], ud[1]]);
                self.watch
                    .start(&LightStart::Punctual { light, pdf_select }, e.as_ref());
                e
            }
        }
    }

    /// s = 1, t = 1: y0 on area emitter `emitter` seen directly by the camera;
    /// f = Le · G · We, p = p_A(y0).
    fn splat_emitter_seen(
        &mut self,
        emitter: u32,
        y0: Vec3,
        normal: Vec3,
        uv: crate::scene::TexCoords,
        pdf_area: f32,
    ) {
        let (tracer, camera) = (self.tracer, &self.tracer.scene.camera);
        let to_cam = camera.position - y0;
        let d2 = to_cam.length_squared();
        let w = to_cam / d2.sqrt();
        let le = tracer.scene.emitted(emitter, normal, w, uv);
        if le == Vec3::ZERO {
            return;
        }
        let Some((px, py, cos_c)) = camera.project(y0) else {
            return;
        };
        self.rays += 1;
        let side = if normal.dot(w) > 0.0 { normal } else { -normal };
        if tracer.visible(tracer.offset(y0, side), camera.position) {
            let g = normal.dot(w).abs() * cos_c / d2;
            let we = camera.importance(cos_c);
            let value = le * g * we / pdf_area;
            if W::WATCHING {
                self.watch.splat(
                    0,
                    &CameraConnection {
                        value,
                        pixel: (px, py),
                        le: Some(le),
                        fs: None,
                        cos_vertex: normal.dot(w).abs(),
                        cos_camera: cos_c,
                        distance: Some(d2.sqrt()),
                        we,
                    },
                );
            }
            self.film.splat(px, py, value);
        }
    }

    /// s = 1, t = 1: the camera sees the environment along `to_env` (radiance `le`, sampled
    /// with density `pdf_dir`); f = L · We · cos θ_c per solid angle at the camera.
    fn splat_environment_seen(&mut self, to_env: Vec3, le: Vec3, pdf_dir: f32) {
        let camera = &self.tracer.scene.camera;
        let Some((px, py, cos_c)) = camera.project(camera.position + to_env) else {
            return;
        };
        self.rays += 1;
        if self.tracer.escapes(camera.position, to_env) {
            let we = camera.importance(cos_c);
            let value = le * we * cos_c / pdf_dir;
            if W::WATCHING {
                self.watch.splat(
                    0,
                    &CameraConnection {
                        value,
                        pixel: (px, py),
                        le: Some(le),
                        fs: None,
                        cos_vertex: 1.0,
                        cos_camera: cos_c,
                        distance: None,
                        we,
                    },
                );
            }
            self.film.splat(px, py, value);
        }
    }

    /// s = i + 1, t = 1: surface vertex y_i (reached from `wo`, throughput `beta`) connected to
    /// the camera; a delta BSDF cannot be.
    fn splat_surface_seen(&mut self, i: u32, y: &super::Interaction, wo: Vec3, beta: Vec3) {
        let (tracer, camera) = (self.tracer, &self.tracer.scene.camera);
        let to_cam = camera.position - y.position;
        let d2 = to_cam.length_squared();
        let wc = to_cam / d2.sqrt();
        let fs = if y.is_delta() {
            Vec3::ZERO
        } else {
            y.bsdf(wo, wc, Mode::Importance)
        };
        if fs == Vec3::ZERO {
            return;
        }
        let Some((px, py, cos_c)) = camera.project(y.position) else {
            return;
        };
        self.rays += 1;
        if tracer.visible(y.offset_towards(tracer, wc), camera.position) {
            // Adjoint BSDF: fs · |wo·ns| |wc·ng| / (|wo·ng| |wc·ns|); times |wc·ns| from G.
            let cos_y = wo.dot(y.ns).abs() * wc.dot(y.ng).abs() / wo.dot(y.ng).abs();
            let g = cos_y * cos_c / d2;
            let we = camera.importance(cos_c);
            let value = beta * fs * g * we;
            if W::WATCHING {
                self.watch.splat(
                    i,
                    &CameraConnection {
                        value,
                        pixel: (px, py),
                        le: None,
                        fs: Some(fs),
                        cos_vertex: cos_y,
                        cos_camera: cos_c,
                        distance: Some(d2.sqrt()),
                        we,
                    },
                );
            }
            self.film.splat(px, py, value);
        }
    }
}
