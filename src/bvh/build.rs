//! Binned SAH build (Wald 2007): 16 bins per axis over centroid bounds, subtrees built in parallel.

use super::{Bvh, BvhNode, BvhTriangle};
use crate::scene::Bounds;
use glam::Vec3;

const BINS: usize = 16;
/// Most triangles in a leaf (the GPU packs a leaf's count into 4 bits).
pub const MAX_LEAF: usize = 8;
/// Cost of a traversal step relative to one triangle test (pbrt's 1/8; on the Cornell box 1/2 and
/// 1/8 measured the same, 1 was 3% slower and 2 was 20% slower).
const TRAVERSAL_COST: f32 = 0.125;
/// Below this many triangles a subtree is built on the current thread.
const PARALLEL_THRESHOLD: usize = 4096;
/// From this depth on, nodes split by count, so the tree stays shallower than the traversal
/// stack (64) for any input below 2^32 triangles.
const MEDIAN_SPLIT_DEPTH: usize = 32;

#[derive(Clone, Copy)]
struct Prim {
    bounds: Bounds,
    centroid: Vec3,
    index: u32,
}

/// Builds the hierarchy over triangles given by their three vertices.
pub fn build(triangles: &[[Vec3; 3]]) -> Bvh {
    build_with(triangles, true)
}

/// A tree split at the median centroid of the widest axis: the baseline the SAH must beat.
pub fn build_median(triangles: &[[Vec3; 3]]) -> Bvh {
    build_with(triangles, false)
}

fn build_with(triangles: &[[Vec3; 3]], sah: bool) -> Bvh {
    if triangles.is_empty() {
        return Bvh {
            nodes: vec![BvhNode::default()],
            triangles: Vec::new(),
        };
    }
    let mut prims: Vec<Prim> = triangles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut b = Bounds::EMPTY;
            t.iter().for_each(|p| b.grow(*p));
            Prim {
                bounds: b,
                centroid: b.center(),
                index: i as u32,
            }
        })
        .collect();
    let (root, mut rest) = build_node(&mut prims, 0, 0, sah);
    let mut nodes = Vec::with_capacity(rest.len() + 1);
    nodes.push(root);
    // The subtree below the root was numbered from 0; it now starts at 1.
    offset_children(&mut rest, 1);
    if nodes[0].count == 0 {
        nodes[0].left_or_first = 1;
    }
    nodes.extend(rest);
    let triangles = prims
        .iter()
        .map(|p| {
            let [a, b, c] = triangles[p.index as usize];
            BvhTriangle {
                v0: a.to_array(),
                scene_index: p.index,
                e1: (b - a).to_array(),
                flags: 0,
                e2: (c - a).to_array(),
                _pad1: 0,
            }
        })
        .collect();
    Bvh { nodes, triangles }
}

fn node_bounds(prims: &[Prim]) -> (Bounds, Bounds) {
    let mut b = Bounds::EMPTY;
    let mut c = Bounds::EMPTY;
    for p in prims {
        b = b.union(p.bounds);
        c.grow(p.centroid);
    }
    (b, c)
}

fn leaf(bounds: Bounds, first: usize, count: usize) -> BvhNode {
    BvhNode {
        min: bounds.min.to_array(),
        left_or_first: first as u32,
        max: bounds.max.to_array(),
        count: count as u32,
    }
}

