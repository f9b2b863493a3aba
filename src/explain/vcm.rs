//! Vertex merging's sample explained (`vcm`, `bpm`, `ppm`): the iteration of the sample index is
//! rebuilt (its N_L light subpaths and their grid, as the render draws them), then the pixel's
//! camera subpath is explained as bdpt's is (`super::bdpt`), with its connections to the light
//! subpath of its own index, the t = 1 splats of that light subpath, and every merge at its
//! vertices: light vertex y_{s-1} of some light path within r of camera vertex x_{t-1}, whose
//! estimate divides by π r² N_L. Every path is weighed against every connection and merge of
//! the estimator that makes it (`super::bdpt::techniques`), on the densities the tracer weighed
//! it with (`reference::vcm::densities`): a merge's camera side at x_{t-1}, its light side at
//! y_{s-1}.
//!
//! A merge's light vertices are those of its light path j, named y_i[j] where j is not the
//! pixel's own.

use super::bdpt::{techniques, Subpaths};
use super::light::{LightPaths, Watcher as LightWatcher};
use super::terms::{unsampled, Term};
use super::{Explanation, MergeIteration, PathTerm, Target, Vertex};
use crate::bsdf::Mode;
use crate::bvh::Bvh;
use crate::reference::bdpt::{self, direction, Contribution, StrategyTarget};
use crate::reference::vcm::{
    densities, Counts, Estimator, Iteration, LightPaths as Iterations, Photons, Sample,
};
use crate::reference::Tracer;
use crate::render::RenderJob;
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::PI;

/// The strategies of a sample, as the tracer adds them.
#[derive(Default)]
struct Collect(Vec<Contribution>);

impl StrategyTarget for Collect {
    fn add(&mut self, c: &Contribution) {
        self.0.push(*c);
    }
}

/// Replays the sample's iteration (`super::explain` checked its place) and explains it.
pub fn explain(scene: &Scene, bvh: &Bvh, job: &RenderJob, target: Target) -> Explanation {
    let tracer = Tracer::new(scene, bvh);
    let cam = &scene.camera;
    let (w, pixels) = (cam.width, cam.width * cam.height);
    let (px, py) = target.pixel;
    let index = py * w + px;
    let sampler = job.sampler(w, cam.height);
    let estimator = Estimator::of(job.integrator).expect("a merging integrator");
    let r1 = crate::render::vcm::first_radius(scene, &job.merging);
    let it = Iteration {
        estimator,
        max_depth: job.max_depth,
        radius: job.merging.radius_at(r1, target.sample),
        light_paths: job.merging.light_paths.unwrap_or(pixels).max(1),
        pixels,
    };
    // The iteration's light subpaths and their grid, as the render's light pass draws them.
    let mut all = Iterations::default();
    let mut path = Vec::new();
    for j in 0..it.light_paths {
        let rng = it.light_stream(&sampler, j, target.sample);
        bdpt::light_subpath(&tracer, it.max_depth, rng, &mut path);
        all.push(&path);
    }
    let photons = Photons::build(&all, it.radius);
    let own = index % it.light_paths;
    let explainer = Merging {
        tracer: &tracer,
        it: &it,
        counts: it.counts(),
        sub: Subpaths::trace(
            &tracer,
            it.max_depth,
            (px, py),
            (
                sampler.camera(index, target.sample),
                it.light_stream(&sampler, own, target.sample),
            ),
        ),
        own,
    };
    let (paths, others) = explainer.paths(&all, &photons, (index, target.sample), &sampler);
    let sum = paths
        .iter()
        .filter(|p| p.t >= 2)
        .fold(Vec3::ZERO, |a, p| a + Vec3::from_array(p.contribution));
    let mut vertices = explainer.sub.vertices(&paths);
    for v in others {
        if !vertices.iter().any(|u| u.name == v.name) {
            vertices.push(v);
        }
    }
    let mut e = Explanation::new(
        job,
        target,
        job.integrator.name(),
        Some(explainer.sub.film()),
        vertices,
        paths,
        sum.to_array(),
    );
    e.merging = Some(MergeIteration {
        radius: it.radius,
        light_paths: it.light_paths,
    });
    e
}

/// One camera sample of a merging estimator and its iteration.
struct Merging<'a> {
    tracer: &'a Tracer<'a>,
    it: &'a Iteration,
    counts: Counts,
    /// The camera subpath, and the light subpath it connects to (light path `own`).
    sub: Subpaths<'a>,
    own: u32,
}

