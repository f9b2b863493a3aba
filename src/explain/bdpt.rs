//! bdpt's sample explained: the pixel's camera subpath x0 x1 … and its light subpath y0 y1 …,
//! watched on their walks (the numbers a render draws), then every strategy (s, t) that added
//! something rebuilt as a path with its factors. Each path is weighed against every strategy
//! that makes it (`techniques`): the path's density under it, p_{s,t}(x̄), and its
//! power-heuristic weight, from the densities the tracer weighed the path with (each vertex's
//! from both sides, as `reference::vcm::densities` gathers them from the subpaths); the
//! weights sum to 1.
//!
//! Names: x_i on the camera subpath, y_j on the light subpath, e_d the fresh emitter sample
//! that next-event estimation (s = 1) connects to x_d. A path is written from the camera,
//! except light tracing's (t = 1), which is written from the light, as light tracing's are.

use super::light::{LightPaths, Watcher as LightWatcher};
use super::path::{Paths, Watcher as CameraWatcher};
use super::terms::{unsampled, Term};
use super::{Explanation, PathTerm, StrategyWeight, Target, Vertex};
use crate::bsdf::Mode;
use crate::bvh::Bvh;
use crate::integrator::emitter_u;
use crate::reference::bdpt::{self, direction, remap_delta, Contribution, Kind};
use crate::reference::path::{self, EmitterConnection};
use crate::reference::vcm::{densities, weight, Counts, Estimator, PathVertex, Technique};
use crate::reference::watch::CameraConnection;
use crate::reference::Tracer;
use crate::render::RenderJob;
use crate::sampling::SampleStream;
use crate::scene::Scene;
use glam::Vec3;

/// One sample's subpaths, as traced and as watched.
pub(super) struct Subpaths<'a> {
    pub(super) tracer: &'a Tracer<'a>,
    /// x0 x1 …
    pub(super) camera: Vec<bdpt::Vertex>,
    /// y0 y1 …
    pub(super) light: Vec<bdpt::Vertex>,
    camera_watch: CameraWatcher,
    light_watch: LightWatcher,
    /// The camera stream, from which next-event estimation draws its emitter samples.
    rng: SampleStream,
}

