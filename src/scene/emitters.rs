//! The emitter table: emissive triangles, punctual lights and an optional environment, one light
//! set chosen in proportion to power, with positions on triangles uniform by area.

use super::environment::Environment;
use super::punctual::PunctualLight;
use super::{TexCoords, TextureRef};
use crate::sampling::{warp, Distribution1D};
use glam::Vec3;

/// An emissive scene triangle: one area emitter.
#[derive(Clone, Copy, Debug)]
pub struct EmitterTriangle {
    /// Index of the triangle in `Scene::triangles`.
    pub triangle: u32,
    /// Emitted radiance, times `texture` at the point where there is one.
    pub radiance: Vec3,
    /// Texture that multiplies `radiance`, if any.
    pub texture: Option<TextureRef>,
    /// The radiance averaged over the triangle (texture included), for its power.
    pub mean_radiance: Vec3,
    /// Surface area of the triangle (world units²).
    pub area: f32,
    /// Both sides emit; otherwise only the front side (the geometric normal's).
    pub two_sided: bool,
}

/// Every light in the scene, with the power distribution that chooses among them.
#[derive(Clone, Debug, Default)]
pub struct Emitters {
    /// Area emitters, in emitter-index order.
    pub triangles: Vec<EmitterTriangle>,
    /// Punctual (delta) lights.
    pub punctual: Vec<PunctualLight>,
    /// The environment, if the scene has one.
    pub environment: Option<Environment>,
    /// Over `triangles`, then `punctual`, then the environment as the last entry when present.
    pub distribution: Distribution1D,
    /// Centre and radius of the scene's bounding sphere (light paths from directional lights).
    pub scene_center: Vec3,
    /// Radius of the scene's bounding sphere (see `scene_center`).
    pub scene_radius: f32,
    /// Emitter index of each scene triangle, or `NOT_EMISSIVE`.
    pub emitter_of_triangle: Vec<u32>,
}

/// Marks a triangle that emits nothing in `Emitters::emitter_of_triangle`.
pub const NOT_EMISSIVE: u32 = u32::MAX;

/// One sampled emitter point (area measure) or environment direction.
#[derive(Clone, Copy, Debug)]
pub enum EmitterSample {
    /// A point on area emitter `emitter` (its index in `Emitters::triangles`).
    Area {
        /// Index of the emitter in `Emitters::triangles`.
        emitter: u32,
        /// The sampled point, in world space.
        position: Vec3,
        /// Unit geometric normal of the emitting triangle (its front side).
        normal: Vec3,
        /// Texture coordinates at the point.
        uv: TexCoords,
        /// p_A(y): selection probability / area.
        pdf_area: f32,
    },
    /// Punctual light `light` (its index in `Emitters::punctual`).
    Punctual {
        /// Its index in `Emitters::punctual`.
        light: u32,
        /// The probability of choosing it.
        pdf_select: f32,
    },
    /// The environment was chosen; its direction is sampled separately.
    Environment {
        /// p of choosing the environment.
        pdf_select: f32,
    },
}

/// Mean of RGB: the scalar power weight (positive whenever any channel is).
pub fn weight(rgb: Vec3) -> f32 {
    (rgb.x + rgb.y + rgb.z) / 3.0
}

impl Emitters {
    /// Builds the table and its power distribution; `triangle_count` is the scene's triangle
    /// count and `bounds` its bounds (for the bounding sphere).
    pub fn new(
        triangles: Vec<EmitterTriangle>,
        punctual: Vec<PunctualLight>,
        environment: Option<Environment>,
        triangle_count: usize,
        bounds: super::Bounds,
    ) -> Self {
        let scene_center = bounds.center();
        let scene_radius = scene_radius(bounds);
        let mut weights: Vec<f64> = triangles
            .iter()
            .map(|e| {
                // Φ = π · L · area per emitting side.
                let sides = if e.two_sided { 2.0 } else { 1.0 };
                std::f64::consts::PI * weight(e.mean_radiance) as f64 * e.area as f64 * sides
            })
            .collect();
        weights.extend(punctual.iter().map(|l| l.power(scene_radius)));
        if let Some(env) = &environment {
            weights.push(env.power(scene_radius));
        }
        let mut emitter_of_triangle = vec![NOT_EMISSIVE; triangle_count];
        for (i, e) in triangles.iter().enumerate() {
            emitter_of_triangle[e.triangle as usize] = i as u32;
        }
        Emitters {
            distribution: Distribution1D::new(&weights).unwrap_or_default(),
            triangles,
            punctual,
            environment,
            emitter_of_triangle,
            scene_center,
            scene_radius,
        }
    }

    /// Whether the scene has no light with positive power.
    pub fn is_empty(&self) -> bool {
        self.distribution.is_empty()
    }

    /// Probability of choosing punctual light `i`.
    pub fn pdf_select_punctual(&self, i: u32) -> f32 {
        self.distribution.pmf(self.triangles.len() + i as usize)
    }

    /// Probability of choosing the area emitter `i`.
    pub fn pdf_select(&self, i: u32) -> f32 {
        self.distribution.pmf(i as usize)
    }

    /// Probability of choosing the environment (0 without one).
    pub fn pdf_select_environment(&self) -> f32 {
        match self.environment {
            Some(_) => self.distribution.pmf(self.distribution.len() - 1),
            None => 0.0,
        }
    }

    /// Chooses an emitter by power with `u[0]` and a point uniformly on it with `u[1..3]`;
    /// `vertices` gives a triangle's positions, `tex_coords` its texture coordinates at
    /// barycentrics (b1, b2).
    pub fn sample(
        &self,
        u: [f32; 3],
        vertices: impl Fn(u32) -> [Vec3; 3],
        tex_coords: impl Fn(u32, f32, f32) -> TexCoords,
    ) -> EmitterSample {
        let (i, pmf) = self.distribution.sample(u[0]);
        if i >= self.triangles.len() + self.punctual.len() {
            return EmitterSample::Environment { pdf_select: pmf };
        }
        if i >= self.triangles.len() {
            return EmitterSample::Punctual {
                light: (i - self.triangles.len()) as u32,
                pdf_select: pmf,
            };
        }
        let e = &self.triangles[i];
        let [a, b, c] = vertices(e.triangle);
        let (b1, b2) = warp::uniform_triangle([u[1], u[2]]);
        EmitterSample::Area {
            emitter: i as u32,
            position: (1.0 - b1 - b2) * a + b1 * b + b2 * c,
            normal: (b - a).cross(c - a).normalize(),
            // Only a textured emitter reads them (`Scene::emitted`).
            uv: if e.texture.is_some() {
                tex_coords(e.triangle, b1, b2)
            } else {
                [glam::Vec2::ZERO; 2]
            },
            pdf_area: pmf / e.area,
        }
    }

    /// Radiance leaving area emitter `i` towards a direction `w` (unit normal `n`), before its
    /// texture (`Scene::emitted`).
    pub fn radiance(&self, i: u32, n: Vec3, w: Vec3) -> Vec3 {
        let e = &self.triangles[i as usize];
        if e.two_sided || n.dot(w) > 0.0 {
            e.radiance
        } else {
            Vec3::ZERO
        }
    }
}

/// The radius of the sphere around `bounds` (at least 1 mm).
pub fn scene_radius(bounds: super::Bounds) -> f32 {
    (0.5 * bounds.extent().length()).max(1e-3)
}
