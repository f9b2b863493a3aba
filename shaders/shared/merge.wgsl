// Vertex merging (reference::vcm) on the wavefront. An iteration is a bdpt pass of a tile that
// holds every pixel (options::check_merging), so the tile's light subpaths are the iteration's
// N_L = P. After them, the light vertices that can merge go into a hashed grid of cells 2r wide
// (reference::vcm::grid's cells and hash), in three dispatches: merge_grid_count counts each
// slot's points by atomic adds, merge_grid_scan turns the counts into each slot's first point,
// and merge_grid_scatter puts each point in its slot's range, which then ends where the next
// one starts. merge_gather merges each camera vertex with the light vertices within r of it in
// the 2×2×2 cells around it. Inside a slot the points' order varies from run to run; every merge
// goes into the fixed-point film by itself, whose integer sums do not depend on the order, so
// the image is bit-identical all the same.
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

// Grid point g is light vertex 1 + g / P of path slot g % P (P = params.paths_in_flight).
fn grid_point_slot(g: u32) -> u32 {
    return g % params.paths_in_flight;
}

fn grid_point_vertex(g: u32) -> u32 {
    return 1u + g / params.paths_in_flight;
}

// The vertex index of grid point g where it is a light vertex that can merge (reference::vcm's
// `mergeable`: after y0, on a surface, with a BSDF that is not all delta), else NO_ENTRY.
// push.count is the tile's paths.
fn grid_point(g: u32) -> u32 {
    let slot = grid_point_slot(g);
    let i = grid_point_vertex(g);
    if slot >= push.count || i >= bdpt_lengths[push.count + slot] {
        return NO_ENTRY;
    }
    let index = vertex_index(1u, slot, i);
    let v = load_bdpt_vertex(index);
    if vkind(v) != KIND_SURFACE || bsdf_is_delta(vinteraction(v).bsdf) {
        return NO_ENTRY;
    }
    return index;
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
