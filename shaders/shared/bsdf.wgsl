// The glTF metallic-roughness BSDF of src/bsdf/ (mod.rs, microfacet.rs, fresnel.rs), in the local
// shading frame (z = the shading normal on the side the path arrived from). Without glossy
// materials in the scene (SCENE_HAS_GLOSSY false) every material is Lambertian and the rest folds
// away; without transmission (SCENE_HAS_TRANSMISSION) the glass lobe does, and without extended
// materials (SCENE_HAS_EXTENSIONS) the layers (shared/layers.wgsl).
#import warp
#import layers

struct Bsdf {
    base_color: vec3<f32>,
    metallic: f32,
    // GGX α = roughness²; 0 is a delta reflection.
    alpha: f32,
    transmission: f32,
    // η(−z side) / η(+z side).
    eta: f32,
    // MATERIAL_LAMBERTIAN | MATERIAL_THIN.
    flags: u32,
    // The opaque dielectric's Fresnel: F0 per channel and F90 (Bsdf::specular_f0, _f90).
    specular_f0: vec3<f32>,
    specular_f90: f32,
    // bsdf::Layers: the coat's weight, α and unit normal (in this frame), the sheen's colour
    // and roughness, the film's weight, index and thickness (nm), and the sheen's albedo table
    // (a texture entry, or -1).
    coat: f32,
    coat_alpha: f32,
    coat_normal: vec3<f32>,
    sheen_color: vec3<f32>,
    sheen_roughness: f32,
    iridescence: f32,
    iridescence_ior: f32,
    iridescence_thickness: f32,
    sheen_table: i32,
}

struct BsdfSample {
    wi: vec3<f32>,
    // f · |cos θi| / pdf.
    weight: vec3<f32>,
    // Solid-angle density; for a delta lobe, the probability of having chosen it.
    pdf: f32,
    delta: bool,
    valid: bool,
}

// The base BSDF without layers and with the core model's Fresnel (F0 = 0.04).
fn base_bsdf(base: vec3<f32>, metallic: f32, alpha: f32, transmission: f32, eta: f32, flags: u32) -> Bsdf {
    return Bsdf(base, metallic, alpha, transmission, eta, flags, vec3<f32>(0.04), 1.0, 0.0, 0.0, vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0), 0.0, 0.0, 0.0, 0.0, -1);
}

fn lambertian_bsdf(albedo: vec3<f32>) -> Bsdf {
    return base_bsdf(albedo, 0.0, 1.0, 0.0, 1.5, MATERIAL_LAMBERTIAN);
}

fn no_bsdf_sample() -> BsdfSample {
    var s: BsdfSample;
    s.valid = false;
    return s;
}

fn bsdf_is_lambertian(b: Bsdf) -> bool {
    return !SCENE_HAS_GLOSSY || (b.flags & MATERIAL_LAMBERTIAN) != 0u;
}

// A Lambertian with no layer over it: f = albedo / π, the cosine-weighted samples exact.
fn bsdf_is_pure_lambertian(b: Bsdf) -> bool {
    return bsdf_is_lambertian(b) && !bsdf_layered(b);
}

fn bsdf_plastic(b: Bsdf) -> f32 {
    return (1.0 - b.metallic) * (1.0 - b.transmission);
}

fn bsdf_glass(b: Bsdf) -> f32 {
    if !SCENE_HAS_TRANSMISSION {
        return 0.0;
    }
    return (1.0 - b.metallic) * b.transmission;
}

fn mean3(c: vec3<f32>) -> f32 {
    return (c.x + c.y + c.z) / 3.0;
}

fn schlick_weight(cos: f32) -> f32 {
    let m = clamp(1.0 - abs(cos), 0.0, 1.0);
    let m2 = m * m;
    return m2 * m2 * m;
}

// Bsdf::dielectric_fresnel: Schlick from F0 to F90, under the film where there is one.
fn dielectric_fresnel(b: Bsdf, cos: f32) -> vec3<f32> {
    let w = schlick_weight(cos);
    let f = b.specular_f0 + (vec3<f32>(b.specular_f90) - b.specular_f0) * w;
    return iridescent(b, f, cos, b.specular_f0);
}

