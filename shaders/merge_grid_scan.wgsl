// merge_grid_scan: where each slot's points start, the exclusive prefix sum of the counts
// (shared/merge.wgsl). One workgroup: each invocation sums a run of slots, the first
// invocation sums the runs, and each then writes its run's starts. The slots are as many as
// the grid points (a power of two above), a few hundred thousand at most on lavapipe: a pass
// over them is far cheaper than the subpaths that made them.
#import merge

const SCAN_THREADS: u32 = 256u;

// Every stage takes the workgroup size as the others do; the scan's is its own, SCAN_THREADS.
override WORKGROUP_SIZE: u32 = 64u;

var<workgroup> runs: array<u32, 256>;

@compute @workgroup_size(256)
fn merge_grid_scan(@builtin(local_invocation_index) lane: u32) {
    let n = grid_slots();
    let per = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    let first = min(lane * per, n);
    let end = min(first + per, n);
    var sum = 0u;
    for (var s = first; s < end; s++) {
        sum += atomicLoad(&merge_grid[s]);
    }
    runs[lane] = sum;
    workgroupBarrier();
    if lane == 0u {
        var total = 0u;
        for (var i = 0u; i < SCAN_THREADS; i++) {
            let x = runs[i];
            runs[i] = total;
            total += x;
        }
    }
    workgroupBarrier();
    var at = runs[lane];
    for (var s = first; s < end; s++) {
        atomicStore(&merge_grid[n + s], at);
        at += atomicLoad(&merge_grid[s]);
    }
}