impl<'a> Subpaths<'a> {
    /// Traces the camera subpath of pixel `pixel` with stream `camera` and the light subpath
    /// with stream `light`, watching both.
    pub(super) fn trace(
        tracer: &'a Tracer<'a>,
        max_depth: u32,
        pixel: (u32, u32),
        (camera_rng, light_rng): (SampleStream, SampleStream),
    ) -> Subpaths<'a> {
        let mut sub = Subpaths {
            tracer,
            camera: Vec::new(),
            light: Vec::new(),
            camera_watch: CameraWatcher::new(),
            light_watch: LightWatcher::default(),
            rng: camera_rng,
        };
        bdpt::camera_subpath_watched(
            tracer,
            max_depth,
            pixel,
            camera_rng,
            &mut sub.camera,
            &mut sub.camera_watch,
        );
        bdpt::light_subpath_watched(
            tracer,
            max_depth,
            light_rng,
            &mut sub.light,
            &mut sub.light_watch,
        );
        sub
    }

    fn scene(&self) -> &'a Scene {
        self.tracer.scene
    }

    pub(super) fn camera_paths(&self) -> Paths<'_> {
        Paths {
            scene: self.scene(),
            watcher: &self.camera_watch,
        }
    }

    fn light_paths(&self) -> LightPaths<'_> {
        LightPaths {
            scene: self.scene(),
            watcher: &self.light_watch,
        }
    }

    /// Where in the pixel the camera ray went.
    pub(super) fn film(&self) -> [f32; 2] {
        self.camera_watch.film()
    }

    /// Next-event estimation's emitter sample from x_{t-1} (t ≥ 2), drawn again from the
    /// numbers the strategy drew it with.
    fn emitter_sample(&self, t: usize) -> Option<EmitterConnection> {
        let pt = &self.camera[t - 1];
        let (wo, _) = direction(pt, &self.camera[t - 2]);
        let u = self.rng.get4(path::dims::emitter(t as u32 - 1));
        path::connect_emitter(self.tracer, &pt.it, wo, emitter_u(u)).0
    }

    /// Every vertex: the camera subpath's, the light subpath's, then the emitter samples of
    /// `paths`.
    pub(super) fn vertices(&self, paths: &[PathTerm]) -> Vec<Vertex> {
        let mut out = self.camera_paths().camera_vertices();
        out.extend(self.light_paths().light_vertices());
        for p in paths.iter().filter(|p| p.s == 1 && p.t >= 2 && !p.merge) {
            if let Some(c) = self.emitter_sample(p.t as usize) {
                let name = format!("e{}", p.t - 1);
                out.push(self.camera_paths().emitter_sample_vertex(name, &c));
            }
        }
        out
    }

    /// The densities of the path of connection (s, t), from both sides, as the tracer weighs
    /// it (`bdpt::mis_weight`, `vcm::densities::connection`).
    pub(super) fn densities(&self, s: usize, t: usize) -> Vec<PathVertex> {
        let scene = self.scene();
        let cam = &scene.camera;
        // The vertex that replaces y0 (next-event estimation's sample) or z0 (t = 1).
        let sampled = match (s, t) {
            (1, 2..) => self
                .emitter_sample(t)
                .map(|c| bdpt::emitter_sample_vertex(scene, c.point, c.pdf_emitter)),
            (_, 1) => Some(bdpt::Vertex::new(
                Kind::Camera,
                cam.position,
                cam.forward,
                Vec3::ONE,
                1.0,
            )),
            _ => None,
        }
        .unwrap_or(self.camera[0]);
        densities::connection(scene, &self.light, &self.camera, s, t, &sampled)
    }

    /// Connection `c` (s, t) as a path with its factors, weighed by `mis` (this strategy
    /// first).
    pub(super) fn connection_term(&self, c: &Contribution, mis: Vec<StrategyWeight>) -> PathTerm {
        let (s, t) = (c.s, c.t);
        let mut term = Term::default();
        if t >= 2 {
            self.camera_paths().camera_part(&mut term, t - 1);
        }
        match (s, t) {
            (0, _) => self.emission_part(&mut term, t as usize),
            (1, _) if t >= 2 => {
                let e = self
                    .emitter_sample(t as usize)
                    .expect("the strategy's sample");
                let name = format!("e{}", t - 1);
                self.camera_paths()
                    .next_event_part(&mut term, t - 1, &e, name);
            }
            (_, 1) => {
                let lights = self.light_paths();
                lights.light_part(&mut term, s - 1);
                lights.camera_part(&mut term, s - 1, &self.camera_connection(c));
                term.splat_pixel = Some([c.pixel.0, c.pixel.1]);
            }
            _ => {
                self.shadow_ray_part(&mut term, s as usize, t as usize);
                let mut light = Term::default();
                self.light_paths().light_part(&mut light, s - 1);
                term.vertices.extend(light.vertices.into_iter().rev());
                term.segments.extend(light.segments.into_iter().rev());
                term.f_factors.extend(light.f_factors.into_iter().rev());
                term.p_factors.extend(light.p_factors.into_iter().rev());
            }
        }
        term.finish((s, t, false), c.weight, mis, c.value * c.weight)
    }

    /// s = 0: the emitter (or the environment) x_{t-1} found, its L_e towards x_{t-2}.
    fn emission_part(&self, term: &mut Term, t: usize) {
        let scene = self.scene();
        let pt = &self.camera[t - 1];
        let le = match (pt.kind, pt.emitter()) {
            (Kind::Environment, _) => scene
                .emitters
                .environment
                .as_ref()
                .map_or(Vec3::ZERO, |env| env.radiance_from(pt.it.position)),
            (_, Some(e)) => {
                let (w, _) = direction(pt, &self.camera[t - 2]);
                scene.emitted(e, pt.it.ng, w, pt.it.uv)
            }
            _ => Vec3::ZERO,
        };
        term.f(format!("L_e(x{} → x{})", t - 1, t - 2), le);
    }

    /// s, t ≥ 2: x_{t-1} and y_{s-1} joined by a shadow ray: both BSDFs (the light side's
    /// adjoint, with its shading-normal correction), G and the transmittance between.
    fn shadow_ray_part(&self, term: &mut Term, s: usize, t: usize) {
        let (z, y) = (&self.camera[t - 1], &self.light[s - 1]);
        let (xn, yn) = (format!("x{}", t - 1), format!("y{}", s - 1));
        let d = y.it.position - z.it.position;
        let distance = d.length();
        let w = d / distance;
        let (wo_z, _) = direction(z, &self.camera[t - 2]);
        let (wo_y, _) = direction(y, &self.light[s - 2]);
        let cos_from = w.dot(z.it.ns).abs();
        let cos_to = w.dot(y.it.ng).abs();
        let g = cos_from * cos_to / (distance * distance);
        let correction = wo_y.dot(y.it.ns).abs() / wo_y.dot(y.it.ng).abs();
        term.f(
            format!("f_s(x{} → {xn} → {yn})", t - 2),
            z.it.bsdf(wo_z, w, Mode::Radiance),
        );
        term.f(format!("G({xn} ↔ {yn})"), Vec3::splat(g));
        term.f(
            format!("f_s(y{} → {yn} → {xn})", s - 2),
            y.it.bsdf(wo_y, -w, Mode::Importance) * correction,
        );
        let transmittance = self.tracer.transmittance_between(&z.it, &y.it);
        if transmittance != Vec3::ONE {
            term.f(format!("T({xn} ↔ {yn})"), transmittance);
        }
        term.vertices.push(yn.clone());
        term.segments.push(unsampled(
            (xn, yn),
            "connection",
            (cos_from, cos_to),
            Some(distance),
            g,
        ));
    }

    /// t = 1: what light tracing's watcher hears of y_{s-1}'s connection to the pinhole.
    fn camera_connection(&self, c: &Contribution) -> CameraConnection {
        let scene = self.scene();
        let cam = &scene.camera;
        let s = c.s as usize;
        let y = &self.light[s - 1];
        let (to_cam, at_infinity) = match y.kind {
            Kind::Environment => (y.it.position, true),
            _ => (cam.position - y.it.position, false),
        };
        // As the tracer computes them (a narrow lobe's f_s changes fast with the direction).
        let distance = (!at_infinity).then(|| to_cam.length_squared().sqrt());
        let wc = to_cam / to_cam.length_squared().sqrt();
        let cos_camera = cam.forward.dot(-wc).abs();
        let (le, fs, cos_vertex) = match y.kind {
            Kind::Environment => (
                scene
                    .emitters
                    .environment
                    .as_ref()
                    .map(|e| e.radiance_from(wc)),
                None,
                1.0,
            ),
            Kind::Emitter { emitter } => (
                Some(scene.emitted(emitter, y.it.ng, wc, y.it.uv)),
                None,
                y.it.ng.dot(wc).abs(),
            ),
            _ => {
                let (wo, _) = direction(y, &self.light[s - 2]);
                let cos = wo.dot(y.it.ns).abs() * wc.dot(y.it.ng).abs() / wo.dot(y.it.ng).abs();
                (None, Some(y.it.bsdf(wo, wc, Mode::Importance)), cos)
            }
        };
        CameraConnection {
            value: c.value,
            pixel: c.pixel,
            le,
            fs,
            cos_vertex,
            cos_camera,
            distance,
            we: cam.importance(cos_camera),
        }
    }
}

