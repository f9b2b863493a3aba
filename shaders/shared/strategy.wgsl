// The strategies (s, t) of one kind for paths of k = push.b + 1 segments, one thread per entry of
// bdpt_enqueue's queue of that kind: each contribution with its MIS weight (shared/bdpt.wgsl).
// s = 0 needs no ray and splats at once; the others queue a shadow ray for light_connect, which
// splats them when the segment is free. Every contribution goes through the deterministic splat
// film (t = 1 lands anywhere).
//
// Each kind has a kernel of its own (bdpt_connect_s0, _t1, _s1 and _st), whose file says which of
// shared/bdpt.wgsl's connect functions `strategy_connection` calls, so that its SPIR-V holds that
// kind's code only: lavapipe inlines every call of a module before it folds a constant switch,
// and one module for the four kinds took it 0.18-0.20 s per kernel to make against 0.02-0.10 s
// (BENCHMARKS.md). One pipeline for all four kinds measured 2-4% slower and compiled no faster.
#import bdpt
#import splat
#import tile

override WORKGROUP_SIZE: u32 = 64u;

// The entries of the queue of strategy kind `kind` (0: s = 0; 1: t = 1; 2: s = 1, t ≥ 2; 3: s,
// t ≥ 2) that invocation `invocation` of workgroup `group` of `groups` claims.
fn connect_strategies(invocation: u32, group: u32, groups: u32, kind: u32) {
    let c = strategy_counter(push.b + 1u, kind);
    let n = queue_length(c);
    let split = queue_split(c);
    for (var round = 0u; ; round++) {
        let items = claim_items(invocation, round, group, groups, claim_counter(CLAIM_STRATEGIES + kind, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            connect_entry(queue_entry(c, i, strategy_queue_capacity(kind)), kind, group, groups);
        }
    }
}

// Entry i of the queue of kind `kind`, for workgroup `group` of `groups` (which picks the
// shadow queue's end and the strategy counts' copy).
fn connect_entry(i: u32, kind: u32, group: u32, groups: u32) {
    let count = push.count;
    let k = push.b + 1u;
    // bdpt_enqueue's entry: slot | s << 24.
    let entry = strategy_queue[strategy_queue_base(kind) + i];
    let slot = entry & ((1u << STRATEGY_SLOT_BITS) - 1u);
    let s = entry >> STRATEGY_SLOT_BITS;
    let t = k + 1u - s;
    let pixel = tile_pixel(slot);
    let c = strategy_connection(slot, s, t, pixel);
    if !c.valid {
        return;
    }
    let value = c.value * mis_weight(slot, s, t, c.rev, merge_eta(tile_sample(slot)));
    // strategy_index(s, t) = (k - 1)(k + 2) / 2 + s.
    let strategy = (k - 1u) * (k + 2u) / 2u + s;
    if c.origin.w == 0.0 {
        splat_strategy(film_pixel(c.pixel, tile_sample(slot), t == 1u), value, strategy, u32(second_half(group, groups)));
    } else {
        push_strategy_ray(push.b, c.origin.xyz, c.dir, c.origin.w, value, film_pixel(c.pixel, tile_sample(slot), t == 1u), strategy, group, groups);
    }
}
