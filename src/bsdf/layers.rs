//! What glTF's material extensions lay over the base BSDF, as the extensions define it:
//!
//! f = coat · f_coat + (1 − coat · F_c(v)) · [f_sheen + s(v, l) · f_base]
//!
//! - `KHR_materials_clearcoat`: a GGX reflection with F0 = 0.04 (η 1.5) and its own roughness;
//!   it attenuates what is below by 1 − coat · F_c with F_c Schlick's at the view's n·v (the
//!   extension's reference takes the view, not the half vector, so a smooth coat over a base
//!   reads exactly F_c + (1 − F_c) · base). A smooth coat is a delta lobe. The coat has a
//!   normal of its own (`clearcoatNormalTexture`), n_c: its n·v, its microfacets and its
//!   mirror are about n_c, and, as the extension's reference weighs the coat's light, its
//!   lobe's cosine is n_c·l rather than the base's n·l.
//! - `KHR_materials_sheen`: the Charlie sheen (`sheen`, its lobe normalised where its albedo
//!   would exceed 1), with the base scaled by s = min(1 − max(sheen) E(v), 1 − max(sheen) E(l))
//!   (E at most 1) so that no energy is made.
//! - `KHR_materials_iridescence`: a thin film that replaces the Fresnel of the base's specular
//!   lobes (`iridescence`), mixed in by its factor.
//!
//! v is the camera side's cosine and l the light side's, so the layered f is not symmetric:
//! importance transport evaluates the adjoint (`crate::bsdf::Mode`).

use super::{fresnel, iridescence, mean, microfacet, sheen};
use crate::sampling::warp::Frame;
use glam::Vec3;

/// The layers over a base BSDF at one point. `Layers::default()` has none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layers {
    /// The clearcoat's weight in [0, 1] (0: none).
    pub coat: f32,
    /// The clearcoat's GGX α = roughness² (0: a smooth, delta coat).
    pub coat_alpha: f32,
    /// The clearcoat's unit normal in the base's shading frame, z > 0 (+z: the base's normal).
    pub coat_normal: Vec3,
    /// The sheen's colour, linear RGB in [0, 1] (zero: none).
    pub sheen_color: Vec3,
    /// The sheen's roughness, in [`sheen::MIN_ROUGHNESS`, 1].
    pub sheen_roughness: f32,
    /// The iridescent film's weight in [0, 1] (0: none).
    pub iridescence: f32,
    /// The film's index of refraction.
    pub iridescence_ior: f32,
    /// The film's thickness, nm.
    pub iridescence_thickness: f32,
}

impl Layers {
    /// No layers (`Layers::default()`, for const contexts).
    pub const NONE: Layers = Layers {
        coat: 0.0,
        coat_alpha: 0.0,
        coat_normal: Vec3::Z,
        sheen_color: Vec3::ZERO,
        sheen_roughness: 0.0,
        iridescence: 0.0,
        iridescence_ior: 0.0,
        iridescence_thickness: 0.0,
    };
}

impl Default for Layers {
    fn default() -> Self {
        Layers::NONE
    }
}

/// A reflection's two directions in the coat's frame, and their half vector.
struct CoatPair {
    frame: Frame,
    wo_c: Vec3,
    wi_c: Vec3,
    h: Vec3,
}

/// The clearcoat's Fresnel: Schlick with F0 = 0.04.
fn coat_fresnel(cos: f32) -> f32 {
    fresnel::schlick_scalar(0.04, cos)
}

impl Layers {
    /// Whether a coat or a sheen lies over the base.
    pub fn any(&self) -> bool {
        self.coat > 0.0 || self.has_sheen()
    }

    fn has_sheen(&self) -> bool {
        self.sheen_color.max_element() > 0.0
    }

    /// Whether the layers are delta lobes or none: no sheen, and a smooth coat or none.
    pub fn is_delta(&self) -> bool {
        !self.has_sheen() && (self.coat == 0.0 || self.coat_alpha == 0.0)
    }

    /// The coat's share of light seen from direction `view` (in the base's frame): coat · F_c
    /// at |n_c·view|.
    pub fn coat_weight(&self, view: Vec3) -> f32 {
        if self.coat > 0.0 {
            self.coat * coat_fresnel(view.dot(self.coat_normal).abs())
        } else {
            0.0
        }
    }

    /// A direction in the base's frame to the coat's (z along n_c).
    pub fn to_coat(&self, w: Vec3) -> Vec3 {
        Frame::new(self.coat_normal).to_local(w)
    }

    /// A direction in the coat's frame to the base's.
    pub fn from_coat(&self, w: Vec3) -> Vec3 {
        Frame::new(self.coat_normal).to_world(w)
    }