/// The density of connection t of `path`: x1 … x_{t-1} from the camera, the rest from the
/// light (a delta lobe's as 1, Russian roulette left out).
fn connection_density(path: &[PathVertex], t: usize) -> f32 {
    let camera = path[1..t].iter().map(|v| v.from_camera);
    let light = path[t..].iter().map(|v| v.from_light);
    camera.chain(light).map(remap_delta).product()
}

/// bdpt's weights as the vertex-merging weights without merges: one light subpath per camera
/// subpath, and no merge radius.
pub(super) const BDPT: Counts = Counts {
    estimator: Estimator::Vcm,
    eta: 0.0,
    light_tracing: 1.0,
};

/// Every technique of `counts` that makes the path x0 … xk of densities `path` (each
/// connection t, and with a merge radius each merge at x_i), with the path's density under it
/// per pixel of the `pixels` and its weight; technique `this` = (s, t, merge) first.
pub(super) fn techniques(
    path: &[PathVertex],
    counts: &Counts,
    pixels: u32,
    this: (u32, u32, bool),
) -> Vec<StrategyWeight> {
    let k = path.len() - 1;
    // The camera's densities are over the image: a pixel's are P times them. Light tracing
    // (t = 1) runs N_L = light_tracing · P light paths, which land anywhere.
    let per_pixel = |t: usize| match t {
        1 => counts.light_tracing * pixels as f32,
        _ => pixels as f32,
    };
    let mut out = Vec::new();
    for t in (1..=k + 1).filter(|&t| counts.connects(path, t)) {
        let w = weight::weight(path, Technique::Connect { t }, counts);
        let p = connection_density(path, t) * per_pixel(t);
        out.push(StrategyWeight::new(
            (k + 1 - t) as u32,
            t as u32,
            false,
            p,
            w,
        ));
    }
    if counts.eta > 0.0 {
        for i in (1..k).filter(|&i| counts.merges_at(path, i)) {
            let w = weight::weight(path, Technique::Merge { i }, counts);
            // x_i sampled from both sides, and found within r by one of N_L light paths.
            let p = connection_density(path, i + 1)
                * remap_delta(path[i].from_light)
                * counts.eta
                * per_pixel(i + 1);
            out.push(StrategyWeight::new(
                (k - i + 1) as u32,
                (i + 1) as u32,
                true,
                p,
                w,
            ));
        }
    }
    this_first(out, this.0, this.1, this.2)
}

