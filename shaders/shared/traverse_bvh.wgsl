// closest_hit and any_hit through the 4-wide BVH of src/bvh (wavefront::layout::wide_bvh), with a
// fixed-size stack: the default traversal, and the one the CPU reference shares.
#import bvh

// STACK_SIZE comes with the generated declarations: three entries per level of the wide tree, so
// the traversal stack of each lane is as small as the tree allows (private arrays are costly on
// lavapipe).

// min and max for the slab test, as a select of a comparison: WGSL's min and max return the
// other argument where one is NaN, which gallivm compiles to a compare and a blend around each
// vminps or vmaxps; this form compiles to the vminps or vmaxps alone (5% off extend and connect
// on the Cornell box, BENCHMARKS.md). A slab's NaN (0 × inf: a ray parallel to a slab, starting
// on its plane) returns the other argument where it comes first and propagates where it comes
// second, to be dropped at the next step or, last of all, against 0 or t_max: that slab then
// bounds nothing, the safe answer.
fn slab_min(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return select(b, a, a < b);
}

fn slab_max(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return select(b, a, a > b);
}

// Entry distances of the ray into the four children's boxes of `n`: infinity where it misses
// within (0, t_max) or there is no child. The same arithmetic as the CPU's slab test, per child;
// where a slab gives NaN, the box is entered wherever the CPU's is (and maybe from nearer).
fn child_entries(n: WideNode, origin: vec3<f32>, inv_dir: vec3<f32>, t_max: f32) -> vec4<f32> {
    let tx0 = (n.min_x - origin.x) * inv_dir.x;
    let tx1 = (n.max_x - origin.x) * inv_dir.x;
    let ty0 = (n.min_y - origin.y) * inv_dir.y;
    let ty1 = (n.max_y - origin.y) * inv_dir.y;
    let tz0 = (n.min_z - origin.z) * inv_dir.z;
    let tz1 = (n.max_z - origin.z) * inv_dir.z;
    let near = slab_max(slab_max(slab_max(slab_min(tx0, tx1), slab_min(ty0, ty1)), slab_min(tz0, tz1)), vec4<f32>(0.0));
    let far = slab_min(slab_min(slab_min(slab_max(tx0, tx1), slab_max(ty0, ty1)), slab_max(tz0, tz1)), vec4<f32>(t_max));
    let entered = (near <= far) & (n.children != vec4<u32>(EMPTY_CHILD));
    return select(vec4<f32>(infinity()), near, entered);
}

// Two children in order of entry distance.
struct Ordered {
    t: vec2<f32>,
    child: vec2<u32>,
}

fn order(ta: f32, ca: u32, tb: f32, cb: u32) -> Ordered {
    let swap = tb < ta;
    return Ordered(select(vec2<f32>(ta, tb), vec2<f32>(tb, ta), swap), select(vec2<u32>(ca, cb), vec2<u32>(cb, ca), swap));
}

// The children of a wide node in order of the distances `t` at which the ray enters them
// (infinity where it does not): the nearest, and of the others the `rest` that it enters, nearest
// first in `child` and `t`.
struct Sorted {
    nearest: u32,
    entered: bool,
    rest: u32,
    child: vec3<u32>,
    t: vec3<f32>,
}

fn sort_children(t: vec4<f32>, children: vec4<u32>) -> Sorted {
    // A sorting network over the four (distance, child) pairs.
    let p01 = order(t.x, children.x, t.y, children.y);
    let p23 = order(t.z, children.z, t.w, children.w);
    let lo = order(p01.t.x, p01.child.x, p23.t.x, p23.child.x);
    let hi = order(p01.t.y, p01.child.y, p23.t.y, p23.child.y);
    let mid = order(lo.t.y, lo.child.y, hi.t.x, hi.child.x);
    // Ascending: lo.x, mid.x, mid.y, hi.y; the others the ray enters are a prefix of the last
    // three.
    let rest = u32(mid.t.x < infinity()) + u32(mid.t.y < infinity()) + u32(hi.t.y < infinity());
    return Sorted(lo.child.x, lo.t.x < infinity(), rest, vec3<u32>(mid.child.x, mid.child.y, hi.child.y), vec3<f32>(mid.t.x, mid.t.y, hi.t.y));
}

