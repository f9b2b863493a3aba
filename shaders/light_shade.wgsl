// light_shade: vertex y_i (i = bounce + 1) of every queued light path (shared/light_path.wgsl):
// its camera connection (s = i + 1, t = 1) for light_connect, then the next BSDF sample in
// importance mode and Russian roulette, with the path state in buffers.
#import light_path
#import splat
#import tile

override WORKGROUP_SIZE: u32 = 64u;
// The wavefront schedule: light_shade finds each ray's closest hit itself (shared/bvh.wgsl's
// ray_hit); the staged one runs extend first.
override EXTEND: bool = false;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_shade(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = queue_length(push.b);
    let split = queue_split(push.b);
    let root = load_root();
    for (var round = 0u; ; round++) {
        let items = claim_items(id.x, round, group.x, groups.x, claim_counter(CLAIM_SHADE, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            light_shade_ray(push.b, i, group.x, groups.x, root);
        }
    }
}

// Vertex y_i of the light path of ray `item` of the bounce's queue; `group` of `groups` picks the
// end of the queues it appends to.
fn light_shade_ray(bounce: u32, item: u32, group: u32, groups: u32, root: WideNode) {
    let slot = ray_queue[(bounce % 2u) * push.count + queue_entry(bounce, item, push.count)];
    var st: LightState;
    st.dir = ray_dir[slot].xyz;
    st.beta = throughput[slot].xyz;
    st.beta0 = throughput[slot].w;
    let i = bounce + 1u;
    let c = light_vertex(&st, ray_hit(slot, EXTEND, root), tile_pixel(slot), tile_sample(slot), i);
    if c.valid {
        push_connection(i, c.origin.xyz, c.dir, c.origin.w, c.value, c.pixel, group, groups);
    }
    if st.alive {
        throughput[slot] = vec4<f32>(st.beta, st.beta0);
        ray_origin[slot] = vec4<f32>(st.origin, 0.0);
        ray_dir[slot] = vec4<f32>(st.dir, 0.0);
        let next = queue_append(bounce + 1u, push.count, group, groups);
        ray_queue[((bounce + 1u) % 2u) * push.count + next] = slot;
    }
}
