// accumulate: each path's radiance into its pixel's fixed-point sum (shared/film.wgsl);
// non-finite samples are dropped and counted, as on the CPU. The pass's queue counters are added
// to the totals the host reads once per batch.
#import film
#import tile

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn accumulate(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot < INVALID_COUNTER {
        atomicAdd(&counter_totals[slot], queue_length(slot));
    }
    if slot >= push.count {
        return;
    }
    splat(film_pixel(tile_pixel(slot), tile_sample(slot), false), radiance[slot].xyz);
}
