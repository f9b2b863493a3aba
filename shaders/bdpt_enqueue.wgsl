// bdpt_enqueue: for paths of k = push.b + 1 segments, the strategies (s, t) each slot's subpaths
// can make, appended to one queue per kind (the kinds of shared/strategy.wgsl) as slot | s << STRATEGY_SLOT_BITS.
// bdpt_connect then runs only threads with work: on lavapipe a thread that has none still pays
// for the whole kernel.
#import bdpt

override WORKGROUP_SIZE: u32 = 64u;

fn enqueue(k: u32, kind: u32, slot: u32, s: u32) {
    let count = push.count;
    // The kind is the same for every lane that gets here together (each call site names one, or
    // one per s), so reserve may share one atomic among them (shared/queue_cpu.wgsl).
    let n = reserve(COUNTER_STRIDE * (STRATEGY_COUNTERS + STRATEGY_KINDS * (k - 1u) + kind));
    // Queues of at most `count` entries for kinds 0 to 2, then kind 3's (k - 2) × count.
    strategy_queue[min(kind, STRATEGY_KINDS - 1u) * count + n] = slot | (s << STRATEGY_SLOT_BITS);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_enqueue(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    let count = push.count;
    if slot >= count {
        return;
    }
    let k = push.b + 1u;
    let nc = bdpt_lengths[slot];
    let nl = bdpt_lengths[count + slot];
    for (var s = 0u; s <= k; s++) {
        let t = k + 1u - s;
        if t > nc || s > nl {
            continue;
        }
        // Only the kind and emitter of z_{t-1} (two words, not the whole vertex).
        let z = vertex_index(0u, slot, t - 1u);
        let kind = bitcast<u32>(bdpt_vertex_row(z, BDPT_VERTEX_POSITION).w);
        if s == 0u {
            // Only a camera subpath that ends on an emitter (or the environment) has s = 0.
            let emitter = bitcast<u32>(bdpt_vertex_row(z, BDPT_VERTEX_BASE).w);
            if kind == KIND_ENVIRONMENT || (kind == KIND_SURFACE && emitter != NOT_EMISSIVE) {
                enqueue(k, 0u, slot, s);
            }
        } else if t == 1u {
            enqueue(k, 1u, slot, s);
        } else if kind == KIND_SURFACE {
            // s ≥ 1 connects to z_{t-1}, which must scatter.
            enqueue(k, min(s, 2u) + 1u, slot, s); // s = 1: kind 2, s ≥ 2: kind 3
        }
    }
}
