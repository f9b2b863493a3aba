// bdpt_enqueue: for paths of k = push.b + 1 segments, the strategies (s, t) each slot's subpaths
// can make, appended to one queue per kind (the kinds of shared/strategy.wgsl) as slot | s << STRATEGY_SLOT_BITS.
// bdpt_connect then runs only threads with work: on lavapipe a thread that has none still pays
// for the whole kernel.
#import bdpt

override WORKGROUP_SIZE: u32 = 64u;

// Entries reserved in a strategy queue: first, first ± 1, ... (down at the back end).
struct Reserved {
    first: u32,
    down: bool,
}

// Entries for `m` strategies in the queue of `kind` for paths of k segments (bdpt.wgsl's
// strategy_counter): at its front or, for the second half of the workgroups, at its back, so
// that lavapipe's two threads write cache lines of their own. Every invocation calls it for
// every kind, so that a subgroup shares one atomic per kind (shared/queue_cpu.wgsl).
fn reserve_strategies(k: u32, kind: u32, m: u32, back: bool) -> Reserved {
    let c = strategy_counter(k, kind);
    let base = strategy_queue_base(kind);
    if back {
        let n = reserve_n(COUNTER_STRIDE * (TAIL_COUNTERS + c), m);
        return Reserved(base + strategy_queue_capacity(kind) - 1u - n, true);
    }
    return Reserved(base + reserve_n(COUNTER_STRIDE * c, m), false);
}

// Entry j of `r`: strategy (s, t) of `slot`, as slot | s << STRATEGY_SLOT_BITS.
fn put_strategy(r: Reserved, j: u32, slot: u32, s: u32) {
    strategy_queue[select(r.first + j, r.first - j, r.down)] = slot | (s << STRATEGY_SLOT_BITS);
}

// Whether camera vertex i of `slot` is an area emitter or the environment.
fn camera_vertex_emits(slot: u32, i: u32) -> bool {
    return bdpt_camera_emits[vertex_index(0u, slot, i)] != 0u;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_enqueue(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let slot = id.x;
    let count = push.count;
    // Threads past the tile take part in the subgroups' reserves with nothing to append.
    let here = slot < count;
    let k = push.b + 1u;
    var nc = 0u;
    var nl = 0u;
    if here {
        nc = bdpt_lengths[slot];
        nl = bdpt_lengths[count + slot];
    }
    // t = k + 1 - s <= nc and s <= nl.
    let s_lo = select(0u, k + 1u - nc, k + 1u > nc);
    let s_hi = min(k, nl);
    let any = here && nc > 0u && s_lo <= s_hi;
    // bpm and ppm merge where vcm connects: of the strategies, s = 0 alone.
    let connects = merging() != MERGE_BPM && merging() != MERGE_PPM;
    // s = 0: z_k is an emitter (or the environment); most vertices are not, so only those go
    // in the queue.
    let s0 = any && s_lo == 0u && camera_vertex_emits(slot, k);
    // t = 1: y_{k-1} seen by the camera.
    let t1 = any && connects && s_hi == k;
    // s >= 1 connects to z_{t-1}, which must scatter: every camera vertex does but the last,
    // which may be the environment, and bdpt_connect finds that out from the vertex it loads
    // anyway (reading a kind here per strategy took longer than the few lanes that it saves).
    // s = 1, t = k >= 2:
    let s1 = any && connects && k >= 2u && s_lo <= 1u && s_hi >= 1u;
    // s, t >= 2:
    let first = max(s_lo, 2u);
    let last = min(s_hi, k - 1u);
    let m = select(0u, last + 1u - first, any && connects && first <= last);
    let back = second_half(group.x, groups.x);
    let e0 = reserve_strategies(k, STRATEGY_S0, u32(s0), back);
    let e1 = reserve_strategies(k, STRATEGY_T1, u32(t1), back);
    let e2 = reserve_strategies(k, STRATEGY_S1, u32(s1), back);
    let e3 = reserve_strategies(k, STRATEGY_ST, m, back);
    if s0 {
        put_strategy(e0, 0u, slot, 0u);
    }
    if t1 {
        put_strategy(e1, 0u, slot, k);
    }
    if s1 {
        put_strategy(e2, 0u, slot, 1u);
    }
    for (var j = 0u; j < m; j++) {
        put_strategy(e3, j, slot, first + j);
    }
}
