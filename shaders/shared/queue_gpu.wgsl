// Queue access on GPUs (wavefront::prelude imports this file there, queue_cpu.wgsl on CPU
// devices).

// reserve: the next entry of the queue counted by word `counter`, one atomic per appending
// invocation (GPUs aggregate such atomics per subgroup themselves).
fn reserve(counter: u32) -> u32 {
    return atomicAdd(&counters[counter], 1u);
}

// reserve_n: `m` consecutive entries (m may be 0) of the queue counted by word `counter`.
fn reserve_n(counter: u32, m: u32) -> u32 {
    if m == 0u {
        return 0u;
    }
    return atomicAdd(&counters[counter], m);
}

// claim_items: the items of a queue stage of n items that an invocation takes in `round`:
// invocation i takes item i in round 0 (the indirect dispatch covers the queue, and the
// hardware balances the workgroups), and none after. The other arguments serve queue_cpu.wgsl.
fn claim_items(invocation: u32, round: u32, group: u32, groups: u32, counter: u32, split: u32, n: u32) -> Items {
    if round == 0u {
        return Items(invocation, min(invocation + 1u, n), 1u);
    }
    return Items(0u, 0u, 1u);
}