// The GGX lobe's Fresnel: metal's (F0 = base colour) and the dielectric's, weighted.
fn specular_fresnel(b: Bsdf, cos: f32) -> vec3<f32> {
    let w = schlick_weight(cos);
    let metal = iridescent(b, b.base_color + (vec3<f32>(1.0) - b.base_color) * w, cos, b.base_color);
    return b.metallic * metal + bsdf_plastic(b) * dielectric_fresnel(b, cos);
}

// Every lobe is a delta lobe: no emitter sample or connection reaches it (Bsdf::is_delta).
fn bsdf_is_delta(b: Bsdf) -> bool {
    var layers_delta = true;
    if SCENE_HAS_EXTENSIONS {
        layers_delta = !bsdf_has_sheen(b) && (b.coat == 0.0 || b.coat_alpha == 0.0);
    }
    return !bsdf_is_lambertian(b) && bsdf_plastic(b) == 0.0 && b.alpha == 0.0 && layers_delta;
}

// The lobes' selection probabilities seen from wo: (diffuse, specular, glass, coat).
fn bsdf_lobes(b: Bsdf, wo: vec3<f32>) -> vec4<f32> {
    let cos_o = wo.z;
    var diffuse = 0.0;
    var specular = 0.0;
    if bsdf_is_lambertian(b) {
        diffuse = mean3(b.base_color);
    } else if cos_o > 0.0 {
        specular = mean3(specular_fresnel(b, cos_o));
        let fd = dielectric_fresnel(b, cos_o);
        diffuse = bsdf_plastic(b) * (1.0 - max(fd.x, max(fd.y, fd.z))) * mean3(b.base_color);
    }
    var glass = bsdf_glass(b);
    var coat = 0.0;
    if bsdf_layered(b) {
        let under = layers_base_weight(b, wo, wo);
        diffuse *= under;
        specular *= under;
        glass *= under;
        diffuse += sheen_weight(b, wo);
        coat = coat_weight(b, wo);
    }
    let total = diffuse + specular + glass + coat;
    if !(total > 0.0 && total < infinity()) {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(diffuse, specular, glass, coat) / total;
}

// The camera side's direction and the light side's (view_and_light in src/bsdf/mod.rs).
struct ViewLight {
    view: vec3<f32>,
    light: vec3<f32>,
}

fn view_and_light(wo: vec3<f32>, wi: vec3<f32>, importance: bool) -> ViewLight {
    if importance {
        return ViewLight(wi, wo);
    }
    return ViewLight(wo, wi);
}

fn ggx_d(h: vec3<f32>, alpha: f32) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    // microfacet::d: without the cancellation near the peak of a narrow lobe.
    let a2 = alpha * alpha;
    let k = a2 * h.z * h.z + h.x * h.x + h.y * h.y;
    return a2 / (PI * k * k);
}

fn ggx_lambda(w: vec3<f32>, alpha: f32) -> f32 {
    let cos2 = w.z * w.z;
    if cos2 <= 0.0 {
        return infinity();
    }
    let tan2 = max((1.0 - cos2) / cos2, 0.0);
    return 0.5 * (sqrt(1.0 + alpha * alpha * tan2) - 1.0);
}

fn ggx_g1(w: vec3<f32>, alpha: f32) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(w, alpha));
}

fn ggx_g2(wo: vec3<f32>, wi: vec3<f32>, alpha: f32) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

// microfacet::sample_visible (Heitz 2018).
fn ggx_sample_visible(wo: vec3<f32>, alpha: f32, u: vec2<f32>) -> vec3<f32> {
    let v = normalize(vec3<f32>(alpha * wo.x, alpha * wo.y, wo.z));
    let len2 = v.x * v.x + v.y * v.y;
    var t1 = vec3<f32>(1.0, 0.0, 0.0);
    if len2 > 0.0 {
        t1 = vec3<f32>(-v.y, v.x, 0.0) / sqrt(len2);
    }
    let t2 = cross(v, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let p1 = r * cos(phi);
    var p2 = r * sin(phi);
    let s = 0.5 * (1.0 + v.z);
    p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * p2;
    let n = p1 * t1 + p2 * t2 + sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0)) * v;
    return normalize(vec3<f32>(alpha * n.x, alpha * n.y, max(n.z, 0.0)));
}