impl Merging<'_> {
    fn scene(&self) -> &Scene {
        self.tracer.scene
    }

    /// Every path the sample adds, in the render's order: the splats of its own light path,
    /// the connections, then the merges; and the vertices of the other light paths it merges
    /// with.
    fn paths(
        &self,
        all: &Iterations,
        photons: &Photons,
        (index, sample): (u32, u32),
        sampler: &crate::sampling::Sampler,
    ) -> (Vec<PathTerm>, Vec<Vertex>) {
        let it = self.it;
        let mut out = Vec::new();
        if index == self.own {
            // With N_L = P (the default) light path `index` alone.
            let mut splats = Collect::default();
            let rng = it.light_stream(sampler, self.own, sample);
            crate::reference::vcm::splat_light_path(
                self.tracer,
                it,
                &self.sub.light,
                rng,
                &mut splats,
            );
            out.extend(splats.0.iter().map(|c| self.connection(c)));
        }
        let mut connections = Collect::default();
        let rng = sampler.camera(index, sample);
        let camera_sample = Sample::new(self.tracer, it, &self.sub.camera, self.pixel(index));
        camera_sample.connect(&self.sub.light, rng, &mut connections);
        out.extend(connections.0.iter().map(|c| self.connection(c)));
        let mut merges = Vec::new();
        camera_sample.merge(all, photons, &mut |j, c| merges.push((j, c)));
        let mut others = Vec::new();
        for (j, c) in merges {
            let (term, vertices) = self.merge(all, j, &c, sampler, sample);
            out.push(term);
            others.extend(vertices);
        }
        (out, others)
    }

    fn pixel(&self, index: u32) -> (u32, u32) {
        let w = self.scene().camera.width;
        (index % w, index / w)
    }

    /// Connection `c` as bdpt explains it, with the estimator's weights.
    fn connection(&self, c: &Contribution) -> PathTerm {
        let path = self.sub.densities(c.s as usize, c.t as usize);
        let mis = techniques(&path, &self.counts, self.it.pixels, (c.s, c.t, false));
        self.sub.connection_term(c, mis)
    }

    /// Merge `c` of light path `j`'s vertex y_{s-1} into camera vertex x_{t-1}: the camera
    /// subpath to x_{t-1}, x_{t-1}'s BSDF towards y_{s-2}, light path j to y_{s-1} (its G and
    /// density included), and the kernel 1 / (π r² N_L).
    fn merge(
        &self,
        all: &Iterations,
        j: u32,
        c: &Contribution,
        sampler: &crate::sampling::Sampler,
        sample: u32,
    ) -> (PathTerm, Vec<Vertex>) {
        let (s, t) = (c.s as usize, c.t as usize);
        let light = &all.path(j as usize)[..s];
        let camera = &self.sub.camera[..t];
        let mut term = Term::default();
        self.sub.camera_paths().camera_part(&mut term, c.t - 1);
        let (z, y) = (&camera[t - 1], &light[s - 1]);
        let (wo, _) = direction(z, &camera[t - 2]);
        let (wi, _) = direction(y, &light[s - 2]);
        let tag = |name: String| match j == self.own {
            true => name,
            false => tag_light_names(&name, j),
        };
        let (xn, yn) = (format!("x{}", t - 1), tag(format!("y{}", s - 1)));
        term.f(
            format!("f_s(x{} → {xn} → {})", t - 2, tag(format!("y{}", s - 2))),
            z.it.bsdf(wo, wi, Mode::Radiance),
        );
        let r = self.it.radius;
        term.p(
            "π r² N_L (kernel)".into(),
            PI * r * r * self.it.light_paths as f32,
        );
        term.vertices.push(yn.clone());
        let apart = (y.it.position - z.it.position).length();
        term.segments
            .push(unsampled((yn, xn), "merge", (1.0, 1.0), Some(apart), 1.0));
        // Light path j to y_{s-1}, watched as it is traced again.
        let mut watch = LightWatcher::default();
        let mut again = Vec::new();
        let rng = self.it.light_stream(sampler, j, sample);
        bdpt::light_subpath_watched(self.tracer, self.it.max_depth, rng, &mut again, &mut watch);
        let mut part = Term::default();
        let lights = LightPaths {
            scene: self.scene(),
            watcher: &watch,
        };
        lights.light_part(&mut part, c.s - 1);
        let mut vertices = lights.light_vertices();
        vertices.truncate(s);
        for v in &mut vertices {
            v.name = tag(std::mem::take(&mut v.name));
        }
        let rename = |v: Vec<String>| v.into_iter().rev().map(&tag);
        term.vertices.extend(rename(part.vertices));
        term.segments
            .extend(part.segments.into_iter().rev().map(|mut seg| {
                seg.from = tag(seg.from);
                seg.to = tag(seg.to);
                seg
            }));
        for (all, from) in [
            (&mut term.f_factors, part.f_factors),
            (&mut term.p_factors, part.p_factors),
        ] {
            all.extend(from.into_iter().rev().map(|mut f| {
                f.name = tag(f.name);
                f
            }));
        }
        // The merged path x0 … x_{t-1} y_{s-2} … y0, as the tracer weighs it: the camera
        // side's densities at x_{t-1}, the light side's at y_{s-1}.
        let path = densities::merge(light, camera);
        let mis = techniques(&path, &self.counts, self.it.pixels, (c.s, c.t, true));
        let term = term.finish((c.s, c.t, true), c.weight, mis, c.value * c.weight);
        (term, vertices)
    }
}

/// `text` with every light vertex name y_i written y_i[j]: of light path j.
fn tag_light_names(text: &str, j: u32) -> String {
    let mut out = String::with_capacity(text.len() + 8);
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let starts = chars[i] == 'y'
            && chars.get(i + 1).is_some_and(|c| c.is_ascii_digit())
            && (i == 0 || !chars[i - 1].is_alphanumeric());
        out.push(chars[i]);
        i += 1;
        if starts {
            while i < chars.len() && chars[i].is_ascii_digit() {
                out.push(chars[i]);
                i += 1;
            }
            out.push_str(&format!("[{j}]"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn light_names_are_tagged_with_their_path() {
        assert_eq!(
            super::tag_light_names("f_s(y0 → y12 → x3) by y", 7),
            "f_s(y0[7] → y12[7] → x3) by y"
        );
    }
}
