// BVH traversal of src/bvh/traverse.rs: closest hit and any hit, with a fixed-size stack.

// STACK_SIZE comes with the generated declarations: the tree's depth + 2, so the traversal
// stack of each lane is as small as the tree allows (private arrays are costly on lavapipe).

fn infinity() -> f32 {
    return bitcast<f32>(0x7f800000u);
}

struct Hit {
    t: f32,
    b1: f32,
    b2: f32,
    // Index into `triangles` (BVH order), or MISS.
    triangle: u32,
}

// Entry distance of the ray into the box, or infinity when it misses within (0, t_max).
fn slab_entry(box_min: vec3<f32>, box_max: vec3<f32>, origin: vec3<f32>, inv_dir: vec3<f32>, t_max: f32) -> f32 {
    let t0 = (box_min - origin) * inv_dir;
    let t1 = (box_max - origin) * inv_dir;
    let lo = min(t0, t1);
    let hi = max(t0, t1);
    let near = max(max(max(lo.x, lo.y), lo.z), 0.0);
    let far = min(min(min(hi.x, hi.y), hi.z), t_max);
    if near <= far {
        return near;
    }
    return infinity();
}

fn is_leaf(reference: u32) -> bool {
    return (reference & LEAF_BIT) != 0u;
}

fn leaf_first(reference: u32) -> u32 {
    return (reference & ~LEAF_BIT) >> 4u;
}

fn leaf_count(reference: u32) -> u32 {
    return reference & 15u;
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

fn closest_hit(origin: vec3<f32>, dir: vec3<f32>, t_max_in: f32) -> Hit {
    var best = Hit(t_max_in, 0.0, 0.0, MISS);
    let inv_dir = vec3<f32>(1.0) / dir;
    // One reference per iteration (a shape SIMD lanes share well): a leaf's triangles are
    // tested, an interior node's record gives both children's boxes at once. The nearer child
    // the ray enters is visited next, a farther one is stacked with its entry distance, so
    // popping skips children that start beyond the closest hit so far. Private arrays are
    // per-lane memory on lavapipe, so every stack access saved counts.
    var stack: array<u32, STACK_SIZE>;
    var entry: array<f32, STACK_SIZE>;
    var sp = 0u;
    // Record 0 holds the root's children (or a leaf root).
    var current = 0u;
    var visiting = true;
    while visiting {
        var descend = false;
        if is_leaf(current) {
            let first = leaf_first(current);
            for (var i = first; i < first + leaf_count(current); i++) {
                let h = intersect_triangle(load_triangle(i), origin, dir, best.t);
                if h.w > 0.0 {
                    best = Hit(h.x, h.y, h.z, i);
                }
            }
        } else {
            let c = load_children(current);
            let ta = slab_entry(c.a_min, c.a_max, origin, inv_dir, best.t);
            let tb = slab_entry(c.b_min, c.b_max, origin, inv_dir, best.t);
            let a_first = ta <= tb;
            let t_near = select(tb, ta, a_first);
            let t_far = select(ta, tb, a_first);
            if t_near < infinity() {
                current = select(c.b_ref, c.a_ref, a_first);
                descend = true;
                if t_far < infinity() && sp < STACK_SIZE {
                    stack[sp] = select(c.a_ref, c.b_ref, a_first);
                    entry[sp] = t_far;
                    sp += 1u;
                }
            }
        }
        if !descend {
            visiting = false;
            while sp > 0u {
                sp -= 1u;
                if entry[sp] < best.t {
                    current = stack[sp];
                    visiting = true;
                    break;
                }
            }
        }
    }
    return best;
}

fn any_hit(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
    let inv_dir = vec3<f32>(1.0) / dir;
    // As closest_hit, without the ordering: both children the ray enters are visited.
    var stack: array<u32, STACK_SIZE>;
    var sp = 0u;
    var current = 0u;
    var visiting = true;
    while visiting {
        var descend = false;
        if is_leaf(current) {
            let first = leaf_first(current);
            for (var i = first; i < first + leaf_count(current); i++) {
                if intersect_triangle(load_triangle(i), origin, dir, t_max).w > 0.0 {
                    return true;
                }
            }
        } else {
            let c = load_children(current);
            let hit_a = slab_entry(c.a_min, c.a_max, origin, inv_dir, t_max) < infinity();
            let hit_b = slab_entry(c.b_min, c.b_max, origin, inv_dir, t_max) < infinity();
            if hit_a || hit_b {
                current = select(c.b_ref, c.a_ref, hit_a);
                descend = true;
                if hit_a && hit_b && sp < STACK_SIZE {
                    stack[sp] = c.b_ref;
                    sp += 1u;
                }
            }
        }
        if !descend {
            visiting = sp > 0u;
            if visiting {
                sp -= 1u;
                current = stack[sp];
            }
        }
    }
    return false;
}

// A point just off the surface at `p` on the side of `n`, so spawned rays miss it.
fn offset_ray_origin(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let a = abs(p);
    return p + n * (params.epsilon + 1e-6 * max(max(a.x, a.y), a.z));
}
