//! The structs the wavefront shares with WGSL (`shaders/shared/types.wgsl`), one definition each
//! on this side; `tests/gpu_shaders.rs` checks every size against naga's layout of the WGSL.

use crate::bvh::Bvh;
use crate::reference::Tracer;
use crate::scene::{Scene, WrapMode};
use bytemuck::{Pod, Zeroable};

/// `Params` in WGSL: the camera and the scene-wide constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuParams {
    pub cam_position: [f32; 4],
    pub cam_right: [f32; 4],
    pub cam_up: [f32; 4],
    pub cam_forward: [f32; 4],
    pub env_radiance: [f32; 4],
    pub width: u32,
    pub height: u32,
    pub max_depth: u32,
    pub seed: u32,
    pub emitter_count: u32,
    pub has_environment: u32,
    pub epsilon: f32,
    /// Path slots per tile (the stride of bdpt's vertex buffer; set by the schedule).
    pub paths_in_flight: u32,
    pub scene_sphere: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuVertex {
    /// xyz position, w texture u.
    pub position: [f32; 4],
    /// xyz shading normal, w texture v.
    pub normal: [f32; 4],
    pub color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    pub base_color: [f32; 4],
    pub emission: [f32; 4],
    pub texture: i32,
    pub double_sided: u32,
    pub _pad: [u32; 2],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTexture {
    pub width: u32,
    pub height: u32,
    pub offset: u32,
    /// wrap_s | wrap_t << 8 (0 repeat, 1 mirrored repeat, 2 clamp to edge).
    pub wrap: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuEmitter {
    pub triangle: u32,
    pub two_sided: u32,
    pub area: f32,
    pub pdf_select: f32,
    pub radiance: [f32; 4],
}

/// An interior node as the GPU traverses it (`BvhChildren` in WGSL): both children's boxes and
/// references, so a visit loads one 64-byte record instead of the node and then its two
/// children. Record i describes the children of CPU node i (a leaf root is its own only child).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuBvhChildren {
    pub a_min: [f32; 3],
    pub a_ref: u32,
    pub a_max: [f32; 3],
    pub b_ref: u32,
    pub b_min: [f32; 3],
    pub _pad0: u32,
    pub b_max: [f32; 3],
    pub _pad1: u32,
}

/// Marks a child reference as a leaf: LEAF_BIT | first triangle << 4 | triangle count. Without
/// it, a reference is the index of the interior node whose record to visit next.
pub const LEAF_BIT: u32 = 1 << 31;
const _: () = assert!(crate::bvh::MAX_LEAF < 16, "a leaf's count has 4 bits");

/// The GPU's records of `bvh` (`GpuBvhChildren`).
pub fn bvh_children(bvh: &Bvh) -> Vec<GpuBvhChildren> {
    let reference = |i: usize| {
        let n = &bvh.nodes[i];
        if n.is_leaf() {
            assert!(
                n.left_or_first < 1 << 27,
                "too many triangles for a leaf reference"
            );
            LEAF_BIT | n.left_or_first << 4 | n.count
        } else {
            i as u32
        }
    };
    bvh.nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let (a, b) = if n.is_leaf() {
                // Only the root's record of a leaf is visited: the leaf, and an empty leaf.
                (i, None)
            } else {
                let l = n.left_or_first as usize;
                (l, Some(l + 1))
            };
            let (a_node, b_node) = (&bvh.nodes[a], b.map(|b| &bvh.nodes[b]));
            GpuBvhChildren {
                a_min: a_node.min,
                a_ref: reference(a),
                a_max: a_node.max,
                b_ref: b.map_or(LEAF_BIT, reference),
                b_min: b_node.map_or([0.0; 3], |n| n.min),
                b_max: b_node.map_or([0.0; 3], |n| n.max),
                ..Default::default()
            }
        })
        .collect()
}

/// `BdptVertex` in WGSL: one subpath vertex (`reference::bdpt::Vertex`); built on the device only.
pub const BDPT_VERTEX_BYTES: usize = 80;

/// The Rust side of each shared struct with its WGSL name, for the layout test.
pub fn shared_struct_sizes() -> Vec<(&'static str, usize)> {
    use std::mem::size_of;
    vec![
        ("Params", size_of::<GpuParams>()),
        ("BvhChildren", size_of::<GpuBvhChildren>()),
        ("BvhTriangle", size_of::<crate::bvh::BvhTriangle>()),
        ("Vertex", size_of::<GpuVertex>()),
        ("Material", size_of::<GpuMaterial>()),
        ("Texture", size_of::<GpuTexture>()),
        ("Emitter", size_of::<GpuEmitter>()),
        ("Push", 16),
        ("BdptVertex", BDPT_VERTEX_BYTES),
    ]
}

