// Vertex merging (reference::vcm) on the wavefront. An iteration traces one light subpath per
// pixel, N_L = P. merge_store copies each light vertex that a merge reads (a MergePoint) out of
// the vertex table into `merge_points`, which holds the whole iteration's: where the image is
// one tile that follows the tile's subpaths, and where it is split each tile's light subpaths
// are traced first, to be stored, and again with the tile's camera subpaths (schedule::bdpt).
// Then the light vertices that can merge go into a hashed grid of cells 2r wide
// (reference::vcm::grid's cells and hash), in three dispatches: merge_grid_count counts each
// slot's points by atomic adds, merge_grid_scan turns the counts into each slot's first point,
// and merge_grid_scatter puts each point in its slot's range, which then ends where the next
// one starts. merge_gather merges each camera vertex of a tile with the light vertices within r
// of it in the 2×2×2 cells around it. Inside a slot the points' order varies from run to run;
// every merge goes into the fixed-point film by itself, whose integer sums do not depend on the
// order, so the image is bit-identical all the same.
//
// merge_grid holds, for S slots (a power of two) and M grid points (params.merge_grid.xy):
// [0, S) the points of each slot; [S, 2S) where each slot's points start (the scan) and, after
// the scatter, end; [2S, 2S + M) the points, slot by slot; [2S + M, 2S + 2M) each point's slot.
#import bdpt

// A grid point that is no light vertex that can merge.
const NO_SLOT: u32 = 0xffffffffu;

fn grid_slots() -> u32 {
    return params.merge_grid.x;
}

fn grid_points() -> u32 {
    return params.merge_grid.y;
}

// The iteration's light subpaths, N_L.
fn grid_light_paths() -> u32 {
    return params.merge_grid.w;
}

// Grid point g is light vertex y_(1 + g / N_L) of light subpath g % N_L (that of the pixel of
// the same index).
fn grid_point_vertex(g: u32) -> u32 {
    return 1u + g / grid_light_paths();
}

// The grid point of light vertex i ≥ 1 of light subpath (pixel) `path`.
fn grid_point_of(path: u32, i: u32) -> u32 {
    return (i - 1u) * grid_light_paths() + path;
}

fn merge_point_flags(g: u32) -> u32 {
    return merge_point_row(MERGE_POINT_ROWS * g + MERGE_POINT_LIGHT_SIDE).z;
}

// Invocations of a dispatch of `groups` workgroups, which grid-stride over the iteration's
// points (more of them than one dispatch's workgroups may hold).
fn grid_stride(groups: vec3<u32>) -> u32 {
    return groups.x * WORKGROUP_SIZE;
}

// The cell of p in cells 2r wide, and its slot: Teschner et al.'s three primes (the prelude's,
// from reference::vcm::grid::HASH_PRIMES), in wrapping u32 arithmetic.
fn grid_cell(p: vec3<f32>, r: f32) -> vec3<i32> {
    return vec3<i32>(floor(p / (2.0 * r)));
}

fn grid_slot(c: vec3<i32>) -> u32 {
    let u = bitcast<vec3<u32>>(c);
    return ((u.x * GRID_PRIME_X) ^ (u.y * GRID_PRIME_Y) ^ (u.z * GRID_PRIME_Z)) & (grid_slots() - 1u);
}

// The range of sorted points [x, y) of slot `s`, once the scatter is done.
fn grid_slot_points(s: u32) -> vec2<u32> {
    let n = grid_slots();
    var first = 0u;
    if s > 0u {
        first = atomicLoad(&merge_grid[n + s - 1u]);
    }
    return vec2<u32>(first, atomicLoad(&merge_grid[n + s]));
}
