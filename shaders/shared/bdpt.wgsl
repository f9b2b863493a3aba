// Bidirectional path tracing (src/reference/bdpt.rs): subpath vertices in `bdpt_vertices`, their
// densities, the MIS weight of a strategy by the ratio sweep, and the evaluation of one strategy.
#import rng
#import warp
#import bvh
#import surface
#import emitter
#import camera

const KIND_CAMERA: u32 = 0u;
const KIND_SURFACE: u32 = 1u;
// y0 on an area emitter (normal: the triangle's front).
const KIND_EMITTER: u32 = 2u;
// The environment at infinity (position: the unit direction towards it).
const KIND_ENVIRONMENT: u32 = 3u;
// Light subpath random-number groups start here (bdpt::dims::LIGHT_BASE = 1 << 30).
const LIGHT_BASE: u32 = 1073741824u;

// Vertex i of subpath `side` (0 camera, 1 light) of tile slot `slot` (`count` paths in the tile).
fn vertex_index(side: u32, slot: u32, i: u32, count: u32) -> u32 {
    return (side * count + slot) * (params.max_depth + 1u) + i;
}

fn make_vertex(kind: u32, position: vec3<f32>, ng: vec3<f32>, ns: vec3<f32>, albedo: vec3<f32>, emitter: u32, beta: vec3<f32>, pdf_fwd: f32) -> BdptVertex {
    return BdptVertex(
        vec4<f32>(position, bitcast<f32>(kind)),
        vec4<f32>(ng, pdf_fwd),
        vec4<f32>(ns, 0.0),
        vec4<f32>(beta, 0.0),
        vec4<f32>(albedo, bitcast<f32>(emitter)),
    );
}

fn surface_vertex(x: Interaction, beta: vec3<f32>) -> BdptVertex {
    return make_vertex(KIND_SURFACE, x.position, x.ng, x.ns, x.albedo, emitter_of_triangle[x.triangle], beta, 0.0);
}

fn vkind(v: BdptVertex) -> u32 {
    return bitcast<u32>(v.position.w);
}

// The area emitter the vertex emits from, or NOT_EMISSIVE.
fn vemitter(v: BdptVertex) -> u32 {
    let k = vkind(v);
    if k == KIND_SURFACE || k == KIND_EMITTER {
        return bitcast<u32>(v.albedo.w);
    }
    return NOT_EMISSIVE;
}

fn vinteraction(v: BdptVertex) -> Interaction {
    return Interaction(v.position.xyz, v.ng.xyz, v.ns.xyz, 0u, v.albedo.xyz, true);
}

// xyz: unit direction from a towards b; w: squared distance (1 when either is at infinity).
fn direction(a: BdptVertex, b: BdptVertex) -> vec4<f32> {
    if vkind(b) == KIND_ENVIRONMENT {
        return vec4<f32>(b.position.xyz, 1.0);
    }
    if vkind(a) == KIND_ENVIRONMENT {
        return vec4<f32>(-a.position.xyz, 1.0);
    }
    let d = b.position.xyz - a.position.xyz;
    let d2 = dot(d, d);
    return vec4<f32>(d / sqrt(d2), d2);
}

// A solid-angle density at `src` towards `to` in the area measure at `to`.
fn to_area(pdf_dir: f32, src: BdptVertex, to: BdptVertex) -> f32 {
    let w = direction(src, to);
    let k = vkind(to);
    if k == KIND_ENVIRONMENT {
        return pdf_dir;
    }
    if k == KIND_CAMERA {
        return pdf_dir / w.w;
    }
    return pdf_dir * abs(dot(to.ng.xyz, w.xyz)) / w.w;
}

// The pinhole's density of direction w (uniform over the film): 1 / (A cos³θ), 0 outside.
fn camera_pdf_dir(w: vec3<f32>) -> f32 {
    let proj = camera_project(params.cam_position.xyz + w);
    if !proj.ok {
        return 0.0;
    }
    let c = proj.cos_theta;
    let area = 4.0 * params.cam_right.w * params.cam_position.w;
    return 1.0 / (area * c * c * c);
}