fn v4(v: glam::Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

/// The scene in the GPU's layout, ready to upload.
pub struct SceneData {
    pub params: GpuParams,
    pub tri_info: Vec<[u32; 4]>,
    pub vertices: Vec<GpuVertex>,
    pub materials: Vec<GpuMaterial>,
    pub textures: Vec<GpuTexture>,
    pub texels: Vec<[f32; 4]>,
    pub emitters: Vec<GpuEmitter>,
    pub emitter_cdf: Vec<f32>,
    pub emitter_of_triangle: Vec<u32>,
}

impl SceneData {
    pub fn new(scene: &Scene, bvh: &Bvh, max_depth: u32, seed: u32) -> SceneData {
        let cam = &scene.camera;
        let em = &scene.emitters;
        let env = em.environment.as_ref();
        let params = GpuParams {
            cam_position: v4(cam.position, cam.tan_half_fov_y),
            cam_right: v4(cam.right, cam.tan_half_fov_x()),
            cam_up: v4(cam.up, 0.0),
            cam_forward: v4(cam.forward, 0.0),
            env_radiance: v4(
                env.map_or(glam::Vec3::ZERO, |e| e.radiance),
                em.pdf_select_environment(),
            ),
            width: cam.width,
            height: cam.height,
            max_depth,
            seed,
            emitter_count: em.triangles.len() as u32,
            has_environment: env.is_some() as u32,
            epsilon: Tracer::new(scene, bvh).epsilon(),
            paths_in_flight: 0,
            scene_sphere: env.map_or([0.0; 4], |e| v4(e.scene_center, e.scene_radius)),
        };
        let tri_info = scene
            .triangles
            .iter()
            .zip(&scene.triangle_material)
            .map(|(t, &m)| [t[0], t[1], t[2], m])
            .collect();
        let vertices = (0..scene.positions.len())
            .map(|i| GpuVertex {
                position: v4(scene.positions[i], scene.uvs[i].x),
                normal: v4(scene.normals[i], scene.uvs[i].y),
                color: v4(scene.colors[i], 1.0),
            })
            .collect();
        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                base_color: v4(m.base_color, 1.0),
                emission: v4(m.emission, 0.0),
                texture: m.base_color_texture.map_or(-1, |t| t as i32),
                double_sided: m.double_sided as u32,
                _pad: [0; 2],
            })
            .collect();
        let wrap = |w: WrapMode| match w {
            WrapMode::Repeat => 0,
            WrapMode::MirroredRepeat => 1,
            WrapMode::ClampToEdge => 2,
        };
        let mut texels = Vec::new();
        let mut textures = Vec::new();
        for t in &scene.textures {
            textures.push(GpuTexture {
                width: t.width,
                height: t.height,
                offset: texels.len() as u32,
                wrap: wrap(t.wrap_s) | wrap(t.wrap_t) << 8,
            });
            texels.extend(t.texels.iter().map(|c| v4(*c, 1.0)));
        }
        let emitters = em
            .triangles
            .iter()
            .enumerate()
            .map(|(i, e)| GpuEmitter {
                triangle: e.triangle,
                two_sided: e.two_sided as u32,
                area: e.area,
                pdf_select: em.pdf_select(i as u32),
                radiance: v4(e.radiance, 0.0),
            })
            .collect();
        SceneData {
            params,
            tri_info,
            vertices,
            materials,
            textures,
            texels,
            emitters,
            emitter_cdf: em.distribution.cdf().to_vec(),
            emitter_of_triangle: em.emitter_of_triangle.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// Each record holds its node's children: boxes equal, references decode to the interior
    /// child's index or the leaf's triangle range.
    #[test]
    fn bvh_records_hold_each_nodes_children() {
        let tri = |i: u32| {
            let c = Vec3::new((i % 7) as f32, (i / 7 % 5) as f32, (i * 37 % 11) as f32);
            [c, c + Vec3::X, c + Vec3::Y * 0.5]
        };
        for n in [1, 5, 300] {
            let bvh = crate::bvh::build(&(0..n).map(tri).collect::<Vec<_>>());
            let records = bvh_children(&bvh);
            assert_eq!(records.len(), bvh.nodes.len());
            let decode = |r: u32| -> (bool, u32, u32) {
                if r & LEAF_BIT != 0 {
                    (true, (r & !LEAF_BIT) >> 4, r & 15)
                } else {
                    (false, r, 0)
                }
            };
            let check = |child: usize, min: [f32; 3], max: [f32; 3], r: u32| {
                let node = &bvh.nodes[child];
                assert_eq!((min, max), (node.min, node.max));
                match decode(r) {
                    (true, first, count) => {
                        assert!(node.is_leaf());
                        assert_eq!((first, count), (node.left_or_first, node.count));
                    }
                    (false, index, _) => {
                        assert!(!node.is_leaf());
                        assert_eq!(index as usize, child);
                    }
                }
            };
            let mut leaves = 0;
            for (i, node) in bvh.nodes.iter().enumerate() {
                let rec = &records[i];
                if node.is_leaf() {
                    leaves += node.count;
                    if i == 0 {
                        check(0, rec.a_min, rec.a_max, rec.a_ref);
                        assert_eq!(rec.b_ref, LEAF_BIT, "an empty second child");
                    }
                    continue;
                }
                let l = node.left_or_first as usize;
                check(l, rec.a_min, rec.a_max, rec.a_ref);
                check(l + 1, rec.b_min, rec.b_max, rec.b_ref);
            }
            assert_eq!(leaves, n, "every triangle in one leaf");
        }
    }
}
