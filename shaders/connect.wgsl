// connect: any-hit test of the shadow rays of bounce push.b; a visible emitter sample adds its
// MIS-weighted contribution to its path's radiance (one shadow ray per path and bounce, so no
// two threads write the same path).
#import bvh

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn connect(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = queue_length(SHADOW_COUNTERS + push.b);
    let split = queue_split(SHADOW_COUNTERS + push.b);
    let root = load_root();
    for (var round = 0u; ; round++) {
        let items = claim_items(id.x, round, group.x, groups.x, claim_counter(CLAIM_CONNECT, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            connect_ray(SHADOW_COUNTERS + push.b, i, root);
        }
    }
}

// Shadow ray i of queue `queue`.
fn connect_ray(queue: u32, i: u32, root: WideNode) {
    let record = queue_entry(queue, i, push.count);
    let origin = shadow_origin[record];
    let dir = shadow_dir[record];
    if !any_hit(root, origin.xyz, dir.xyz, origin.w) {
        let value = shadow_value[record];
        let slot = bitcast<u32>(value.w);
        radiance[slot] = vec4<f32>(radiance[slot].xyz + value.xyz, 0.0);
    }
}
