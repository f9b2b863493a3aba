// One vertex of a camera path (src/reference/path.rs, one loop iteration), on a path state held
// by the caller: the wavefront's shade stage keeps it in buffers, the megakernel in registers.
#import sampler
#import warp
#import bvh
#import surface
#import emitter
#import camera

struct PathState {
    origin: vec3<f32>,
    dir: vec3<f32>,
    // Solid-angle pdf of the BSDF sample that made `dir`; 0 for the camera ray and after a
    // delta lobe (no MIS).
    prev_pdf: f32,
    beta: vec3<f32>,
    // The roulette reference (reference::radiance_reference): 1 / Π η'² of the refractions.
    rr_reference: f32,
    radiance: vec3<f32>,
    prev_position: vec3<f32>,
    // Whether the path goes on to another vertex.
    alive: bool,
}

// An emitter sample's shadow ray: its contribution counts when the segment is free.
struct ShadowRay {
    // xyz: origin; w: t_max.
    origin: vec4<f32>,
    dir: vec3<f32>,
    value: vec3<f32>,
    valid: bool,
}

// A camera path through pixel `pixel` for sample `sample`: the camera ray (dims::CAMERA:
// [jitter x, jitter y, -, -]) and unit throughput.
fn camera_path_start(pixel: u32, sample: u32) -> PathState {
    let jitter = camera4(pixel, sample, PATH_DIM_CAMERA);
    let px = pixel % params.width;
    let py = pixel / params.width;
    var st: PathState;
    st.origin = params.cam_position.xyz;
    st.dir = camera_ray_direction(f32(px) + jitter.x, f32(py) + jitter.y);
    st.prev_pdf = 0.0;
    st.beta = vec3<f32>(1.0);
    st.rr_reference = 1.0;
    st.radiance = vec3<f32>(0.0);
    st.alive = true;
    return st;
}

// Shades x_depth, the surface `h` the ray (*st).dir found (or a miss): adds the emission the
// BSDF sample found, returns the emitter sample's shadow ray, and samples the next direction
// ((*st).alive tells whether there is one).
fn path_vertex(st: ptr<function, PathState>, h: Hit, pixel: u32, sample: u32, depth: u32) -> ShadowRay {
    var out = ShadowRay(vec4<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), false);
    (*st).alive = false;
    let dir = (*st).dir;
    let prev_pdf = (*st).prev_pdf;
    var beta = (*st).beta;

    if h.triangle == MISS {
        // Left the scene: the environment, if any, is the emitter.
        if SCENE_HAS_ENVIRONMENT {
            var weight = 1.0;
            if prev_pdf > 0.0 {
                weight = power_heuristic(prev_pdf, params.env_radiance.w * env_pdf(dir));
            }
            (*st).radiance += beta * env_radiance_from(dir) * weight;
        }
        return out;
    }
    let x = interaction(h, dir);
    if !x.scatters {
        return out; // a one-sided back face
    }
    beta *= x.transmittance;
    let wo = -dir;

    // Strategy 1: the BSDF-sampled ray found an emitter.
    let emitter = emitter_of(x.triangle);
    if emitter != NOT_EMISSIVE {
        let e = load_emitter(emitter);
        let le = emitted(e, x.ng, wo, x.uv);
        var weight = 1.0;
        if prev_pdf > 0.0 {
            // Both pdfs in the area measure at x: p_A = p_ω · |cos θ_x| / d².
            let to_prev = x.position - (*st).prev_position;
            let d2 = dot(to_prev, to_prev);
            let cos_x = abs(dot(x.ng, wo));
            let pdf_bsdf_area = prev_pdf * cos_x / d2;
            let pdf_light_area = e.pdf_select / e.area;
            weight = power_heuristic(pdf_bsdf_area, pdf_light_area);
        }
        (*st).radiance += beta * le * weight;
    }
    if depth >= params.max_depth {
        return out;
    }

    // Strategy 2: next-event estimation (not at a delta surface); dims::EMITTER.
    let u = camera4(pixel, sample, path_dim_emitter(depth));
    if !bsdf_is_delta(x.bsdf) {
        let c = connect_emitter(x, wo, u.zxy);
        if c.valid {
            let weight = power_heuristic(c.pdf_emitter, c.pdf_bsdf);
            out = ShadowRay(c.origin, c.dir, beta * (c.value * weight), true);
        }
    }

    // Extend: wi from the BSDF; dims::BSDF: [u, v, lobe, -].
    let ub = camera4(pixel, sample, path_dim_bsdf(depth));
    let s = bsdf_sample(x, wo, ub.xyz, false);
    if !s.valid {
        return out;
    }
    beta *= s.weight;
    let rr_reference = radiance_reference((*st).rr_reference, x, s.wi);
    if depth >= RR_DEPTH {
        let q = min(max_component(beta) / rr_reference, 0.95);
        if u.w >= q {
            return out;
        }
        beta /= q;
    }
    (*st).beta = beta;
    (*st).rr_reference = rr_reference;
    (*st).prev_position = x.position;
    (*st).origin = offset_towards(x, s.wi);
    (*st).dir = s.wi;
    // After a delta lobe, emission found next has no other technique: weight 1.
    (*st).prev_pdf = select(s.pdf, 0.0, s.delta);
    (*st).alive = true;
    return out;
}
