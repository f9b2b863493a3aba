//! Light tracing's sample explained: the light path of the pixel's sample (light path p is
//! sample p / pixels of path index p % pixels), kept step by step (`LightWatch`), then each of
//! its camera connections rebuilt as a path y0 … y_i x0 with its factors, and the pixel it
//! splats to.

use super::terms::{segment, unsampled, Reached, Term};
use super::{Explanation, PathTerm, Segment, StrategyWeight, Target, Vertex};
use crate::bsdf::{Mode, Sample};
use crate::bvh::Bvh;
use crate::reference::light::{self, Emission, SplatTarget};
use crate::reference::watch::{CameraConnection, LightStart, LightWatch};
use crate::reference::{Interaction, Tracer};
use crate::render::RenderJob;
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::PI;

/// The steps of one light path.
#[derive(Default)]
pub(super) struct Watcher {
    start: Option<(LightStart, Option<Emission>)>,
    /// y1, y2, …
    hits: Vec<Interaction>,
    /// The BSDF sample leaving y_i, at i - 1.
    scattered: Vec<Sample>,
    /// Russian roulette's q after y_i, (i, q).
    roulette: Vec<(u32, f32)>,
    /// Each camera connection, (i, connection), in the order the tracer splatted them.
    splats: Vec<(u32, CameraConnection)>,
}

impl LightWatch for Watcher {
    fn start(&mut self, y0: &LightStart, ray: Option<&Emission>) {
        self.start = Some((*y0, ray.copied()));
    }

    fn hit(&mut self, _i: u32, y: &Interaction) {
        self.hits.push(*y);
    }

    fn splat(&mut self, i: u32, c: &CameraConnection) {
        self.splats.push((i, *c));
    }

    fn scattered(&mut self, _i: u32, s: &Sample) {
        self.scattered.push(*s);
    }

    fn roulette(&mut self, i: u32, q: f32) {
        self.roulette.push((i, q));
    }
}

/// The splats go to the watcher alone.
struct NoFilm;

impl SplatTarget for NoFilm {
    fn splat(&mut self, _x: u32, _y: u32, _value: Vec3) {}
}

/// Replays the light path (`super::explain` checked its place) and explains it.
pub fn explain(scene: &Scene, bvh: &Bvh, job: &RenderJob, target: Target) -> Explanation {
    let tracer = Tracer::new(scene, bvh);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (px, py) = target.pixel;
    let rng = job.sampler(w, h).light(py * w + px, target.sample);
    let mut watcher = Watcher::default();
    light::trace_light_path_watched(&tracer, job.max_depth, rng, &mut NoFilm, &mut watcher);
    let paths = LightPaths {
        scene,
        watcher: &watcher,
    };
    let terms: Vec<PathTerm> = watcher.splats.iter().map(|s| paths.term(s)).collect();
    let sum = terms
        .iter()
        .fold(Vec3::ZERO, |a, t| a + Vec3::from_array(t.contribution));
    let vertices = paths.vertices();
    Explanation::new(job, target, "light", None, vertices, terms, sum.to_array())
}

/// The light path's connections, rebuilt from what the watcher kept.
pub(super) struct LightPaths<'a> {
    pub(super) scene: &'a Scene,
    pub(super) watcher: &'a Watcher,
}

fn y(i: u32) -> String {
    format!("y{i}")
}

