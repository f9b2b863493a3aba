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

/// `BdptVertex` in WGSL: one subpath vertex (`reference::bdpt::Vertex`); built on the device only.
pub const BDPT_VERTEX_BYTES: usize = 80;

/// The Rust side of each shared struct with its WGSL name, for the layout test.
pub fn shared_struct_sizes() -> Vec<(&'static str, usize)> {
    use std::mem::size_of;
    vec![
        ("Params", size_of::<GpuParams>()),
        ("BvhNode", size_of::<crate::bvh::BvhNode>()),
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
