//! Bounding volume hierarchy: binned SAH build on the host, a flat node array the GPU uses as is,
//! and CPU closest-hit and any-hit traversal.

mod build;
mod traverse;
pub mod wide;

pub use build::{build, build_median, MAX_LEAF};
pub use traverse::{traverse_brute_force, Hit};

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// The classic 32-byte binary node (the GPU traverses a 4-wide tree collapsed from these:
/// `wide::wide_bvh`).
///
/// ```text
/// offset  0: bounds min (3 × f32)
/// offset 12: interior: index of the left child (the right child is left + 1)
///            leaf:     index of the first triangle in `Bvh::triangles`
/// offset 16: bounds max (3 × f32)
/// offset 28: leaf: triangle count (≥ 1); interior: 0
/// ```
/// Node 0 is the root. Children are stored next to each other, so one index reaches both.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BvhNode {
    /// Lower corner of the node's bounds (world space).
    pub min: [f32; 3],
    /// Interior: index of the left child (the right is left + 1); leaf: index of its first
    /// triangle in `Bvh::triangles`.
    pub left_or_first: u32,
    /// Upper corner of the node's bounds (world space).
    pub max: [f32; 3],
    /// Leaf: number of triangles (≥ 1); interior: 0.
    pub count: u32,
}

impl BvhNode {
    /// Whether the node is a leaf (it holds triangles).
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

crate::wgsl::structs::gpu_struct! {
    /// A triangle as the traversal wants it: a vertex and two edges, in BVH leaf order.
    "BvhTriangle" pub struct BvhTriangle {
        /// First vertex (world space).
        pub v0: [f32; 3],
        /// Index of the triangle in the scene.
        pub scene_index: u32,
        /// Second vertex less the first.
        pub e1: [f32; 3],
        /// TRIANGLE_* bits.
        pub flags: u32,
        /// Third vertex less the first.
        pub e2: [f32; 3],
        /// Padding to 48 bytes (zero).
        pub _pad1: u32,
    }
}

/// `BvhTriangle::flags`: the triangle's material tests alpha (cut-out or blended), so a hit on
/// it may let the ray pass (`Bvh::closest_hit_with`).
pub const TRIANGLE_ALPHA: u32 = 1;

/// A binary BVH over a scene's triangles: the nodes (root first) and the triangles in leaf
/// order.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// The nodes; node 0 is the root, children after their parent, side by side.
    pub nodes: Vec<BvhNode>,
    /// The triangles in leaf order: a leaf holds `count` of them from `left_or_first`.
    pub triangles: Vec<BvhTriangle>,
}

/// A ray with its range: hits count only for t in (0, t_max).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Where the ray starts (world space).
    pub origin: Vec3,
    /// Its direction; need not be unit length: t is measured in multiples of it.
    pub dir: Vec3,
    /// Hits count only for t below this (in multiples of `dir`; infinity for no bound).
    pub t_max: f32,
}

impl Bvh {
    /// Flags the triangles whose scene index `tested` picks with TRIANGLE_ALPHA.
    pub fn mark_alpha_tested(&mut self, tested: impl Fn(u32) -> bool) {
        for t in &mut self.triangles {
            if tested(t.scene_index) {
                t.flags |= TRIANGLE_ALPHA;
            }
        }
    }

    /// Levels below the root of the deepest leaf (0 for a single leaf).
    pub fn depth(&self) -> u32 {
        let mut depth = vec![0u32; self.nodes.len()];
        let mut deepest = 0;
        // Children always come after their parent, so one forward pass suffices.
        for i in 0..self.nodes.len() {
            let n = &self.nodes[i];
            deepest = deepest.max(depth[i]);
            if !n.is_leaf() && !self.triangles.is_empty() {
                let l = n.left_or_first as usize;
                depth[l] = depth[i] + 1;
                depth[l + 1] = depth[i] + 1;
            }
        }
        deepest
    }

    /// Surface area heuristic cost with unit traversal and intersection costs, relative to the
    /// root's area: the figure SAH builds minimise.
    pub fn sah_cost(&self) -> f64 {
        let area = |n: &BvhNode| {
            let e = Vec3::from(n.max) - Vec3::from(n.min);
            (e.x * e.y + e.y * e.z + e.z * e.x) as f64
        };
        let root = area(&self.nodes[0]).max(1e-30);
        self.nodes
            .iter()
            .map(|n| {
                let c = if n.is_leaf() { n.count as f64 } else { 1.0 };
                c * area(n) / root
            })
            .sum()
    }
}

/// The BVH over a scene's triangles, those of cut-out or blended materials flagged.
pub fn build_for_scene(scene: &crate::scene::Scene) -> Bvh {
    let tris: Vec<[Vec3; 3]> = (0..scene.triangle_count() as u32)
        .map(|t| scene.vertices(t))
        .collect();
    let mut bvh = build(&tris);
    bvh.mark_alpha_tested(|t| scene.material_of(t).alpha_mode != crate::scene::AlphaMode::Opaque);
    bvh
}
