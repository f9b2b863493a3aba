//! The probe's other side: each case's output beside what the Rust function gives for its input,
//! one `Comparison` per number.

use super::cases::{Case, Pair, MATERIALS};
use super::{Comparison, ACOS_ERROR, ATAN2_ERROR, SEED};
use crate::bsdf::{Bsdf, Mode};
use crate::integrator::emitter_u;
use crate::reference::bdpt::{self, Kind, Vertex};
use crate::reference::{path, Interaction, Tracer};
use crate::sampling::SampleStream;
use crate::scene::punctual::PunctualLight;
use crate::scene::{EmitterSample, Environment, Scene};
use glam::Vec3;

impl Case {
    /// This case's comparisons, from its output rows `out`.
    pub(super) fn compare(
        &self,
        tracer: &Tracer,
        pairs: &[Pair],
        out: &[[f32; 4]],
        to: &mut Vec<Comparison>,
    ) {
        let scene = tracer.scene;
        match *self {
            Case::Bsdf {
                material,
                wo,
                wi,
                u,
                mode,
            } => {
                let input = format!("{} wo {wo} wi {wi} u {u:?} {mode:?}", MATERIALS[material].0);
                compare_bsdf(
                    &MATERIALS[material].1,
                    (wo, wi, u, mode),
                    out,
                    &mut Out::new(to, input),
                );
            }
            Case::Environment { d, u } => {
                let env = scene.emitters.environment.as_ref().expect("an environment");
                compare_environment(env, d, u, out, &mut Out::new(to, format!("d {d} u {u:?}")));
            }
            Case::EmitterSample { u } => {
                compare_emitter_sample(scene, u, out, &mut Out::new(to, format!("u {u:?}")))
            }
            Case::EmitterSelect { entry } => compare_emitter_select(
                scene,
                entry,
                out,
                &mut Out::new(to, format!("entry {entry}")),
            ),
            Case::Light { light, w, u } => {
                let l = &scene.emitters.punctual[light as usize];
                let input = format!("light {light} ({:?}) w {w} u {u:?}", l.kind);
                compare_light(l, w, u, out, &mut Out::new(to, input));
            }
            Case::Sobol {
                index,
                shuffle,
                scramble,
            } => {
                let input = format!("index {index:#x} shuffle {shuffle:#x} scramble {scramble:x?}");
                let columns = crate::sampling::sobol::columns();
                let v =
                    crate::sampling::sobol::shuffled_scrambled4(&columns, index, shuffle, scramble);
                let function = "sobol::shuffled_scrambled4 / sobol_shuffled_scrambled4";
                compare_bits(function, v, out, &mut Out::new(to, input));
            }
            Case::Stream {
                sampler,
                light,
                index,
                k,
                group,
            } => {
                let input = format!(
                    "{} (2^{} samples, {}x{}, seed {:#x}) {} {index} sample {k} group {group}",
                    sampler.kind.name(),
                    sampler.log2_budget,
                    sampler.width,
                    sampler.height,
                    sampler.seed,
                    if light { "light path" } else { "pixel" }
                );
                let stream = match light {
                    true => sampler.light(index, k),
                    false => sampler.camera(index, k),
                };
                let function = "SampleStream::bits4 / stream_bits4";
                compare_bits(function, stream.bits4(group), out, &mut Out::new(to, input));
            }
            Case::Strategy { slot, s, t } => {
                let p = &pairs[slot];
                let input = format!(
                    "strategy s {s} t {t} of pixel {} sample {} (slot {slot}; camera {:?}; light {:?})",
                    p.pixel,
                    p.sample,
                    kinds(&p.camera),
                    kinds(&p.light)
                );
                compare_strategy(tracer, p, (s, t), out, &mut Out::new(to, input));
            }
        }
    }
}

/// The kinds of a subpath's vertices, for the messages.
fn kinds(path: &[Vertex]) -> Vec<&'static str> {
    path.iter()
        .map(|v| match v.kind {
            Kind::Camera => "camera",
            Kind::Surface { .. } if v.delta => "surface (left by a delta lobe)",
            Kind::Surface { .. } => "surface",
            Kind::Emitter { .. } => "emitter",
            Kind::Environment => "environment",
            Kind::Point { .. } => "point light",
            Kind::Directional { .. } => "directional light",
        })
        .collect()
}

