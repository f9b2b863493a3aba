// A light path (src/reference/light.rs) on a state held by the caller: light_generate and
// light_shade keep it in buffers, light_megakernel in registers. Each vertex yields at most one
// camera connection, which the caller tests for visibility and splats.
#import sampler
#import warp
#import bvh
#import surface
#import camera
#import emitter

struct LightState {
    origin: vec3<f32>,
    dir: vec3<f32>,
    beta: vec3<f32>,
    // The throughput's start, which Russian roulette compares against.
    beta0: f32,
    // Whether there is a ray to extend.
    alive: bool,
}

// A camera connection: its value splats onto `pixel` when the segment is free.
struct Connection {
    // xyz: origin; w: t_max.
    origin: vec4<f32>,
    dir: vec3<f32>,
    value: vec3<f32>,
    pixel: u32,
    valid: bool,
}

// y0 on an emitter chosen by power (or the environment), its connection to the camera
// (s = 1, t = 1), and the first ray with β = Le · cos / (p_A(y0) · p_ω).
fn light_start(st: ptr<function, LightState>, index: u32, sample: u32) -> Connection {
    var out = Connection(vec4<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), 0u, false);
    (*st).alive = false;
    // dims::EMITTER: [u, v, choice, side]; dims::EMISSION_DIR: [u, v, -, -]
    let u = light4(index, sample, LIGHT_DIM_EMITTER);
    let ud = light4(index, sample, LIGHT_DIM_EMISSION_DIR);
    let s = sample_emitter(u.zxy);
    var origin: vec3<f32>;
    var dir: vec3<f32>;
    var beta: vec3<f32>;
    let cam = params.cam_position.xyz;
    if is_punctual(s.emitter) {
        // A delta emitter: the camera cannot see it (no s = 1, t = 1), as path tracing cannot.
        let l = load_light(s.emitter - params.emitter_count);
        if light_kind(l) == LIGHT_DIRECTIONAL {
            let r = params.scene_sphere.w;
            origin = disk_origin(params.scene_sphere.xyz, r, -l.direction.xyz, ud.xy);
            dir = l.direction.xyz;
            beta = l.intensity.xyz * (PI * r * r) / s.pdf;
        } else {
            let e = light_sample_emission(l, ud.xy);
            let i = light_intensity_towards(l, e.xyz);
            if !(e.w > 0.0) || all(i == vec3<f32>(0.0)) {
                return out;
            }
            origin = l.position.xyz;
            dir = e.xyz;
            beta = i / (s.pdf * e.w);
        }
    } else if is_area_emitter(s.emitter) {
        let y0 = s.position;
        let normal = s.normal;
        let to_cam = cam - y0;
        let d2 = dot(to_cam, to_cam);
        let w = to_cam / sqrt(d2);
        let le0 = emitted(s.record, normal, w, s.uv);
        if any(le0 != vec3<f32>(0.0)) {
            let proj = camera_project(y0);
            if proj.ok {
                var side0 = normal;
                if dot(normal, w) <= 0.0 {
                    side0 = -normal;
                }
                let g = abs(dot(normal, w)) * proj.cos_theta / d2;
                let we = camera_importance(proj.cos_theta);
                let start = offset_ray_origin(y0, side0);
                out = Connection(vec4<f32>(start, 1.0), cam - start, le0 * g * we / s.pdf, proj.pixel, true);
            }
        }
        // Emit from the front (or either side of a double-sided emitter).
        var side = normal;
        var side_pdf = 1.0;
        if s.record.two_sided != 0u {
            side_pdf = 0.5;
            if !(u.w < 0.5) {
                side = -normal;
            }
        }
        let local = cosine_hemisphere(ud.xy);
        dir = frame_to_world(side, local);
        let pdf_dir = side_pdf * local.z * FRAC_1_PI;
        if pdf_dir <= 0.0 {
            return out;
        }
        let le = emitted(s.record, side, dir, s.uv);
        beta = le * local.z / (s.pdf * pdf_dir);
        origin = offset_ray_origin(y0, side);
    } else {
        // The environment "vertex" is a direction: light arrives from to_env.
        let es = env_sample(u.xy);
        let to_env = es.dir;
        let pdf_dir = s.pdf * es.pdf;
        let le = env_radiance_from(to_env);
        if all(le == vec3<f32>(0.0)) || !(pdf_dir > 0.0) {
            return out;
        }
        let proj = camera_project(cam + to_env);
        if proj.ok {
            let we = camera_importance(proj.cos_theta);
            out = Connection(vec4<f32>(cam, infinity()), to_env, le * we * proj.cos_theta / pdf_dir, proj.pixel, true);
        }
        // A ray towards the scene from a disk of its radius, perpendicular to the light.
        let r = params.scene_sphere.w;
        let pdf_pos = 1.0 / (PI * r * r);
        origin = disk_origin(params.scene_sphere.xyz, r, to_env, ud.xy);
        dir = -to_env;
        beta = le / (pdf_pos * pdf_dir);
    }
    (*st).origin = origin;
    (*st).dir = dir;
    (*st).beta = beta;
    (*st).beta0 = max_component(beta);
    (*st).alive = params.max_depth >= 2u;
    return out;
}

// Vertex y_i that the ray (*st).dir found (`h`, or a miss): its camera connection, then the next
// direction by BSDF sampling in importance mode and Russian roulette.
fn light_vertex(st: ptr<function, LightState>, h: Hit, index: u32, sample: u32, i: u32) -> Connection {
    var out = Connection(vec4<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), 0u, false);
    (*st).alive = false;
    let dir = (*st).dir;
    if h.triangle == MISS {
        return out;
    }
    let y = interaction(h, dir);
    if !y.scatters {
        return out; // a one-sided back face
    }
    var beta = (*st).beta * y.transmittance;
    let beta0 = (*st).beta0;
    let wo = -dir;

    // Connect y_i to the camera.
    let cam = params.cam_position.xyz;
    let to_cam = cam - y.position;
    let d2 = dot(to_cam, to_cam);
    let wc = to_cam / sqrt(d2);
    var fs_c = vec3<f32>(0.0);
    if !bsdf_is_delta(y.bsdf) {
        fs_c = bsdf_eval(y, wo, wc, true);
    }
    if any(fs_c != vec3<f32>(0.0)) {
        let proj = camera_project(y.position);
        if proj.ok {
            // Adjoint BSDF: fs · |wo·ns| |wc·ng| / (|wo·ng| |wc·ns|); times |wc·ns| from G.
            let cos_y = abs(dot(wo, y.ns)) * abs(dot(wc, y.ng)) / abs(dot(wo, y.ng));
            let g = cos_y * proj.cos_theta / d2;
            let we = camera_importance(proj.cos_theta);
            let start = offset_towards(y, wc);
            out = Connection(vec4<f32>(start, 1.0), cam - start, beta * fs_c * g * we, proj.pixel, true);
        }
    }
    if i + 1u >= params.max_depth {
        return out;
    }

    // Extend in importance mode: dims::BSDF: [u, v, roulette, lobe].
    let ub = light4(index, sample, light_dim_bsdf(i));
    let s = bsdf_sample(y, wo, ub.xyw, true);
    if !s.valid {
        return out;
    }
    beta *= s.weight;
    if i + 1u >= RR_DEPTH {
        let q = min(max_component(beta) / beta0, 0.95);
        if ub.z >= q {
            return out;
        }
        beta /= q;
    }
    (*st).beta = beta;
    (*st).origin = offset_towards(y, s.wi);
    (*st).dir = s.wi;
    (*st).alive = true;
    return out;
}
