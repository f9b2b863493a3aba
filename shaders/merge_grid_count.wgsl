// merge_grid_count: each grid point that can merge counted in its slot, and its slot kept
// (shared/merge.wgsl). One invocation per grid point of the iteration, grid-striding; push.a is
// the sample.
#import merge

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn merge_grid_count(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let m = grid_points();
    let r = merge_radius(push.a);
    for (var g = id.x; g < m; g += grid_stride(groups)) {
        var s = NO_SLOT;
        if (merge_point_flags(g) & MERGE_POINT_MERGEABLE) != 0u {
            let p = bitcast<vec4<f32>>(merge_point_row(MERGE_POINT_ROWS * g + MERGE_POINT_POSITION)).xyz;
            s = grid_slot(grid_cell(p, r));
            atomicAdd(&merge_grid[s], 1u);
        }
        atomicStore(&merge_grid[2u * grid_slots() + m + g], s);
    }
}
