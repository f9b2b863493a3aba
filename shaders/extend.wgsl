// extend: closest hit of every queued ray (bounce push.b).
#import bvh

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn extend(@builtin(global_invocation_id) id: vec3<u32>) {
    let bounce = push.b;
    if id.x >= queue_length(bounce) {
        return;
    }
    let slot = ray_queue[(bounce % 2u) * push.count + queue_entry(bounce, id.x, push.count)];
    let h = closest_hit(ray_origin[slot].xyz, ray_dir[slot].xyz, infinity());
    hits[slot] = vec4<f32>(h.t, h.b1, h.b2, bitcast<f32>(h.triangle));
}
