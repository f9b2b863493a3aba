//! What glTF's material extensions lay over the base BSDF, as the extensions define it:
//!
//! f = coat · f_coat + (1 − coat · F_c(v)) · [f_sheen + s(v, l) · f_base]
//!
//! - `KHR_materials_clearcoat`: a GGX reflection with F0 = 0.04 (η 1.5) and its own roughness;
//!   it attenuates what is below by 1 − coat · F_c with F_c Schlick's at the view's n·v (the
//!   extension's reference takes the view, not the half vector, so a smooth coat over a base
//!   reads exactly F_c + (1 − F_c) · base). A smooth coat is a delta lobe.
//! - `KHR_materials_sheen`: the Charlie sheen (`sheen`, its lobe normalised where its albedo
//!   would exceed 1), with the base scaled by s = min(1 − max(sheen) E(v), 1 − max(sheen) E(l))
//!   (E at most 1) so that no energy is made.
//! - `KHR_materials_iridescence`: a thin film that replaces the Fresnel of the base's specular
//!   lobes (`iridescence`), mixed in by its factor.
//!
//! v is the camera side's cosine and l the light side's, so the layered f is not symmetric:
//! importance transport evaluates the adjoint (`crate::bsdf::Mode`).

use super::{fresnel, iridescence, mean, microfacet, sheen};
use glam::Vec3;

/// The layers over a base BSDF at one point. `Layers::default()` has none.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Layers {
    /// The clearcoat's weight in [0, 1] (0: none).
    pub coat: f32,
    /// The clearcoat's GGX α = roughness² (0: a smooth, delta coat).
    pub coat_alpha: f32,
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
        sheen_color: Vec3::ZERO,
        sheen_roughness: 0.0,
        iridescence: 0.0,
        iridescence_ior: 0.0,
        iridescence_thickness: 0.0,
    };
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

    /// The coat's share of light seen from cos θ = `view`: coat · F_c.
    pub fn coat_weight(&self, view: f32) -> f32 {
        if self.coat > 0.0 {
            self.coat * coat_fresnel(view)
        } else {
            0.0
        }
    }

    /// The sheen's albedo scaling of the base: 1 − max(sheen) · E, the smaller of the view's
    /// and the light's.
    fn sheen_scaling(&self, view: f32, light: f32) -> f32 {
        if !self.has_sheen() {
            return 1.0;
        }
        let m = self.sheen_color.max_element();
        let e = |mu: f32| 1.0 - m * sheen::albedo(mu, self.sheen_roughness).min(1.0);
        e(view).min(e(light)).max(0.0)
    }

    /// The base's weight under the layers for a view and a light cosine.
    pub fn base_weight(&self, view: f32, light: f32) -> f32 {
        (1.0 - self.coat_weight(view)) * self.sheen_scaling(view, light)
    }

    /// The sheen's estimated albedo seen from cos θo (under the coat): its share when choosing
    /// a lobe (sampled with the cosine-weighted technique).
    pub fn sheen_weight(&self, cos_o: f32) -> f32 {
        if !self.has_sheen() {
            return 0.0;
        }
        (1.0 - self.coat_weight(cos_o))
            * mean(self.sheen_color)
            * sheen::albedo(cos_o, self.sheen_roughness).min(1.0)
    }

    /// The layered f from the base's `f_base` (the non-delta parts), for wo.z > 0 and the
    /// view's and light's cosines.
    pub fn over(&self, f_base: Vec3, wo: Vec3, wi: Vec3, view: f32, light: f32) -> Vec3 {
        let mut f = f_base * self.sheen_scaling(view, light);
        if wi.z > 0.0 && self.has_sheen() {
            let r = self.sheen_roughness;
            f += self.sheen_color * (sheen::eval(wo, wi, r) / sheen::normalization(wo.z, wi.z, r));
        }
        f *= 1.0 - self.coat_weight(view);
        if wi.z > 0.0 && self.coat > 0.0 && self.coat_alpha > 0.0 {
            let h = (wo + wi).normalize();
            let a = self.coat_alpha;
            let dg = microfacet::d(h, a) * microfacet::g2(wo, wi, a) / (4.0 * wo.z * wi.z);
            f += Vec3::splat(self.coat * coat_fresnel(wo.dot(h)) * dg);
        }
        f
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
