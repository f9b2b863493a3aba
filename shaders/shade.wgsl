// shade: one vertex x_depth (depth = bounce + 1 segments) of every queued path (shared/path.wgsl:
// emission found by BSDF sampling, MIS-weighted; one emitter sample, whose shadow ray goes to
// `connect`; the next BSDF sample; Russian roulette), with the path state in buffers.
#import path

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn shade(@builtin(global_invocation_id) id: vec3<u32>) {
    let bounce = push.b;
    if id.x >= atomicLoad(&counters[bounce]) {
        return;
    }
    let slot = ray_queue[(bounce % 2u) * push.count + id.x];
    var st: PathState;
    st.dir = ray_dir[slot].xyz;
    st.prev_pdf = ray_dir[slot].w;
    st.beta = throughput[slot].xyz;
    st.radiance = radiance[slot].xyz;
    st.prev_position = prev_position[slot].xyz;
    let h = hits[slot];
    let shadow = path_vertex(&st, Hit(h.x, h.y, h.z, bitcast<u32>(h.w)), push.first_pixel + slot, push.a, bounce + 1u);
    radiance[slot] = vec4<f32>(st.radiance, 0.0);
    if shadow.valid {
        let record = atomicAdd(&counters[SHADOW_COUNTERS + bounce], 1u);
        shadow_origin[record] = shadow.origin;
        shadow_dir[record] = vec4<f32>(shadow.dir, 0.0);
        shadow_value[record] = vec4<f32>(shadow.value, bitcast<f32>(slot));
    }
    if st.alive {
        throughput[slot] = vec4<f32>(st.beta, 0.0);
        prev_position[slot] = vec4<f32>(st.prev_position, 0.0);
        ray_origin[slot] = vec4<f32>(st.origin, 0.0);
        ray_dir[slot] = vec4<f32>(st.dir, st.prev_pdf);
        let next = atomicAdd(&counters[bounce + 1u], 1u);
        ray_queue[((bounce + 1u) % 2u) * push.count + next] = slot;
    }
}
