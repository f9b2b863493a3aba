//! The glTF 2.0 metallic-roughness material as a BSDF (glTF 2.0, Appendix B, with
//! `KHR_materials_transmission`, `_ior` and `_volume`), in the local shading frame: z is the
//! shading normal on the side the path arrived from.
//!
//! f = metallic · metal + (1 − metallic) · [transmission · glass + (1 − transmission) · plastic]
//! - metal: a GGX reflection lobe with Schlick Fresnel, F0 = base colour;
//! - plastic (the spec's `fresnel_mix`): the same GGX lobe with the dielectric's Fresnel (F0 =
//!   0.04 in the core model) over a Lambertian base weighted by 1 − F (F at the half vector, so
//!   the sum stays reciprocal);
//! - glass: a dielectric with the exact Fresnel equations, refracting (a solid body,
//!   `KHR_materials_volume`) or passing straight through (thin-walled), transmission tinted by
//!   the base colour: smooth, or with roughness the GGX rough dielectric of Walter et al. 2007.
//!
//! The opaque dielectric's Fresnel runs from `specular_f0` to `specular_f90`
//! (`KHR_materials_ior`, `KHR_materials_specular`); thin-walled glass with roughness is the
//! extension's rough thin wall (`thin_glass_lobe`). Over the base lie the layers (`layers`):
//! an iridescent film in the specular Fresnel, a sheen and a clearcoat.
//!
//! Roughness 0 makes the GGX lobe a delta reflection and glass smooth. Those are delta lobes,
//! which only sampling can find
//! (`Sample::delta`); `eval` and `pdf` are the rest. Transmissive materials scatter on both
//! sides: seen from −z they are the same material with η inverted.
//! A material with metallic 0, roughness 1, no metallic-roughness texture and no transmission is
//! Lambertian (albedo = base colour, no specular layer): the convention the team's Mitsuba
//! references use for diffuse glTF materials (`../shared/reference/README.md`).
//!
//! Directions point away from the surface: `wo` towards where the path came from, `wi` the
//! other. In radiance transport (camera paths) wo points at the camera side; in importance
//! transport (light paths) wo points at the light and `eval` returns the adjoint BSDF
//! f*(wo, wi) = f(wi, wo).

pub mod fresnel;
pub mod iridescence;
mod layers;
pub mod microfacet;
pub mod sheen;

pub use layers::Layers;

use crate::sampling::warp;
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// What a path carries: radiance (sampled from the camera) or importance (from the lights).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Camera paths: the path carries radiance, `wo` points towards the camera side.
    Radiance,
    /// Light paths: the path carries importance, `wo` points towards the light; `eval` gives
    /// the adjoint BSDF.
    Importance,
}

/// The material's parameters at one surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bsdf {
    /// Linear RGB base colour: the metal's F0, the plastic's diffuse albedo and the glass's tint.
    pub base_color: Vec3,
    /// Share of the metal lobe, in [0, 1].
    pub metallic: f32,
    /// GGX α = roughness²; 0 is a smooth (delta) reflection.
    pub alpha: f32,
    /// Share of glass in the non-metallic part, in [0, 1] (`KHR_materials_transmission`).
    pub transmission: f32,
    /// Relative index of refraction η(−z side) / η(+z side).
    pub eta: f32,
    /// Transmission passes straight through (no volume behind the surface).
    pub thin: bool,
    /// A pure Lambertian base with albedo `base_color`: no specular layer (see the module
    /// docs); the layers may still lie over it.
    pub lambertian: bool,
    /// The opaque dielectric's reflectance at normal incidence, per channel:
    /// ((ior − 1)/(ior + 1))² × `KHR_materials_specular`'s colour, times its factor (0.04
    /// without the extensions).
    pub specular_f0: Vec3,
    /// Its reflectance at grazing incidence: the specular factor (1 without the extension).
    pub specular_f90: f32,
    /// Clearcoat, sheen and iridescence (`Layers::default()`: none).
    pub layers: Layers,
}

