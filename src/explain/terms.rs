//! What every explained path is built of, whichever tracer made it: segments in the area
//! measure, and a path's factors as they are collected.

use super::{strategy_name, Factor, PathTerm, Segment, StrategyWeight, Vertex};
use glam::Vec3;

/// A vertex as a segment reaches it: a surface, or the environment.
pub enum Reached {
    /// A surface: its position and geometric normal.
    Surface(Vec3, Vec3),
    /// The environment (or a directional light), at infinity.
    Infinity,
}

/// The environment as a vertex: the direction towards it.
pub fn infinite_vertex(name: String, dir: Vec3) -> Vertex {
    Vertex {
        name,
        kind: "environment",
        position: dir.to_array(),
        geometric_normal: None,
        shading_normal: None,
        material: None,
        lobe: None,
    }
}

pub fn projected(pdf: f32, cos: f32) -> f32 {
    if cos > 0.0 {
        pdf / cos
    } else {
        0.0
    }
}

/// The segment `names` = (from, to) from `origin` (|cos| `cos_from` over its shading normal or
/// the camera's axis) sampled by `sampled_by` on `subpath` with solid-angle density `pdf` to
/// `to`, in the area measure.
pub fn segment(
    (from, to_name): (String, String),
    subpath: &'static str,
    sampled_by: &'static str,
    origin: Vec3,
    cos_from: f32,
    pdf: f32,
    to: &Reached,
) -> Segment {
    let pdf_projected = projected(pdf, cos_from);
    // (cos_to, distance, G, the receiver's density, its measure); at infinity the density
    // stays per solid angle and G keeps the sender's cosine alone.
    let (cos_to, distance, g, pdf_area, measure) = match *to {
        Reached::Surface(position, ng) => {
            let d = position - origin;
            let d2 = d.length_squared();
            let cos_to = ng.dot(d / d2.sqrt()).abs();
            let g = cos_from * cos_to / d2;
            (cos_to, Some(d2.sqrt()), g, pdf_projected * g, "area")
        }
        Reached::Infinity => (1.0, None, cos_from, pdf, "solid angle"),
    };
    Segment {
        from,
        to: to_name,
        subpath,
        sampled_by,
        delta: false,
        pdf_solid_angle: pdf,
        pdf_projected,
        cos_from,
        cos_to,
        distance,
        g,
        pdf_area,
        measure,
    }
}

/// A segment that nothing sampled (`kind`: `connection`, a shadow ray or the pinhole's;
/// `merge`): its subpath, sampler and measure, with the cosines at its ends, its length and G.
pub fn unsampled(
    (from, to): (String, String),
    kind: &'static str,
    (cos_from, cos_to): (f32, f32),
    distance: Option<f32>,
    g: f32,
) -> Segment {
    Segment {
        from,
        to,
        subpath: kind,
        sampled_by: kind,
        delta: false,
        pdf_solid_angle: 0.0,
        pdf_projected: 0.0,
        cos_from,
        cos_to,
        distance,
        g,
        pdf_area: 0.0,
        measure: kind,
    }
}

/// A path's parts as they are built.
#[derive(Default)]
pub struct Term {
    pub vertices: Vec<String>,
    pub segments: Vec<Segment>,
    pub f_factors: Vec<Factor>,
    pub p_factors: Vec<Factor>,
    /// Light tracing: the pixel the path splats to.
    pub splat_pixel: Option<[u32; 2]>,
}

impl Term {
    pub fn f(&mut self, name: String, value: Vec3) {
        self.f_factors.push(Factor {
            name,
            value: value.to_array(),
        });
    }

    pub fn p(&mut self, name: String, value: f32) {
        self.p_factors.push(Factor {
            name,
            value: [value; 3],
        });
    }

    /// A camera-path segment: its G into f, its receiver's density into p.
    pub fn segment(&mut self, s: Segment) {
        self.f(format!("G({} ↔ {})", s.from, s.to), Vec3::splat(s.g));
        let measure = if s.measure == "area" { "p_A" } else { "p_ω" };
        self.p(format!("{measure}({})", s.to), s.pdf_area);
        self.segments.push(s);
    }

    /// The path of strategy (s, t) (a merge where `merge`), which the tracer added with weight
    /// `weight` as `contribution`; `mis`: the strategies that make it, this one first.
    pub fn finish(
        self,
        (s, t, merge): (u32, u32, bool),
        weight: f32,
        mis: Vec<StrategyWeight>,
        contribution: Vec3,
    ) -> PathTerm {
        let f = self
            .f_factors
            .iter()
            .fold(Vec3::ONE, |a, x| a * Vec3::from_array(x.value));
        let p = self.p_factors.iter().fold(1.0, |a, x| a * x.value[0]);
        let weights_sum = mis.iter().map(|m| m.weight).sum();
        PathTerm {
            strategy: strategy_name(s, t, merge).to_string(),
            s,
            t,
            merge,
            vertices: self.vertices,
            segments: self.segments,
            f_factors: self.f_factors,
            f: f.to_array(),
            p_factors: self.p_factors,
            p,
            f_over_p: (f / p).to_array(),
            weight,
            mis,
            weights_sum,
            contribution: contribution.to_array(),
            splat_pixel: self.splat_pixel,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The solid angle of triangle abc seen from the origin (Van Oosterom and Strackee 1983).
    fn solid_angle(a: Vec3, b: Vec3, c: Vec3) -> f64 {
        let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c)).abs();
        let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
        2.0 * num.atan2(den)
    }

    #[test]
    fn the_area_density_is_the_solid_angle_density_times_d_omega_over_d_a() {
        // A vertex y on a tilted quad, seen from x: a small square around y subtends a solid
        // angle Ω; Ω / its area is dω/dA, by which the segment converts a density per
        // steradian to one per unit area (cos at y over d²).
        let x = Vec3::new(0.1, -0.2, 0.3);
        let normal = Vec3::new(0.3, 1.0, -0.4).normalize();
        let (u, v) = {
            let u = normal.cross(Vec3::X).normalize();
            (u, normal.cross(u))
        };
        for y in [Vec3::new(0.5, 2.0, -0.7), Vec3::new(-1.5, 0.8, 2.5)] {
            let pdf = 0.37;
            let s = segment(
                ("x".into(), "y".into()),
                "camera",
                "bsdf",
                x,
                0.6,
                pdf,
                &Reached::Surface(y, normal),
            );
            let h = 1e-3;
            let corner = |a: f32, b: f32| y + (u * a + v * b) * h / 2.0 - x;
            let (p, q, r, t) = (
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
            );
            let omega = solid_angle(p, q, r) + solid_angle(p, r, t);
            let d_omega_d_a = omega / (h as f64 * h as f64);
            let conversion = (s.pdf_area / pdf) as f64;
            assert!(
                (conversion / d_omega_d_a - 1.0).abs() < 1e-3,
                "p_A / p_ω = {conversion}, dω/dA = {d_omega_d_a}"
            );
            // And p_A = p⊥ · G, with G's cosine at x taken back out by p⊥.
            assert!((s.pdf_area - s.pdf_projected * s.g).abs() <= 1e-6 * s.pdf_area);
        }
    }
}
