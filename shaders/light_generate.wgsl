// light_generate: the start of a light path (src/reference/light.rs): y0 on an emitter chosen by
// power (or the environment), its connection to the camera (s = 1, t = 1), and the first ray,
// with β = Le · cos / (p_A(y0) · p_ω).
#import rng
#import warp
#import bvh
#import camera
#import emitter
#import splat

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_generate(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    let index = push.first_pixel + slot;
    // dims::EMITTER = 0: [choice, u, v, side]; dims::EMISSION_DIR = 1: [u, v, -, -]
    let u = sample4(index, push.a, 0u, params.seed);
    let ud = sample4(index, push.a, 1u, params.seed);
    let s = sample_emitter(u.xyz);
    var origin: vec3<f32>;
    var dir: vec3<f32>;
    var beta: vec3<f32>;
    let cam = params.cam_position.xyz;
    if s.emitter < params.emitter_count {
        let y0 = s.position;
        let normal = s.normal;
        let to_cam = cam - y0;
        let d2 = dot(to_cam, to_cam);
        let w = to_cam / sqrt(d2);
        let le0 = emitter_radiance(s.emitter, normal, w);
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
                push_connection(0u, start, cam - start, 1.0, le0 * g * we / s.pdf, proj.pixel);
            }
        }
        // Emit from the front (or either side of a double-sided emitter).
        var side = normal;
        var side_pdf = 1.0;
        if emitters[s.emitter].two_sided != 0u {
            side_pdf = 0.5;
            if !(u.w < 0.5) {
                side = -normal;
            }
        }
        let local = cosine_hemisphere(ud.xy);
        dir = frame_to_world(side, local);
        let pdf_dir = side_pdf * local.z * FRAC_1_PI;
        if pdf_dir <= 0.0 {
            return;
        }
        let le = emitter_radiance(s.emitter, side, dir);
        beta = le * local.z / (s.pdf * pdf_dir);
        origin = offset_ray_origin(y0, side);
    } else {
        // The environment "vertex" is a direction: light arrives from to_env.
        let to_env = uniform_sphere(u.yz);
        let pdf_dir = s.pdf * UNIFORM_SPHERE_PDF;
        let proj = camera_project(cam + to_env);
        if proj.ok {
            let we = camera_importance(proj.cos_theta);
            push_connection(0u, cam, to_env, infinity(), params.env_radiance.xyz * we * proj.cos_theta / pdf_dir, proj.pixel);
        }
        // A ray towards the scene from a disk of its radius, perpendicular to the light.
        let r = params.scene_sphere.w;
        let disk = concentric_disk(ud.xy);
        let pdf_pos = 1.0 / (PI * r * r);
        origin = params.scene_sphere.xyz + r * (to_env + frame_to_world(to_env, vec3<f32>(disk.x, disk.y, 0.0)));
        dir = -to_env;
        beta = params.env_radiance.xyz / (pdf_pos * pdf_dir);
    }
    if params.max_depth < 2u {
        return;
    }
    ray_origin[slot] = vec4<f32>(origin, 0.0);
    ray_dir[slot] = vec4<f32>(dir, 0.0);
    // w: the throughput's start, which Russian roulette compares against.
    throughput[slot] = vec4<f32>(beta, max_component(beta));
    let next = atomicAdd(&counters[0], 1u);
    ray_queue[next] = slot;
}