/// How much the environment's radiance changes within `ACOS_ERROR` of direction `d` in θ and
/// `ATAN2_ERROR` in φ: the most a lookup can be off when the device computes those more
/// coarsely than the CPU (bilinear in the map, so the extremes lie at the corners and edges of
/// that patch). Zero for a constant environment.
fn environment_slack(env: &Environment, d: Vec3) -> Vec3 {
    if env.map.is_none() {
        return Vec3::ZERO;
    }
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let phi = d.x.atan2(-d.z);
    let at = |t: f32, p: f32| Vec3::new(t.sin() * p.sin(), t.cos(), -t.sin() * p.cos());
    let here = env.radiance_from(d);
    let (dt, dp) = (ACOS_ERROR, ATAN2_ERROR);
    let mut slack = Vec3::ZERO;
    for (a, b) in [
        (1.0, 0.0),
        (-1.0, 0.0),
        (0.0, 1.0),
        (0.0, -1.0),
        (1.0, 1.0),
        (-1.0, -1.0),
        (1.0, -1.0),
        (-1.0, 1.0),
    ] {
        let there = env.radiance_from(at(theta + a * dt, phi + b * dp));
        slack = slack.max((there - here).abs());
    }
    slack
}

/// Collects one case's comparisons under its input.
struct Out<'a> {
    to: &'a mut Vec<Comparison>,
    input: String,
}