// Descends into the children of a wide node that the ray enters at distances `t`: the nearest
// becomes `current`, the others the ray enters go on the stack with their distances, farthest
// first, without branches (the stack has room for three more entries per level). False when the
// ray enters none.
fn descend(t: vec4<f32>, children: vec4<u32>, current: ptr<function, u32>, stack: ptr<function, array<u32, STACK_SIZE>>, entry: ptr<function, array<f32, STACK_SIZE>>, sp: ptr<function, u32>) -> bool {
    let s = sort_children(t, children);
    if !s.entered {
        return false;
    }
    *current = s.nearest;
    // All three slots are written, and the count says how many stay.
    let c0 = select(select(s.child.x, s.child.y, s.rest == 2u), s.child.z, s.rest == 3u);
    let t0 = select(select(s.t.x, s.t.y, s.rest == 2u), s.t.z, s.rest == 3u);
    let at = *sp;
    (*stack)[at] = c0;
    (*entry)[at] = t0;
    (*stack)[at + 1u] = select(s.child.x, s.child.y, s.rest == 3u);
    (*entry)[at + 1u] = select(s.t.x, s.t.y, s.rest == 3u);
    (*stack)[at + 2u] = s.child.x;
    (*entry)[at + 2u] = s.t.x;
    *sp = at + s.rest;
    return true;
}

// A shadow ray's traversal stack, its top four entries in registers: `n0` on top, `count` of the
// four in use. A push shifts them down with selects (vector operations for all lanes), where a
// write to a private array at a per-lane index is a scalar store per lane on lavapipe; what
// falls off the bottom goes to the array below them, under an `if` that no lane takes until its
// stack is that deep. Connect took 8-9% less than with descend's writes to an array (three
// registers did about as well, six or eight worse; closest_hit's stack so, with its entry
// distances, made extend slower: BENCHMARKS.md).
struct ShadowStack {
    n0: u32,
    n1: u32,
    n2: u32,
    n3: u32,
    count: u32,
    // The entries below the registers' (pushed first, popped last).
    sp: u32,
    below: array<u32, STACK_SIZE>,
}

// Pushes the first k (0-3) of `c`, c.x on top.
fn shadow_push(s: ptr<function, ShadowStack>, k: u32, c: vec3<u32>) {
    if (*s).count + k > 4u {
        if k >= 1u && (*s).count > 3u {
            (*s).below[(*s).sp] = (*s).n3;
            (*s).sp += 1u;
        }
        if k >= 2u && (*s).count > 2u {
            (*s).below[(*s).sp] = (*s).n2;
            (*s).sp += 1u;
        }
        if k >= 3u && (*s).count > 1u {
            (*s).below[(*s).sp] = (*s).n1;
            (*s).sp += 1u;
        }
    }
    let k1 = k == 1u;
    let k2 = k == 2u;
    let k3 = k == 3u;
    (*s).n3 = select(select(select((*s).n3, (*s).n2, k1), (*s).n1, k2), (*s).n0, k3);
    (*s).n2 = select(select(select((*s).n2, (*s).n1, k1), (*s).n0, k2), c.z, k3);
    (*s).n1 = select(select((*s).n1, (*s).n0, k1), c.y, k >= 2u);
    (*s).n0 = select((*s).n0, c.x, k >= 1u);
    (*s).count = min((*s).count + k, 4u);
}

// Pops the top entry into `current`; false when the stack is empty.
fn shadow_pop(s: ptr<function, ShadowStack>, current: ptr<function, u32>) -> bool {
    if (*s).count > 0u {
        *current = (*s).n0;
        (*s).n0 = (*s).n1;
        (*s).n1 = (*s).n2;
        (*s).n2 = (*s).n3;
        (*s).count -= 1u;
        return true;
    }
    if (*s).sp > 0u {
        (*s).sp -= 1u;
        *current = (*s).below[(*s).sp];
        return true;
    }
    return false;
}

