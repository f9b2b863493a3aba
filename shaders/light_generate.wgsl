// light_generate: the start of every light path of the tile (shared/light_path.wgsl), its
// camera connection for light_connect, and the first ray queue.
#import light_path
#import splat
#import tile

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_generate(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    var st: LightState;
    let c = light_start(&st, tile_pixel(slot), tile_sample(slot));
    if c.valid {
        push_connection(0u, c.origin.xyz, c.dir, c.origin.w, c.value, c.pixel, group.x, groups.x);
    }
    if st.alive {
        ray_origin[slot] = vec4<f32>(st.origin, 0.0);
        ray_dir[slot] = vec4<f32>(st.dir, 0.0);
        throughput[slot] = vec4<f32>(st.beta, st.beta0);
        let next = queue_append(0u, push.count, group.x, groups.x);
        ray_queue[next] = slot;
    }
}
