// connect: any-hit test of the shadow rays of bounce push.b; a visible emitter sample adds its
// MIS-weighted contribution to its path's radiance (one shadow ray per path and bounce, so no
// two threads write the same path).
#import bvh

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn connect(@builtin(global_invocation_id) id: vec3<u32>) {
    let bounce = push.b;
    let queue = SHADOW_COUNTERS + bounce;
    if id.x >= queue_length(queue) {
        return;
    }
    let record = queue_entry(queue, id.x, push.count);
    let origin = shadow_origin[record];
    let dir = shadow_dir[record];
    if !any_hit(origin.xyz, dir.xyz, origin.w) {
        let value = shadow_value[record];
        let slot = bitcast<u32>(value.w);
        radiance[slot] = vec4<f32>(radiance[slot].xyz + value.xyz, 0.0);
    }
}