impl<'a> Out<'a> {
    fn new(to: &'a mut Vec<Comparison>, input: String) -> Out<'a> {
        Out { to, input }
    }

    fn one(&mut self, function: &'static str, quantity: &str, rust: f32, gpu: f32) {
        self.with_slack(function, quantity, rust, gpu, 0.0);
    }

    fn with_slack(
        &mut self,
        function: &'static str,
        quantity: &str,
        rust: f32,
        gpu: f32,
        slack: f32,
    ) {
        self.to.push(Comparison {
            function,
            input: self.input.clone(),
            quantity: quantity.to_string(),
            rust,
            gpu,
            slack,
        });
    }

    /// The xyz of `gpu` against `rust`.
    fn vec(&mut self, function: &'static str, quantity: &str, rust: Vec3, gpu: [f32; 4]) {
        self.vec_with_slack(function, quantity, rust, gpu, Vec3::ZERO);
    }

    fn vec_with_slack(
        &mut self,
        function: &'static str,
        quantity: &str,
        rust: Vec3,
        gpu: [f32; 4],
        slack: Vec3,
    ) {
        for k in 0..3 {
            self.with_slack(
                function,
                &format!("{quantity}[{k}]"),
                rust[k],
                gpu[k],
                slack[k],
            );
        }
    }

    /// A yes or no, as 1 or 0.
    fn flag(&mut self, function: &'static str, quantity: &str, rust: bool, gpu: bool) {
        self.one(function, quantity, rust as u32 as f32, gpu as u32 as f32);
    }
}

/// The probe's flags word: bit 0 valid, bit 1 delta.
fn flags(word: f32) -> (bool, bool) {
    let bits = word.to_bits();
    (bits & 1 != 0, bits & 2 != 0)
}

fn compare_bsdf(
    b: &Bsdf,
    (wo, wi, u, mode): (Vec3, Vec3, [f32; 3], Mode),
    out: &[[f32; 4]],
    o: &mut Out,
) {
    o.vec(
        "Bsdf::eval / bsdf_local_eval",
        "f",
        b.eval(wo, wi, mode),
        out[0],
    );
    o.one(
        "Bsdf::pdf / bsdf_local_pdf",
        "pdf",
        b.pdf(wo, wi),
        out[0][3],
    );
    const SAMPLE: &str = "Bsdf::sample / bsdf_local_sample";
    let (valid, delta) = flags(out[2][3]);
    let s = b.sample(wo, u, mode);
    o.flag(SAMPLE, "valid", s.is_some(), valid);
    if let (Some(s), true) = (s, valid) {
        o.vec(SAMPLE, "wi", s.wi, out[1]);
        o.one(SAMPLE, "pdf", s.pdf, out[1][3]);
        o.vec(SAMPLE, "weight", s.weight, out[2]);
        o.flag(SAMPLE, "delta", s.delta, delta);
    }
}

fn compare_environment(env: &Environment, d: Vec3, u: [f32; 2], out: &[[f32; 4]], o: &mut Out) {
    o.vec_with_slack(
        "Environment::radiance_from / env_radiance_from",
        "radiance",
        env.radiance_from(d),
        out[0],
        environment_slack(env, d),
    );
    o.one("Environment::pdf / env_pdf", "pdf", env.pdf(d), out[0][3]);
    const SAMPLE: &str = "Environment::sample / env_sample";
    let (dir, pdf) = env.sample(u);
    o.vec(SAMPLE, "dir", dir, out[1]);
    o.one(SAMPLE, "pdf", pdf, out[1][3]);
}

fn compare_light(l: &PunctualLight, w: Vec3, u: [f32; 2], out: &[[f32; 4]], o: &mut Out) {
    o.vec(
        "PunctualLight::intensity_towards / light_intensity_towards",
        "intensity",
        l.intensity_towards(w),
        out[0],
    );
    o.one(
        "PunctualLight::emission_pdf / light_emission_pdf",
        "pdf",
        l.emission_pdf(w),
        out[0][3],
    );
    const SAMPLE: &str = "PunctualLight::sample_emission / light_sample_emission";
    let (dir, pdf) = l.sample_emission(u);
    o.vec(SAMPLE, "dir", dir, out[1]);
    o.one(SAMPLE, "pdf", pdf, out[1][3]);
}

fn compare_emitter_sample(scene: &Scene, u: [f32; 3], out: &[[f32; 4]], o: &mut Out) {
    const SAMPLE: &str = "Emitters::sample / sample_emitter";
    let em = &scene.emitters;
    let areas = em.triangles.len() as u32;
    let (entry, pdf) = match scene.sample_emitter(u) {
        EmitterSample::Area {
            emitter,
            position,
            normal,
            pdf_area,
            ..
        } => {
            o.vec(SAMPLE, "position", position, out[1]);
            o.vec(SAMPLE, "normal", normal, out[2]);
            (emitter, pdf_area)
        }
        EmitterSample::Punctual { light, pdf_select } => (areas + light, pdf_select),
        EmitterSample::Environment { pdf_select } => (areas + em.punctual.len() as u32, pdf_select),
    };
    o.one(SAMPLE, "entry", entry as f32, out[0][0].to_bits() as f32);
    o.one(SAMPLE, "pdf", pdf, out[0][1]);
}

/// The point's 32 bits per dimension, as two 16-bit halves (exact in f32, and a difference of
/// one in either is past the tolerance), so that the comparison is bit for bit.
/// Four words the GPU wrote as 16-bit halves (`probe_out_bits`) against the CPU's.
fn compare_bits(function: &'static str, v: [u32; 4], out: &[[f32; 4]], o: &mut Out) {
    for (d, bits) in v.iter().enumerate() {
        let (row, lane) = (d / 2, 2 * (d % 2));
        o.one(
            function,
            &format!("u[{d}] >> 16"),
            (bits >> 16) as f32,
            out[row][lane],
        );
        o.one(
            function,
            &format!("u[{d}] & 0xffff"),
            (bits & 0xffff) as f32,
            out[row][lane + 1],
        );
    }
}

fn compare_emitter_select(scene: &Scene, entry: u32, out: &[[f32; 4]], o: &mut Out) {
    let em = &scene.emitters;
    let areas = em.triangles.len() as u32;
    let select = out[0][0];
    if entry < areas {
        let p = em.pdf_select(entry);
        o.one("Emitters::pdf_select / Emitter.pdf_select", "p", p, select);
        let area_pdf = p / em.triangles[entry as usize].area;
        o.one(
            "Emitters::pdf_select / area / emitter_area_pdf",
            "pdf",
            area_pdf,
            out[0][1],
        );
    } else if entry < areas + em.punctual.len() as u32 {
        let p = em.pdf_select_punctual(entry - areas);
        o.one(
            "Emitters::pdf_select_punctual / PunctualLight.position.w",
            "p",
            p,
            select,
        );
    } else {
        let p = em.pdf_select_environment();
        o.one(
            "Emitters::pdf_select_environment / params.env_radiance.w",
            "p",
            p,
            select,
        );
    }
}

/// Strategy (s, t) of pair `p`: the CPU's `bdpt::connect` (which traces the shadow ray) against
/// the WGSL's connection (which leaves it to a later stage) and its MIS weight; where the CPU's
/// connection is blocked, the weight alone against `bdpt::mis_weight` (but for s = 1, whose
/// emitter sample only `connect` draws).
fn compare_strategy(
    tracer: &Tracer,
    p: &Pair,
    (s, t): (usize, usize),
    out: &[[f32; 4]],
    o: &mut Out,
) {
    const WEIGHT: &str = "bdpt::mis_weight / mis_weight";
    let connect = match (s, t) {
        (0, _) => "bdpt::connect / connect_s0",
        (_, 1) => "bdpt::connect / connect_t1",
        (1, _) => "bdpt::connect / connect_s1",
        _ => "bdpt::connect / connect_st",
    };
    let scene = tracer.scene;
    let width = scene.camera.width;
    let rng = SampleStream::new(p.pixel, p.sample, SEED);
    let own = (p.pixel % width, p.pixel / width);
    let (c, _) = bdpt::connect(tracer, &p.light, &p.camera, s, t, own, rng);
    let (valid, _) = flags(out[0][1]);
    match c {
        Some(c) => {
            o.flag(connect, "valid", true, valid);
            if valid {
                o.one(WEIGHT, "weight", c.weight, out[0][0]);
                let slack = value_slack(tracer, p, (s, t), c.value);
                o.vec_with_slack(connect, "value", c.value, out[1], slack);
                let pixel = c.pixel.1 * width + c.pixel.0;
                o.one(connect, "pixel", pixel as f32, out[0][2].to_bits() as f32);
            }
        }
        None if valid && s != 1 => {
            let cam = &scene.camera;
            let z0 = Vertex {
                kind: Kind::Camera,
                it: Interaction::at(cam.position, cam.forward),
                beta: Vec3::ONE,
                pdf_fwd: 1.0,
                pdf_rev: 0.0,
                delta: false,
            };
            let sampled = if t == 1 { &z0 } else { &p.camera[t - 1] };
            let w = bdpt::mis_weight(scene, &p.light, &p.camera, s, t, sampled);
            o.one(
                WEIGHT,
                "weight (connection blocked on the CPU)",
                w,
                out[0][0],
            );
        }
        None => {}
    }
}

/// `environment_slack` carried into a strategy's `value` where it has the environment's
/// radiance as a factor: s = 0 ending there, t = 1 from a light subpath that starts there, or
/// s = 1 with an environment sample (whose direction `path::connect_emitter` draws again).
fn value_slack(tracer: &Tracer, p: &Pair, (s, t): (usize, usize), value: Vec3) -> Vec3 {
    let Some(env) = tracer.scene.emitters.environment.as_ref() else {
        return Vec3::ZERO;
    };
    let seen = |v: &Vertex| (v.kind == Kind::Environment).then_some(v.it.position);
    let d = match (s, t) {
        (0, _) => seen(&p.camera[t - 1]),
        (_, 1) => seen(&p.light[s - 1]),
        (1, _) => {
            let (z, before) = (&p.camera[t - 1].it, p.camera[t - 2].it.position);
            let wo = (before - z.position).normalize();
            let rng = SampleStream::new(p.pixel, p.sample, SEED);
            let u = rng.get4(path::dims::emitter(t as u32 - 1));
            match path::connect_emitter(tracer, z, wo, emitter_u(u)).0 {
                Some(c) => match c.point {
                    path::EmitterPoint::Environment { dir } => Some(dir),
                    _ => None,
                },
                None => None,
            }
        }
        _ => None,
    };
    let Some(d) = d else { return Vec3::ZERO };
    let le = env.radiance_from(d);
    let per_radiance = Vec3::select(le.cmpgt(Vec3::ZERO), value.abs() / le, Vec3::ZERO);
    per_radiance * environment_slack(env, d)
}
