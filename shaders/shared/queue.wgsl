// Two-ended queues (ray queues and shadow-ray records): the first half of a dispatch's
// workgroups appends at the front of a queue, the second half at the back, each end with its own
// counter (the back's is TAIL_COUNTERS past the front's). lavapipe runs each half of a dispatch
// on its own thread, so the two threads' appends neither contend for one counter (a locked add
// whose cache line would travel between the cores at every append) nor write into the same
// cache lines of the queue. Counter c is word COUNTER_STRIDE · c (a cache line each), and
// reserve() takes the entries. The stages that work through a queue take their items with
// claim_items(), a round at a time. Both come from shared/queue_cpu.wgsl or queue_gpu.wgsl, as the
// prelude imports.

// The items first, first + step, ... below end.
struct Items {
    first: u32,
    end: u32,
    step: u32,
}

// Stages that claim items, one claim counter per stage and bounce (bdpt_connect: one per kind).
const CLAIM_EXTEND: u32 = 0u;
const CLAIM_SHADE: u32 = 1u;
const CLAIM_CONNECT: u32 = 2u;
const CLAIM_STRATEGIES: u32 = 3u;

// The first of the two counter words of the items claimed by `stage` at bounce `b`.
fn claim_counter(stage: u32, b: u32) -> u32 {
    return COUNTER_STRIDE * (CLAIM_COUNTERS + 2u * (stage * MAX_BOUNCES + b));
}

// Items in queue `c` (a ray or shadow-ray counter, c < 2 * MAX_BOUNCES).
fn queue_length(c: u32) -> u32 {
    return atomicLoad(&counters[COUNTER_STRIDE * c]) + atomicLoad(&counters[COUNTER_STRIDE * (TAIL_COUNTERS + c)]);
}

// Where the items of queue `c` divide between the two halves of a claiming stage's workgroups
// (shared/queue_cpu.wgsl): at the boundary of the ends when both hold items, so that each thread
// first works on the items that it appended, otherwise in the middle.
fn queue_split(c: u32) -> u32 {
    let front = atomicLoad(&counters[COUNTER_STRIDE * c]);
    let back = atomicLoad(&counters[COUNTER_STRIDE * (TAIL_COUNTERS + c)]);
    if front > 0u && back > 0u {
        return front;
    }
    return (front + back) / 2u;
}

// The entry that holds item `i` of queue `c` of `capacity` entries: the front's items, then the
// back's from the last entry down.
fn queue_entry(c: u32, i: u32, capacity: u32) -> u32 {
    let front = atomicLoad(&counters[COUNTER_STRIDE * c]);
    return select(capacity - 1u - (i - front), i, i < front);
}

// Whether workgroup `group` of `groups` is in the second half of its dispatch: a lavapipe thread
// each, with the back ends of the queues and the second copy of per-thread counts.
fn second_half(group: u32, groups: u32) -> bool {
    return group >= groups / 2u;
}

// Reserves an entry of queue `c` for an item of workgroup `group` of `groups`.
fn queue_append(c: u32, capacity: u32, group: u32, groups: u32) -> u32 {
    if !second_half(group, groups) {
        return reserve(COUNTER_STRIDE * c);
    }
    return capacity - 1u - reserve(COUNTER_STRIDE * (TAIL_COUNTERS + c));
}
