// reserve: the next entry of the queue counted by word `counter`, one atomic per subgroup: the
// first appending invocation reserves the entries of all of them, each takes its rank among
// them. For lavapipe, which runs a subgroup as the lanes of one SIMD vector and turns each
// invocation's atomic into a locked add of its own (wavefront::prelude picks this file there);
// its masked execution keeps the appending lanes together from the reduction to the broadcast.
fn reserve(counter: u32) -> u32 {
    let n = subgroupAdd(1u);
    let rank = subgroupExclusiveAdd(1u);
    var base = 0u;
    if rank == 0u {
        base = atomicAdd(&counters[counter], n);
    }
    return subgroupBroadcastFirst(base) + rank;
}