// Light vertex `light` emitting towards `to`, in the area measure at `to`.
fn pdf_emit(light: BdptVertex, to: BdptVertex) -> f32 {
    let w = direction(light, to).xyz;
    if vkind(light) == KIND_ENVIRONMENT {
        let r = params.scene_sphere.w;
        let pdf_pos = 1.0 / (PI * r * r);
        if vkind(to) == KIND_SURFACE {
            return pdf_pos * abs(dot(to.ng.xyz, w));
        }
        return pdf_pos;
    }
    let e = vemitter(light);
    if e == NOT_EMISSIVE {
        return 0.0;
    }
    let cos_l = dot(light.ng.xyz, w);
    var pdf_dir = max(cos_l, 0.0) * FRAC_1_PI;
    if emitters[e].two_sided != 0u {
        pdf_dir = 0.5 * abs(cos_l) * FRAC_1_PI;
    }
    return to_area(pdf_dir, light, to);
}

// Density of choosing `v` as y0.
fn pdf_emitter_origin(v: BdptVertex) -> f32 {
    if vkind(v) == KIND_ENVIRONMENT {
        return params.env_radiance.w * UNIFORM_SPHERE_PDF;
    }
    let e = vemitter(v);
    if e == NOT_EMISSIVE {
        return 0.0;
    }
    return emitters[e].pdf_select / emitters[e].area;
}

// Density of `src` sampling `to`, area measure at `to`.
fn vertex_pdf(src: BdptVertex, to: BdptVertex) -> f32 {
    let k = vkind(src);
    let w = direction(src, to).xyz;
    if k == KIND_CAMERA {
        return to_area(camera_pdf_dir(w), src, to);
    }
    if k == KIND_SURFACE {
        return to_area(bsdf_pdf(vinteraction(src), w), src, to);
    }
    return pdf_emit(src, to);
}

fn pdf_ratio(rev: f32, fwd: f32) -> f32 {
    if fwd > 0.0 {
        return rev / fwd;
    }
    return 0.0;
}

// The power-heuristic weight of strategy (s, t): light vertices at bdpt_vertices[lb + i],
// camera vertices at [cb + i]; `sampled` replaces y0 (s = 1, t ≥ 2) or z0 (t = 1).
fn mis_weight(lb: u32, cb: u32, s: u32, t: u32, sampled: BdptVertex) -> f32 {
    var pt = sampled;
    if t > 1u {
        pt = bdpt_vertices[cb + t - 1u];
    }
    var qs = sampled;
    if s > 1u || (s == 1u && t == 1u) {
        qs = bdpt_vertices[lb + s - 1u];
    }
    var pt_rev: f32;
    if s > 0u {
        pt_rev = vertex_pdf(qs, pt);
    } else {
        pt_rev = pdf_emitter_origin(pt);
    }
    var pt_minus_rev = 0.0;
    if t > 1u {
        let pm = bdpt_vertices[cb + t - 2u];
        if s > 0u {
            pt_minus_rev = vertex_pdf(pt, pm);
        } else {
            pt_minus_rev = pdf_emit(pt, pm);
        }
    }
    var qs_rev = 0.0;
    var qs_minus_rev = 0.0;
    if s > 0u {
        qs_rev = vertex_pdf(pt, qs);
        if s > 1u {
            qs_minus_rev = vertex_pdf(qs, bdpt_vertices[lb + s - 2u]);
        }
    }

    var sum = 0.0;
    var r = 1.0;
    for (var i = t - 1u; i >= 1u; i--) {
        var rev = bdpt_vertices[cb + i].ns.w;
        if i == t - 1u {
            rev = pt_rev;
        } else if i + 2u == t {
            rev = pt_minus_rev;
        }
        r *= pdf_ratio(rev, bdpt_vertices[cb + i].ng.w);
        sum += r * r;
    }
    r = 1.0;
    for (var j = 0u; j < s; j++) {
        let i = s - 1u - j;
        var rev = bdpt_vertices[lb + i].ns.w;
        var fwd = bdpt_vertices[lb + i].ng.w;
        if i == s - 1u {
            rev = qs_rev;
            fwd = qs.ng.w;
        } else if i + 2u == s {
            rev = qs_minus_rev;
        }
        r *= pdf_ratio(rev, fwd);
        sum += r * r;
    }
    return 1.0 / (1.0 + sum);
}

