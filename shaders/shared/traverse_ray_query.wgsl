// closest_hit and any_hit through the acceleration structure the device built from the scene's
// triangles (src/gpu/accel.rs): `--traversal ray-query`. Its geometry 0 holds the opaque
// triangles, which the device tests on its own; geometry 1 the alpha-tested ones, whose
// candidates come back here to be accepted or let pass. The root node the stages load goes
// unused.
#import bvh

// The scene's index of a hit's triangle: traced_triangles lists the opaque triangles, then the
// alpha-tested ones, after a first word that counts the opaque (a primitive index counts within
// its geometry).
fn traced_scene_triangle(geometry: u32, primitive: u32) -> u32 {
    var row = primitive;
    if SCENE_HAS_ALPHA && geometry == 1u {
        row += table_word(traced_triangles, 0u);
    }
    return table_word(traced_triangles, row + 1u);
}

// Whether candidate `c`, on an alpha-tested triangle, stops the ray (the alpha test does not let
// it pass there).
fn candidate_stops(c: RayIntersection, origin: vec3<f32>, dir: vec3<f32>) -> bool {
    let scene_index = traced_scene_triangle(c.geometry_index, c.primitive_index);
    return !alpha_passes(scene_index, c.barycentrics.x, c.barycentrics.y, origin, dir);
}

fn closest_hit(root: WideNode, origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> Hit {
    var rq: ray_query;
    rayQueryInitialize(&rq, scene_tlas, RayDesc(RAY_FLAG_NONE, 0xffu, 0.0, t_max, origin, dir));
    // Only alpha-tested triangles have candidates (the others are opaque). A ray query cannot
    // be passed to a function, so each traversal has this loop; the test is shared.
    while rayQueryProceed(&rq) {
        if SCENE_HAS_ALPHA && candidate_stops(rayQueryGetCandidateIntersection(&rq), origin, dir) {
            rayQueryConfirmIntersection(&rq);
        }
    }
    let h = rayQueryGetCommittedIntersection(&rq);
    if h.kind == RAY_QUERY_INTERSECTION_NONE {
        return Hit(t_max, 0.0, 0.0, MISS);
    }
    return Hit(h.t, h.barycentrics.x, h.barycentrics.y, traced_scene_triangle(h.geometry_index, h.primitive_index));
}

fn any_hit(root: WideNode, origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
    var rq: ray_query;
    rayQueryInitialize(&rq, scene_tlas, RayDesc(RAY_FLAG_TERMINATE_ON_FIRST_HIT, 0xffu, 0.0, t_max, origin, dir));
    // As in closest_hit.
    while rayQueryProceed(&rq) {
        if SCENE_HAS_ALPHA && candidate_stops(rayQueryGetCandidateIntersection(&rq), origin, dir) {
            rayQueryConfirmIntersection(&rq);
        }
    }
    return rayQueryGetCommittedIntersection(&rq).kind != RAY_QUERY_INTERSECTION_NONE;
}
