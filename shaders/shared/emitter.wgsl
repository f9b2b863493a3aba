// Emitter sampling of src/scene/emitters.rs: chosen by power, points uniform by area; and
// next-event estimation's connection of a sample to a surface point (path::connect_emitter).
#import warp
#import surface
#import environment

struct EmitterSample {
    // Area emitter index, or emitter_count for the environment.
    emitter: u32,
    position: vec3<f32>,
    normal: vec3<f32>,
    // Texture coordinates at the point, xy: TEXCOORD_0, zw: TEXCOORD_1 (only with emissive
    // textures in the scene).
    uv: vec4<f32>,
    // Area emitters: p_A = p_select / area. Environment: p_select.
    pdf: f32,
    // The area emitter's record, loaded once for the caller (every table row costs a fetch).
    record: Emitter,
}

// The entry i with cdf[i] <= u < cdf[i + 1] (as Distribution1D::sample).
fn sample_emitter_index(u: f32) -> u32 {
    // Entries of the distribution (buffers may be padded, so not arrayLength).
    let n = params.emitter_count + params.lights.x + params.has_environment;
    // partition_point: the first cdf entry > u.
    var lo = 0u;
    var hi = n + 1u;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if emitter_cdf_entry(mid) <= u {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return clamp(lo, 1u, n) - 1u;
}

// Whether emitter index i (from sample_emitter) is an area emitter rather than the environment;
// a constant where the scene has one kind only, so the other kind's code folds away.
fn is_area_emitter(i: u32) -> bool {
    if !SCENE_HAS_ENVIRONMENT && !SCENE_HAS_PUNCTUAL {
        return true;
    }
    if !SCENE_HAS_AREA_EMITTERS {
        return false;
    }
    return i < params.emitter_count;
}

// Whether emitter index i is a punctual light (light i - emitter_count).
fn is_punctual(i: u32) -> bool {
    if !SCENE_HAS_PUNCTUAL {
        return false;
    }
    return i >= params.emitter_count && i < params.emitter_count + params.lights.x;
}

fn light_kind(l: PunctualLight) -> u32 {
    return bitcast<u32>(l.direction.w);
}

// Radiant intensity of a point or spot light towards unit direction w (PunctualLight::
// intensity_towards, with the glTF spec's spot falloff).
fn light_intensity_towards(l: PunctualLight, w: vec3<f32>) -> vec3<f32> {
    if light_kind(l) != LIGHT_SPOT {
        return l.intensity.xyz;
    }
    let scale = 1.0 / max(l.cos_inner - l.cos_outer, 0.001);
    let a = clamp((dot(l.direction.xyz, w) - l.cos_outer) * scale, 0.0, 1.0);
    return l.intensity.xyz * (a * a);
}

// Density per solid angle of light_sample_emission returning w.
fn light_emission_pdf(l: PunctualLight, w: vec3<f32>) -> f32 {
    if light_kind(l) != LIGHT_SPOT {
        return UNIFORM_SPHERE_PDF;
    }
    if dot(l.direction.xyz, w) >= l.cos_outer {
        return 1.0 / (2.0 * PI * (1.0 - l.cos_outer));
    }
    return 0.0;
}

// An emission direction (uniform on the sphere, or in a spot's outer cone) and its density.
fn light_sample_emission(l: PunctualLight, u: vec2<f32>) -> vec4<f32> {
    if light_kind(l) != LIGHT_SPOT {
        return vec4<f32>(uniform_sphere(u), UNIFORM_SPHERE_PDF);
    }
    let c = 1.0 - u.x * (1.0 - l.cos_outer);
    let sn = sqrt(max(1.0 - c * c, 0.0));
    let phi = 2.0 * PI * u.y;
    let d = frame_to_world(l.direction.xyz, vec3<f32>(sn * cos(phi), sn * sin(phi), c));
    return vec4<f32>(d, light_emission_pdf(l, d));
}

// A point on the disk of radius r around c facing `towards`, r before the centre (light paths
// from a directional light or the environment; scene::punctual::disk_origin).
fn disk_origin(c: vec3<f32>, r: f32, towards: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let disk = concentric_disk(u);
    return c + r * (towards + frame_to_world(towards, vec3<f32>(disk.x, disk.y, 0.0)));
}

fn sample_emitter(u: vec3<f32>) -> EmitterSample {
    var s: EmitterSample;
    let i = sample_emitter_index(u.x);
    s.emitter = i;
    if is_punctual(i) {
        s.pdf = load_light(i - params.emitter_count).position.w;
        return s;
    }
    if !is_area_emitter(i) {
        s.pdf = params.env_radiance.w;
        return s;
    }
    let e = load_emitter(i);
    s.record = e;
    let v = triangle_vertices(e.triangle);
    let b = uniform_triangle(u.yz);
    s.position = (1.0 - b.x - b.y) * v[0] + b.x * v[1] + b.y * v[2];
    s.normal = normalize(cross(v[1] - v[0], v[2] - v[0]));
    if SCENE_HAS_EMISSIVE_TEXTURES {
        let idx = table_row(tri_info, e.triangle);
        let t0 = load_vertex(idx.x);
        let t1 = load_vertex(idx.y);
        let t2 = load_vertex(idx.z);
        let b0 = 1.0 - b.x - b.y;
        let uv0 = b0 * vec2<f32>(t0.position.w, t0.normal.w) + b.x * vec2<f32>(t1.position.w, t1.normal.w)
            + b.y * vec2<f32>(t2.position.w, t2.normal.w);
        s.uv = vec4<f32>(uv0, b0 * t0.uv1.xy + b.x * t1.uv1.xy + b.y * t2.uv1.xy);
    }
    s.pdf = e.pdf_select / e.area;
    return s;
}

// Radiance leaving area emitter `e` (unit normal `n`) towards `w` at texture coordinates `uv`
// (Scene::emitted).
fn emitted(e: Emitter, n: vec3<f32>, w: vec3<f32>, uv: vec4<f32>) -> vec3<f32> {
    if e.two_sided != 0u || dot(n, w) > 0.0 {
        let texture = bitcast<i32>(e.radiance.w);
        if SCENE_HAS_EMISSIVE_TEXTURES && texture >= 0 {
            return e.radiance.xyz * sample_texture(texture, uv).xyz;
        }
        return e.radiance.xyz;
    }
    return vec3<f32>(0.0);
}

// Radiance leaving area emitter `i` (unit normal `n`) towards `w` at `uv`.
fn emitter_radiance(i: u32, n: vec3<f32>, w: vec3<f32>, uv: vec4<f32>) -> vec3<f32> {
    return emitted(load_emitter(i), n, w, uv);
}

// An emitter sample connected to x, before any MIS weight: fs · G · Le / p in the area measure
// (the solid-angle measure for the environment), the densities of the sample and of BSDF
// sampling at x finding it, and the shadow ray that decides it (origin.w = t_max).
struct EmitterConnection {
    value: vec3<f32>,
    pdf_emitter: f32,
    pdf_bsdf: f32,
    // Area emitter index, or emitter_count for the environment.
    emitter: u32,
    // The point and its front normal; for the environment, the direction towards it.
    position: vec3<f32>,
    normal: vec3<f32>,
    origin: vec4<f32>,
    dir: vec3<f32>,
    valid: bool,
}

// From x reached from wo; x must not be a delta surface.
fn connect_emitter(x: Interaction, wo: vec3<f32>, u: vec3<f32>) -> EmitterConnection {
    var c: EmitterConnection;
    c.valid = false;
    let s = sample_emitter(u);
    c.emitter = s.emitter;
    let zero = vec3<f32>(0.0);
    if is_area_emitter(s.emitter) {
        let to_y = s.position - x.position;
        let d2 = dot(to_y, to_y);
        let wi = to_y / sqrt(d2);
        let fs = bsdf_eval(x, wo, wi, false);
        let le = emitted(s.record, s.normal, -wi, s.uv);
        let cos_x = abs(dot(wi, x.ns));
        let cos_y = abs(dot(s.normal, -wi));
        if all(fs == zero) || all(le == zero) || d2 <= 0.0 {
            return c;
        }
        let g = cos_x * cos_y / d2;
        let start = offset_towards(x, wi);
        var side = s.normal;
        if dot(s.normal, -wi) <= 0.0 {
            side = -s.normal;
        }
        let end = offset_ray_origin(s.position, side);
        c.value = fs * g * le / s.pdf;
        c.pdf_emitter = s.pdf;
        c.pdf_bsdf = bsdf_pdf(x, wo, wi) * cos_y / d2;
        c.position = s.position;
        c.normal = s.normal;
        c.origin = vec4<f32>(start, 1.0);
        c.dir = end - start;
        c.valid = true;
        return c;
    }
    if is_punctual(s.emitter) {
        // A delta emitter: no BSDF sample finds it (pdf_bsdf 0: MIS weight 1).
        let l = load_light(s.emitter - params.emitter_count);
        var wi = -l.direction.xyz;
        var le = l.intensity.xyz;
        var t_max = infinity();
        c.position = wi;
        if light_kind(l) != LIGHT_DIRECTIONAL {
            let to_y = l.position.xyz - x.position;
            let d2 = dot(to_y, to_y);
            wi = to_y / sqrt(d2);
            le = light_intensity_towards(l, -wi) / d2;
            t_max = 1.0;
            c.position = l.position.xyz;
        }
        let fs = bsdf_eval(x, wo, wi, false);
        if all(fs == zero) || all(le == zero) || any(le != le) {
            return c;
        }
        let start = offset_towards(x, wi);
        c.value = fs * abs(dot(wi, x.ns)) * le / s.pdf;
        c.pdf_emitter = s.pdf;
        c.pdf_bsdf = 0.0;
        c.normal = l.direction.xyz;
        c.origin = vec4<f32>(start, t_max);
        c.dir = select(wi, l.position.xyz - start, t_max == 1.0);
        c.valid = true;
        return c;
    }
    // The environment: a direction by its sampling (solid-angle measure).
    let es = env_sample(u.yz);
    let wi = es.dir;
    let pdf_dir = s.pdf * es.pdf;
    let fs = bsdf_eval(x, wo, wi, false);
    let cos_x = abs(dot(wi, x.ns));
    let le = env_radiance_from(wi);
    if all(fs == zero) || all(le == zero) || !(pdf_dir > 0.0) {
        return c;
    }
    c.value = fs * cos_x * le / pdf_dir;
    c.pdf_emitter = pdf_dir;
    c.pdf_bsdf = bsdf_pdf(x, wo, wi);
    c.position = wi;
    c.normal = -wi;
    c.origin = vec4<f32>(offset_towards(x, wi), infinity());
    c.dir = wi;
    c.valid = true;
    return c;
}
