// generate: one camera ray per pixel of the tile for sample push.a (the path state of
// src/reference/path.rs at its start), and the first ray queue.
#import rng
#import camera

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn generate(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    let pixel = push.first_pixel + slot;
    let px = pixel % params.width;
    let py = pixel / params.width;
    // dims::CAMERA = 0: [jitter x, jitter y, -, -]
    let jitter = sample4(pixel, push.a, 0u, params.seed);
    let dir = camera_ray_direction(f32(px) + jitter.x, f32(py) + jitter.y);
    ray_origin[slot] = vec4<f32>(params.cam_position.xyz, 0.0);
    // w: solid-angle pdf of the BSDF sample that made this ray; 0 marks the camera ray.
    ray_dir[slot] = vec4<f32>(dir, 0.0);
    throughput[slot] = vec4<f32>(1.0);
    radiance[slot] = vec4<f32>(0.0);
    ray_queue[slot] = slot;
    if slot == 0u {
        atomicStore(&counters[0], push.count);
    }
}
