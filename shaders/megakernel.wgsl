// megakernel: whole camera paths in one dispatch (one thread per slot of the tile, its pixel and sample from tile.wgsl),
// with the same shared functions as the wavefront stages and the path state in registers: the
// other side of the wavefront-versus-megakernel comparison.
#import path
#import film
#import tile

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn megakernel(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    let pixel = tile_pixel(slot);
    let sample = tile_sample(slot);
    var st = camera_path_start(pixel, sample);
    let root = load_root();
    var rays = 0u;
    var shadow_rays = 0u;
    for (var depth = 1u; depth <= params.max_depth; depth++) {
        let h = closest_hit(root, st.origin, st.dir, infinity());
        rays += 1u;
        let shadow = path_vertex(&st, h, pixel, sample, depth);
        if shadow.valid {
            shadow_rays += 1u;
            if !any_hit(root, shadow.origin.xyz, shadow.dir, shadow.origin.w) {
                st.radiance += shadow.value;
            }
        }
        if !st.alive {
            break;
        }
    }
    splat(film_pixel(pixel, sample, false), st.radiance);
    // Per-bounce occupancy is not tracked here; the totals count the rays.
    atomicAdd(&counter_totals[0], rays);
    atomicAdd(&counter_totals[SHADOW_COUNTERS], shadow_rays);
}

