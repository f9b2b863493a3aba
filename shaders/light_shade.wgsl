// light_shade: vertex y_i (i = bounce + 1) of every queued light path (shared/light_path.wgsl):
// its camera connection (s = i + 1, t = 1) for light_connect, then the next BSDF sample in
// importance mode and Russian roulette, with the path state in buffers.
#import light_path
#import splat

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_shade(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let bounce = push.b;
    if id.x >= queue_length(bounce) {
        return;
    }
    let slot = ray_queue[(bounce % 2u) * push.count + queue_entry(bounce, id.x, push.count)];
    var st: LightState;
    st.dir = ray_dir[slot].xyz;
    st.beta = throughput[slot].xyz;
    st.beta0 = throughput[slot].w;
    let h = hits[slot];
    let i = bounce + 1u;
    let c = light_vertex(&st, Hit(h.x, h.y, h.z, bitcast<u32>(h.w)), push.first_pixel + slot, push.a, i);
    if c.valid {
        push_connection(i, c.origin.xyz, c.dir, c.origin.w, c.value, c.pixel, group.x, groups.x);
    }
    if st.alive {
        throughput[slot] = vec4<f32>(st.beta, st.beta0);
        ray_origin[slot] = vec4<f32>(st.origin, 0.0);
        ray_dir[slot] = vec4<f32>(st.dir, 0.0);
        let next = queue_append(bounce + 1u, push.count, group.x, groups.x);
        ray_queue[((bounce + 1u) % 2u) * push.count + next] = slot;
    }
}
