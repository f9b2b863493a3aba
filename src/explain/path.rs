//! Path tracing's sample explained: the tracer's steps (`PathWatch`) kept as they come, then
//! each term it added rebuilt as a path with its factors.

use super::terms::{infinite_vertex, projected, segment, Reached, Term};
use super::{Explanation, PathTerm, Segment, StrategyWeight, Target, Vertex};
use crate::bsdf::{Mode, Sample};
use crate::bvh::Bvh;
use crate::reference::path::{self, EmitterConnection, EmitterPoint};
use crate::reference::watch::{EnvironmentFound, PathWatch};
use crate::reference::{power_heuristic, Interaction, Tracer};
use crate::render::RenderJob;
use crate::scene::Scene;
use glam::Vec3;

/// A term the tracer added, as it was told.
enum Told {
    /// Emission at x_depth, found by BSDF sampling: Le, weight, (p_bsdf, p_emitter).
    Emission(u32, Vec3, f32, Option<(f32, f32)>),
    /// The environment past x_(depth - 1).
    Environment(u32, EnvironmentFound),
    /// Next-event estimation from x_depth.
    NextEvent(u32, EmitterConnection, f32),
}

/// The steps of one sample, and the throughput and sum as the tracer keeps them.
pub(super) struct Watcher {
    film: [f32; 2],
    camera_dir: Vec3,
    /// x1, x2, …: the vertices the camera path found.
    hits: Vec<Interaction>,
    /// The direction that left the environment's ray, where the path escaped.
    escaped: Option<Vec3>,
    /// The BSDF sample leaving x_i, at i - 1.
    scattered: Vec<Sample>,
    /// Russian roulette's q after x_i, (i, q).
    roulette: Vec<(u32, f32)>,
    beta: Vec3,
    pending_q: Option<f32>,
    /// The terms, each with its contribution as the tracer added it.
    told: Vec<(Told, Vec3)>,
    sum: Vec3,
}

impl Watcher {
    pub(super) fn new() -> Watcher {
        Watcher {
            film: [0.0; 2],
            camera_dir: Vec3::ZERO,
            hits: Vec::new(),
            escaped: None,
            scattered: Vec::new(),
            roulette: Vec::new(),
            beta: Vec3::ONE,
            pending_q: None,
            told: Vec::new(),
            sum: Vec3::ZERO,
        }
    }

    /// Where in the pixel the camera ray went.
    pub(super) fn film(&self) -> [f32; 2] {
        self.film
    }

    /// The throughput as the tracer's is when it reaches the next vertex: divided by the q of
    /// the roulette it survived.
    fn arrive(&mut self) {
        if let Some(q) = self.pending_q.take() {
            self.beta /= q;
        }
    }

    fn add(&mut self, told: Told, value: Vec3) {
        self.sum += value;
        self.told.push((told, value));
    }
}

impl PathWatch for Watcher {
    fn camera(&mut self, film: [f32; 2], dir: Vec3) {
        self.film = film;
        self.camera_dir = dir;
    }

    fn hit(&mut self, _depth: u32, x: &Interaction) {
        self.arrive();
        self.beta *= x.transmittance;
        self.hits.push(*x);
    }

    fn escaped(&mut self, depth: u32, dir: Vec3, found: Option<EnvironmentFound>) {
        self.arrive();
        self.escaped = Some(dir);
        if let Some(f) = found {
            let value = self.beta * f.0 * f.1;
            self.add(Told::Environment(depth, f), value);
        }
    }

    fn emission(&mut self, depth: u32, le: Vec3, weight: f32, pdfs: Option<(f32, f32)>) {
        let value = self.beta * le * weight;
        self.add(Told::Emission(depth, le, weight, pdfs), value);
    }

    fn next_event(&mut self, depth: u32, c: &EmitterConnection, weight: f32) {
        let value = self.beta * (c.value * weight);
        self.add(Told::NextEvent(depth, *c, weight), value);
    }

    fn scattered(&mut self, _depth: u32, s: &Sample) {
        self.beta *= s.weight;
        self.scattered.push(*s);
    }

    fn roulette(&mut self, depth: u32, q: f32) {
        self.pending_q = Some(q);
        self.roulette.push((depth, q));
    }
}

/// Replays the sample (`super::explain` checked its place) and explains it.
pub fn explain(scene: &Scene, bvh: &Bvh, job: &RenderJob, target: Target) -> Explanation {
    let tracer = Tracer::new(scene, bvh);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (px, py) = target.pixel;
    let rng = job.sampler(w, h).camera(py * w + px, target.sample);
    let mut watcher = Watcher::new();
    path::sample_pixel_watched(&tracer, job.max_depth, (px, py), rng, &mut watcher);
    let paths = Paths {
        scene,
        watcher: &watcher,
    };
    let paths_built = watcher.told.iter().map(|t| paths.term(t)).collect();
    let (film, sum) = (Some(watcher.film), watcher.sum.to_array());
    Explanation::new(
        job,
        target,
        "path",
        film,
        paths.vertices(),
        paths_built,
        sum,
    )
}

