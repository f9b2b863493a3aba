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

// Entry distance of the ray into the node's box, or infinity when it misses within (0, t_max).
fn slab_entry(node: BvhNode, origin: vec3<f32>, inv_dir: vec3<f32>, t_max: f32) -> f32 {
    let t0 = (node.min - origin) * inv_dir;
    let t1 = (node.max - origin) * inv_dir;
    let lo = min(t0, t1);
    let hi = max(t0, t1);
    let near = max(max(max(lo.x, lo.y), lo.z), 0.0);
    let far = min(min(min(hi.x, hi.y), hi.z), t_max);
    if near <= far {
        return near;
    }
    return infinity();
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
    // One node per iteration (a shape SIMD lanes share well). The node being visited stays in a
    // register: an interior node goes on to its nearer child at once and only a farther child
    // that the ray also enters is stacked, with its entry distance, so popping skips nodes that
    // start beyond the closest hit so far. Private arrays are per-lane memory on lavapipe, so
    // every stack access saved counts.
    var stack: array<u32, STACK_SIZE>;
    var entry: array<f32, STACK_SIZE>;
    var sp = 0u;
    var current = 0u;
    var visiting = slab_entry(load_node(0u), origin, inv_dir, best.t) < infinity();
    while visiting {
        let node = load_node(current);
        var descend = false;
        if node.count > 0u {
            for (var i = node.left_or_first; i < node.left_or_first + node.count; i++) {
                let h = intersect_triangle(load_triangle(i), origin, dir, best.t);
                if h.w > 0.0 {
                    best = Hit(h.x, h.y, h.z, i);
                }
            }
        } else {
            let l = node.left_or_first;
            let ta = slab_entry(load_node(l), origin, inv_dir, best.t);
            let tb = slab_entry(load_node(l + 1u), origin, inv_dir, best.t);
            let a_first = ta <= tb;
            let t_near = select(tb, ta, a_first);
            let t_far = select(ta, tb, a_first);
            if t_near < infinity() {
                current = select(l + 1u, l, a_first);
                descend = true;
                if t_far < infinity() && sp < STACK_SIZE {
                    stack[sp] = select(l, l + 1u, a_first);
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
    // As closest_hit: the visited node in a register, its right child stacked.
    var stack: array<u32, STACK_SIZE>;
    var sp = 0u;
    var current = 0u;
    var visiting = true;
    while visiting {
        let node = load_node(current);
        var descend = false;
        if slab_entry(node, origin, inv_dir, t_max) < infinity() {
            if node.count > 0u {
                for (var i = node.left_or_first; i < node.left_or_first + node.count; i++) {
                    if intersect_triangle(load_triangle(i), origin, dir, t_max).w > 0.0 {
                        return true;
                    }
                }
            } else if sp < STACK_SIZE {
                current = node.left_or_first;
                stack[sp] = node.left_or_first + 1u;
                sp += 1u;
                descend = true;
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