impl LightPaths<'_> {
    /// y0, the hits, and the camera x0.
    fn vertices(&self) -> Vec<Vertex> {
        let mut out = self.light_vertices();
        let camera = self.scene.camera.position;
        out.push(Vertex {
            name: "x0".into(),
            kind: "camera",
            position: camera.to_array(),
            geometric_normal: None,
            shading_normal: None,
            material: None,
            lobe: None,
        });
        out
    }

    /// y0 and the hits.
    pub(super) fn light_vertices(&self) -> Vec<Vertex> {
        let bare = |name: String, kind, position: Vec3, normal: Option<Vec3>| Vertex {
            name,
            kind,
            position: position.to_array(),
            geometric_normal: normal.map(|n| n.to_array()),
            shading_normal: None,
            material: None,
            lobe: None,
        };
        let mut out = Vec::new();
        match self.watcher.start {
            Some((
                LightStart::Area {
                    position, normal, ..
                },
                _,
            )) => out.push(bare(y(0), "emitter", position, Some(normal))),
            Some((LightStart::Environment { to_env, .. }, _)) => {
                out.push(bare(y(0), "environment", to_env, None))
            }
            Some((LightStart::Punctual { light, .. }, _)) => {
                let l = &self.scene.emitters.punctual[light as usize];
                let at = if l.is_directional() {
                    -l.direction
                } else {
                    l.position
                };
                out.push(bare(y(0), "punctual", at, None))
            }
            None => {}
        }
        for (i, x) in self.watcher.hits.iter().enumerate() {
            let lobe =
                self.watcher
                    .scattered
                    .get(i)
                    .map(|s| match (s.delta, s.wi.dot(x.ng) > 0.0) {
                        (false, _) => "scattering",
                        (true, true) => "delta reflection",
                        (true, false) => "delta transmission",
                    });
            out.push(Vertex {
                name: y(i as u32 + 1),
                kind: "surface",
                position: x.position.to_array(),
                geometric_normal: Some(x.ng.to_array()),
                shading_normal: Some(x.ns.to_array()),
                material: Some(self.scene.material_of(x.triangle).name.clone()),
                lobe,
            });
        }
        out
    }

    /// The connection of y_i to the camera as a path y0 … y_i x0.
    fn term(&self, (i, c): &(u32, CameraConnection)) -> PathTerm {
        let mut t = Term::default();
        self.light_part(&mut t, *i);
        self.camera_part(&mut t, *i, c);
        t.splat_pixel = Some([c.pixel.0, c.pixel.1]);
        // Light tracing's connection from y_i is bdpt's s = i + 1, t = 1, the one strategy.
        let mis = vec![StrategyWeight::new(i + 1, 1, false, 0.0, 1.0)];
        t.finish((i + 1, 1, false), 1.0, mis, c.value)
    }

    /// y0 … y_i: y0's emission and density, and each segment up to y_i with its BSDF sample
    /// (y_i's own, if any, is the connection's to add).
    pub(super) fn light_part(&self, t: &mut Term, i: u32) {
        let (start, ray) = self
            .watcher
            .start
            .expect("a light path that connects started");
        self.start_part(t, &start, ray.as_ref(), i);
        for j in 1..i {
            self.scatter_part(t, j);
        }
    }

    /// y0's emission and density, and for i ≥ 1 the segment to y1.
    fn start_part(&self, t: &mut Term, start: &LightStart, ray: Option<&Emission>, i: u32) {
        t.vertices.push(y(0));
        let (measure, p) = match *start {
            LightStart::Area { pdf_area, .. } => ("p_A", pdf_area),
            LightStart::Environment { pdf_dir, .. } => ("p_ω", pdf_dir),
            LightStart::Punctual { pdf_select, .. } => ("p (a discrete choice)", pdf_select),
        };
        t.p(format!("{measure}(y0)"), p);
        if i == 0 {
            return;
        }
        let e = ray.expect("a light path that reaches y1 has its first ray");
        let y1 = &self.watcher.hits[0];
        t.f("L_e(y0 → y1)".into(), e.le);
        let to = Reached::Surface(y1.position, y1.ng);
        let s = match *start {
            LightStart::Area { normal, .. } => {
                let cos = e.dir.dot(normal).abs();
                segment(
                    (y(0), y(1)),
                    "light",
                    "emission",
                    e.origin,
                    cos,
                    e.pdf_dir,
                    &to,
                )
            }
            // A point or spot light emits per steradian: no cosine at y0.
            LightStart::Punctual { light, .. }
                if !self.scene.emitters.punctual[light as usize].is_directional() =>
            {
                segment(
                    (y(0), y(1)),
                    "light",
                    "emission",
                    e.origin,
                    1.0,
                    e.pdf_dir,
                    &to,
                )
            }
            // From infinity (the environment, a directional light): y1 from a disk across
            // the scene, perpendicular to the light.
            _ => self.disk_segment(y1, e.dir),
        };
        t.segment(s);
        if y1.transmittance != Vec3::ONE {
            t.f("T(y0 → y1)".into(), y1.transmittance);
        }
    }

    /// The segment from infinity to y1 through a disk of the scene's radius: density 1 / (π r²)
    /// per unit of the disk, |cos| at y1 per unit of y1's surface.
    fn disk_segment(&self, y1: &Interaction, dir: Vec3) -> Segment {
        let r = self.scene.emitters.scene_radius;
        let pdf_disk = 1.0 / (PI * r * r);
        let cos_to = y1.ng.dot(dir).abs();
        Segment {
            from: y(0),
            to: y(1),
            subpath: "light",
            sampled_by: "emission (a disk across the scene)",
            delta: false,
            pdf_solid_angle: pdf_disk,
            pdf_projected: pdf_disk,
            cos_from: 1.0,
            cos_to,
            distance: None,
            g: cos_to,
            pdf_area: pdf_disk * cos_to,
            measure: "area",
        }
    }

    /// The BSDF sample (importance mode) leaving y_j for y_(j+1): f_s with the adjoint
    /// shading-normal correction, the segment, and the roulette after y_j.
    fn scatter_part(&self, t: &mut Term, j: u32) {
        let w = self.watcher;
        let x = &w.hits[j as usize - 1];
        let s = &w.scattered[j as usize - 1];
        let wo = -self.arriving(j);
        let cos = s.wi.dot(x.ns).abs();
        let fs = if s.delta {
            s.weight * s.pdf / cos
        } else {
            let correction = wo.dot(x.ns).abs() * s.wi.dot(x.ng).abs() / (wo.dot(x.ng).abs() * cos);
            x.bsdf(wo, s.wi, Mode::Importance) * correction
        };
        t.vertices.push(y(j));
        t.f(format!("f_s(y{} → y{j} → y{})", j - 1, j + 1), fs);
        let next = &w.hits[j as usize];
        let to = Reached::Surface(next.position, next.ng);
        let mut seg = segment(
            (y(j), y(j + 1)),
            "light",
            "bsdf",
            x.position,
            cos,
            s.pdf,
            &to,
        );
        seg.delta = s.delta;
        t.segment(seg);
        if let Some(&(_, q)) = w.roulette.iter().find(|(d, _)| *d == j) {
            t.p(format!("q(y{j}) (roulette)"), q);
        }
        if next.transmittance != Vec3::ONE {
            t.f(format!("T(y{j} → y{})", j + 1), next.transmittance);
        }
    }

    /// The direction the light path arrived at y_j along.
    fn arriving(&self, j: u32) -> Vec3 {
        match j {
            1 => {
                self.watcher
                    .start
                    .and_then(|(_, e)| e)
                    .expect("a first ray")
                    .dir
            }
            _ => self.watcher.scattered[j as usize - 2].wi,
        }
    }

    /// y_i's connection to the camera x0: f_s (a surface vertex) or L_e (y0), G and W_e; the
    /// pinhole is reached by the connection, and has no density of its own.
    pub(super) fn camera_part(&self, t: &mut Term, i: u32, c: &CameraConnection) {
        let camera = self.scene.camera.position;
        if i > 0 {
            t.vertices.push(y(i));
        }
        t.vertices.push("x0".into());
        // |cos| at y_i over its shading normal, where the adjoint correction is folded into
        // f_s as at the other light vertices.
        let cos_ns = match i {
            0 => 0.0,
            _ => {
                let x = &self.watcher.hits[i as usize - 1];
                (camera - x.position).normalize().dot(x.ns).abs()
            }
        };
        let (fs_factor, cos_from) = match c.fs {
            Some(fs) if cos_ns > 0.0 => (Some(fs * (c.cos_vertex / cos_ns)), cos_ns),
            Some(fs) => (Some(fs), c.cos_vertex),
            None => (None, c.cos_vertex),
        };
        if let Some(le) = c.le {
            t.f("L_e(y0 → x0)".into(), le);
        }
        if let Some(fs) = fs_factor {
            t.f(format!("f_s(y{} → y{i} → x0)", i.saturating_sub(1)), fs);
        }
        let g = match c.distance {
            Some(d) => cos_from * c.cos_camera / (d * d),
            None => c.cos_camera,
        };
        t.f(format!("G(y{i} ↔ x0)"), Vec3::splat(g));
        t.f("W_e(x0)".into(), Vec3::splat(c.we));
        t.segments.push(unsampled(
            (y(i), "x0".into()),
            "connection",
            (cos_from, c.cos_camera),
            c.distance,
            g,
        ));
    }
}
