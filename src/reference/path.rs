//! Path tracing from the camera: BSDF sampling, next-event estimation on emitters, and MIS
//! (power heuristic) between the two; Russian roulette from `RR_DEPTH` segments.
//!
//! A path x0 (camera) x1 … xk (emitter) has k segments; `max_depth` bounds k. A camera sample's
//! estimate sums, at each vertex x_i, the emission it sees (strategy "BSDF sampling reached an
//! emitter") and one emitter sample (strategy "next-event estimation"), each with its MIS weight.

use super::watch::{EnvironmentFound, PathWatch};
use super::{power_heuristic, radiance_reference, roulette, survival, Tracer, RR_DEPTH};
use crate::bsdf::Mode;
use crate::integrator::emitter_u;
use crate::sampling::SampleStream;
use crate::scene::EmitterSample;
use glam::Vec3;

/// Random-number layout of a camera sample (groups of four, `SampleStream::get4`).
pub use crate::integrator::path_dims as dims;

/// Where the previous BSDF sample came from, for the MIS weight of emission it finds.
#[derive(Clone, Copy)]
struct BsdfSampled {
    position: Vec3,
    /// Solid-angle pdf of the sampled direction.
    pdf_dir: f32,
}

/// One camera sample through film position (pixel + jitter); returns its radiance estimate and
/// the number of rays it cast.
pub fn sample_pixel(
    tracer: &Tracer,
    max_depth: u32,
    px: u32,
    py: u32,
    rng: SampleStream,
) -> (Vec3, u64) {
    sample_pixel_watched(tracer, max_depth, (px, py), rng, &mut ())
}

/// `sample_pixel`, telling `watch` each step (`pathwave explain`).
pub fn sample_pixel_watched<W: PathWatch>(
    tracer: &Tracer,
    max_depth: u32,
    (px, py): (u32, u32),
    rng: SampleStream,
    watch: &mut W,
) -> (Vec3, u64) {
    let scene = tracer.scene;
    let camera = &scene.camera;
    let emitters = &scene.emitters;
    let jitter = rng.get4(dims::CAMERA);
    // Pinhole with a box filter: We/p for the camera vertex and direction is 1 per pixel.
    let mut origin = camera.position;
    let film = [px as f32 + jitter[0], py as f32 + jitter[1]];
    let mut dir = camera.ray_direction(film[0], film[1]);
    watch.camera(film, dir);
    let mut beta = Vec3::ONE; // throughput: Π fs · G / p so far
    let mut rr_reference = 1.0; // `radiance_reference`
    let mut radiance = Vec3::ZERO;
    let mut prev: Option<BsdfSampled> = None;
    let mut rays = 0u64;

    // `depth` = number of segments of the path once this ray has hit x_depth.
    for depth in 1..=max_depth {
        rays += 1;
        let Some(hit) = tracer.intersect(origin, dir) else {
            // Left the scene: the environment, if any, is the emitter.
            let found = environment_found(emitters, prev, dir);
            if let Some((le, weight, _)) = found {
                radiance += beta * le * weight;
            }
            watch.escaped(depth, dir, found);
            break;
        };
        let Some(x) = hit else { break }; // a one-sided back face
        watch.hit(depth, &x);
        beta *= x.transmittance;
        let wo = -dir;

        // Strategy 1: the BSDF-sampled ray found an emitter.
        let emitter = emitters.emitter_of_triangle[x.triangle as usize];
        if emitter != crate::scene::emitters::NOT_EMISSIVE {
            let le = scene.emitted(emitter, x.ng, wo, x.uv);
            let pdfs = prev.map(|p| emission_pdfs(emitters, emitter, &x, wo, p));
            let weight = pdfs.map_or(1.0, |(b, l)| power_heuristic(b, l));
            radiance += beta * le * weight;
            watch.emission(depth, le, weight, pdfs);
        }
        if depth == max_depth {
            break;
        }

        // Strategy 2: next-event estimation, an emitter point y connected to x (one more segment);
        // a delta BSDF cannot reach it.
        let u = rng.get4(dims::emitter(depth));
        if !emitters.is_empty() && !x.is_delta() {
            let (c, shadow_rays) = connect_emitter(tracer, &x, wo, emitter_u(u));
            if let Some(c) = c {
                let weight = power_heuristic(c.pdf_emitter, c.pdf_bsdf);
                radiance += beta * (c.value * weight);
                watch.next_event(depth, &c, weight);
            }
            rays += shadow_rays;
        }

        // Extend: sample wi from the BSDF.
        let ub = rng.get4(dims::bsdf(depth));
        let Some(s) = x.sample_bsdf(wo, [ub[0], ub[1], ub[2]], Mode::Radiance) else {
            break; // nothing scatters that way
        };
        watch.scattered(depth, &s);
        beta *= s.weight; // fs · |cos θ| / p_ω
        rr_reference = radiance_reference(rr_reference, &x, s.wi);

        if depth >= RR_DEPTH {
            if W::WATCHING {
                watch.roulette(depth, survival(beta, rr_reference));
            }
            if !roulette(&mut beta, rr_reference, u[3]) {
                break;
            }
        }
        // After a delta lobe, emission found next has no other technique: weight 1.
        prev = (!s.delta).then_some(BsdfSampled {
            position: x.position,
            pdf_dir: s.pdf,
        });
        origin = x.offset_towards(tracer, s.wi);
        dir = s.wi;
    }
    (radiance, rays)
}

