// dispatch_setup: turns queue counter push.a into the indirect dispatch arguments at entry push.b
// (no host read-back between stages).

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(1)
fn dispatch_setup() {
    let n = atomicLoad(&counters[push.a]);
    let base = 3u * push.b;
    dispatch_args[base] = (n + WORKGROUP_SIZE - 1u) / WORKGROUP_SIZE;
    dispatch_args[base + 1u] = 1u;
    dispatch_args[base + 2u] = 1u;
}
