// merge_store: the tile's light vertices y1 … y_(max_depth - 1), each as the MergePoint that a
// merge with it reads (merge_gather's merge_one), into the iteration's grid point of its light
// subpath and index (shared/merge.wgsl); a vertex that cannot merge (reference::vcm's
// `mergeable`: after y0, on a surface, with a BSDF that is not all delta), or that the subpath
// does not reach, is stored as such. One invocation per vertex of the tile, grid-striding;
// push.count is the tile's paths.
#import merge
#import tile

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn merge_store(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let count = push.count;
    let per_path = max(params.max_depth, 2u) - 1u;
    for (var l = id.x; l < count * per_path; l += grid_stride(groups)) {
        let slot = l % count;
        let i = 1u + l / count;
        let g = grid_point_of(tile_pixel(slot), i);
        store_merge_point(g, merge_point(slot, i));
    }
}

// Light vertex i of `slot` as a merge reads it; flags 0 where it cannot merge.
fn merge_point(slot: u32, i: u32) -> MergePoint {
    var none: MergePoint;
    if i >= bdpt_lengths[push.count + slot] {
        return none;
    }
    let y = load_bdpt_vertex(vertex_index(1u, slot, i));
    if vkind(y) != KIND_SURFACE || bsdf_is_delta(vinteraction(y).bsdf) {
        return none;
    }
    let before = load_bdpt_vertex(vertex_index(1u, slot, i - 1u));
    let w = direction(y, before);
    var flags = MERGE_POINT_MERGEABLE;
    // to_area's factors towards y_(s-2): none towards the environment, nothing towards a
    // punctual light.
    var side = vec2<f32>(1.0);
    if vdelta_light(before) {
        flags |= MERGE_POINT_DELTA_LIGHT;
    } else if vkind(before) != KIND_ENVIRONMENT {
        side = vec2<f32>(abs(dot(before.ng.xyz, w.xyz)), w.w);
    }
    if vdelta_at(vertex_index(1u, slot, i - 1u)) {
        flags |= MERGE_POINT_DELTA_BEFORE;
    }
    var mis = 0.0;
    if i >= 2u {
        let third = vertex_index(1u, slot, i - 2u);
        if vdelta_at(third) {
            flags |= MERGE_POINT_DELTA_THIRD;
        }
        mis = bdpt_mis[third];
    }
    return MergePoint(
        vec4<f32>(y.position.xyz, y.ng.w),
        vec4<f32>(y.beta.xyz, mis),
        vec4<f32>(w.xyz, before.ng.w),
        vec4<f32>(side, bitcast<f32>(flags), 0.0),
    );
}
