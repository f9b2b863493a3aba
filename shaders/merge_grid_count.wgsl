// merge_grid_count: each grid point that can merge counted in its slot, and its slot kept
// (shared/merge.wgsl). One invocation per grid point; push.a is the sample, push.count the
// tile's paths.
#import merge

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn merge_grid_count(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = id.x;
    let m = grid_points();
    if g >= m {
        return;
    }
    var s = NO_SLOT;
    let index = grid_point(g);
    if index != NO_ENTRY {
        let p = bdpt_vertex_row(index, BDPT_VERTEX_POSITION).xyz;
        s = grid_slot(grid_cell(p, merge_radius(push.a)));
        atomicAdd(&merge_grid[s], 1u);
    }
    atomicStore(&merge_grid[2u * grid_slots() + m + g], s);
}
