// bdpt_connect: the strategies (s, t) of one kind (STRATEGY_KIND) for paths of k = push.b + 1
// segments, one thread per entry of bdpt_enqueue's queue of that kind: each contribution with its
// MIS weight (shared/bdpt.wgsl).
// s = 0 needs no ray and splats at once; the others queue a shadow ray for light_connect, which
// splats them when the segment is free. Every contribution goes through the deterministic splat
// film (t = 1 lands anywhere). One pipeline per kind: Mesa 22.3's lavapipe ran every branch of
// a kernel for every lane. Mesa 25's skips the kinds a dispatch does not take, but one pipeline
// for all four (the kind in the push constants) measured 2-4% slower and compiled no faster
// (BENCHMARKS.md), so a kernel still holds only the code its threads need.
#import bdpt
#import splat

override WORKGROUP_SIZE: u32 = 64u;
// 0: s = 0; 1: t = 1; 2: s = 1, t ≥ 2; 3: s, t ≥ 2.
override STRATEGY_KIND: u32 = 0u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_connect(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = atomicLoad(&counters[COUNTER_STRIDE * (STRATEGY_COUNTERS + STRATEGY_KINDS * push.b + STRATEGY_KIND)]);
    let split = n / 2u;
    for (var round = 0u; ; round++) {
        let items = claim_items(id.x, round, group.x, groups.x, claim_counter(CLAIM_STRATEGIES + STRATEGY_KIND, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            connect_entry(i);
        }
    }
}

// Entry i of the kind's queue.
fn connect_entry(i: u32) {
    let count = push.count;
    let k = push.b + 1u;
    // bdpt_enqueue's entry: slot | s << 24.
    let entry = strategy_queue[min(STRATEGY_KIND, STRATEGY_KINDS - 1u) * count + i];
    let slot = entry & ((1u << STRATEGY_SLOT_BITS) - 1u);
    let s = entry >> STRATEGY_SLOT_BITS;
    let t = k + 1u - s;
    let pixel = push.first_pixel + slot;
    var c: Connection;
    switch STRATEGY_KIND {
        case 0u: {
            c = connect_s0(slot, t, pixel);
        }
        case 1u: {
            c = connect_t1(slot, s);
        }
        case 2u: {
            c = connect_s1(slot, t, pixel, push.a);
        }
        default: {
            c = connect_st(slot, s, t, pixel);
        }
    }
    if !c.valid {
        return;
    }
    let value = c.value * mis_weight(slot, s, t, c.rev);
    // strategy_index(s, t) = (k - 1)(k + 2) / 2 + s.
    let strategy = (k - 1u) * (k + 2u) / 2u + s;
    if c.origin.w == 0.0 {
        splat_strategy(c.pixel, value, strategy);
    } else {
        push_strategy_ray(push.b, c.origin.xyz, c.dir, c.origin.w, value, c.pixel, strategy);
    }
}