impl Default for Bsdf {
    /// glTF's dielectric with no texture: white, metallic 0, roughness 1, η 1.5.
    fn default() -> Self {
        Bsdf {
            base_color: Vec3::ONE,
            metallic: 0.0,
            alpha: 1.0,
            transmission: 0.0,
            eta: 1.5,
            thin: false,
            lambertian: false,
            specular_f0: Vec3::splat(0.04),
            specular_f90: 1.0,
            layers: Layers::default(),
        }
    }
}

/// A sampled direction.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// The sampled direction, in the local shading frame, pointing away from the surface.
    pub wi: Vec3,
    /// f · |cos θi| / pdf: the throughput factor.
    pub weight: Vec3,
    /// Solid-angle density; for a delta lobe, the probability of having chosen it.
    pub pdf: f32,
    /// Sampled from a delta lobe: no other technique can find `wi`.
    pub delta: bool,
}

/// Mean of RGB, the scalar weight of a colour (as `emitters::weight`).
fn mean(c: Vec3) -> f32 {
    (c.x + c.y + c.z) / 3.0
}

fn flip_z(w: Vec3) -> Vec3 {
    Vec3::new(w.x, w.y, -w.z)
}

fn reflect_z(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

/// Probabilities of choosing each lobe seen from wo: in proportion to its estimated albedo.
/// The cosine-weighted technique serves the diffuse base and the sheen.
#[derive(Clone, Copy, Debug, Default)]
struct Lobes {
    diffuse: f32,
    specular: f32,
    glass: f32,
    coat: f32,
}

/// The camera-side direction (the view) and the light side of a query in `mode`: the layers'
/// weights are functions of the view, as glTF's layering defines them.
fn view_and_light(wo: Vec3, wi: Vec3, mode: Mode) -> (Vec3, Vec3) {
    match mode {
        Mode::Radiance => (wo, wi),
        Mode::Importance => (wi, wo),
    }
}

impl Bsdf {
    /// A pure Lambertian BSDF with the given albedo (linear RGB).
    pub fn lambertian(albedo: Vec3) -> Bsdf {
        Bsdf {
            base_color: albedo,
            lambertian: true,
            ..Bsdf::default()
        }
    }

    /// A Lambertian base with no layer over it: f = albedo / π, sampled exactly by the cosine.
    pub fn is_pure_lambertian(&self) -> bool {
        self.lambertian && !self.layers.any()
    }

    /// Weight of the plastic layer (GGX with the dielectric's Fresnel over Lambertian).
    fn plastic(&self) -> f32 {
        (1.0 - self.metallic) * (1.0 - self.transmission)
    }

    fn glass(&self) -> f32 {
        (1.0 - self.metallic) * self.transmission
    }

    /// Fresnel of the opaque dielectric: Schlick between `specular_f0` and `specular_f90`,
    /// under the iridescent film where there is one.
    fn dielectric_fresnel(&self, cos: f32) -> Vec3 {
        let m = (1.0 - cos.abs()).clamp(0.0, 1.0);
        let m2 = m * m;
        let f0 = self.specular_f0;
        let f = f0 + (Vec3::splat(self.specular_f90) - f0) * (m2 * m2 * m);
        self.layers.iridescent(f, cos, f0)
    }

    /// Fresnel of the GGX lobe: metal's (F0 = base colour) and the dielectric's, weighted.
    fn specular_fresnel(&self, cos: f32) -> Vec3 {
        let metal =
            self.layers
                .iridescent(fresnel::schlick(self.base_color, cos), cos, self.base_color);
        self.metallic * metal + self.plastic() * self.dielectric_fresnel(cos)
    }

    /// Whether every lobe is a delta lobe (no emitter sample or connection can reach it).
    pub fn is_delta(&self) -> bool {
        !self.lambertian && self.plastic() == 0.0 && self.alpha == 0.0 && self.layers.is_delta()
    }

    /// Whether the BSDF transmits light to the other side.
    pub fn transmits(&self) -> bool {
        !self.lambertian && self.glass() > 0.0
    }

    fn lobes(&self, wo: Vec3) -> Lobes {
        let cos_o = wo.z;
        if self.is_pure_lambertian() {
            return Lobes {
                diffuse: 1.0,
                ..Lobes::default()
            };
        }
        let (mut diffuse, mut specular) = (0.0, 0.0);
        if self.lambertian {
            diffuse = mean(self.base_color);
        } else if cos_o > 0.0 {
            specular = mean(self.specular_fresnel(cos_o));
            diffuse = self.plastic()
                * (1.0 - self.dielectric_fresnel(cos_o).max_element())
                * mean(self.base_color);
        }
        let mut glass = self.glass();
        let mut coat = 0.0;
        if self.layers.any() {
            // The base's share under the layers, and the layers' own.
            let under = self.layers.base_weight(wo, wo);
            (diffuse, specular, glass) = (diffuse * under, specular * under, glass * under);
            diffuse += self.layers.sheen_weight(wo);
            coat = self.layers.coat_weight(wo);
        }
        let total = diffuse + specular + glass + coat;
        if total <= 0.0 || !total.is_finite() {
            return Lobes::default();
        }
        Lobes {
            diffuse: diffuse / total,
            specular: specular / total,
            glass: glass / total,
            coat: coat / total,
        }
    }

    /// The non-delta part of f(wo, wi) (no cosine). The base's reflection lobes are symmetric;
    /// rough glass's transmission is not (`rough_glass`), nor are the layers, whose weights
    /// follow the view (the camera side: wo in radiance transport, wi in importance).
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: Mode) -> Vec3 {
        if wo.z < 0.0 && self.transmits() {
            // Seen from the other side: the same material in the mirrored frame.
            return self.flipped().eval(flip_z(wo), flip_z(wi), mode);
        }
        if wo.z <= 0.0 || wi.z == 0.0 {
            return Vec3::ZERO;
        }
        if self.is_pure_lambertian() {
            return if wi.z > 0.0 {
                self.base_color * FRAC_1_PI
            } else {
                Vec3::ZERO
            };
        }
        let f = self.base_eval(wo, wi, mode);
        if !self.layers.any() {
            return f;
        }
        let (view, light) = view_and_light(wo, wi, mode);
        self.layers.over(f, wo, wi, view, light)
    }

    /// The base material's non-delta f(wo, wi), for wo.z > 0.
    fn base_eval(&self, wo: Vec3, wi: Vec3, mode: Mode) -> Vec3 {
        if self.lambertian {
            return self.base_color * if wi.z > 0.0 { FRAC_1_PI } else { 0.0 };
        }
        let mut f = Vec3::ZERO;
        if wi.z > 0.0 {
            let h = (wo + wi).normalize();
            let cos_oh = wo.dot(h);
            let fd = self.dielectric_fresnel(cos_oh);
            f = self.base_color * ((self.plastic() * (Vec3::ONE - fd)) * FRAC_1_PI);
            if self.alpha > 0.0 {
                let dg = microfacet::d(h, self.alpha) * microfacet::g2(wo, wi, self.alpha)
                    / (4.0 * wo.z * wi.z);
                f += self.specular_fresnel(cos_oh) * dg;
            }
        }
        if self.rough_glass() {
            f += self.glass_lobe(wo, wi, mode).0;
        }
        f
    }

    /// Solid-angle density of `sample` drawing wi from its non-delta lobes.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z < 0.0 && self.transmits() {
            return self.flipped().pdf(flip_z(wo), flip_z(wi));
        }
        if wo.z <= 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        if self.is_pure_lambertian() {
            return wi.z.max(0.0) * FRAC_1_PI;
        }
        let lobes = self.lobes(wo);
        let mut p = 0.0;
        if wi.z > 0.0 {
            p += lobes.diffuse * wi.z * FRAC_1_PI;
            let h = (wo + wi).normalize();
            // A reflected direction's density: the half vector's, times dh/dwi = 1/(4 wo·h).
            if self.alpha > 0.0 && lobes.specular > 0.0 {
                p +=
                    lobes.specular * microfacet::visible_pdf(wo, h, self.alpha) / (4.0 * wo.dot(h));
            }
            if self.layers.coat_alpha > 0.0 && lobes.coat > 0.0 {
                p += self.layers.rough_coat_pdf(lobes.coat, wo, wi);
            }
        }
        if self.rough_glass() && lobes.glass > 0.0 {
            p += lobes.glass * self.glass_lobe(wo, wi, Mode::Radiance).1;
        }
        p
    }

    /// Glass with roughness: the rough dielectric of Walter et al. 2007 (GGX), or the rough
    /// thin wall (`thin_glass_lobe`); smooth glass is a delta lobe (`sample_glass`).
    fn rough_glass(&self) -> bool {
        self.transmits() && self.alpha > 0.0
    }

    /// The same material seen from its other side: the frame mirrored, η inverted.
    fn flipped(&self) -> Bsdf {
        Bsdf {
            eta: 1.0 / self.eta,
            ..*self
        }
    }

    /// The relative index a thin wall's Fresnel sees: both of its faces border the outside, so
    /// light enters the denser medium whichever side it comes from.
    fn thin_eta(&self) -> f32 {
        self.eta.max(1.0 / self.eta)
    }

    /// Rough glass's f(wo, wi) (weighted by the glass share, transmission tinted by the base
    /// colour) and the density of sampling wi inside the lobe, for wo.z > 0.
    ///
    /// Transmission through microfacet h = ±normalize(wo + η' wi), η' = η(wi side)/η(wo side):
    /// f = (1 − F) D G2 |wi·h| |wo·h| / (|wi.z| |wo.z| (wi·h + wo·h/η')²), divided by η'² in
    /// radiance transport (as smooth glass, `sample_glass`); its density is the visible
    /// normal's times |dh/dwi| = |wi·h| / (wi·h + wo·h/η')², times 1 − F.
    fn glass_lobe(&self, wo: Vec3, wi: Vec3, mode: Mode) -> (Vec3, f32) {
        if self.thin {
            return self.thin_glass_lobe(wo, wi);
        }
        let glass = self.glass();
        let alpha = self.alpha;
        if wi.z > 0.0 {
            let h = (wo + wi).normalize();
            let f = fresnel::dielectric(wo.dot(h), self.eta).0;
            let value =
                f * microfacet::d(h, alpha) * microfacet::g2(wo, wi, alpha) / (4.0 * wo.z * wi.z);
            let pdf = f * microfacet::visible_pdf(wo, h, alpha) / (4.0 * wo.dot(h));
            return (Vec3::splat(glass * value), pdf);
        }
        let eta = self.eta;
        let mut h = (wo + eta * wi).normalize_or_zero();
        if h.z < 0.0 {
            h = -h;
        }
        let (cos_oh, cos_ih) = (wo.dot(h), wi.dot(h));
        // Microfacets seen from behind by either direction transmit nothing.
        if h == Vec3::ZERO || cos_oh <= 0.0 || cos_ih >= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let f = fresnel::dielectric(cos_oh, eta).0;
        let denom = cos_ih + cos_oh / eta;
        let value = (1.0 - f)
            * microfacet::d(h, alpha)
            * microfacet::g2(wo, wi, alpha)
            * (cos_ih * cos_oh).abs()
            / (wi.z.abs() * wo.z * denom * denom);
        let scale = match mode {
            Mode::Radiance => 1.0 / (eta * eta),
            Mode::Importance => 1.0,
        };
        let pdf =
            (1.0 - f) * microfacet::visible_pdf(wo, h, alpha) * cos_ih.abs() / (denom * denom);
        (self.base_color * (glass * value * scale), pdf)
    }

    /// A rough thin wall (`KHR_materials_transmission` without a volume): light enters and
    /// leaves through the same microfacets, so the transmitted lobe is the reflected one
    /// mirrored through the surface, and the mean direction passes straight through. Both
    /// lobes read the slab's Fresnel R' = 2R / (1 + R) (every internal reflection summed) at
    /// the half vector of wo and wi mirrored to wo's side. Symmetric, with no η² (the light
    /// leaves into the medium it came from).
    fn thin_glass_lobe(&self, wo: Vec3, wi: Vec3) -> (Vec3, f32) {
        let (glass, alpha) = (self.glass(), self.alpha);
        let wr = Vec3::new(wi.x, wi.y, wi.z.abs());
        let h = (wo + wr).normalize_or_zero();
        let cos_oh = wo.dot(h);
        if cos_oh <= 0.0 || wr.z <= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let r = slab_reflectance(fresnel::dielectric(cos_oh, self.thin_eta()).0);
        let dg = microfacet::d(h, alpha) * microfacet::g2(wo, wr, alpha) / (4.0 * wo.z * wr.z);
        let pdf = microfacet::visible_pdf(wo, h, alpha) / (4.0 * cos_oh);
        if wi.z > 0.0 {
            (Vec3::splat(glass * r * dg), r * pdf)
        } else {
            (self.base_color * (glass * (1.0 - r) * dg), (1.0 - r) * pdf)
        }
    }

    /// Samples wi from wo (`u[0]`, `u[1]`: the direction; `u[2]`: the lobe, then within the
    /// glass lobe reflection or transmission). Non-delta samples are weighted by the whole
    /// mixture's density (one-sample MIS over the lobes), so `pdf` is their density.
    pub fn sample(&self, wo: Vec3, u: [f32; 3], mode: Mode) -> Option<Sample> {
        if wo.z <= 0.0 {
            return None;
        }
        if self.is_pure_lambertian() {
            let wi = warp::cosine_hemisphere([u[0], u[1]]);
            let pdf = wi.z * FRAC_1_PI;
            if pdf <= 0.0 {
                return None;
            }
            return Some(Sample {
                wi,
                weight: self.base_color,
                pdf,
                delta: false,
            });
        }
        let lobes = self.lobes(wo);
        let [u_diffuse, u_specular, u_glass] = [
            lobes.diffuse,
            lobes.diffuse + lobes.specular,
            lobes.diffuse + lobes.specular + lobes.glass,
        ];
        let wi = if u[2] < u_diffuse {
            warp::cosine_hemisphere([u[0], u[1]])
        } else if u[2] < u_specular {
            if self.alpha == 0.0 {
                // A mirror: f = F δ(wi − reflect(wo)) / |cos θi|.
                let wi = reflect_z(wo);
                let under = self.under_layers(wo, wi, mode);
                return Some(Sample {
                    wi,
                    weight: self.specular_fresnel(wo.z) * under / lobes.specular,
                    pdf: lobes.specular,
                    delta: true,
                });
            }
            reflect_about(wo, microfacet::sample_visible(wo, self.alpha, [u[0], u[1]]))?
        } else if lobes.glass > 0.0 && (u[2] < u_glass || lobes.coat == 0.0) {
            let u_glass = ((u[2] - u_specular) / lobes.glass).clamp(0.0, 1.0);
            if !self.rough_glass() {
                let mut s = self.sample_glass(wo, u_glass, lobes.glass, mode)?;
                s.weight *= self.under_layers(wo, s.wi, mode);
                return Some(s);
            }
            self.sample_rough_glass(wo, [u[0], u[1]], u_glass)?
        } else if lobes.coat > 0.0 {
            let layers = &self.layers;
            if layers.coat_alpha == 0.0 {
                // A smooth coat: its mirror reflection about n_c, weighted by its Fresnel at
                // the view (and n·v / n·l in importance transport: the adjoint of the coat's
                // light weighed by n_c·l, `Layers::over`).
                let wi = layers.coat_mirror(wo)?;
                let (view, light) = view_and_light(wo, wi, mode);
                let mut weight = layers.coat_weight(view) / lobes.coat;
                if mode == Mode::Importance {
                    weight *= view.z / light.z;
                }
                return Some(Sample {
                    wi,
                    weight: Vec3::splat(weight),
                    pdf: lobes.coat,
                    delta: true,
                });
            }
            let wo_c = layers.to_coat(wo);
            if wo_c.z <= 0.0 {
                return None;
            }
            let h = microfacet::sample_visible(wo_c, layers.coat_alpha, [u[0], u[1]]);
            // Below the base the coat's density is not counted (`pdf`): no such sample.
            let wi = layers.from_coat(reflect_about(wo_c, h)?);
            if wi.z <= 0.0 {
                return None;
            }
            wi
        } else {
            return None;
        };
        let f = self.eval(wo, wi, mode);
        let pdf = self.pdf(wo, wi);
        if pdf <= 0.0 || f == Vec3::ZERO {
            return None;
        }
        Some(Sample {
            wi,
            weight: f * wi.z.abs() / pdf,
            pdf,
            delta: false,
        })
    }

    /// The base's weight under the layers for a delta lobe's pair of directions.
    fn under_layers(&self, wo: Vec3, wi: Vec3, mode: Mode) -> f32 {
        if !self.layers.any() {
            return 1.0;
        }
        let (view, light) = view_and_light(wo, wi, mode);
        self.layers.base_weight(view, light)
    }

    /// Rough glass's direction: a visible normal, then reflection with probability F, else
    /// refraction through it (or, for a thin wall, the reflection mirrored through the
    /// surface). None where the direction is neither lobe's.
    fn sample_rough_glass(&self, wo: Vec3, u: [f32; 2], u_glass: f32) -> Option<Vec3> {
        let h = microfacet::sample_visible(wo, self.alpha, u);
        if self.thin {
            let r = slab_reflectance(fresnel::dielectric(wo.dot(h), self.thin_eta()).0);
            let wr = reflect_about(wo, h)?;
            return Some(if u_glass < r { wr } else { flip_z(wr) });
        }
        let (f, cos_t) = fresnel::dielectric(wo.dot(h), self.eta);
        let (wi, reflected) = if u_glass < f {
            (2.0 * wo.dot(h) * h - wo, true)
        } else {
            let cos_oh = wo.dot(h);
            let wi = (-wo / self.eta + (cos_oh / self.eta - cos_t) * h).normalize();
            (wi, false)
        };
        // A reflection into the surface or a refraction out of it is neither lobe's.
        ((wi.z > 0.0) == reflected).then_some(wi)
    }

    /// The smooth dielectric: reflection with probability F, else transmission.
    ///
    /// Radiance vs importance: across an interface radiance changes as L/η² = const, so the
    /// radiance BTDF carries (η_o/η_i)² = 1/η'² with η' = η(wi side)/η(wo side). Generalised
    /// reciprocity (Veach 1997, §5.2) makes the BTDF for the other direction f(wi, wo) =
    /// f(wo, wi) · (η_o/η_i)², so the adjoint f*(wo, wi) = f(wi, wo) that importance transport
    /// uses has no such factor: light paths carry flux, which refraction does not compress.
    fn sample_glass(&self, wo: Vec3, u: f32, p_lobe: f32, mode: Mode) -> Option<Sample> {
        let glass = self.glass();
        let f = if self.thin {
            slab_reflectance(fresnel::dielectric(wo.z, self.thin_eta()).0)
        } else {
            fresnel::dielectric(wo.z, self.eta).0
        };
        if u < f {
            return Some(Sample {
                wi: reflect_z(wo),
                weight: Vec3::splat(glass / p_lobe),
                pdf: p_lobe * f,
                delta: true,
            });
        }
        let (wi, scale) = if self.thin {
            (-wo, 1.0)
        } else {
            // Snell: wi = −wo/η + (cos θo/η − cos θt) z, on the other side.
            let eta = self.eta;
            let cos_t = fresnel::dielectric(wo.z, eta).1;
            let wi = Vec3::new(-wo.x / eta, -wo.y / eta, -cos_t);
            let scale = match mode {
                Mode::Radiance => 1.0 / (eta * eta),
                Mode::Importance => 1.0,
            };
            (wi.normalize(), scale)
        };
        Some(Sample {
            wi,
            weight: self.base_color * (glass * scale / p_lobe),
            pdf: p_lobe * (1.0 - f),
            delta: true,
        })
    }
}

