// merge_gather: the merges of each path slot's camera subpath (reference::vcm's Sample::merge):
// at each camera vertex z_{t-1} (t ≥ 2) on a surface whose BSDF is not all delta (ppm: up to the
// first that the subpath did not leave along a delta lobe), with every light vertex y_{s-1}
// within the iteration's radius r (shared/merge.wgsl's grid), where the path z0 … z_{t-1}
// y_{s-2} … y0 has at most max_depth segments. Each merge, β_z · f_s(z; to z_{t-2}, to y_{s-2}) ·
// β_y / (π r² N_L) times its MIS weight, is splatted on the slot's pixel. One invocation per
// slot; push.a is the sample, push.count the tile's paths. The light vertices are the
// iteration's, from every tile (merge_store).
#import merge
#import splat
#import tile

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn merge_gather(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    let nc = bdpt_lengths[slot];
    let sample = tile_sample(slot);
    let r = merge_radius(sample);
    let last = min(merging_camera_end(slot, nc), params.max_depth);
    for (var t = 2u; t <= last; t++) {
        merge_at(slot, t, r, sample);
    }
}

// The camera vertices the estimator merges at are z_1 … z_{end-1}: all (vcm, bpm), or for ppm
// up to the first that the subpath did not leave along a delta lobe (Sample::camera_len).
fn merging_camera_end(slot: u32, nc: u32) -> u32 {
    if merging() != MERGE_PPM {
        return nc;
    }
    for (var i = 1u; i < nc; i++) {
        if !vdelta_at(vertex_index(0u, slot, i)) {
            return i + 1u;
        }
    }
    return nc;
}

// The camera side of a merge at z = z_{t-1}: what its weight needs that no light vertex changes.
struct CameraEnd {
    slot: u32,
    t: u32,
    z: BdptVertex,
    x: Interaction,
    before: BdptVertex,
    to_camera: vec3<f32>,
    pixel: u32,
}

// Every merge at camera vertex z_{t-1} of `slot`.
fn merge_at(slot: u32, t: u32, r: f32, sample: u32) {
    let z = load_bdpt_vertex(vertex_index(0u, slot, t - 1u));
    if vkind(z) != KIND_SURFACE {
        return;
    }
    let x = vinteraction(z);
    if bsdf_is_delta(x.bsdf) {
        return;
    }
    let before = load_bdpt_vertex(vertex_index(0u, slot, t - 2u));
    let end = CameraEnd(slot, t, z, x, before, direction(z, before).xyz, film_pixel(tile_pixel(slot), sample, false));
    let eta = merge_eta(sample);
    let q = z.position.xyz;
    // The cells that the ball [q − r, q + r] meets: two per axis (grid::search); two cells that
    // hash to one slot are searched once.
    let lo = grid_cell(q - vec3<f32>(r), r);
    var seen: array<u32, 8>;
    for (var n = 0u; n < 8u; n++) {
        let c = lo + vec3<i32>(vec3<u32>(n & 1u, (n >> 1u) & 1u, (n >> 2u) & 1u));
        let s = grid_slot(c);
        var again = false;
        for (var m = 0u; m < n; m++) {
            again = again || seen[m] == s;
        }
        seen[n] = s;
        if again {
            continue;
        }
        let range = grid_slot_points(s);
        for (var k = range.x; k < range.y; k++) {
            let g = atomicLoad(&merge_grid[2u * grid_slots() + k]);
            merge_one(end, g, r, eta);
        }
    }
}

// The merge of grid point g (light vertex y_{s-1}, as merge_store kept it) into the camera
// end, where it lies within r.
fn merge_one(end: CameraEnd, g: u32, r: f32, eta: f32) {
    let s = grid_point_vertex(g) + 1u;
    if s + end.t - 2u > params.max_depth {
        return;
    }
    let y = load_merge_point(g);
    let d = y.position.xyz - end.z.position.xyz;
    if dot(d, d) > r * r {
        return;
    }
    let to_light = y.to_light.xyz;
    let f = bsdf_eval(end.x, end.to_camera, to_light, false);
    if is_zero(f) {
        return;
    }
    let w = merge_weight(end, s, y, eta);
    if w <= 0.0 {
        return;
    }
    splat(end.pixel, end.z.beta.xyz * f * y.beta.xyz * (w / eta));
}

// The MIS weight of the merge (reference::vcm::weight for Technique::Merge, over the path of
// densities::merge): relative to the connection (s − 1, t) that the merge extends, whose density
// it multiplies by η p(y_{s-1}) (y's own forward density at the merged vertex), the connection
// itself, and the sweeps along both subpaths as mis_weight's, with the merged vertex's
// densities towards z_{t-2} and y_{s-2} in place of the stored ones.
fn merge_weight(end: CameraEnd, s: u32, y: MergePoint, eta: f32) -> f32 {
    let merges = merging();
    if merges == MERGE_PPM {
        return 1.0;
    }
    let own = remap_delta(y.position.w) * eta;
    if own <= 0.0 {
        return 0.0;
    }
    let vcm = merges == MERGE_VCM;
    let t = end.t;
    let flags = bitcast<u32>(y.light_side.z);
    let camera_side = to_area(bsdf_pdf(end.x, y.to_light.xyz, end.to_camera), end.z, end.before);
    var light_side = 0.0;
    if (flags & MERGE_POINT_DELTA_LIGHT) == 0u {
        // to_area at y_{s-2}, with the factors merge_store kept.
        light_side = bsdf_pdf(end.x, end.to_camera, y.to_light.xyz) * y.light_side.x / y.light_side.y;
    }
    // The connection (s − 1, t): z to y_{s-2}.
    let light_delta = (flags & MERGE_POINT_DELTA_BEFORE) != 0u;
    var sum = f32(vcm && !light_delta);
    // Fewer camera vertices: z as the light side samples it is y_{s-1}'s own density.
    let r1 = pdf_ratio(y.position.w, end.z.ng.w);
    let d2 = t >= 3u && vdelta_at(vertex_index(0u, end.slot, t - 2u));
    var near = f32(vcm && !d2);
    if t >= 3u && !d2 {
        near += merge_term(camera_side, eta);
    }
    sum += r1 * r1 * near;
    if t >= 3u {
        let r2 = r1 * pdf_ratio(camera_side, end.before.ng.w);
        let d3 = t >= 4u && vdelta_at(vertex_index(0u, end.slot, t - 3u));
        var below = f32(vcm && !d2 && !d3);
        if t >= 4u {
            below += bdpt_mis[vertex_index(0u, end.slot, t - 3u)];
        }
        sum += r2 * r2 * below;
    }
    // Fewer light vertices, from y_{s-2}, which the merged vertex samples with `light_side`.
    let q1 = pdf_ratio(light_side, y.to_light.w);
    let e3 = s >= 3u && (flags & MERGE_POINT_DELTA_THIRD) != 0u;
    var below = f32(vcm && !light_delta && !e3);
    if s >= 3u {
        below += y.beta.w;
    }
    sum += q1 * q1 * below;
    if s >= 3u && !light_delta {
        sum += merge_term(light_side, eta);
    }
    return 1.0 / (1.0 + sum / (own * own));
}
