// Two-ended queues (ray queues and shadow-ray records): the first half of a dispatch's
// workgroups appends at the front of a queue, the second half at the back, each end with its own
// counter (the back's is TAIL_COUNTERS past the front's). lavapipe runs each half of a dispatch
// on its own thread, so the two threads' appends neither contend for one counter (a locked add
// whose cache line would travel between the cores at every append) nor write into the same
// cache lines of the queue. Counter c is word COUNTER_STRIDE · c (a cache line each), and
// reserve() (shared/reserve_atomic.wgsl or reserve_subgroup.wgsl, as the prelude imports) takes
// the entries.

// Items in queue `c` (a ray or shadow-ray counter, c < 2 * MAX_BOUNCES).
fn queue_length(c: u32) -> u32 {
    return atomicLoad(&counters[COUNTER_STRIDE * c]) + atomicLoad(&counters[COUNTER_STRIDE * (TAIL_COUNTERS + c)]);
}

// The entry that holds item `i` of queue `c` of `capacity` entries: the front's items, then the
// back's from the last entry down.
fn queue_entry(c: u32, i: u32, capacity: u32) -> u32 {
    let front = atomicLoad(&counters[COUNTER_STRIDE * c]);
    return select(capacity - 1u - (i - front), i, i < front);
}

// Reserves an entry of queue `c` for an item of workgroup `group` of `groups`.
fn queue_append(c: u32, capacity: u32, group: u32, groups: u32) -> u32 {
    if group < groups / 2u {
        return reserve(COUNTER_STRIDE * c);
    }
    return capacity - 1u - reserve(COUNTER_STRIDE * (TAIL_COUNTERS + c));
}
