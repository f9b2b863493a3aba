// The layers over the base BSDF (src/bsdf/layers.rs, sheen.rs, iridescence.rs): a clearcoat, a
// Charlie sheen and an iridescent film. Without extended materials in the scene
// (SCENE_HAS_EXTENSIONS false) the stand-ins at the end take their place: the driver then
// compiles none of this.

#if SCENE_HAS_EXTENSIONS

// sheen::d: the Charlie distribution at cos θh, α = roughness².
fn sheen_d(cos_h: f32, alpha: f32) -> f32 {
    let sin2 = max(1.0 - cos_h * cos_h, 0.0);
    return (2.0 + 1.0 / alpha) * pow(sin2, 0.5 / alpha) / (2.0 * PI);
}

// sheen::l: the fitted exponent of the visibility's Λ.
fn sheen_l(x: f32, alpha: f32) -> f32 {
    let t = (1.0 - alpha) * (1.0 - alpha);
    let a = mix(21.5473, 25.3245, t);
    let b = mix(3.82987, 3.32435, t);
    let c = mix(0.19823, 0.16801, t);
    let d = mix(-1.97760, -1.27393, t);
    let e = mix(-4.32054, -4.85967, t);
    return a / (1.0 + b * pow(x, c)) + d * x + e;
}

fn sheen_lambda(cos: f32, alpha: f32) -> f32 {
    if cos < 0.5 {
        return exp(sheen_l(cos, alpha));
    }
    return exp(2.0 * sheen_l(0.5, alpha) - sheen_l(1.0 - cos, alpha));
}

// sheen::eval: a white sheen's f (no cosine), wo.z, wi.z > 0.
fn sheen_eval(wo: vec3<f32>, wi: vec3<f32>, roughness: f32) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    let alpha = roughness * roughness;
    let h = normalize(wo + wi);
    let f = sheen_d(h.z, alpha) / ((1.0 + sheen_lambda(wo.z, alpha) + sheen_lambda(wi.z, alpha)) * 4.0 * wo.z * wi.z);
    if f < infinity() {
        return f;
    }
    return 0.0;
}

// sheen::albedo from its table texture (sheen::albedo_texels: 16 bits in red and green).
fn sheen_albedo(mu: f32, roughness: f32, table: i32) -> f32 {
    if !SCENE_HAS_TEXTURES || table < 0 {
        return 0.0;
    }
    let n = f32(SHEEN_ALBEDO_SIZE);
    let uv = (vec2<f32>(clamp(mu, 0.0, 1.0), clamp(roughness, 0.0, 1.0)) * (n - 1.0) + 0.5) / n;
    let t = sample_texture(table, vec4<f32>(uv, 0.0, 0.0));
    return (t.x * 255.0 * 256.0 + t.y * 255.0) / 65535.0 * SHEEN_ALBEDO_MAX;
}

fn bsdf_has_sheen(b: Bsdf) -> bool {
    return max(b.sheen_color.x, max(b.sheen_color.y, b.sheen_color.z)) > 0.0;
}

// Layers::any: a coat or a sheen over the base.
fn bsdf_layered(b: Bsdf) -> bool {
    return (b.coat > 0.0 || bsdf_has_sheen(b));
}

// Layers::coat_weight: coat · F_c at |n_c·view|, F0 = 0.04.
fn coat_weight(b: Bsdf, view: vec3<f32>) -> f32 {
    if b.coat <= 0.0 {
        return 0.0;
    }
    return b.coat * (0.04 + 0.96 * schlick_weight(abs(dot(view, b.coat_normal))));
}

// Layers::sheen_scaling.
fn sheen_scaling(b: Bsdf, view: vec3<f32>, light: vec3<f32>) -> f32 {
    if !bsdf_has_sheen(b) {
        return 1.0;
    }
    let m = max(b.sheen_color.x, max(b.sheen_color.y, b.sheen_color.z));
    let ev = 1.0 - m * min(sheen_albedo(abs(view.z), b.sheen_roughness, b.sheen_table), 1.0);
    let el = 1.0 - m * min(sheen_albedo(abs(light.z), b.sheen_roughness, b.sheen_table), 1.0);
    return max(min(ev, el), 0.0);
}