/// The environment that a ray leaving the scene along `dir` finds: its radiance, its MIS
/// weight and the two strategies' densities (against emitter sampling, where the BSDF sample
/// `prev` cast the ray).
fn environment_found(
    emitters: &crate::scene::Emitters,
    prev: Option<BsdfSampled>,
    dir: Vec3,
) -> Option<EnvironmentFound> {
    let env = emitters.environment.as_ref()?;
    let pdfs = prev.map(|p| (p.pdf_dir, emitters.pdf_select_environment() * env.pdf(dir)));
    let weight = pdfs.map_or(1.0, |(b, e)| power_heuristic(b, e));
    Some((env.radiance_from(dir), weight, pdfs))
}

/// The densities of BSDF sampling (from `prev`) and of emitter sampling finding point x of
/// area emitter `emitter` (reached from `wo`), both in the area measure at x: p_A = p_ω ·
/// |cos θ_x| / d².
fn emission_pdfs(
    emitters: &crate::scene::Emitters,
    emitter: u32,
    x: &super::Interaction,
    wo: Vec3,
    prev: BsdfSampled,
) -> (f32, f32) {
    let d2 = (x.position - prev.position).length_squared();
    let cos_x = x.ng.dot(wo).abs();
    let pdf_bsdf_area = prev.pdf_dir * cos_x / d2;
    let pdf_light_area = emitters.pdf_select(emitter) / emitters.triangles[emitter as usize].area;
    (pdf_bsdf_area, pdf_light_area)
}

/// Where an emitter sample landed.
#[derive(Clone, Copy, Debug)]
pub enum EmitterPoint {
    /// A point on an area emitter.
    Area {
        /// The area emitter's index (`Emitters::triangles`).
        emitter: u32,
        /// The point (world space).
        position: Vec3,
        /// The triangle's front normal.
        normal: Vec3,
    },
    /// Punctual light `light` (where it is: `Emitters::punctual`).
    Punctual {
        /// The light's index in `Emitters::punctual`.
        light: u32,
    },
    /// A direction towards the environment.
    Environment {
        /// The unit direction from x towards the environment (world space).
        dir: Vec3,
    },
}

/// An emitter sample connected to a surface point x, before any MIS weight.
#[derive(Clone, Copy, Debug)]
pub struct EmitterConnection {
    /// fs · G · Le / p, in the area measure (the solid-angle measure for the environment).
    pub value: Vec3,
    /// Its factors: fs at x towards the sample; G (|cos| at x over the shading normal, times
    /// |cos| at the emitter over d² for an area emitter; the punctual light's 1 / d² is in
    /// `le`; no distance at infinity); and the emitted radiance (a punctual light's intensity
    /// over d², the environment's radiance).
    pub fs: Vec3,
    /// See `fs`.
    pub g: f32,
    /// See `fs`.
    pub le: Vec3,
    /// The density of the emitter sample, in that measure.
    pub pdf_emitter: f32,
    /// The density of BSDF sampling at x finding the same point, in that measure (0 for a
    /// punctual light, which no BSDF sample finds).
    pub pdf_bsdf: f32,
    /// Where the sample landed.
    pub point: EmitterPoint,
}

/// Next-event estimation's emitter sample seen from x (reached from `wo`), when it contributes
/// and is visible; and the shadow rays cast. bdpt's s = 1 strategy uses the same.
pub fn connect_emitter(
    tracer: &Tracer,
    x: &super::Interaction,
    wo: Vec3,
    u: [f32; 3],
) -> (Option<EmitterConnection>, u64) {
    let receiver = Receiver { tracer, x, wo };
    match tracer.scene.sample_emitter(u) {
        EmitterSample::Area {
            emitter,
            position,
            normal,
            uv,
            pdf_area,
        } => receiver.area_emitter(emitter, position, normal, uv, pdf_area),
        EmitterSample::Punctual { light, pdf_select } => receiver.punctual(light, pdf_select),
        EmitterSample::Environment { pdf_select } => receiver.environment(pdf_select, [u[1], u[2]]),
    }
}