fn ggx_visible_pdf(wo: vec3<f32>, h: vec3<f32>, alpha: f32) -> f32 {
    if wo.z <= 0.0 {
        return 0.0;
    }
    return ggx_g1(wo, alpha) * max(dot(wo, h), 0.0) * ggx_d(h, alpha) / wo.z;
}

// fresnel::dielectric: (F, cos θt).
fn fresnel_dielectric(cos_in: f32, eta_in: f32) -> vec2<f32> {
    var cos_i = cos_in;
    var eta = eta_in;
    if cos_i < 0.0 {
        cos_i = -cos_i;
        eta = 1.0 / eta;
    }
    let sin2_t = max(1.0 - cos_i * cos_i, 0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return vec2<f32>(1.0, 0.0);
    }
    let cos_t = sqrt(1.0 - sin2_t);
    let r_parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return vec2<f32>(0.5 * (r_parallel * r_parallel + r_perpendicular * r_perpendicular), cos_t);
}

fn bsdf_transmits(b: Bsdf) -> bool {
    return !bsdf_is_lambertian(b) && bsdf_glass(b) > 0.0;
}

// Bsdf::rough_glass: the rough dielectric (Walter et al. 2007) or the rough thin wall; smooth
// glass is delta.
fn bsdf_rough_glass(b: Bsdf) -> bool {
    return SCENE_HAS_TRANSMISSION && bsdf_transmits(b) && b.alpha > 0.0;
}

fn bsdf_thin(b: Bsdf) -> bool {
    return (b.flags & MATERIAL_THIN) != 0u;
}

// Bsdf::thin_eta: a thin wall's faces both border the outside.
fn thin_eta(b: Bsdf) -> f32 {
    return max(b.eta, 1.0 / b.eta);
}

// slab_reflectance: R + T²R / (1 − R²).
fn slab_reflectance(r: f32) -> f32 {
    if r < 1.0 {
        return 2.0 * r / (1.0 + r);
    }
    return 1.0;
}

// Bsdf::thin_glass_lobe: the rough thin wall, its transmission the reflection mirrored.
fn thin_glass_lobe(b: Bsdf, wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    let glass = bsdf_glass(b);
    let alpha = b.alpha;
    let wr = vec3<f32>(wi.x, wi.y, abs(wi.z));
    let hl = dot(wo + wr, wo + wr);
    if !(hl > 0.0) || wr.z <= 0.0 {
        return vec4<f32>(0.0);
    }
    let h = (wo + wr) * inverseSqrt(hl);
    let cos_oh = dot(wo, h);
    if cos_oh <= 0.0 {
        return vec4<f32>(0.0);
    }
    let r = slab_reflectance(fresnel_dielectric(cos_oh, thin_eta(b)).x);
    let dg = ggx_d(h, alpha) * ggx_g2(wo, wr, alpha) / (4.0 * wo.z * wr.z);
    let pdf = ggx_visible_pdf(wo, h, alpha) / (4.0 * cos_oh);
    if wi.z > 0.0 {
        return vec4<f32>(vec3<f32>(glass * r * dg), r * pdf);
    }
    return vec4<f32>(b.base_color * (glass * (1.0 - r) * dg), (1.0 - r) * pdf);
}

fn flip_z(w: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(w.x, w.y, -w.z);
}