/// The sample's paths, rebuilt from what the watcher kept.
pub(super) struct Paths<'a> {
    pub(super) scene: &'a Scene,
    pub(super) watcher: &'a Watcher,
}

impl Paths<'_> {
    fn x(&self, i: u32) -> String {
        format!("x{i}")
    }

    /// Every vertex: x0, the hits, the environment past them, then the emitter samples.
    fn vertices(&self) -> Vec<Vertex> {
        let mut out = self.camera_vertices();
        for (told, _) in &self.watcher.told {
            if let Told::NextEvent(d, c, _) = told {
                out.push(self.emitter_sample_vertex(format!("y{d}"), c));
            }
        }
        out
    }

    /// x0, the hits and the environment past them.
    pub(super) fn camera_vertices(&self) -> Vec<Vertex> {
        let w = self.watcher;
        let mut out = vec![Vertex {
            name: self.x(0),
            kind: "camera",
            position: self.scene.camera.position.to_array(),
            geometric_normal: None,
            shading_normal: None,
            material: None,
            lobe: None,
        }];
        for (i, x) in w.hits.iter().enumerate() {
            out.push(self.surface_vertex(i as u32 + 1, x));
        }
        if let (Some(dir), true) = (w.escaped, self.scene.emitters.environment.is_some()) {
            out.push(infinite_vertex(self.x(w.hits.len() as u32 + 1), dir));
        }
        out
    }

    fn surface_vertex(&self, i: u32, x: &Interaction) -> Vertex {
        let emits = self.scene.emitters.emitter_of_triangle[x.triangle as usize]
            != crate::scene::emitters::NOT_EMISSIVE;
        let lobe = self.watcher.scattered.get(i as usize - 1).map(|s| {
            match (s.delta, s.wi.dot(x.ng) > 0.0) {
                (false, _) => "scattering",
                (true, true) => "delta reflection",
                (true, false) => "delta transmission",
            }
        });
        Vertex {
            name: self.x(i),
            kind: if emits { "emitter" } else { "surface" },
            position: x.position.to_array(),
            geometric_normal: Some(x.ng.to_array()),
            shading_normal: Some(x.ns.to_array()),
            material: Some(self.scene.material_of(x.triangle).name.clone()),
            lobe,
        }
    }

    /// The emitter sample of connection `c`, named `name`.
    pub(super) fn emitter_sample_vertex(&self, name: String, c: &EmitterConnection) -> Vertex {
        let none = |kind, position: Vec3, normal: Option<Vec3>| Vertex {
            name: name.clone(),
            kind,
            position: position.to_array(),
            geometric_normal: normal.map(|n| n.to_array()),
            shading_normal: None,
            material: None,
            lobe: None,
        };
        match c.point {
            EmitterPoint::Area {
                position, normal, ..
            } => none("emitter", position, Some(normal)),
            EmitterPoint::Punctual { light } => {
                let l = &self.scene.emitters.punctual[light as usize];
                let at = if l.is_directional() {
                    -l.direction
                } else {
                    l.position
                };
                none("punctual", at, None)
            }
            EmitterPoint::Environment { dir } => none("environment", dir, None),
        }
    }

    /// The term `told` as a path with its factors.
    fn term(&self, (told, contribution): &(Told, Vec3)) -> PathTerm {
        // (s, t) in bdpt's notation: the emitter found at x_k is s = 0, t = k + 1; the emitter
        // sample from x_d is s = 1, t = d + 1.
        let (st, ends, w, mis) = match told {
            Told::Emission(k, _, w, pdfs) | Told::Environment(k, (_, w, pdfs)) => {
                ((0, k + 1, false), *k, *w, mis_of(*w, *pdfs, *k, false))
            }
            Told::NextEvent(d, c, w) => (
                (1, d + 1, false),
                *d,
                *w,
                mis_of(*w, Some((c.pdf_bsdf, c.pdf_emitter)), *d + 1, true),
            ),
        };
        let mut t = Term::default();
        self.camera_part(&mut t, ends);
        match told {
            Told::Emission(k, le, ..) => {
                t.f(format!("L_e(x{k} → x{})", k - 1), *le);
            }
            Told::Environment(k, (le, ..)) => {
                t.f(format!("L_e(x{k} → x{})", k - 1), *le);
            }
            Told::NextEvent(d, c, _) => self.next_event_part(&mut t, *d, c, format!("y{d}")),
        }
        t.finish(st, w, mis, *contribution)
    }

    /// x0 … x_m: the camera segments, and each BSDF sample between them (x_m's own, if any,
    /// is the emitter sample's to add).
    pub(super) fn camera_part(&self, t: &mut Term, m: u32) {
        let w = self.watcher;
        let camera = &self.scene.camera;
        let pixels = (camera.width * camera.height) as f32;
        for i in 0..m {
            let hit = w.hits.get(i as usize);
            let to = hit.map_or(Reached::Infinity, |x| Reached::Surface(x.position, x.ng));
            t.vertices.push(self.x(i));
            if i == 0 {
                // The pixel's importance and its ray's density (per pixel: N / (A cos⁴θ) and
                // N / (A cos³θ)), whose ratio with the cosine is 1.
                let cos = w.camera_dir.dot(camera.forward);
                let area = camera.image_plane_area();
                let pdf = pixels / (area * cos * cos * cos);
                t.f("W_e(x0 → x1)".into(), Vec3::splat(pdf / cos));
                let s = segment(
                    (self.x(0), self.x(1)),
                    "camera",
                    "camera",
                    camera.position,
                    cos,
                    pdf,
                    &to,
                );
                t.segment(s);
            } else {
                let x = &w.hits[i as usize - 1];
                let s = &w.scattered[i as usize - 1];
                let wo = if i == 1 {
                    -w.camera_dir
                } else {
                    -w.scattered[i as usize - 2].wi
                };
                let cos = s.wi.dot(x.ns).abs();
                // A delta lobe's f_s without its δ: weight · p / cos.
                let fs = if s.delta {
                    s.weight * s.pdf / cos
                } else {
                    x.bsdf(wo, s.wi, Mode::Radiance)
                };
                t.f(format!("f_s(x{} → x{i} → x{})", i - 1, i + 1), fs);
                let mut seg = segment(
                    (self.x(i), self.x(i + 1)),
                    "camera",
                    "bsdf",
                    x.position,
                    cos,
                    s.pdf,
                    &to,
                );
                seg.delta = s.delta;
                t.segment(seg);
                if let Some(&(_, q)) = w.roulette.iter().find(|(d, _)| *d == i) {
                    t.p(format!("q(x{i}) (roulette)"), q);
                }
            }
            if let Some(x) = hit.filter(|x| x.transmittance != Vec3::ONE) {
                t.f(format!("T(x{i} → x{})", i + 1), x.transmittance);
            }
        }
        t.vertices.push(self.x(m));
    }

    /// The emitter sample `y` (its name) connected to x_d: its segment, f_s, G and L_e, and its
    /// density.
    pub(super) fn next_event_part(&self, t: &mut Term, d: u32, c: &EmitterConnection, y: String) {
        let x = &self.watcher.hits[d as usize - 1];
        let (wi, distance, cos_to, measure) = match c.point {
            EmitterPoint::Area {
                position, normal, ..
            } => {
                let to = position - x.position;
                let d = to.length();
                (to / d, Some(d), normal.dot(to / d).abs(), "area")
            }
            EmitterPoint::Punctual { light } => {
                let l = &self.scene.emitters.punctual[light as usize];
                if l.is_directional() {
                    (-l.direction, None, 1.0, "discrete")
                } else {
                    let to = l.position - x.position;
                    (to.normalize(), Some(to.length()), 1.0, "discrete")
                }
            }
            EmitterPoint::Environment { dir } => (dir, None, 1.0, "solid angle"),
        };
        let cos_from = wi.dot(x.ns).abs();
        let pdf_solid_angle = match (measure, distance) {
            ("area", Some(r)) => c.pdf_emitter * r * r / cos_to.max(f32::MIN_POSITIVE),
            _ => c.pdf_emitter,
        };
        t.vertices.push(y.clone());
        t.f(format!("f_s(x{} → x{d} → {y})", d - 1), c.fs);
        t.f(format!("G(x{d} ↔ {y})"), Vec3::splat(c.g));
        t.f(format!("L_e({y} → x{d})"), c.le);
        t.p(format!("p({y}) ({measure})"), c.pdf_emitter);
        t.segments.push(Segment {
            from: self.x(d),
            to: y,
            subpath: "connection",
            sampled_by: "emitter",
            delta: false,
            pdf_solid_angle,
            pdf_projected: projected(pdf_solid_angle, cos_from),
            cos_from,
            cos_to,
            distance,
            g: c.g,
            pdf_area: c.pdf_emitter,
            measure,
        });
    }
}

/// The strategies that make a path of `k` segments whose last vertex this strategy sampled
/// with weight `w`; `pdfs`: (BSDF sampling's, the emitter sample's) densities there, where
/// both can.
fn mis_of(w: f32, pdfs: Option<(f32, f32)>, k: u32, next_event: bool) -> Vec<StrategyWeight> {
    // bsdf sampling is s = 0, t = k + 1; next-event estimation s = 1, t = k.
    let (this, other) = match next_event {
        true => ((1, k), (0, k + 1)),
        false => ((0, k + 1), (1, k)),
    };
    let Some((bsdf, emitter)) = pdfs else {
        return vec![StrategyWeight::new(this.0, this.1, false, 0.0, w)];
    };
    let (mine, theirs) = if next_event {
        (emitter, bsdf)
    } else {
        (bsdf, emitter)
    };
    vec![
        StrategyWeight::new(this.0, this.1, false, mine, w),
        StrategyWeight::new(
            other.0,
            other.1,
            false,
            theirs,
            power_heuristic(theirs, mine),
        ),
    ]
}