// Layers::base_weight.
fn layers_base_weight(b: Bsdf, view: vec3<f32>, light: vec3<f32>) -> f32 {
    return (1.0 - coat_weight(b, view)) * sheen_scaling(b, view, light);
}

// Layers::sheen_weight: the sheen's share of the cosine-weighted technique.
fn sheen_weight(b: Bsdf, wo: vec3<f32>) -> f32 {
    if !bsdf_has_sheen(b) {
        return 0.0;
    }
    return (1.0 - coat_weight(b, wo)) * mean3(b.sheen_color) * min(sheen_albedo(wo.z, b.sheen_roughness, b.sheen_table), 1.0);
}

// Layers::coat_pair: wo and wi in the coat's frame and their half vector (valid: both above
// the coat).
struct CoatPair {
    wo_c: vec3<f32>,
    wi_c: vec3<f32>,
    h: vec3<f32>,
    valid: bool,
}

fn coat_pair(b: Bsdf, wo: vec3<f32>, wi: vec3<f32>) -> CoatPair {
    let m = frame_of(b.coat_normal);
    let wo_c = wo * m;
    let wi_c = wi * m;
    return CoatPair(wo_c, wi_c, normalize(wo_c + wi_c), wo_c.z > 0.0 && wi_c.z > 0.0);
}

// Layers::rough_coat: coat × GGX about n_c, times n_c·l / n·l.
fn rough_coat(b: Bsdf, wo: vec3<f32>, wi: vec3<f32>, light: vec3<f32>) -> f32 {
    let c = coat_pair(b, wo, wi);
    if !c.valid {
        return 0.0;
    }
    let a = b.coat_alpha;
    let dg = ggx_d(c.h, a) * ggx_g2(c.wo_c, c.wi_c, a) / (4.0 * c.wo_c.z * c.wi_c.z);
    let light_c = light * frame_of(b.coat_normal);
    return b.coat * (0.04 + 0.96 * schlick_weight(dot(c.wo_c, c.h))) * dg * (light_c.z / light.z);
}

// Layers::rough_coat_pdf: the coat's visible normals about n_c, times p_lobe.
fn rough_coat_pdf(b: Bsdf, p_lobe: f32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    let c = coat_pair(b, wo, wi);
    if !c.valid {
        return 0.0;
    }
    return p_lobe * ggx_visible_pdf(c.wo_c, c.h, b.coat_alpha) / (4.0 * dot(c.wo_c, c.h));
}

// Layers::over: the layered f from the base's.
fn layers_over(b: Bsdf, f_base: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>, view: vec3<f32>, light: vec3<f32>) -> vec3<f32> {
    var f = f_base * sheen_scaling(b, view, light);
    if wi.z > 0.0 && bsdf_has_sheen(b) {
        // sheen::normalization: the lobe's albedo at most 1.
        let r = b.sheen_roughness;
        let norm = max(max(sheen_albedo(wo.z, r, b.sheen_table), sheen_albedo(wi.z, r, b.sheen_table)), 1.0);
        f += b.sheen_color * (sheen_eval(wo, wi, r) / norm);
    }
    f *= 1.0 - coat_weight(b, view);
    if wi.z > 0.0 && b.coat > 0.0 && b.coat_alpha > 0.0 {
        f += vec3<f32>(rough_coat(b, wo, wi, light));
    }
    return f;
}

// iridescence::sensitivity: the colour matching functions' response to a path difference.
fn iridescence_sensitivity(opd: f32, shift: vec3<f32>) -> vec3<f32> {
    let phase = 2.0 * PI * opd * 1e-9;
    let val = vec3<f32>(5.4856e-13, 4.4201e-13, 5.2481e-13);
    let pos = vec3<f32>(1.6810e6, 1.7953e6, 2.2084e6);
    let v = vec3<f32>(4.3278e9, 9.3046e9, 6.6121e9);
    var xyz = val * sqrt(2.0 * PI * v) * cos(pos * phase + shift) * exp(-phase * phase * v);
    xyz.x += 9.7470e-14 * sqrt(2.0 * PI * 4.5282e9) * cos(2.2399e6 * phase + shift.x) * exp(-4.5282e9 * phase * phase);
    xyz /= 1.0685e-7;
    let m = mat3x3<f32>(
        vec3<f32>(3.2404542, -0.969266, 0.0556434),
        vec3<f32>(-1.5371385, 1.8760108, -0.2040259),
        vec3<f32>(-0.4985314, 0.041556, 1.0572252),
    );
    return m * xyz;
}