// Bsdf::glass_lobe: rough glass's f(wo, wi) (xyz) and its density inside the lobe (w), wo.z > 0.
fn glass_lobe(b: Bsdf, wo: vec3<f32>, wi: vec3<f32>, importance: bool) -> vec4<f32> {
    if bsdf_thin(b) {
        return thin_glass_lobe(b, wo, wi);
    }
    let glass = bsdf_glass(b);
    let alpha = b.alpha;
    if wi.z > 0.0 {
        let h = normalize(wo + wi);
        let f = fresnel_dielectric(dot(wo, h), b.eta).x;
        let value = f * ggx_d(h, alpha) * ggx_g2(wo, wi, alpha) / (4.0 * wo.z * wi.z);
        let pdf = f * ggx_visible_pdf(wo, h, alpha) / (4.0 * dot(wo, h));
        return vec4<f32>(vec3<f32>(glass * value), pdf);
    }
    let eta = b.eta;
    var h = wo + eta * wi;
    let hl = dot(h, h);
    if !(hl > 0.0) {
        return vec4<f32>(0.0);
    }
    h = h * inverseSqrt(hl);
    if h.z < 0.0 {
        h = -h;
    }
    let cos_oh = dot(wo, h);
    let cos_ih = dot(wi, h);
    if cos_oh <= 0.0 || cos_ih >= 0.0 {
        return vec4<f32>(0.0);
    }
    let f = fresnel_dielectric(cos_oh, eta).x;
    let denom = cos_ih + cos_oh / eta;
    let value = (1.0 - f) * ggx_d(h, alpha) * ggx_g2(wo, wi, alpha) * abs(cos_ih * cos_oh) / (abs(wi.z) * wo.z * denom * denom);
    var scale = 1.0 / (eta * eta);
    if importance {
        scale = 1.0;
    }
    let pdf = (1.0 - f) * ggx_visible_pdf(wo, h, alpha) * abs(cos_ih) / (denom * denom);
    return vec4<f32>(b.base_color * (glass * value * scale), pdf);
}

// A query (b, wo, wi) of a transmissive material from its −z side, as the same material seen
// from +z: the frame mirrored, η inverted (Bsdf::flipped).
struct Query {
    b: Bsdf,
    wo: vec3<f32>,
    wi: vec3<f32>,
}

fn seen_from_wo(b: Bsdf, wo: vec3<f32>, wi: vec3<f32>) -> Query {
    var q = Query(b, wo, wi);
    if SCENE_HAS_TRANSMISSION && wo.z < 0.0 && bsdf_transmits(b) {
        q.b.eta = 1.0 / b.eta;
        q.wo = flip_z(wo);
        q.wi = flip_z(wi);
    }
    return q;
}

// The non-delta part of f(wo, wi), without the cosine (Bsdf::eval).
fn bsdf_local_eval(b_in: Bsdf, wo_in: vec3<f32>, wi_in: vec3<f32>, importance: bool) -> vec3<f32> {
    let q = seen_from_wo(b_in, wo_in, wi_in);
    let b = q.b;
    let wo = q.wo;
    let wi = q.wi;
    if wo.z <= 0.0 || wi.z == 0.0 {
        return vec3<f32>(0.0);
    }
    if bsdf_is_pure_lambertian(b) {
        if wi.z > 0.0 {
            return b.base_color * FRAC_1_PI;
        }
        return vec3<f32>(0.0);
    }
    var f = vec3<f32>(0.0);
    if bsdf_is_lambertian(b) {
        // A Lambertian base under layers.
        if wi.z > 0.0 {
            f = b.base_color * FRAC_1_PI;
        }
    } else if wi.z > 0.0 {
        let h = normalize(wo + wi);
        let cos_oh = dot(wo, h);
        let fd = dielectric_fresnel(b, cos_oh);
        f = b.base_color * ((bsdf_plastic(b) * (vec3<f32>(1.0) - fd)) * FRAC_1_PI);
        if b.alpha > 0.0 {
            let dg = ggx_d(h, b.alpha) * ggx_g2(wo, wi, b.alpha) / (4.0 * wo.z * wi.z);
            f += specular_fresnel(b, cos_oh) * dg;
        }
    }
    if bsdf_rough_glass(b) {
        f += glass_lobe(b, wo, wi, importance).xyz;
    }
    if bsdf_layered(b) {
        let vl = view_and_light(wo, wi, importance);
        f = layers_over(b, f, wo, wi, vl.view, vl.light);
    }
    return f;
}

