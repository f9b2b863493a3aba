// What every traversal shares: hits, the BVH's leaves and triangles (src/bvh/traverse.rs), the
// alpha test, and ray offsets. closest_hit and any_hit come from the traversal the prelude
// imports: traverse_bvh (ours, the default) or traverse_ray_query (the device's).
// Hits on triangles flagged TRIANGLE_ALPHA count only where alpha_passes says the ray does not
// pass (cut-out and blended surfaces, shared/surface.wgsl).
#import surface

// Iterations of closest_hit's loop (traverse_bvh; the device's ray queries count none) since the
// caller zeroed it, counted only where COUNT_ITERATIONS is set: bvh_order, for the bench that
// measures how evenly the SIMD lanes' traversals end (benches/ray_order.rs). Every other kernel
// compiles the count away.
override COUNT_ITERATIONS: bool = false;
var<private> traversal_iterations: u32;

fn infinity() -> f32 {
    return bitcast<f32>(0x7f800000u);
}

struct Hit {
    t: f32,
    b1: f32,
    b2: f32,
    // The scene's index of the triangle hit (shade needs no BVH-order index), or MISS.
    triangle: u32,
}

fn is_leaf(reference: u32) -> bool {
    return (reference & LEAF_BIT) != 0u;
}

fn leaf_first(reference: u32) -> u32 {
    return (reference & ~LEAF_BIT) >> LEAF_COUNT_BITS;
}

fn leaf_count(reference: u32) -> u32 {
    return reference & LEAF_COUNT_MASK;
}

// Möller–Trumbore, both sides. Returns (t, b1, b2, 1) on a hit, w = 0 otherwise.
fn intersect_triangle(tri: BvhTriangle, origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> vec4<f32> {
    let p = cross(dir, tri.e2);
    let det = dot(tri.e1, p);
    if det == 0.0 || !(abs(det) < infinity()) {
        return vec4<f32>(0.0);
    }
    let inv = 1.0 / det;
    let s = origin - tri.v0;
    let b1 = dot(s, p) * inv;
    if !(b1 >= 0.0 && b1 <= 1.0) {
        return vec4<f32>(0.0);
    }
    let q = cross(s, tri.e1);
    let b2 = dot(dir, q) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return vec4<f32>(0.0);
    }
    let t = dot(tri.e2, q) * inv;
    if t > 0.0 && t < t_max {
        return vec4<f32>(t, b1, b2, 1.0);
    }
    return vec4<f32>(0.0);
}

// Whether the ray passes its hit `h` on `tri` (Tracer::passes): only flagged triangles test.
fn passes(tri: BvhTriangle, h: vec4<f32>, origin: vec3<f32>, dir: vec3<f32>) -> bool {
    return SCENE_HAS_ALPHA && (tri.flags & TRIANGLE_ALPHA) != 0u && alpha_passes(tri.scene_index, h.y, h.z, origin, dir);
}

// The root of the BVH, which every ray visits first: a stage loads it once for all its rays and
// passes it to the traversals (every table row costs a fetch call on lavapipe).
fn load_root() -> WideNode {
    return load_wide_node(0u);
}

// The closest hit of the ray in slot `slot`: traced here from `root` when `trace` (the shade
// kernels of the wavefront schedule), else what extend found.
fn ray_hit(slot: u32, trace: bool, root: WideNode) -> Hit {
    if trace {
        return closest_hit(root, ray_origin[slot].xyz, ray_dir[slot].xyz, infinity());
    }
    let h = hits[slot];
    return Hit(h.x, h.y, h.z, bitcast<u32>(h.w));
}

// A point just off the surface at `p` on the side of `n`, so spawned rays miss it.
fn offset_ray_origin(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let a = abs(p);
    return p + n * (params.epsilon + 1e-6 * max(max(a.x, a.y), a.z));
}