fn ior_f0(n1: vec3<f32>, n2: f32) -> vec3<f32> {
    let r = (n1 - vec3<f32>(n2)) / (n1 + vec3<f32>(n2));
    return r * r;
}

// iridescence::fresnel: a thin film's reflectance over a base of F0 `f0`.
fn iridescence_fresnel(cos: f32, film_ior: f32, thickness: f32, f0: vec3<f32>) -> vec3<f32> {
    let cos1 = clamp(cos, 0.0, 1.0);
    let t = clamp(thickness / 30.0, 0.0, 1.0);
    let eta2 = 1.0 + (film_ior - 1.0) * t * t * (3.0 - 2.0 * t);
    let sin2_t2 = (1.0 - cos1 * cos1) / (eta2 * eta2);
    let cos2_t2 = 1.0 - sin2_t2;
    if cos2_t2 < 0.0 {
        return vec3<f32>(1.0);
    }
    let cos2 = sqrt(cos2_t2);
    let w1 = schlick_weight(cos1);
    let r0 = ior_f0(vec3<f32>(eta2), 1.0).x;
    let r12 = r0 + (1.0 - r0) * w1;
    let t121 = 1.0 - r12;
    var phi12 = 0.0;
    if eta2 < 1.0 {
        phi12 = PI;
    }
    let phi21 = PI - phi12;
    let sqrt_f0 = sqrt(clamp(f0, vec3<f32>(0.0), vec3<f32>(0.9999)));
    let base_ior = (vec3<f32>(1.0) + sqrt_f0) / (vec3<f32>(1.0) - sqrt_f0);
    let r1 = ior_f0(base_ior, eta2);
    let r23 = r1 + (vec3<f32>(1.0) - r1) * schlick_weight(cos2);
    let phi23 = select(vec3<f32>(0.0), vec3<f32>(PI), base_ior < vec3<f32>(eta2));
    let opd = 2.0 * eta2 * thickness * cos2;
    let phi = vec3<f32>(phi21) + phi23;
    let r123 = clamp(r12 * r23, vec3<f32>(1e-5), vec3<f32>(0.9999));
    let r123_sqrt = sqrt(r123);
    let rs = t121 * t121 * r23 / (vec3<f32>(1.0) - r123);
    var total = vec3<f32>(r12) + rs;
    var cm = rs - vec3<f32>(t121);
    for (var m = 1; m <= 2; m++) {
        cm *= r123_sqrt;
        total += cm * 2.0 * iridescence_sensitivity(f32(m) * opd, f32(m) * phi);
    }
    return max(total, vec3<f32>(0.0));
}

// Layers::iridescent: a specular Fresnel with the film mixed in.
fn iridescent(b: Bsdf, f: vec3<f32>, cos: f32, f0: vec3<f32>) -> vec3<f32> {
    if b.iridescence <= 0.0 {
        return f;
    }
    return mix(f, iridescence_fresnel(abs(cos), b.iridescence_ior, b.iridescence_thickness, f0), b.iridescence);
}

#else

fn bsdf_has_sheen(b: Bsdf) -> bool {
    return false;
}

fn bsdf_layered(b: Bsdf) -> bool {
    return false;
}

fn coat_weight(b: Bsdf, view: vec3<f32>) -> f32 {
    return 0.0;
}

fn layers_base_weight(b: Bsdf, view: vec3<f32>, light: vec3<f32>) -> f32 {
    return 1.0;
}

fn sheen_weight(b: Bsdf, wo: vec3<f32>) -> f32 {
    return 0.0;
}

fn rough_coat_pdf(b: Bsdf, p_lobe: f32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    return 0.0;
}

fn layers_over(b: Bsdf, f_base: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>, view: vec3<f32>, light: vec3<f32>) -> vec3<f32> {
    return f_base;
}

fn iridescent(b: Bsdf, f: vec3<f32>, cos: f32, f0: vec3<f32>) -> vec3<f32> {
    return f;
}

#endif
