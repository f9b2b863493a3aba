// Queue access on CPU devices (lavapipe; wavefront::prelude imports this file there and
// queue_gpu.wgsl elsewhere). lavapipe runs a subgroup as the lanes of one SIMD vector, so the
// masked execution keeps a subgroup's lanes together from a reduction to its broadcast, which
// Vulkan promises elsewhere only with maximal reconvergence.

// reserve: the next entry of the queue counted by word `counter`, one atomic per subgroup: the
// first appending invocation reserves the entries of all of them, each takes its rank among
// them. gallivm would turn each invocation's atomic into a locked add of its own.
fn reserve(counter: u32) -> u32 {
    let n = subgroupAdd(1u);
    let rank = subgroupExclusiveAdd(1u);
    var base = 0u;
    if rank == 0u {
        base = atomicAdd(&counters[counter], n);
    }
    return subgroupBroadcastFirst(base) + rank;
}

// reserve_n: `m` consecutive entries (m may be 0) of the queue counted by word `counter`, one
// atomic per subgroup, as reserve.
fn reserve_n(counter: u32, m: u32) -> u32 {
    let n = subgroupAdd(m);
    let before = subgroupExclusiveAdd(m);
    var base = 0u;
    // The first active invocation (naga has no subgroupElect) takes them all.
    if subgroupExclusiveAdd(1u) == 0u && n > 0u {
        base = atomicAdd(&counters[counter], n);
    }
    return subgroupBroadcastFirst(base) + before;
}

// CLAIM_CHUNK (wavefront::prelude): the items a subgroup claims at once.

// claim_items: the items of a queue stage of n items that an invocation of workgroup `group` of
// `groups` takes in `round` (0, 1, ...); none once the queue is used up. A dispatch has one
// workgroup per lavapipe thread (wavefront::claim_groups), and each subgroup claims CLAIM_CHUNK
// consecutive items at a time: the first half of the workgroups from items [0, split), the
// second half from [split, n), each half with its own counter (word `counter`, and the next
// counter for the second half), and from the other half once its own is used up.
//
// lavapipe gives each thread a fixed share of a dispatch's workgroups, so with one invocation per
// item a thread that woke late or was preempted held up the end of every dispatch; here the
// other thread takes over the rest. `split` (queue_split) keeps each thread on the items whose
// path state it wrote, while both have some left.
fn claim_items(invocation: u32, round: u32, group: u32, groups: u32, counter: u32, split: u32, n: u32) -> Items {
    let rank = subgroupExclusiveAdd(1u);
    let width = subgroupAdd(1u);
    let second = second_half(group, groups);
    for (var other = 0u; other < 2u; other++) {
        let upper = second != (other == 1u);
        let first = select(0u, split, upper);
        let end = select(split, n, upper);
        var base = 0u;
        if rank == 0u {
            base = atomicAdd(&counters[counter + COUNTER_STRIDE * u32(upper)], CLAIM_CHUNK);
        }
        base = first + subgroupBroadcastFirst(base);
        if base < end {
            return Items(base + rank, min(base + CLAIM_CHUNK, end), width);
        }
    }
    return Items(0u, 0u, 1u);
}
