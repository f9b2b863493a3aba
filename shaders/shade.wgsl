// shade: one vertex x_depth (depth = bounce + 1 segments) of every queued path, as one iteration
// of the loop in src/reference/path.rs: emission found by BSDF sampling (MIS-weighted), one
// emitter sample (its shadow ray goes to `connect`), the next BSDF sample, Russian roulette.
#import rng
#import warp
#import bvh
#import surface
#import emitter

override WORKGROUP_SIZE: u32 = 64u;

fn push_shadow_ray(origin: vec3<f32>, dir: vec3<f32>, t_max: f32, value: vec3<f32>, slot: u32) {
    let record = atomicAdd(&counters[SHADOW_COUNTERS + push.b], 1u);
    shadow_origin[record] = vec4<f32>(origin, t_max);
    shadow_dir[record] = vec4<f32>(dir, 0.0);
    shadow_value[record] = vec4<f32>(value, bitcast<f32>(slot));
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn shade(@builtin(global_invocation_id) id: vec3<u32>) {
    let bounce = push.b;
    if id.x >= atomicLoad(&counters[bounce]) {
        return;
    }
    let slot = ray_queue[(bounce % 2u) * push.count + id.x];
    let depth = bounce + 1u;
    let pixel = push.first_pixel + slot;
    let sample = push.a;
    let seed = params.seed;
    let dir = ray_dir[slot].xyz;
    let prev_pdf = ray_dir[slot].w;
    var beta = throughput[slot].xyz;
    var l = radiance[slot].xyz;
    let h = hits[slot];
    let tri = bitcast<u32>(h.w);

    if tri == MISS {
        // Left the scene: the environment, if any, is the emitter.
        if params.has_environment != 0u {
            var weight = 1.0;
            if prev_pdf > 0.0 {
                weight = power_heuristic(prev_pdf, params.env_radiance.w * UNIFORM_SPHERE_PDF);
            }
            l += beta * params.env_radiance.xyz * weight;
            radiance[slot] = vec4<f32>(l, 0.0);
        }
        return;
    }
    let x = interaction(Hit(h.x, h.y, h.z, tri), dir);
    if !x.scatters {
        return; // a one-sided back face
    }
    let wo = -dir;

    // Strategy 1: the BSDF-sampled ray found an emitter.
    let emitter = emitter_of_triangle[x.triangle];
    if emitter != NOT_EMISSIVE {
        let le = emitter_radiance(emitter, x.ng, wo);
        var weight = 1.0;
        if prev_pdf > 0.0 {
            // Both pdfs in the area measure at x: p_A = p_ω · |cos θ_x| / d².
            let to_prev = x.position - prev_position[slot].xyz;
            let d2 = dot(to_prev, to_prev);
            let cos_x = abs(dot(x.ng, wo));
            let pdf_bsdf_area = prev_pdf * cos_x / d2;
            let pdf_light_area = emitters[emitter].pdf_select / emitters[emitter].area;
            weight = power_heuristic(pdf_bsdf_area, pdf_light_area);
        }
        l += beta * le * weight;
    }
    radiance[slot] = vec4<f32>(l, 0.0);
    if depth >= params.max_depth {
        return;
    }

    // Strategy 2: next-event estimation; dims::emitter(depth) = 2·depth - 1.
    let u = sample4(pixel, sample, 2u * depth - 1u, seed);
    let s = sample_emitter(u.xyz);
    if s.emitter < params.emitter_count {
        let to_y = s.position - x.position;
        let d2 = dot(to_y, to_y);
        let wi = to_y / sqrt(d2);
        let fs = bsdf_eval(x, wi);
        let le = emitter_radiance(s.emitter, s.normal, -wi);
        let cos_x = dot(wi, x.ns);
        let cos_y = abs(dot(s.normal, -wi));
        let zero = vec3<f32>(0.0);
        if !(all(fs == zero) || all(le == zero) || cos_x <= 0.0 || d2 <= 0.0) {
            let g = cos_x * cos_y / d2;
            let start = offset_ray_origin(x.position, x.ng);
            var side = s.normal;
            if dot(s.normal, -wi) <= 0.0 {
                side = -s.normal;
            }
            let end = offset_ray_origin(s.position, side);
            let pdf_bsdf_area = bsdf_pdf(x, wi) * cos_y / d2;
            let weight = power_heuristic(s.pdf, pdf_bsdf_area);
            let contribution = fs * g * le / s.pdf * weight;
            push_shadow_ray(start, end - start, 1.0, beta * contribution, slot);
        }
    } else {
        // The environment: a direction uniform on the sphere (solid-angle measure).
        let wi = uniform_sphere(u.yz);
        let pdf_dir = s.pdf * UNIFORM_SPHERE_PDF;
        let fs = bsdf_eval(x, wi);
        let cos_x = dot(wi, x.ns);
        if !(all(fs == vec3<f32>(0.0)) || cos_x <= 0.0) {
            let weight = power_heuristic(pdf_dir, bsdf_pdf(x, wi));
            let contribution = fs * cos_x * params.env_radiance.xyz / pdf_dir * weight;
            push_shadow_ray(offset_ray_origin(x.position, x.ng), wi, infinity(), beta * contribution, slot);
        }
    }

    // Extend: wi ∝ cos θ about the shading normal; dims::bsdf(depth) = 2·depth.
    let ub = sample4(pixel, sample, 2u * depth, seed);
    let wi = frame_to_world(x.ns, cosine_hemisphere(ub.xy));
    let pdf_dir = bsdf_pdf(x, wi);
    if pdf_dir <= 0.0 {
        return;
    }
    let fs = bsdf_eval(x, wi);
    let cos_s = dot(wi, x.ns);
    beta *= fs * cos_s / pdf_dir;
    if depth >= RR_DEPTH {
        let q = min(max_component(beta), 0.95);
        if u.w >= q {
            return;
        }
        beta /= q;
    }
    throughput[slot] = vec4<f32>(beta, 0.0);
    prev_position[slot] = vec4<f32>(x.position, 0.0);
    ray_origin[slot] = vec4<f32>(offset_ray_origin(x.position, x.ng), 0.0);
    ray_dir[slot] = vec4<f32>(wi, pdf_dir);
    let next = atomicAdd(&counters[bounce + 1u], 1u);
    ray_queue[((bounce + 1u) % 2u) * push.count + next] = slot;
}