// descend for shadow rays: the others go on a ShadowStack, without their distances.
fn descend_shadow(t: vec4<f32>, children: vec4<u32>, current: ptr<function, u32>, stack: ptr<function, ShadowStack>) -> bool {
    let s = sort_children(t, children);
    if !s.entered {
        return false;
    }
    *current = s.nearest;
    shadow_push(stack, s.rest, s.child);
    return true;
}

// Pops the nearest stacked child whose entry distance is below `t` into `current`, dropping the
// ones beyond it; false when the stack runs out.
fn pop_entered(t: f32, current: ptr<function, u32>, stack: ptr<function, array<u32, STACK_SIZE>>, entry: ptr<function, array<f32, STACK_SIZE>>, sp: ptr<function, u32>) -> bool {
    while *sp > 0u {
        *sp -= 1u;
        if (*entry)[*sp] < t {
            *current = (*stack)[*sp];
            return true;
        }
    }
    return false;
}

fn closest_hit(root: WideNode, origin: vec3<f32>, dir: vec3<f32>, t_max_in: f32) -> Hit {
    var best = Hit(t_max_in, 0.0, 0.0, MISS);
    let inv_dir = vec3<f32>(1.0) / dir;
    // Each iteration tests a leaf's triangles and then visits a wide node (its four children's
    // boxes at once), each for the lanes whose reference is one: a lane whose leaf is done pops
    // its next reference and, where that is a node, visits it in the same iteration. SIMD lanes
    // run both halves whenever any lane needs one, so pairing them keeps most lanes at work in
    // both (one reference per iteration took 5-18% longer, BENCHMARKS.md). The nearest child
    // the ray enters is visited next and the others are stacked with their entry distances,
    // farthest first, so popping skips children that start beyond the closest hit so far.
    // Private arrays are per-lane memory on lavapipe, so every stack access saved counts.
    var stack: array<u32, STACK_SIZE>;
    var entry: array<f32, STACK_SIZE>;
    var sp = 0u;
    var current = 0u;
    var visiting = descend(child_entries(root, origin, inv_dir, best.t), root.children, &current, &stack, &entry, &sp);
    while visiting {
        if COUNT_ITERATIONS {
            traversal_iterations += 1u;
        }
        if is_leaf(current) {
            let first = leaf_first(current);
            for (var i = first; i < first + leaf_count(current); i++) {
                let tri = load_triangle(i);
                let h = intersect_triangle(tri, origin, dir, best.t);
                if h.w > 0.0 && !passes(tri, h, origin, dir) {
                    best = Hit(h.x, h.y, h.z, tri.scene_index);
                }
            }
            visiting = pop_entered(best.t, &current, &stack, &entry, &sp);
        }
        if visiting && !is_leaf(current) {
            let n = load_wide_node(current);
            if !descend(child_entries(n, origin, inv_dir, best.t), n.children, &current, &stack, &entry, &sp) {
                visiting = pop_entered(best.t, &current, &stack, &entry, &sp);
            }
        }
    }
    return best;
}

fn any_hit(root: WideNode, origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
    let inv_dir = vec3<f32>(1.0) / dir;
    // As closest_hit: a leaf and then a node per iteration, the nearest child next. The range
    // never shrinks, so the others are stacked without their entry distances and a popped
    // child needs no entry test. Nearest first meets an occluder sooner: a stack of every
    // entered child, under a per-lane `if` each, took 9-11% longer (BENCHMARKS.md).
    var stack: ShadowStack;
    var current = 0u;
    var visiting = descend_shadow(child_entries(root, origin, inv_dir, t_max), root.children, &current, &stack);
    while visiting {
        if is_leaf(current) {
            let first = leaf_first(current);
            for (var i = first; i < first + leaf_count(current); i++) {
                let tri = load_triangle(i);
                let h = intersect_triangle(tri, origin, dir, t_max);
                if h.w > 0.0 && !passes(tri, h, origin, dir) {
                    return true;
                }
            }
            visiting = shadow_pop(&stack, &current);
        }
        if visiting && !is_leaf(current) {
            let n = load_wide_node(current);
            if !descend_shadow(child_entries(n, origin, inv_dir, t_max), n.children, &current, &stack) {
                visiting = shadow_pop(&stack, &current);
            }
        }
    }
    return false;
}