// One evaluated strategy: its weighted contribution on `pixel`, and the shadow ray that decides
// it (origin.w = t_max; 0 when no ray is needed).
struct Strategy {
    value: vec3<f32>,
    pixel: u32,
    origin: vec4<f32>,
    dir: vec3<f32>,
    valid: bool,
}

fn no_strategy() -> Strategy {
    return Strategy(vec3<f32>(0.0), 0u, vec4<f32>(0.0), vec3<f32>(0.0), false);
}

fn camera_vertex() -> BdptVertex {
    let f = params.cam_forward.xyz;
    return make_vertex(KIND_CAMERA, params.cam_position.xyz, f, f, vec3<f32>(0.0), NOT_EMISSIVE, vec3<f32>(1.0), 1.0);
}

fn is_zero(v: vec3<f32>) -> bool {
    return all(v == vec3<f32>(0.0));
}

// Strategy (s, t) of the subpaths at lb and cb (bdpt::connect); `pixel` is the camera subpath's.
fn evaluate_strategy(lb: u32, cb: u32, s: u32, t: u32, pixel: u32, sample: u32) -> Strategy {
    var out = no_strategy();
    let cam = params.cam_position.xyz;
    if s == 0u {
        // The camera subpath's last vertex is the emitter.
        let pt = bdpt_vertices[cb + t - 1u];
        var le = vec3<f32>(0.0);
        if vkind(pt) == KIND_ENVIRONMENT {
            le = params.env_radiance.xyz;
        } else if vemitter(pt) != NOT_EMISSIVE {
            let w = direction(pt, bdpt_vertices[cb + t - 2u]).xyz;
            le = emitter_radiance(vemitter(pt), pt.ng.xyz, w);
        }
        if is_zero(le) {
            return out;
        }
        let weight = mis_weight(lb, cb, s, t, pt);
        return Strategy(pt.beta.xyz * le * weight, pixel, vec4<f32>(0.0), vec3<f32>(0.0), true);
    }
    if t == 1u {
        // y_{s-1} seen by the pinhole, splatted where it projects.
        let qs = bdpt_vertices[lb + s - 1u];
        let z0 = camera_vertex();
        if vkind(qs) == KIND_ENVIRONMENT {
            let to_env = qs.position.xyz;
            let proj = camera_project(cam + to_env);
            if !proj.ok {
                return out;
            }
            let value = params.env_radiance.xyz * camera_importance(proj.cos_theta) * proj.cos_theta * qs.beta.xyz;
            let weight = mis_weight(lb, cb, s, t, z0);
            return Strategy(value * weight, proj.pixel, vec4<f32>(cam, infinity()), to_env, true);
        }
        let proj = camera_project(qs.position.xyz);
        if !proj.ok {
            return out;
        }
        let to_cam = cam - qs.position.xyz;
        let d2 = dot(to_cam, to_cam);
        let wc = to_cam / sqrt(d2);
        var f: vec3<f32>;
        var cos_q: f32;
        var side = qs.ng.xyz;
        if vkind(qs) == KIND_EMITTER {
            let n = qs.ng.xyz;
            if dot(n, wc) <= 0.0 {
                side = -n;
            }
            f = emitter_radiance(vemitter(qs), n, wc);
            cos_q = abs(dot(n, wc));
        } else {
            // Adjoint BSDF: fs · |wo·ns| |wc·ng| / (|wo·ng| |wc·ns|); times |wc·ns| from G.
            let wo = direction(qs, bdpt_vertices[lb + s - 2u]).xyz;
            let y = vinteraction(qs);
            cos_q = abs(dot(wo, y.ns)) * abs(dot(wc, y.ng)) / abs(dot(wo, y.ng));
            f = bsdf_eval(y, wc);
        }
        if is_zero(f) {
            return out;
        }
        let g = cos_q * proj.cos_theta / d2;
        let value = qs.beta.xyz * f * g * camera_importance(proj.cos_theta);
        let weight = mis_weight(lb, cb, s, t, z0);
        let start = offset_ray_origin(qs.position.xyz, side);
        return Strategy(value * weight, proj.pixel, vec4<f32>(start, 1.0), cam - start, true);
    }
    let pt = bdpt_vertices[cb + t - 1u];
    if vkind(pt) != KIND_SURFACE {
        return out;
    }
    let z = vinteraction(pt);
    if s == 1u {
        // Next-event estimation at z_{t-1}: dims::emitter(t - 1) = 2 (t - 1) - 1.
        let u = sample4(pixel, sample, 2u * (t - 1u) - 1u, params.seed);
        let e = sample_emitter(u.xyz);
        if e.emitter < params.emitter_count {
            let to_y = e.position - z.position;
            let d2 = dot(to_y, to_y);
            let wi = to_y / sqrt(d2);
            let fs = bsdf_eval(z, wi);
            let le = emitter_radiance(e.emitter, e.normal, -wi);
            let cos_z = dot(wi, z.ns);
            if is_zero(fs) || is_zero(le) || cos_z <= 0.0 || d2 <= 0.0 {
                return out;
            }
            let start = offset_ray_origin(z.position, z.ng);
            var side = e.normal;
            if dot(e.normal, -wi) <= 0.0 {
                side = -e.normal;
            }
            let end = offset_ray_origin(e.position, side);
            let g = cos_z * abs(dot(e.normal, wi)) / d2;
            let sampled = make_vertex(KIND_EMITTER, e.position, e.normal, e.normal, vec3<f32>(0.0), e.emitter, vec3<f32>(1.0 / e.pdf), e.pdf);
            let weight = mis_weight(lb, cb, s, t, sampled);
            let value = pt.beta.xyz * fs * g * le / e.pdf;
            return Strategy(value * weight, pixel, vec4<f32>(start, 1.0), end - start, true);
        }
        let wi = uniform_sphere(u.yz);
        let pdf_dir = e.pdf * UNIFORM_SPHERE_PDF;
        let fs = bsdf_eval(z, wi);
        let cos_z = dot(wi, z.ns);
        if is_zero(fs) || cos_z <= 0.0 {
            return out;
        }
        let sampled = make_vertex(KIND_ENVIRONMENT, wi, -wi, -wi, vec3<f32>(0.0), NOT_EMISSIVE, vec3<f32>(1.0 / pdf_dir), pdf_dir);
        let weight = mis_weight(lb, cb, s, t, sampled);
        let value = pt.beta.xyz * fs * cos_z * params.env_radiance.xyz / pdf_dir;
        return Strategy(value * weight, pixel, vec4<f32>(offset_ray_origin(z.position, z.ng), infinity()), wi, true);
    }
    // y_{s-1} and z_{t-1} joined by a shadow ray.
    let qs = bdpt_vertices[lb + s - 1u];
    let y = vinteraction(qs);
    let d = y.position - z.position;
    let d2 = dot(d, d);
    let w = d / sqrt(d2);
    let fs_z = bsdf_eval(z, w);
    let fs_y = bsdf_eval(y, -w);
    let cos_z = dot(w, z.ns);
    if is_zero(fs_z) || is_zero(fs_y) || cos_z <= 0.0 || d2 <= 0.0 {
        return out;
    }
    // The light side in importance mode: adjoint correction times |w·ns| from G.
    let wo = direction(qs, bdpt_vertices[lb + s - 2u]).xyz;
    let cos_y = abs(dot(wo, y.ns)) * abs(dot(w, y.ng)) / abs(dot(wo, y.ng));
    let g = cos_z * cos_y / d2;
    let weight = mis_weight(lb, cb, s, t, pt);
    let value = qs.beta.xyz * fs_y * g * fs_z * pt.beta.xyz;
    let start = offset_ray_origin(z.position, z.ng);
    let end = offset_ray_origin(y.position, y.ng);
    return Strategy(value * weight, pixel, vec4<f32>(start, 1.0), end - start, true);
}