// Solid-angle density of bsdf_local_sample drawing wi from its non-delta lobes (Bsdf::pdf).
fn bsdf_local_pdf(b_in: Bsdf, wo_in: vec3<f32>, wi_in: vec3<f32>) -> f32 {
    let q = seen_from_wo(b_in, wo_in, wi_in);
    let b = q.b;
    let wo = q.wo;
    let wi = q.wi;
    if wo.z <= 0.0 || wi.z == 0.0 {
        return 0.0;
    }
    if bsdf_is_pure_lambertian(b) {
        return max(wi.z, 0.0) * FRAC_1_PI;
    }
    let lobes = bsdf_lobes(b, wo);
    var p = 0.0;
    if wi.z > 0.0 {
        p += lobes.x * wi.z * FRAC_1_PI;
        let h = normalize(wo + wi);
        if b.alpha > 0.0 && lobes.y > 0.0 {
            p += lobes.y * ggx_visible_pdf(wo, h, b.alpha) / (4.0 * dot(wo, h));
        }
        if SCENE_HAS_EXTENSIONS && b.coat_alpha > 0.0 && lobes.w > 0.0 {
            p += rough_coat_pdf(b, lobes.w, wo, wi);
        }
    }
    if bsdf_rough_glass(b) && lobes.z > 0.0 {
        p += lobes.z * glass_lobe(b, wo, wi, false).w;
    }
    return p;
}

// Bsdf::sample_glass: the smooth dielectric (or a thin slab), chosen with probability p_lobe;
// reflection with probability F, else transmission.
fn smooth_glass_sample(b: Bsdf, wo: vec3<f32>, u_glass: f32, p_lobe: f32, importance: bool) -> BsdfSample {
    let glass = bsdf_glass(b);
    let thin = bsdf_thin(b);
    let fc = fresnel_dielectric(wo.z, b.eta);
    var f = fc.x;
    if thin {
        f = slab_reflectance(fresnel_dielectric(wo.z, thin_eta(b)).x);
    }
    if u_glass < f {
        return BsdfSample(vec3<f32>(-wo.x, -wo.y, wo.z), vec3<f32>(glass / p_lobe), p_lobe * f, true, true);
    }
    var wt = -wo;
    var scale = 1.0;
    if !thin {
        wt = normalize(vec3<f32>(-wo.x / b.eta, -wo.y / b.eta, -fc.y));
        if !importance {
            scale = 1.0 / (b.eta * b.eta);
        }
    }
    return BsdfSample(wt, b.base_color * (glass * scale / p_lobe), p_lobe * (1.0 - f), true, true);
}

// The base's weight under the layers for a delta lobe's directions (Bsdf::under_layers).
fn under_layers(b: Bsdf, wo: vec3<f32>, wi: vec3<f32>, importance: bool) -> f32 {
    if !bsdf_layered(b) {
        return 1.0;
    }
    let vl = view_and_light(wo, wi, importance);
    return layers_base_weight(b, vl.view, vl.light);
}

// wo reflected about h, with z = 0 marking a reflection into the surface (reflect_about).
fn reflect_about(wo: vec3<f32>, h: vec3<f32>) -> vec3<f32> {
    let wi = 2.0 * dot(wo, h) * h - wo;
    if wi.z <= 0.0 {
        return vec3<f32>(0.0);
    }
    return wi;
}

// Bsdf::sample_rough_glass: a visible normal, then reflection with probability F, else
// refraction through it (a thin wall: the reflection mirrored). z = 0: neither lobe's.
fn sample_rough_glass(b: Bsdf, wo: vec3<f32>, u: vec2<f32>, u_glass: f32) -> vec3<f32> {
    let h = ggx_sample_visible(wo, b.alpha, u);
    if bsdf_thin(b) {
        let r = slab_reflectance(fresnel_dielectric(dot(wo, h), thin_eta(b)).x);
        let wr = reflect_about(wo, h);
        if u_glass < r {
            return wr;
        }
        return flip_z(wr);
    }
    let fh = fresnel_dielectric(dot(wo, h), b.eta);
    let reflected = u_glass < fh.x;
    var wi: vec3<f32>;
    if reflected {
        wi = 2.0 * dot(wo, h) * h - wo;
    } else {
        wi = normalize(-wo / b.eta + (dot(wo, h) / b.eta - fh.y) * h);
    }
    // A reflection into the surface or a refraction out of it is neither lobe's.
    if (wi.z > 0.0) != reflected {
        return vec3<f32>(0.0);
    }
    return wi;
}

