//! `KHR_lights_punctual` lights: points, spots and directional lights, radiometric (a point or
//! spot light's intensity × colour is its radiant intensity in W/sr, a directional light's the
//! irradiance in W/m² on a surface facing it, as Mitsuba's `point` and `directional`).
//!
//! They are delta emitters: no path hits them, so only next-event estimation, light tracing
//! and bdpt's strategies with light vertices reach them. Light paths start at a point or spot
//! light's position (spot: uniform in its outer cone), and for a directional light on a disk of
//! the scene's radius facing it.

use crate::sampling::warp;
use glam::Vec3;
use std::f32::consts::PI;

/// What kind of punctual light, with the spot cones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PunctualKind {
    /// Emits equally in every direction from `PunctualLight::position`.
    Point,
    /// The glTF spec's smooth falloff between the cones' cosines.
    Spot {
        /// Cosine of the inner cone's half-angle: full intensity inside it.
        cos_inner: f32,
        /// Cosine of the outer cone's half-angle: no emission outside it.
        cos_outer: f32,
    },
    /// Parallel light along `PunctualLight::direction`, from infinity.
    Directional,
}

/// A `KHR_lights_punctual` light placed in the world.
#[derive(Clone, Debug)]
pub struct PunctualLight {
    /// The light's name in the glTF file.
    pub name: String,
    /// Point, spot or directional, with the spot's cones.
    pub kind: PunctualKind,
    /// World position (point, spot).
    pub position: Vec3,
    /// Unit direction the light shines along (spot, directional): its node's −Z.
    pub direction: Vec3,
    /// W/sr (point, spot) or W/m² (directional), RGB.
    pub intensity: Vec3,
}

/// The glTF spec's spot falloff: (cd · scale + offset)², clamped, with cd the cosine to the
/// spot's axis and the cones' difference floored at 0.001.
pub fn spot_falloff(cos_to_axis: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let scale = 1.0 / (cos_inner - cos_outer).max(0.001);
    let a = ((cos_to_axis - cos_outer) * scale).clamp(0.0, 1.0);
    a * a
}

impl PunctualLight {
    /// A delta in direction (at infinity) rather than in position.
    pub fn is_directional(&self) -> bool {
        self.kind == PunctualKind::Directional
    }

    /// Radiant intensity towards unit direction `w` (point and spot lights).
    pub fn intensity_towards(&self, w: Vec3) -> Vec3 {
        match self.kind {
            PunctualKind::Spot {
                cos_inner,
                cos_outer,
            } => self.intensity * spot_falloff(self.direction.dot(w), cos_inner, cos_outer),
            _ => self.intensity,
        }
    }

    /// Φ by the mean of RGB, for choosing among emitters by power; `scene_radius` sizes a
    /// directional light's disk.
    pub fn power(&self, scene_radius: f32) -> f64 {
        let i = super::emitters::weight(self.intensity) as f64;
        let pi = std::f64::consts::PI;
        match self.kind {
            PunctualKind::Point => 4.0 * pi * i,
            // 2π ∫ falloff d(cos θ): 1 inside the inner cone, the square's ⅓ across the edge.
            PunctualKind::Spot {
                cos_inner,
                cos_outer,
            } => {
                let edge = (cos_inner - cos_outer).max(0.0) as f64;
                2.0 * pi * ((1.0 - cos_inner as f64) + edge / 3.0) * i
            }
            PunctualKind::Directional => pi * (scene_radius as f64).powi(2) * i,
        }
    }

    /// An emission direction for a light path from a point or spot light and its density per
    /// solid angle: uniform on the sphere, or uniform in the spot's outer cone.
    pub fn sample_emission(&self, u: [f32; 2]) -> (Vec3, f32) {
        match self.kind {
            PunctualKind::Spot { cos_outer, .. } => {
                let cos = 1.0 - u[0] * (1.0 - cos_outer);
                let sin = (1.0 - cos * cos).max(0.0).sqrt();
                let phi = 2.0 * PI * u[1];
                let local = Vec3::new(sin * phi.cos(), sin * phi.sin(), cos);
                let d = warp::Frame::new(self.direction).to_world(local);
                (d, self.emission_pdf(d))
            }
            _ => (warp::uniform_sphere(u), warp::UNIFORM_SPHERE_PDF),
        }
    }

    /// The density per solid angle of `sample_emission` returning `w`.
    pub fn emission_pdf(&self, w: Vec3) -> f32 {
        match self.kind {
            PunctualKind::Spot { cos_outer, .. } => {
                if self.direction.dot(w) >= cos_outer {
                    1.0 / (2.0 * PI * (1.0 - cos_outer))
                } else {
                    0.0
                }
            }
            _ => warp::UNIFORM_SPHERE_PDF,
        }
    }
}

/// A point on the disk of radius `radius` around `center` facing `towards` (unit): where light
/// paths from a directional light or the environment start, at the disk's distance `radius`
/// before the centre. The density is 1 / (π r²) per unit area.
pub fn disk_origin(center: Vec3, radius: f32, towards: Vec3, u: [f32; 2]) -> Vec3 {
    let frame = warp::Frame::new(towards);
    let disk = warp::concentric_disk(u);
    center + radius * (towards + disk.x * frame.t + disk.y * frame.b)
}
