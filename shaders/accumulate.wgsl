// accumulate: each path's radiance into its pixel's sum (the film owns one entry per pixel and
// samples arrive in order, so the sum is deterministic); non-finite samples are dropped and
// counted, as on the CPU. The pass's queue counters are added to the totals the host reads once
// per batch.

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
    let l = radiance[slot].xyz;
    let big = bitcast<f32>(0x7f800000u);
    if abs(l.x) < big && abs(l.y) < big && abs(l.z) < big {
        let pixel = push.first_pixel + slot;
        film[pixel] = vec4<f32>(film[pixel].xyz + l, 0.0);
    } else {
        atomicAdd(&counter_totals[INVALID_COUNTER], 1u);
    }
}
