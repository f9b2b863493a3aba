// light_shade: vertex y_i (i = bounce + 1) of every queued light path, as one iteration of the
// loop in src/reference/light.rs: its connection to the camera (s = i + 1, t = 1; tested and
// splatted by light_connect), then the next direction by BSDF sampling in importance mode (with
// Veach's adjoint shading-normal correction) and Russian roulette.
#import rng
#import warp
#import bvh
#import surface
#import camera
#import splat

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_shade(@builtin(global_invocation_id) id: vec3<u32>) {
    let bounce = push.b;
    if id.x >= atomicLoad(&counters[bounce]) {
        return;
    }
    let slot = ray_queue[(bounce % 2u) * push.count + id.x];
    let i = bounce + 1u;
    let index = push.first_pixel + slot;
    let dir = ray_dir[slot].xyz;
    let h = hits[slot];
    let tri = bitcast<u32>(h.w);
    if tri == MISS {
        return;
    }
    let y = interaction(Hit(h.x, h.y, h.z, tri), dir);
    if !y.scatters {
        return; // a one-sided back face
    }
    var beta = throughput[slot].xyz;
    let beta0 = throughput[slot].w;
    let wo = -dir;

    // Connect y_i to the camera.
    let cam = params.cam_position.xyz;
    let to_cam = cam - y.position;
    let d2 = dot(to_cam, to_cam);
    let wc = to_cam / sqrt(d2);
    let fs_c = bsdf_eval(y, wc);
    if any(fs_c != vec3<f32>(0.0)) {
        let proj = camera_project(y.position);
        if proj.ok {
            // Adjoint BSDF: fs · |wo·ns| |wc·ng| / (|wo·ng| |wc·ns|); times |wc·ns| from G.
            let cos_y = abs(dot(wo, y.ns)) * abs(dot(wc, y.ng)) / abs(dot(wo, y.ng));
            let g = cos_y * proj.cos_theta / d2;
            let we = camera_importance(proj.cos_theta);
            let start = offset_ray_origin(y.position, y.ng);
            push_connection(i, start, cam - start, 1.0, beta * fs_c * g * we, proj.pixel);
        }
    }
    if i + 1u >= params.max_depth {
        return;
    }

    // Extend: dims::bsdf(i) = 1 + i: [u, v, roulette, -].
    let ub = sample4(index, push.a, 1u + i, params.seed);
    let wi = frame_to_world(y.ns, cosine_hemisphere(ub.xy));
    let pdf_dir = bsdf_pdf(y, wi);
    if pdf_dir <= 0.0 {
        return;
    }
    let fs = bsdf_eval(y, wi);
    let correction = abs(dot(wo, y.ns)) * abs(dot(wi, y.ng)) / (abs(dot(wo, y.ng)) * abs(dot(wi, y.ns)));
    beta *= fs * correction * abs(dot(wi, y.ns)) / pdf_dir;
    if i + 1u >= RR_DEPTH {
        let q = min(max_component(beta) / beta0, 0.95);
        if ub.z >= q {
            return;
        }
        beta /= q;
    }
    throughput[slot] = vec4<f32>(beta, beta0);
    ray_origin[slot] = vec4<f32>(offset_ray_origin(y.position, y.ng), 0.0);
    ray_dir[slot] = vec4<f32>(wi, pdf_dir);
    let next = atomicAdd(&counters[bounce + 1u], 1u);
    ray_queue[((bounce + 1u) % 2u) * push.count + next] = slot;
}