    /// The sheen's albedo scaling of the base: 1 − max(sheen) · E, the smaller of the view's
    /// and the light's.
    fn sheen_scaling(&self, view: Vec3, light: Vec3) -> f32 {
        if !self.has_sheen() {
            return 1.0;
        }
        let m = self.sheen_color.max_element();
        let e = |w: Vec3| 1.0 - m * sheen::albedo(w.z.abs(), self.sheen_roughness).min(1.0);
        e(view).min(e(light)).max(0.0)
    }

    /// The base's weight under the layers for the view's and the light's directions.
    pub fn base_weight(&self, view: Vec3, light: Vec3) -> f32 {
        (1.0 - self.coat_weight(view)) * self.sheen_scaling(view, light)
    }

    /// The sheen's estimated albedo seen from `wo` (under the coat): its share when choosing
    /// a lobe (sampled with the cosine-weighted technique).
    pub fn sheen_weight(&self, wo: Vec3) -> f32 {
        if !self.has_sheen() {
            return 0.0;
        }
        (1.0 - self.coat_weight(wo))
            * mean(self.sheen_color)
            * sheen::albedo(wo.z, self.sheen_roughness).min(1.0)
    }

    /// The layered f from the base's `f_base` (the non-delta parts), for wo.z > 0 and the
    /// view's and light's directions (wo and wi, in the order of the transport's mode).
    pub fn over(&self, f_base: Vec3, wo: Vec3, wi: Vec3, view: Vec3, light: Vec3) -> Vec3 {
        let mut f = f_base * self.sheen_scaling(view, light);
        if wi.z > 0.0 && self.has_sheen() {
            let r = self.sheen_roughness;
            f += self.sheen_color * (sheen::eval(wo, wi, r) / sheen::normalization(wo.z, wi.z, r));
        }
        f *= 1.0 - self.coat_weight(view);
        if wi.z > 0.0 && self.coat > 0.0 && self.coat_alpha > 0.0 {
            f += Vec3::splat(self.rough_coat(wo, wi, light));
        }
        f
    }

    /// The rough coat's f in the base's frame: coat × GGX about n_c, times n_c·l / n·l (the
    /// coat's light is weighed by its own cosine). 0 where either direction is below the coat.
    fn rough_coat(&self, wo: Vec3, wi: Vec3, light: Vec3) -> f32 {
        let Some(CoatPair {
            frame,
            wo_c,
            wi_c,
            h,
        }) = self.coat_pair(wo, wi)
        else {
            return 0.0;
        };
        let a = self.coat_alpha;
        let dg = microfacet::d(h, a) * microfacet::g2(wo_c, wi_c, a) / (4.0 * wo_c.z * wi_c.z);
        let light_c = frame.to_local(light);
        self.coat * coat_fresnel(wo_c.dot(h)) * dg * (light_c.z / light.z)
    }

    /// Density of the rough coat's sampling (visible normals about n_c) drawing wi from wo,
    /// times `p_lobe`, the probability of choosing the coat.
    pub fn rough_coat_pdf(&self, p_lobe: f32, wo: Vec3, wi: Vec3) -> f32 {
        let Some(CoatPair { wo_c, h, .. }) = self.coat_pair(wo, wi) else {
            return 0.0;
        };
        p_lobe * microfacet::visible_pdf(wo_c, h, self.coat_alpha) / (4.0 * wo_c.dot(h))
    }

    /// wo and wi in the coat's frame with their half vector; None where either is below the
    /// coat.
    fn coat_pair(&self, wo: Vec3, wi: Vec3) -> Option<CoatPair> {
        let frame = Frame::new(self.coat_normal);
        let (wo_c, wi_c) = (frame.to_local(wo), frame.to_local(wi));
        let above = wo_c.z > 0.0 && wi_c.z > 0.0;
        above.then(|| CoatPair {
            frame,
            wo_c,
            wi_c,
            h: (wo_c + wi_c).normalize(),
        })
    }

    /// The smooth coat's mirror direction of `wo`, about n_c: None where wo is below the coat
    /// or the mirror below the base (a coat reflects, and never into the surface).
    pub fn coat_mirror(&self, wo: Vec3) -> Option<Vec3> {
        let frame = Frame::new(self.coat_normal);
        let wo_c = frame.to_local(wo);
        let wi = frame.to_world(Vec3::new(-wo_c.x, -wo_c.y, wo_c.z));
        (wo_c.z > 0.0 && wi.z > 0.0).then_some(wi)
    }

    /// A specular Fresnel `f` (normal incidence `f0`) at cos θ, with the iridescent film mixed
    /// in by its weight.
    pub fn iridescent(&self, f: Vec3, cos: f32, f0: Vec3) -> Vec3 {
        if self.iridescence <= 0.0 {
            return f;
        }
        let film = iridescence::fresnel(
            cos.abs(),
            self.iridescence_ior,
            self.iridescence_thickness,
            f0,
        );
        f.lerp(film, self.iridescence)
    }
}
