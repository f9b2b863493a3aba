// merge_grid_scatter: each grid point that can merge into its slot's range of the sorted
// points (shared/merge.wgsl); a slot's start moves on with each, so that it ends where the next
// slot's points start. One invocation per grid point, grid-striding.
#import merge

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn merge_grid_scatter(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let m = grid_points();
    let n = grid_slots();
    for (var g = id.x; g < m; g += grid_stride(groups)) {
        let s = atomicLoad(&merge_grid[2u * n + m + g]);
        if s != NO_SLOT {
            let at = atomicAdd(&merge_grid[n + s], 1u);
            atomicStore(&merge_grid[2u * n + at], g);
        }
    }
}
