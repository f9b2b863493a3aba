//! The device's own traversal (`--traversal ray-query`, shaders/shared/traverse_ray_query.wgsl):
//! the acceleration structure it builds from the BVH's triangles, and the table that names the
//! scene triangle of each of its hits.

use crate::bvh::{Bvh, TRIANGLE_ALPHA};
use crate::gpu::accel::SceneAccel;
use crate::gpu::pipeline::{Binding, BindingKind};
use crate::gpu::{Gpu, Table};
use crate::scene::Scene;
use crate::Result;

/// The bindings that the ray-query traversal adds after the others.
pub const BINDINGS: [Binding; 2] = [
    Binding {
        name: "traced_triangles",
        ty: "texture_storage_2d<rgba32uint, read>",
        kind: BindingKind::Table,
    },
    Binding {
        name: "scene_tlas",
        ty: "acceleration_structure",
        kind: BindingKind::AccelerationStructure,
    },
];

/// The scene as the device traces it.
pub struct TracedScene {
    /// The device's acceleration structures over the BVH's triangles.
    pub accel: SceneAccel,
    /// The count of opaque triangles, then the scene index of each triangle of the structure:
    /// the opaque ones (its geometry 0), then the alpha-tested (geometry 1).
    pub triangles: Table,
}

/// The triangles of the structure, opaque first, and the words of `TracedScene::triangles`.
fn traced_order(scene: &Scene, bvh: &Bvh) -> (Vec<[u32; 3]>, Vec<[u32; 3]>, Vec<u32>) {
    // The BVH's triangles are the ones every traversal sees (it leaves out none that a ray can
    // hit); scene order keeps the structure's input the same whatever the BVH's leaf order.
    let mut traced: Vec<(u32, bool)> = bvh
        .triangles
        .iter()
        .map(|t| (t.scene_index, t.flags & TRIANGLE_ALPHA != 0))
        .collect();
    traced.sort_unstable();
    let (alpha, opaque): (Vec<_>, Vec<_>) = traced.into_iter().partition(|t| t.1);
    let mut words = Vec::with_capacity(1 + opaque.len() + alpha.len());
    words.push(opaque.len() as u32);
    words.extend(opaque.iter().chain(&alpha).map(|t| t.0));
    let vertices =
        |list: &[(u32, bool)]| list.iter().map(|t| scene.triangles[t.0 as usize]).collect();
    (vertices(&opaque), vertices(&alpha), words)
}

impl TracedScene {
    /// Builds the device's acceleration structures over `bvh`'s triangles (opaque, then
    /// alpha-tested) and uploads the table of their scene indices.
    pub fn new(gpu: &Gpu, scene: &Scene, bvh: &Bvh) -> Result<TracedScene> {
        let (opaque, alpha, words) = traced_order(scene, bvh);
        let positions: Vec<[f32; 3]> = scene.positions.iter().map(|p| p.to_array()).collect();
        let accel = SceneAccel::build(gpu, &positions, &opaque, &alpha)?;
        let triangles = Table::upload(gpu, "traced triangles", &words)?;
        Ok(TracedScene { accel, triangles })
    }
}
