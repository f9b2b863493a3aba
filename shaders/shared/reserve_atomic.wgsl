// reserve: the next entry of the queue counted by word `counter`, one atomic per appending
// invocation (GPUs aggregate such atomics per subgroup themselves).
fn reserve(counter: u32) -> u32 {
    return atomicAdd(&counters[counter], 1u);
}
