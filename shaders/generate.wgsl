// generate: one camera ray per pixel of the tile at its slot's sample (tile.wgsl; the path state of
// src/reference/path.rs at its start), and the first ray queue.
#import path
#import tile

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn generate(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    let st = camera_path_start(tile_pixel(slot), tile_sample(slot));
    ray_origin[slot] = vec4<f32>(st.origin, 0.0);
    // w: solid-angle pdf of the BSDF sample that made this ray; 0 marks the camera ray.
    ray_dir[slot] = vec4<f32>(st.dir, st.prev_pdf);
    throughput[slot] = vec4<f32>(st.beta, st.rr_reference);
    radiance[slot] = vec4<f32>(st.radiance, 0.0);
    ray_queue[slot] = slot;
    if slot == 0u {
        atomicStore(&counters[0], push.count);
    }
}
