// light_connect: visibility of the camera connections of light vertex y_k (k = push.b), or of
// bdpt's connections of paths of k + 1 segments; a free segment splats its value onto its pixel
// (fixed point, see shared/splat.wgsl).
#import bvh
#import splat

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_connect(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = queue_length(SHADOW_COUNTERS + push.b);
    let split = queue_split(SHADOW_COUNTERS + push.b);
    let root = load_root();
    for (var round = 0u; ; round++) {
        let items = claim_items(id.x, round, group.x, groups.x, claim_counter(CLAIM_CONNECT, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            light_connect_ray(SHADOW_COUNTERS + push.b, i, root, u32(second_half(group.x, groups.x)));
        }
    }
}

// Shadow ray i of queue `queue`; `copy` picks the strategy counts' copy (splat_strategy).
fn light_connect_ray(queue: u32, i: u32, root: WideNode, copy: u32) {
    let record = queue_entry(queue, i, push.count);
    let origin = shadow_origin[record];
    let dir = shadow_dir[record];
    if !any_hit(root, origin.xyz, dir.xyz, origin.w) {
        let value = shadow_value[record];
        let strategy = bitcast<u32>(dir.w);
        if strategy == 0u {
            splat(bitcast<u32>(value.w), value.xyz);
        } else {
            splat_strategy(bitcast<u32>(value.w), value.xyz, strategy - 1u, copy);
        }
    }
}
