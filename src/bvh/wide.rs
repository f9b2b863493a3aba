//! The GPU's 4-wide BVH, collapsed from the binary tree: the nodes the wavefront traverses.

use super::Bvh;
use crate::wgsl::structs::gpu_struct;

gpu_struct! {
    /// A node of the GPU's 4-wide BVH: up to four children's boxes, one axis bound per row for
    /// all four (so one visit tests all four with vector arithmetic), and their references. It is
    /// the binary tree collapsed: each wide node takes the place of a binary interior node and of
    /// its largest interior descendants, up to four children. A visit thus loads 7 table rows for
    /// four children, and a ray makes about half as many visits.
    "WideNode" pub struct GpuWideNode {
        /// Lower x bound of each child's box.
        pub min_x: [f32; 4],
        /// Lower y bound of each child's box.
        pub min_y: [f32; 4],
        /// Lower z bound of each child's box.
        pub min_z: [f32; 4],
        /// Upper x bound of each child's box.
        pub max_x: [f32; 4],
        /// Upper y bound of each child's box.
        pub max_y: [f32; 4],
        /// Upper z bound of each child's box.
        pub max_z: [f32; 4],
        /// A wide node's index, a leaf reference (`leaf_reference`), or EMPTY_CHILD.
        pub children: [u32; 4],
    }
}

/// Marks a child reference as a leaf (`leaf_reference`). Without
/// it, a reference is the index of the wide node to visit next.
pub const LEAF_BIT: u32 = 1 << 31;
/// An unused child slot (a leaf without triangles, never entered).
pub const EMPTY_CHILD: u32 = LEAF_BIT;
/// A leaf reference's triangle count takes its low LEAF_COUNT_BITS bits, the first triangle
/// the bits above them (shared/bvh.wgsl decodes them with these constants).
pub const LEAF_COUNT_BITS: u32 = 4;
/// The count's bits of a leaf reference.
pub const LEAF_COUNT_MASK: u32 = (1 << LEAF_COUNT_BITS) - 1;
const _: () = assert!(
    super::MAX_LEAF <= LEAF_COUNT_MASK as usize,
    "a leaf's count fits its bits"
);

/// A leaf reference to `count` triangles from `first`.
pub fn leaf_reference(first: u32, count: u32) -> u32 {
    LEAF_BIT | first << LEAF_COUNT_BITS | count
}

/// Triangles a leaf reference can address (the bits beside the leaf bit and the count).
pub const MAX_WIDE_BVH_TRIANGLES: usize = 1 << (31 - LEAF_COUNT_BITS);

/// The GPU's 4-wide BVH of `bvh`, root first, and its depth in wide nodes; an error for more
/// triangles than its leaf references address.
pub fn wide_bvh(bvh: &Bvh) -> crate::Result<(Vec<GpuWideNode>, u32)> {
    if bvh.triangles.len() > MAX_WIDE_BVH_TRIANGLES {
        return Err(crate::Error::Settings(format!(
            "the scene has {} triangles; the wavefront's BVH addresses at most {MAX_WIDE_BVH_TRIANGLES} (render it with --backend cpu)",
            bvh.triangles.len()
        )));
    }
    let nodes = &bvh.nodes;
    let area = |i: usize| {
        let e = glam::Vec3::from(nodes[i].max) - glam::Vec3::from(nodes[i].min);
        e.x * e.y + e.y * e.z + e.z * e.x
    };
    // The binary nodes whose children a wide node takes: their children, and in place of the
    // largest interior ones, those nodes' children, while there is room.
    let children_of = |i: usize| -> Vec<usize> {
        let n = &nodes[i];
        if n.is_leaf() {
            return vec![i]; // only for a leaf root
        }
        let l = n.left_or_first as usize;
        let mut kids = vec![l, l + 1];
        while kids.len() < 4 {
            let Some(k) = kids
                .iter()
                .enumerate()
                .filter(|(_, &c)| !nodes[c].is_leaf())
                .max_by(|a, b| area(*a.1).total_cmp(&area(*b.1)))
                .map(|(k, _)| k)
            else {
                break;
            };
            let c = kids.remove(k);
            let l = nodes[c].left_or_first as usize;
            kids.splice(k..k, [l, l + 1]);
        }
        kids
    };
    // Breadth first: wide node w stands for binary node order[w].
    let mut order = vec![0usize];
    let mut level = vec![1u32];
    let mut out = Vec::new();
    let mut w = 0;
    while w < order.len() {
        let mut node = GpuWideNode {
            children: [EMPTY_CHILD; 4],
            ..Default::default()
        };
        for (k, c) in children_of(order[w]).into_iter().enumerate() {
            let n = &nodes[c];
            node.min_x[k] = n.min[0];
            node.min_y[k] = n.min[1];
            node.min_z[k] = n.min[2];
            node.max_x[k] = n.max[0];
            node.max_y[k] = n.max[1];
            node.max_z[k] = n.max[2];
            node.children[k] = if n.is_leaf() {
                // Below MAX_WIDE_BVH_TRIANGLES: checked above (a leaf's first triangle is a triangle index).
                leaf_reference(n.left_or_first, n.count)
            } else {
                order.push(c);
                level.push(level[w] + 1);
                (order.len() - 1) as u32
            };
        }
        out.push(node);
        w += 1;
    }
    let depth = level.into_iter().max().unwrap_or(1);
    Ok((out, depth))
}
