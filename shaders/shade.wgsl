// shade: one vertex x_depth (depth = bounce + 1 segments) of every queued path (shared/path.wgsl:
// emission found by BSDF sampling, MIS-weighted; one emitter sample, whose shadow ray goes to
// `connect`; the next BSDF sample; Russian roulette), with the path state in buffers.
#import path
#import tile

override WORKGROUP_SIZE: u32 = 64u;
// The wavefront schedule: shade finds each ray's closest hit itself (extend's work, without its
// dispatch and the round trip through `hits`); the staged one runs extend first.
override EXTEND: bool = false;

@compute @workgroup_size(WORKGROUP_SIZE)
fn shade(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = queue_length(push.b);
    let split = queue_split(push.b);
    let root = load_root();
    for (var round = 0u; ; round++) {
        let items = claim_items(id.x, round, group.x, groups.x, claim_counter(CLAIM_SHADE, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            shade_ray(push.b, i, group.x, groups.x, root);
        }
    }
}

// Vertex x_depth of the path of ray i of the bounce's queue; `group` of `groups` picks the end
// of the queues it appends to.
fn shade_ray(bounce: u32, i: u32, group: u32, groups: u32, root: WideNode) {
    let slot = ray_queue[(bounce % 2u) * push.count + queue_entry(bounce, i, push.count)];
    var st: PathState;
    st.dir = ray_dir[slot].xyz;
    st.prev_pdf = ray_dir[slot].w;
    st.beta = throughput[slot].xyz;
    st.rr_reference = throughput[slot].w;
    // What this vertex adds; most vertices add nothing, so the sum is read and written only
    // when there is something to add.
    st.radiance = vec3<f32>(0.0);
    st.prev_position = prev_position[slot].xyz;
    let shadow = path_vertex(&st, ray_hit(slot, EXTEND, root), tile_pixel(slot), tile_sample(slot), bounce + 1u);
    if any(st.radiance != vec3<f32>(0.0)) {
        radiance[slot] = vec4<f32>(radiance[slot].xyz + st.radiance, 0.0);
    }
    if shadow.valid {
        let record = queue_append(SHADOW_COUNTERS + bounce, push.count, group, groups);
        shadow_origin[record] = shadow.origin;
        shadow_dir[record] = vec4<f32>(shadow.dir, 0.0);
        shadow_value[record] = vec4<f32>(shadow.value, bitcast<f32>(slot));
    }
    if st.alive {
        throughput[slot] = vec4<f32>(st.beta, st.rr_reference);
        prev_position[slot] = vec4<f32>(st.prev_position, 0.0);
        ray_origin[slot] = vec4<f32>(st.origin, 0.0);
        ray_dir[slot] = vec4<f32>(st.dir, st.prev_pdf);
        let next = queue_append(bounce + 1u, push.count, group, groups);
        ray_queue[((bounce + 1u) % 2u) * push.count + next] = slot;
    }
}
