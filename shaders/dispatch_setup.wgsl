// dispatch_setup: turns queue counter push.a into the indirect dispatch arguments at entry push.b
// and, unless push.count is NO_ENTRY, counter push.first_pixel into entry push.count: one
// dispatch sizes the next two (no host read-back between stages, and a dispatch fewer per
// bounce, each of which costs a wake-up of lavapipe's threads).

override WORKGROUP_SIZE: u32 = 64u;

fn set_dispatch(counter: u32, entry: u32) {
    // Every queue has two ends (shared/queue.wgsl).
    let n = queue_length(counter);
    dispatch_args[3u * entry] = (n + WORKGROUP_SIZE - 1u) / WORKGROUP_SIZE;
    dispatch_args[3u * entry + 1u] = 1u;
    dispatch_args[3u * entry + 2u] = 1u;
}

@compute @workgroup_size(1)
fn dispatch_setup() {
    set_dispatch(push.a, push.b);
    if push.count != NO_ENTRY {
        set_dispatch(push.first_pixel, push.count);
    }
}