/// The strategies of `mis` that can make the path, strategy (s, t) (or its merge) first: one
/// whose density of the path is 0 cannot (a merge's path moves a vertex by up to r, which can
/// put it behind a surface), and the sweep would give it weight 1.
pub(super) fn this_first(
    mut mis: Vec<StrategyWeight>,
    s: u32,
    t: u32,
    merge: bool,
) -> Vec<StrategyWeight> {
    let is_this = |m: &StrategyWeight| (m.s, m.t, m.merge) == (s, t, merge);
    mis.retain(|m| m.pdf > 0.0 || is_this(m));
    if let Some(i) = mis.iter().position(is_this) {
        let this = mis.remove(i);
        mis.insert(0, this);
    }
    mis
}

/// Replays the sample (`super::explain` checked its place) and explains it.
pub fn explain(scene: &Scene, bvh: &Bvh, job: &RenderJob, target: Target) -> Explanation {
    let tracer = Tracer::new(scene, bvh);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (px, py) = target.pixel;
    let streams = job.sampler(w, h).streams(py * w + px, target.sample);
    let sub = Subpaths::trace(
        &tracer,
        job.max_depth,
        (px, py),
        (streams.camera, streams.light),
    );
    let mut paths = Vec::new();
    // The strategies in the tracer's order (`bdpt::sample_pixel`).
    for t in 1..=sub.camera.len() {
        for s in 0..=sub.light.len() {
            let k = s + t - 1;
            if k == 0 || k as u64 > job.max_depth as u64 {
                continue;
            }
            let (c, _) = bdpt::connect(
                &tracer,
                &sub.light,
                &sub.camera,
                s,
                t,
                (px, py),
                streams.camera,
            );
            let Some(c) = c.filter(|c| c.weight > 0.0) else {
                continue;
            };
            let mis = techniques(&sub.densities(s, t), &BDPT, w * h, (c.s, c.t, false));
            paths.push(sub.connection_term(&c, mis));
        }
    }
    // The pixel's own: light tracing's strategies splat where they project.
    let sum = paths
        .iter()
        .filter(|p| p.t >= 2)
        .fold(Vec3::ZERO, |a, p| a + Vec3::from_array(p.contribution));
    let vertices = sub.vertices(&paths);
    Explanation::new(
        job,
        target,
        "bdpt",
        Some(sub.film()),
        vertices,
        paths,
        sum.to_array(),
    )
}
