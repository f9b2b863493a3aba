// extend: closest hit of every queued ray (bounce push.b).
#import bvh

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn extend(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = queue_length(push.b);
    let split = queue_split(push.b);
    let root = load_root();
    for (var round = 0u; ; round++) {
        let items = claim_items(id.x, round, group.x, groups.x, claim_counter(CLAIM_EXTEND, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            extend_ray(push.b, i, root);
        }
    }
}

// The closest hit of ray i of the bounce's queue.
fn extend_ray(bounce: u32, i: u32, root: WideNode) {
    let slot = ray_queue[(bounce % 2u) * push.count + queue_entry(bounce, i, push.count)];
    let h = closest_hit(root, ray_origin[slot].xyz, ray_dir[slot].xyz, infinity());
    hits[slot] = vec4<f32>(h.t, h.b1, h.b2, bitcast<f32>(h.triangle));
}