// Bsdf::sample: u.xy the direction, u.z the lobe (then, inside the glass lobe, reflection or
// transmission). Importance transport leaves out refraction's 1/η² (see Bsdf::sample_glass).
fn bsdf_local_sample(b: Bsdf, wo: vec3<f32>, u: vec3<f32>, importance: bool) -> BsdfSample {
    var s = no_bsdf_sample();
    if wo.z <= 0.0 {
        return s;
    }
    if bsdf_is_pure_lambertian(b) {
        let wi = cosine_hemisphere(u.xy);
        let pdf = wi.z * FRAC_1_PI;
        if pdf > 0.0 {
            s = BsdfSample(wi, b.base_color, pdf, false, true);
        }
        return s;
    }
    let lobes = bsdf_lobes(b, wo);
    let u_specular = lobes.x + lobes.y;
    let u_glass = u_specular + lobes.z;
    var wi: vec3<f32>;
    if u.z < lobes.x {
        wi = cosine_hemisphere(u.xy);
    } else if u.z < u_specular {
        if b.alpha == 0.0 {
            let wr = vec3<f32>(-wo.x, -wo.y, wo.z);
            let under = under_layers(b, wo, wr, importance);
            return BsdfSample(wr, specular_fresnel(b, wo.z) * under / lobes.y, lobes.y, true, true);
        }
        wi = reflect_about(wo, ggx_sample_visible(wo, b.alpha, u.xy));
    } else if SCENE_HAS_TRANSMISSION && lobes.z > 0.0 && (u.z < u_glass || lobes.w == 0.0) {
        let ug = clamp((u.z - u_specular) / lobes.z, 0.0, 1.0);
        if !bsdf_rough_glass(b) {
            var g = smooth_glass_sample(b, wo, ug, lobes.z, importance);
            g.weight *= under_layers(b, wo, g.wi, importance);
            return g;
        }
        wi = sample_rough_glass(b, wo, u.xy, ug);
    } else if SCENE_HAS_EXTENSIONS && lobes.w > 0.0 {
        // The coat's lobes, about its own normal; none into the surface (Bsdf::sample).
        let wo_c = wo * frame_of(b.coat_normal);
        if wo_c.z <= 0.0 {
            return s;
        }
        if b.coat_alpha == 0.0 {
            // A smooth coat: its mirror reflection, weighted by its Fresnel at the view.
            let wr = frame_to_world(b.coat_normal, vec3<f32>(-wo_c.x, -wo_c.y, wo_c.z));
            if wr.z <= 0.0 {
                return s;
            }
            let vl = view_and_light(wo, wr, importance);
            var weight = coat_weight(b, vl.view) / lobes.w;
            if importance {
                weight *= vl.view.z / vl.light.z;
            }
            return BsdfSample(wr, vec3<f32>(weight), lobes.w, true, true);
        }
        let wr_c = reflect_about(wo_c, ggx_sample_visible(wo_c, b.coat_alpha, u.xy));
        if wr_c.z == 0.0 {
            return s;
        }
        wi = frame_to_world(b.coat_normal, wr_c);
        if wi.z <= 0.0 {
            return s;
        }
    } else {
        return s;
    }
    if wi.z == 0.0 {
        return s;
    }
    let f = bsdf_local_eval(b, wo, wi, importance);
    let pdf = bsdf_local_pdf(b, wo, wi);
    if pdf > 0.0 && any(f != vec3<f32>(0.0)) {
        s = BsdfSample(wi, f * abs(wi.z) / pdf, pdf, false, true);
    }
    return s;
}