/// A thin slab's reflectance with every internal reflection summed: R + T²R / (1 − R²) =
/// 2R / (1 + R) (1 under total internal reflection).
fn slab_reflectance(r: f32) -> f32 {
    if r < 1.0 {
        2.0 * r / (1.0 + r)
    } else {
        1.0
    }
}

/// wo reflected about the microfacet normal h; None where it points into the surface (the
/// sampled density has no mass there).
fn reflect_about(wo: Vec3, h: Vec3) -> Option<Vec3> {
    let wi = 2.0 * wo.dot(h) * h - wo;
    (wi.z > 0.0).then_some(wi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metal(alpha: f32) -> Bsdf {
        Bsdf {
            base_color: Vec3::new(0.9, 0.6, 0.3),
            metallic: 1.0,
            alpha,
            ..Bsdf::default()
        }
    }

    #[test]
    fn a_white_mirror_and_clear_glass_are_lossless() {
        let wo = Vec3::new(0.5, 0.2, 0.8).normalize();
        let mirror = Bsdf {
            base_color: Vec3::ONE,
            ..metal(0.0)
        };
        let s = mirror.sample(wo, [0.3, 0.7, 0.5], Mode::Radiance).unwrap();
        assert!(s.delta && (s.weight - Vec3::ONE).abs().max_element() < 1e-6);
        assert!((s.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
        let glass = Bsdf {
            base_color: Vec3::ONE,
            metallic: 0.0,
            transmission: 1.0,
            ..metal(0.0)
        };
        // Importance: every sample carries weight 1 (F and 1 − F are the choice's probabilities).
        for u in [0.01, 0.5, 0.99] {
            let s = glass.sample(wo, [0.0, 0.0, u], Mode::Importance).unwrap();
            assert!((s.weight - Vec3::ONE).abs().max_element() < 1e-6);
            assert!((s.wi.length() - 1.0).abs() < 1e-5);
        }
        assert!(mirror.is_delta() && glass.is_delta());
    }

    #[test]
    fn refraction_obeys_snell() {
        let glass = Bsdf {
            base_color: Vec3::ONE,
            metallic: 0.0,
            transmission: 1.0,
            ..metal(0.0)
        };
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let s = glass.sample(wo, [0.0, 0.0, 0.99], Mode::Radiance).unwrap();
        let sin_o = (1.0 - wo.z * wo.z).sqrt();
        let sin_i = (1.0 - s.wi.z * s.wi.z).sqrt();
        assert!(s.wi.z < 0.0 && (sin_o - 1.5 * sin_i).abs() < 1e-5);
        assert!((s.weight.x - 1.0 / 2.25).abs() < 1e-5);
    }

    #[test]
    fn sampled_weights_equal_eval_cos_over_pdf() {
        let b = metal(0.3);
        let wo = Vec3::new(0.3, -0.4, 0.7).normalize();
        let s = b.sample(wo, [0.4, 0.6, 0.5], Mode::Radiance).unwrap();
        let expect = b.eval(wo, s.wi, Mode::Radiance) * s.wi.z / b.pdf(wo, s.wi);
        assert!((s.weight - expect).abs().max_element() < 1e-5);
    }
}