/// Builds the node over `prims` (which start at `first` in the final order) and returns it with
/// its descendants laid out as [left, right, left's descendants…, right's descendants…], child
/// indices relative to the start of that list.
fn build_node(
    prims: &mut [Prim],
    first: usize,
    depth: usize,
    sah: bool,
) -> (BvhNode, Vec<BvhNode>) {
    let (bounds, centroids) = node_bounds(prims);
    let n = prims.len();
    let split = if sah && n > 1 && depth < MEDIAN_SPLIT_DEPTH {
        find_split(prims, bounds, centroids)
    } else {
        None
    };
    let mid = match split {
        Some((axis, pos, cost)) if cost < n as f32 || n > MAX_LEAF => {
            let mid = partition(prims, |p| p.centroid[axis] < pos);
            if mid == 0 || mid == n {
                n / 2 // all centroids in one bin (coincident): split by count
            } else {
                mid
            }
        }
        _ if n > MAX_LEAF => {
            let axis = centroids.extent().max_position();
            prims.select_nth_unstable_by(n / 2, |a, b| {
                a.centroid[axis].total_cmp(&b.centroid[axis])
            });
            n / 2
        }
        _ => return (leaf(bounds, first, n), Vec::new()),
    };
    let (left, right) = prims.split_at_mut(mid);
    let ((l, mut ld), (r, mut rd)) = if n >= PARALLEL_THRESHOLD {
        rayon::join(
            || build_node(left, first, depth + 1, sah),
            || build_node(right, first + mid, depth + 1, sah),
        )
    } else {
        (
            build_node(left, first, depth + 1, sah),
            build_node(right, first + mid, depth + 1, sah),
        )
    };
    let mut out = Vec::with_capacity(2 + ld.len() + rd.len());
    let mut l = l;
    let mut r = r;
    if !l.is_leaf() {
        l.left_or_first += 2;
    }
    if !r.is_leaf() {
        r.left_or_first += 2 + ld.len() as u32;
    }
    offset_children(&mut ld, 2);
    offset_children(&mut rd, 2 + ld.len() as u32);
    out.push(l);
    out.push(r);
    out.append(&mut ld);
    out.append(&mut rd);
    let interior = BvhNode {
        min: bounds.min.to_array(),
        left_or_first: 0,
        max: bounds.max.to_array(),
        count: 0,
    };
    (interior, out)
}

fn offset_children(nodes: &mut [BvhNode], by: u32) {
    for n in nodes {
        if !n.is_leaf() {
            n.left_or_first += by;
        }
    }
}

/// The best (axis, position, SAH cost in triangle tests) over all bin boundaries, or None when the
/// centroids coincide.
fn find_split(prims: &[Prim], bounds: Bounds, centroids: Bounds) -> Option<(usize, f32, f32)> {
    let mut best: Option<(usize, f32, f32)> = None;
    let extent = centroids.extent();
    let parent_area = bounds.half_area().max(f32::MIN_POSITIVE);
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / extent[axis];
        let lo = centroids.min[axis];
        let mut bin_bounds = [Bounds::EMPTY; BINS];
        let mut bin_count = [0u32; BINS];
        for p in prims {
            let b = (((p.centroid[axis] - lo) * scale) as usize).min(BINS - 1);
            bin_bounds[b] = bin_bounds[b].union(p.bounds);
            bin_count[b] += 1;
        }
        // Sweep from the right to get the area and count of every right side.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0u32; BINS];
        let (mut acc, mut cnt) = (Bounds::EMPTY, 0);
        for i in (1..BINS).rev() {
            acc = acc.union(bin_bounds[i]);
            cnt += bin_count[i];
            right_area[i] = if cnt > 0 { acc.half_area() } else { 0.0 };
            right_count[i] = cnt;
        }
        let (mut acc, mut cnt) = (Bounds::EMPTY, 0);
        for i in 1..BINS {
            acc = acc.union(bin_bounds[i - 1]);
            cnt += bin_count[i - 1];
            if cnt == 0 || right_count[i] == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST
                + (acc.half_area() * cnt as f32 + right_area[i] * right_count[i] as f32)
                    / parent_area;
            if best.is_none_or(|b| cost < b.2) {
                best = Some((axis, lo + i as f32 / scale, cost));
            }
        }
    }
    best
}

/// In-place partition; returns the number of elements for which `left` holds.
fn partition(prims: &mut [Prim], left: impl Fn(&Prim) -> bool) -> usize {
    let mut i = 0;
    for j in 0..prims.len() {
        if left(&prims[j]) {
            prims.swap(i, j);
            i += 1;
        }
    }
    i
}
