// bvh_order: the closest hits of given rays, taken in the order of a queue of their slots: the
// traversal on its own, for the bench that times one ray order against another
// (benches/ray_order.rs). Item i traces the ray in slot ray_queue[i] and writes its hit there,
// and with COUNT_ITERATIONS the iterations of its traversal loop to shadow_value[slot].x.
#import bvh

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn bvh_order(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= push.count {
        return;
    }
    let slot = ray_queue[i];
    traversal_iterations = 0u;
    let h = closest_hit(load_root(), ray_origin[slot].xyz, ray_dir[slot].xyz, infinity());
    hits[slot] = vec4<f32>(h.t, h.b1, h.b2, bitcast<f32>(h.triangle));
    if COUNT_ITERATIONS {
        shadow_value[slot] = vec4<f32>(f32(traversal_iterations), 0.0, 0.0, 0.0);
    }
}
