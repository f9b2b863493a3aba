// light_connect: visibility of the camera connections of light vertex y_k (k = push.b), or of
// bdpt's connections of paths of k + 1 segments; a free segment splats its value onto its pixel
// (fixed point, see shared/splat.wgsl).
#import bvh
#import splat

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_connect(@builtin(global_invocation_id) id: vec3<u32>) {
    let queue = SHADOW_COUNTERS + push.b;
    if id.x >= queue_length(queue) {
        return;
    }
    let record = queue_entry(queue, id.x, push.count);
    let origin = shadow_origin[record];
    let dir = shadow_dir[record];
    if !any_hit(origin.xyz, dir.xyz, origin.w) {
        let value = shadow_value[record];
        let strategy = bitcast<u32>(dir.w);
        if strategy == 0u {
            splat(bitcast<u32>(value.w), value.xyz);
        } else {
            splat_strategy(bitcast<u32>(value.w), value.xyz, strategy - 1u);
        }
    }
}
