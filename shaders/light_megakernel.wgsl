// light_megakernel: whole light paths in one dispatch (one per slot of the tile), with the same
// shared functions as light_generate and light_shade, splatting as they go.
#import light_path
#import splat
#import tile

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn light_megakernel(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    let index = tile_pixel(slot);
    let sample = tile_sample(slot);
    var st: LightState;
    var rays = 0u;
    var connections = 0u;
    var c = light_start(&st, index, sample);
    let root = load_root();
    for (var i = 1u; ; i++) {
        if c.valid {
            connections += 1u;
            if !any_hit(root, c.origin.xyz, c.dir, c.origin.w) {
                splat(c.pixel, c.value);
            }
        }
        if !st.alive {
            break;
        }
        let h = closest_hit(root, st.origin, st.dir, infinity());
        rays += 1u;
        c = light_vertex(&st, h, index, sample, i);
    }
    atomicAdd(&counter_totals[0], rays);
    atomicAdd(&counter_totals[SHADOW_COUNTERS], connections);
}