/// Surface point x, reached from `wo`, taking an emitter sample.
struct Receiver<'a> {
    tracer: &'a Tracer<'a>,
    x: &'a super::Interaction,
    wo: Vec3,
}

impl Receiver<'_> {
    /// Point y on area emitter `emitter` (front normal `ny`, texture coordinates `uv`), chosen
    /// with density `pdf_area`.
    fn area_emitter(
        &self,
        emitter: u32,
        y: Vec3,
        ny: Vec3,
        uv: crate::scene::TexCoords,
        pdf_area: f32,
    ) -> (Option<EmitterConnection>, u64) {
        let (tracer, x, wo) = (self.tracer, self.x, self.wo);
        let to_y = y - x.position;
        let d2 = to_y.length_squared();
        let wi = to_y / d2.sqrt();
        let fs = x.bsdf(wo, wi, Mode::Radiance);
        let le = tracer.scene.emitted(emitter, ny, -wi, uv);
        let cos_x = wi.dot(x.ns).abs(); // the BSDF's projected-solid-angle cosine
        let cos_y = ny.dot(-wi).abs();
        if fs == Vec3::ZERO || le == Vec3::ZERO || d2 <= 0.0 {
            return (None, 0);
        }
        let g = cos_x * cos_y / d2;
        let from = x.offset_towards(tracer, wi);
        let to = tracer.offset(y, if ny.dot(-wi) > 0.0 { ny } else { -ny });
        if !tracer.visible(from, to) {
            return (None, 1);
        }
        let c = EmitterConnection {
            value: fs * g * le / pdf_area,
            fs,
            g,
            le,
            pdf_emitter: pdf_area,
            pdf_bsdf: x.bsdf_pdf(wo, wi) * cos_y / d2,
            point: EmitterPoint::Area {
                emitter,
                position: y,
                normal: ny,
            },
        };
        (Some(c), 1)
    }

    /// Punctual light `light`, chosen with probability `pdf_select`: a delta emitter, which no
    /// BSDF sample finds (pdf_bsdf = 0, so its MIS weight is 1).
    fn punctual(&self, light: u32, pdf_select: f32) -> (Option<EmitterConnection>, u64) {
        let (tracer, x, wo) = (self.tracer, self.x, self.wo);
        let l = &tracer.scene.emitters.punctual[light as usize];
        let (wi, le, visible) = if l.is_directional() {
            // Irradiance E from −direction; the solid-angle measure's delta cancels.
            (-l.direction, l.intensity, None)
        } else {
            let to_y = l.position - x.position;
            let d2 = to_y.length_squared();
            let wi = to_y / d2.sqrt();
            (wi, l.intensity_towards(-wi) / d2, Some(l.position))
        };
        let fs = x.bsdf(wo, wi, Mode::Radiance);
        let cos_x = wi.dot(x.ns).abs();
        if fs == Vec3::ZERO || le == Vec3::ZERO || !le.is_finite() {
            return (None, 0);
        }
        let from = x.offset_towards(tracer, wi);
        let unoccluded = match visible {
            Some(p) => tracer.visible(from, p),
            None => tracer.escapes(from, wi),
        };
        if !unoccluded {
            return (None, 1);
        }
        let c = EmitterConnection {
            value: fs * cos_x * le / pdf_select,
            fs,
            g: cos_x,
            le,
            pdf_emitter: pdf_select,
            pdf_bsdf: 0.0,
            point: EmitterPoint::Punctual { light },
        };
        (Some(c), 1)
    }

    /// The environment, chosen with probability `pdf_select`: a direction by its sampling
    /// (`u`), in the solid-angle measure (no G at infinity).
    fn environment(&self, pdf_select: f32, u: [f32; 2]) -> (Option<EmitterConnection>, u64) {
        let (tracer, x, wo) = (self.tracer, self.x, self.wo);
        let env = tracer
            .scene
            .emitters
            .environment
            .as_ref()
            .expect("environment sampled");
        let (wi, pdf_env) = env.sample(u);
        let pdf_dir = pdf_select * pdf_env;
        let fs = x.bsdf(wo, wi, Mode::Radiance);
        let cos_x = wi.dot(x.ns).abs();
        let le = env.radiance_from(wi);
        if fs == Vec3::ZERO || le == Vec3::ZERO || pdf_dir <= 0.0 {
            return (None, 0);
        }
        if !tracer.escapes(x.offset_towards(tracer, wi), wi) {
            return (None, 1);
        }
        let c = EmitterConnection {
            value: fs * cos_x * le / pdf_dir,
            fs,
            g: cos_x,
            le,
            pdf_emitter: pdf_dir,
            pdf_bsdf: x.bsdf_pdf(wo, wi),
            point: EmitterPoint::Environment { dir: wi },
        };
        (Some(c), 1)
    }
}
