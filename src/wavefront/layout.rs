//! The structs the wavefront shares with WGSL, one definition each, here: their WGSL declarations
//! and table-row loaders are generated into every stage's prelude (`wgsl`), and
//! `tests/gpu_shaders.rs` checks every field's offset against naga's layout of that WGSL.

use crate::bvh::{Bvh, BvhTriangle};
use crate::reference::Tracer;
use crate::scene::punctual::PunctualKind;
use crate::scene::{
    AlphaMode, Emitters, EnvironmentMap, Material, Scene, Texture, TextureRef, WrapMode,
};
use crate::wgsl::structs::{
    declaration, field_loader, gpu_struct, loader, row_constants, row_loader, row_storer, Field,
    GpuStruct, Read,
};
use std::collections::BTreeMap;

gpu_struct! {
    /// Per-dispatch constants (16 bytes of push constants; the host pushes them as
    /// [a, b, first_pixel, count]).
    "Push" pub struct GpuPush {
        /// Sample index (generate, shade), or which counter (dispatch_setup).
        pub a: u32,
        /// Bounce index (extend, shade, connect), or which dispatch entry (dispatch_setup).
        pub b: u32,
        /// First pixel of the tile.
        pub first_pixel: u32,
        /// Paths in the tile.
        pub count: u32,
    }
}
const _: () = assert!(std::mem::size_of::<GpuPush>() == std::mem::size_of::<[u32; 4]>());

gpu_struct! {
    /// The camera and the scene-wide constants.
    "Params" pub struct GpuParams {
        /// xyz: camera position; w: tan(yfov / 2).
        pub cam_position: [f32; 4],
        /// xyz: camera right; w: tan(yfov / 2) × aspect.
        pub cam_right: [f32; 4],
        /// xyz: camera up (unit, the image's vertical axis); w: unused.
        pub cam_up: [f32; 4],
        /// xyz: the unit direction the camera looks along; w: unused.
        pub cam_forward: [f32; 4],
        /// rgb: environment radiance; w: probability of choosing the environment.
        pub env_radiance: [f32; 4],
        /// Image width in pixels.
        pub width: u32,
        /// Image height in pixels.
        pub height: u32,
        /// Path segments from the camera, cut at MAX_BOUNCES.
        pub max_depth: u32,
        /// The render's seed (the fourth key of every sample stream).
        pub seed: u32,
        /// Area emitters (the environment, when present, is entry `emitter_count` of the cdf).
        pub emitter_count: u32,
        /// 1 when the scene has an environment, else 0.
        pub has_environment: u32,
        /// Ray offset from surfaces, scaled to the scene.
        pub epsilon: f32,
        /// Path slots per tile (the stride of bdpt's vertex buffer; set by the schedule).
        pub paths_in_flight: u32,
        /// xyz: centre of the scene's bounding sphere; w: its radius (light paths from the
        /// environment).
        pub scene_sphere: [f32; 4],
        /// The environment map (shared/environment.wgsl): width, height, and the first words
        /// of its column cdfs and cell densities in `environment_cdf` (the row cdf is first).
        pub env_map: [u32; 4],
        /// x, y: cos and sin of the environment map's rotation about +Y.
        pub env_rotation: [f32; 4],
        /// x: punctual lights (entries `emitter_count`.. of the cdf, before the environment);
        /// yzw: unused.
        pub lights: [u32; 4],
        /// x: words between the two copies of bdpt's strategy counts (`strategy_copy_words`);
        /// yzw: unused.
        pub bdpt: [u32; 4],
        /// x: the sampler (`SamplerKind::code`); y: log2 of its budget (`Sampler`); zw: unused.
        pub sampler: [u32; 4],
        /// Adaptive sampling (shared/tile.wgsl): x: film pixels from the even samples' film
        /// to the odd ones'; y: to bdpt's t = 1 splats (0 and 0 unless adaptive); z: 1 where a
        /// tile's pixels are listed in `pixel_list`; w: unused.
        pub adaptive: [u32; 4],
        /// Vertex merging (shared/merge.wgsl): x: the first radius r_1; y: the exponent of the
        /// radius's shrinking, (α − 1) / 2; z: light subpaths per iteration, N_L; w: unused.
        pub merge: [f32; 4],
        /// Vertex merging: x: slots of the hashed grid (a power of two); y: grid points, one per
        /// light subpath vertex after y0 of the iteration (`merge_grid_size`); z: the estimator
        /// (`Estimator::code`, MERGE_NONE without merging); w: the iteration's light subpaths,
        /// N_L (the stride of the grid's points).
        pub merge_grid: [u32; 4],
    }
}

/// The hashed grid of vertex merging's light vertices for `paths` light subpaths at
/// `max_depth`: (slots, points). A point per light vertex y1 … y_{max_depth - 1} of each path
/// (at least one), and as many slots, rounded up to a power of two (as reference::vcm::grid).
pub fn merge_grid_size(paths: u32, max_depth: u32) -> (u32, u32) {
    let points = paths * max_depth.saturating_sub(1).max(1);
    (points.next_power_of_two(), points)
}

/// Words between the two copies of bdpt's strategy counts (splat.wgsl's splat_strategy): the
/// strategies of paths up to `max_depth` segments, rounded up to whole cache lines of 16 words.
pub fn strategy_copy_words(max_depth: u32) -> u32 {
    (crate::reference::bdpt::strategy_count(max_depth) as u32).next_multiple_of(16)
}

gpu_struct! {
    /// A mesh vertex: its position, shading normal, colour, tangent and texture coordinates.
    "Vertex" pub struct GpuVertex {
        /// xyz: position; w: texture u.
        pub position: [f32; 4],
        /// xyz: shading normal; w: texture v.
        pub normal: [f32; 4],
        /// rgba: vertex colour.
        pub color: [f32; 4],
        /// xyz: tangent, w: its bitangent's handedness (where a normal texture needs it).
        pub tangent: [f32; 4],
        /// xy: TEXCOORD_1 (where a texture reads it); zw: unused.
        pub uv1: [f32; 4],
    }
}

gpu_struct! {
    /// A scene material (`scene::Material`): its glTF factors, texture entries and flags.
    "Material" pub struct GpuMaterial {
        /// rgb: base colour factor; w: metallic factor.
        pub base_color: [f32; 4],
        /// rgb: emitted radiance.
        pub emission: [f32; 4],
        /// Index into `textures`, or -1: the base colour texture.
        pub texture: i32,
        /// Index into `textures`, or -1: metallic (blue) and roughness (green).
        pub metallic_roughness_texture: i32,
        /// MATERIAL_* bits.
        pub flags: u32,
        /// Perceptual roughness factor (GGX α = roughness²).
        pub roughness: f32,
        /// KHR_materials_transmission factor: the glass share of the non-metallic part.
        pub transmission: f32,
        /// Inside over outside.
        pub ior: f32,
        /// Index into `textures`, or -1: the tangent-space normal texture.
        pub normal_texture: i32,
        /// normalTexture scale: multiplies the x and y of the texture's normals.
        pub normal_scale: f32,
        /// Index into `textures`, or -1: its red channel scales `transmission`.
        pub transmission_texture: i32,
        /// The base colour's alpha factor (MATERIAL_ALPHA_MASK or _BLEND).
        pub alpha: f32,
        /// MATERIAL_ALPHA_MASK: alpha below it is cut out.
        pub alpha_cutoff: f32,
        /// Padding (zero).
        pub unused: u32,
        /// rgb: the volume's Beer-Lambert absorption coefficient (Material::absorption, zero
        /// unless the material absorbs); w: unused.
        pub absorption: [f32; 4],
        /// rgb: the opaque dielectric's F0 before its textures (((ior − 1)/(ior + 1))² ×
        /// specularColorFactor); w: specularFactor (`scene::Extensions`).
        pub specular: [f32; 4],
        /// x: clearcoatFactor; y: clearcoatRoughnessFactor; z: sheenRoughnessFactor; w:
        /// iridescenceFactor.
        pub layer_factors: [f32; 4],
        /// rgb: sheenColorFactor; w: iridescenceIor.
        pub sheen: [f32; 4],
        /// xy: the film's thickness range (nm); z: the clearcoat normal texture's scale; w:
        /// unused.
        pub layer_factors_2: [f32; 4],
        /// Texture entries, or -1: x specular (alpha), y specular colour (rgb), z clearcoat
        /// (red), w clearcoat roughness (green).
        pub layer_textures: [i32; 4],
        /// Texture entries, or -1: x sheen colour (rgb), y sheen roughness (alpha), z
        /// iridescence (red), w iridescence thickness (green).
        pub layer_textures_2: [i32; 4],
        /// Texture entries, or -1: x the sheen's albedo table, y the clearcoat's normal
        /// texture; zw: unused (-1).
        pub layer_textures_3: [i32; 4],
    }
}

gpu_struct! {
    /// A material's use of a texture (`scene::TextureRef`): the image, how it is read, and the
    /// texture coordinates' transform. Images that several uses share are stored once.
    "Texture" pub struct GpuTexture {
        /// Image width in texels.
        pub width: u32,
        /// Image height in texels.
        pub height: u32,
        /// First texel in `texels` (RGBA8, one u32 each).
        pub offset: u32,
        /// wrap_s | wrap_t << WRAP_T_SHIFT (each a WRAP_* mode) | TEXTURE_SRGB | TEXTURE_UV1.
        pub flags: u32,
        /// KHR_texture_transform: u' = dot(transform_u.xyz, (u, v, 1)).
        pub transform_u: [f32; 4],
        /// v' = dot(transform_v.xyz, (u, v, 1)).
        pub transform_v: [f32; 4],
    }
}

gpu_struct! {
    /// An area emitter: an emissive triangle (`scene::EmitterTriangle`).
    "Emitter" pub struct GpuEmitter {
        /// The scene triangle it is.
        pub triangle: u32,
        /// 1 when both sides emit, else 0.
        pub two_sided: u32,
        /// The triangle's area (world units²).
        pub area: f32,
        /// Probability of choosing this emitter.
        pub pdf_select: f32,
        /// rgb: emitted radiance; w: the emissive texture's index (bits of an i32), or -1.
        pub radiance: [f32; 4],
    }
}

gpu_struct! {
    /// A punctual light (`scene::punctual::PunctualLight`).
    "PunctualLight" pub struct GpuPunctualLight {
        /// xyz: position; w: probability of choosing this light.
        pub position: [f32; 4],
        /// xyz: the unit direction it shines along; w: kind (LIGHT_*).
        pub direction: [f32; 4],
        /// rgb: W/sr (point, spot) or W/m² (directional); w: unused.
        pub intensity: [f32; 4],
        /// Cosine of a spot's inner cone angle, inside which it shines at full intensity (1 for
        /// point and directional lights).
        pub cos_inner: f32,
        /// Cosine of a spot's outer cone angle, outside which it is dark (-1 for a point light,
        /// 1 for a directional one).
        pub cos_outer: f32,
        /// Padding (zero).
        pub unused0: u32,
        /// Padding (zero).
        pub unused1: u32,
    }
}

/// `GpuPunctualLight` kinds.
pub const LIGHT_POINT: u32 = 0;
/// `GpuPunctualLight` kind: a spot light.
pub const LIGHT_SPOT: u32 = 1;
/// `GpuPunctualLight` kind: a directional light.
pub const LIGHT_DIRECTIONAL: u32 = 2;

gpu_struct! {
    /// A bdpt subpath vertex (`reference::bdpt::Vertex`), built on the device only.
    "BdptVertex" pub struct GpuBdptVertex {
        /// xyz: position, or the unit direction towards the environment; w: kind (bits, KIND_*).
        pub position: [f32; 4],
        /// xyz: geometric normal on the side the subpath arrived from; w: pdf_fwd.
        pub ng: [f32; 4],
        /// xyz: shading normal; w: the clearcoat's own normal in the shading frame, x and y as
        /// pack2x16snorm bits (where the scene has one; the reverse density goes into
        /// `bdpt_mis`).
        pub ns: [f32; 4],
        /// rgb: throughput up to and including this vertex (1 / p for y0); w (bits): the BSDF's
        /// flags, the material << VERTEX_MATERIAL_SHIFT, VERTEX_BACK when the subpath arrived
        /// at the back of the surface, VERTEX_DELTA when it left along a delta lobe.
        pub beta: [f32; 4],
        /// rgb: base colour; w: area emitter index (bits), or NOT_EMISSIVE.
        pub base: [f32; 4],
        /// The rest of the BSDF (shared/bsdf.wgsl's Bsdf): x: metallic; y: α; z: transmission;
        /// w: η.
        pub material: [f32; 4],
        /// xy: TEXCOORD_0; zw: TEXCOORD_1.
        pub uv: [f32; 4],
    }
}

gpu_struct! {
    /// What a merge with light vertex y_{s-1} reads of its light subpath (merge_gather's
    /// merge_one), copied out of the vertex table by merge_store: an iteration's light vertices
    /// outlive the tile whose pass traced them, so that every tile's camera subpaths merge with
    /// all of them.
    "MergePoint" pub struct GpuMergePoint {
        /// xyz: y_{s-1}'s position; w: its pdf_fwd.
        pub position: [f32; 4],
        /// rgb: y_{s-1}'s throughput; w: `bdpt_mis` of y_{s-3} (0 for s < 3).
        pub beta: [f32; 4],
        /// xyz: the unit direction from y_{s-1} to y_{s-2}; w: y_{s-2}'s pdf_fwd.
        pub to_light: [f32; 4],
        /// x: |cos| at y_{s-2} of that direction and y: the squared distance (both 1 where
        /// y_{s-2} is at infinity), to_area's factors; z (bits): MERGE_POINT_* flags, 0 for a
        /// vertex that cannot merge; w: unused.
        pub light_side: [f32; 4],
    }
}

/// `GpuMergePoint::light_side.z`: the vertex can merge (reference::vcm's `mergeable`).
pub const MERGE_POINT_MERGEABLE: u32 = 1;
/// `GpuMergePoint::light_side.z`: y_{s-2} is a punctual light (a delta in position).
pub const MERGE_POINT_DELTA_LIGHT: u32 = 2;
/// `GpuMergePoint::light_side.z`: the subpath left y_{s-2} along a delta lobe.
pub const MERGE_POINT_DELTA_BEFORE: u32 = 4;
/// `GpuMergePoint::light_side.z`: the subpath left y_{s-3} along a delta lobe.
pub const MERGE_POINT_DELTA_THIRD: u32 = 8;

/// `GpuMaterial::flags`: both sides scatter (double-sided or transmissive).
pub const MATERIAL_TWO_SIDED: u32 = 1;
/// Lambertian by the convention of `crate::bsdf`.
pub const MATERIAL_LAMBERTIAN: u32 = 2;
/// Transmission passes straight through.
pub const MATERIAL_THIN: u32 = 4;
/// alphaMode MASK: cut out where the base colour's alpha < `alpha_cutoff`.
pub const MATERIAL_ALPHA_MASK: u32 = 8;
/// alphaMode BLEND: a ray stops with probability alpha (`scene::AlphaMode::Blend`).
pub const MATERIAL_ALPHA_BLEND: u32 = 16;
/// The material's extensions change its BSDF (`scene::Material::extended`): specular,
/// clearcoat, sheen, iridescence, or an ior whose F0 is not 0.04.
pub const MATERIAL_EXTENDED: u32 = 32;

/// `GpuBdptVertex::beta.w`: the subpath left the vertex along a delta lobe.
pub const VERTEX_DELTA: u32 = 1 << 31;
/// `GpuBdptVertex::beta.w`: the subpath arrived at the back of the surface (its stored normal
/// is the front one reversed).
pub const VERTEX_BACK: u32 = 1 << 30;
/// `GpuBdptVertex::beta.w`: the material's index, below VERTEX_BACK (where a connection reads
/// the vertex's volume).
pub const VERTEX_MATERIAL_SHIFT: u32 = 8;
/// Materials a bdpt vertex can name.
pub const MAX_MATERIALS: usize = 1 << (30 - VERTEX_MATERIAL_SHIFT);
const _: () = assert!(
    (MATERIAL_EXTENDED << 1) <= 1 << VERTEX_MATERIAL_SHIFT,
    "the BSDF's flags fit below the material"
);

/// `GpuTexture::flags`: the texels' rgb is sRGB-encoded.
pub const TEXTURE_SRGB: u32 = 1 << 16;
/// `GpuTexture::flags`: the texture reads TEXCOORD_1.
pub const TEXTURE_UV1: u32 = 1 << 17;

/// A texture's wrap modes (in `GpuTexture::flags`: wrap_s | wrap_t << WRAP_T_SHIFT); this one:
/// repeat.
pub const WRAP_REPEAT: u32 = 0;
/// Wrap mode: mirrored repeat.
pub const WRAP_MIRRORED_REPEAT: u32 = 1;
/// Wrap mode: clamp to edge.
pub const WRAP_CLAMP_TO_EDGE: u32 = 2;
/// Shift of wrap_t in `GpuTexture::flags` (wrap_s takes the bits below it).
pub const WRAP_T_SHIFT: u32 = 8;

/// The triangle of a ray's hit when it hits nothing (`Hit` in shared/bvh.wgsl).
pub const MISS: u32 = u32::MAX;

pub use crate::bvh::wide::{wide_bvh, GpuWideNode, EMPTY_CHILD, LEAF_BIT, MAX_WIDE_BVH_TRIANGLES};

/// Bytes of one bdpt subpath vertex in the vertex buffer.
pub const BDPT_VERTEX_BYTES: usize = std::mem::size_of::<GpuBdptVertex>();
/// Bytes of one of vertex merging's light vertices in its table.
pub const MERGE_POINT_BYTES: usize = std::mem::size_of::<GpuMergePoint>();

/// Each shared struct's WGSL name and fields, for the layout test.
pub fn shared_structs() -> Vec<(&'static str, usize, Vec<Field>)> {
    fn entry<T: GpuStruct>() -> (&'static str, usize, Vec<Field>) {
        (T::WGSL_NAME, T::size(), T::fields())
    }
    vec![
        entry::<GpuPush>(),
        entry::<GpuParams>(),
        entry::<GpuWideNode>(),
        entry::<BvhTriangle>(),
        entry::<GpuVertex>(),
        entry::<GpuMaterial>(),
        entry::<GpuTexture>(),
        entry::<GpuEmitter>(),
        entry::<GpuPunctualLight>(),
        entry::<GpuBdptVertex>(),
        entry::<GpuMergePoint>(),
    ]
}

/// The WGSL of the shared structs and of the loaders of their table rows (each table of
/// `wavefront::bindings` holds one struct), for the prelude.
pub fn wgsl() -> String {
    let mut s = declarations();
    s += &loader::<GpuWideNode>("load_wide_node", "nodes", &[]);
    s += &bdpt_vertex_rows();
    s += &row_constants::<GpuMergePoint>("MERGE_POINT");
    s += &row_loader::<GpuMergePoint>(
        "load_merge_point",
        &|i| format!("merge_point_row({i})"),
        &[],
    );
    s += &row_storer::<GpuMergePoint>("store_merge_point", "store_merge_point_row", &[]);
    s += &loader::<BvhTriangle>("load_triangle", "triangles", &[]);
    s += &vertex_loaders();
    s += &surface_material_loader();
    s += &loader::<GpuTexture>("load_texture", "textures", &[]);
    s += &alpha_material_loader();
    s += &loader::<GpuEmitter>("load_emitter", "emitters", &[]);
    s += &loader::<GpuPunctualLight>(
        "load_light",
        "lights",
        &[Read::Skip("unused0"), Read::Skip("unused1")],
    );
    s
}

/// A field read only where the WGSL constant `constant` is true, else `otherwise`.
const fn when(field: &'static str, constant: &'static str, otherwise: &'static str) -> Read {
    Read::When {
        field,
        constant,
        otherwise,
    }
}

/// The WGSL declarations of the shared structs.
fn declarations() -> String {
    [
        declaration::<GpuPush>(),
        declaration::<GpuParams>(),
        declaration::<GpuWideNode>(),
        declaration::<BvhTriangle>(),
        declaration::<GpuVertex>(),
        declaration::<GpuMaterial>(),
        declaration::<GpuTexture>(),
        declaration::<GpuEmitter>(),
        declaration::<GpuPunctualLight>(),
        declaration::<GpuBdptVertex>(),
        declaration::<GpuMergePoint>(),
    ]
    .concat()
}

/// bdpt's subpath vertices: path state in a table (shared/tables.wgsl's bdpt_row), their row
/// constants, loader and storer. Only glossy BSDFs read the material row and only textured
/// emitters the uvs, so a scene without them neither writes nor reads those rows (a row store
/// costs more than a buffer's here).
fn bdpt_vertex_rows() -> String {
    let unread = [
        ("material", "SCENE_HAS_GLOSSY"),
        ("uv", "SCENE_HAS_EMISSIVE_TEXTURES"),
    ];
    let mut s = row_constants::<GpuBdptVertex>("BDPT_VERTEX");
    s += &row_loader::<GpuBdptVertex>(
        "load_bdpt_vertex",
        &|i| format!("bdpt_row({i})"),
        &unread.map(|(field, constant)| when(field, constant, "vec4<f32>(0.0)")),
    );
    s += &row_storer::<GpuBdptVertex>("store_bdpt_vertex", "store_bdpt_row", &unread);
    s
}

/// The loaders of a vertex's position alone and of the whole vertex. Without vertex colours in
/// the scene, every colour is white and its row is not loaded; so for the other optional rows.
fn vertex_loaders() -> String {
    let mut s = field_loader::<GpuVertex>("vertex_position", "vertices", "position");
    s += &loader::<GpuVertex>(
        "load_vertex",
        "vertices",
        &[
            when("color", "SCENE_HAS_VERTEX_COLORS", "vec4<f32>(1.0)"),
            when("tangent", "SCENE_HAS_NORMAL_MAPS", "vec4<f32>(0.0)"),
            when("uv1", "SCENE_HAS_UV1", "vec4<f32>(0.0)"),
        ],
    );
    s
}

/// What shading reads of a material: not its emission, nor what the scene's materials lack
/// (every table row costs a fetch on lavapipe).
fn surface_material_loader() -> String {
    loader::<GpuMaterial>(
        "load_surface_material",
        "materials",
        &[
            Read::Skip("emission"),
            when("normal_texture", "SCENE_HAS_NORMAL_MAPS", "-1"),
            when("normal_scale", "SCENE_HAS_NORMAL_MAPS", "1.0"),
            when("transmission", "SCENE_HAS_TRANSMISSION", "0.0"),
            when("ior", "SCENE_HAS_TRANSMISSION", "1.5"),
            when("transmission_texture", "SCENE_HAS_TRANSMISSION", "-1"),
            Read::Skip("alpha"),
            Read::Skip("alpha_cutoff"),
            Read::Skip("unused"),
            when("absorption", "SCENE_HAS_VOLUMES", "vec4<f32>(0.0)"),
            when(
                "specular",
                "SCENE_HAS_EXTENSIONS",
                "vec4<f32>(0.04, 0.04, 0.04, 1.0)",
            ),
            when("layer_factors", "SCENE_HAS_EXTENSIONS", "vec4<f32>(0.0)"),
            when("sheen", "SCENE_HAS_EXTENSIONS", "vec4<f32>(0.0)"),
            when("layer_factors_2", "SCENE_HAS_EXTENSIONS", "vec4<f32>(0.0)"),
            when("layer_textures", "SCENE_HAS_EXTENSIONS", "vec4<i32>(-1)"),
            when("layer_textures_2", "SCENE_HAS_EXTENSIONS", "vec4<i32>(-1)"),
            when("layer_textures_3", "SCENE_HAS_EXTENSIONS", "vec4<i32>(-1)"),
        ],
    )
}

/// What the traversal's alpha test reads of a material.
fn alpha_material_loader() -> String {
    loader::<GpuMaterial>(
        "load_alpha_material",
        "materials",
        &[
            Read::Skip("base_color"),
            Read::Skip("emission"),
            Read::Skip("metallic_roughness_texture"),
            Read::Skip("roughness"),
            Read::Skip("transmission"),
            Read::Skip("ior"),
            Read::Skip("normal_texture"),
            Read::Skip("normal_scale"),
            Read::Skip("transmission_texture"),
            Read::Skip("absorption"),
            Read::Skip("specular"),
            Read::Skip("layer_factors"),
            Read::Skip("sheen"),
            Read::Skip("layer_factors_2"),
            Read::Skip("layer_textures"),
            Read::Skip("layer_textures_2"),
            Read::Skip("layer_textures_3"),
        ],
    )
}

fn v4(v: glam::Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

/// A texture use, as a map key (the transform's bits).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct TextureKey(u32, u32, [u32; 6]);

impl TextureKey {
    fn of(r: &TextureRef) -> TextureKey {
        let t = r.transform;
        TextureKey(
            r.texture,
            r.uv_set,
            [t[0][0], t[0][1], t[0][2], t[1][0], t[1][1], t[1][2]].map(f32::to_bits),
        )
    }
}

/// The texels of all the scene's images, one after the other, as the GPU's texel tables hold
/// them (RGBA8 words, r in the low byte: WGSL's unpack4x8unorm): bytes from `first` on into
/// `dst`, zero past the end.
pub fn copy_texels(textures: &[Texture], first: u64, dst: &mut [u8]) {
    let mut at = 0u64; // the first byte of the texture being looked at
    let mut written = 0usize;
    for t in textures {
        let bytes: &[u8] = bytemuck::cast_slice(&t.texels);
        let end = at + bytes.len() as u64;
        if end > first + written as u64 && written < dst.len() {
            let from = (first + written as u64 - at) as usize;
            let n = (bytes.len() - from).min(dst.len() - written);
            dst[written..written + n].copy_from_slice(&bytes[from..from + n]);
            written += n;
        }
        at = end;
    }
    dst[written..].fill(0);
}

/// The GPU's texture table (one entry per distinct use of an image by the materials and
/// emitters) and the entry of each use; the texels lie in the images' order (`copy_texels`).
struct TextureTables {
    table: Vec<GpuTexture>,
    entries: BTreeMap<TextureKey, u32>,
}

impl TextureTables {
    fn of(scene: &Scene) -> TextureTables {
        let mut offsets = Vec::with_capacity(scene.textures.len());
        let mut texels = 0u64;
        for t in &scene.textures {
            offsets.push(texels as u32);
            texels += t.texels.len() as u64;
        }
        let uses = scene
            .materials
            .iter()
            .flat_map(|m| {
                [
                    m.base_color_texture,
                    m.metallic_roughness_texture,
                    m.normal_texture,
                    m.transmission_texture,
                ]
                .into_iter()
                .chain(m.extensions.textures())
            })
            .chain(scene.emitters.triangles.iter().map(|e| e.texture))
            .flatten();
        let (mut table, mut entries) = (Vec::new(), BTreeMap::new());
        for r in uses {
            entries.entry(TextureKey::of(&r)).or_insert_with(|| {
                let image = r.texture as usize;
                table.push(gpu_texture(&scene.textures[image], &r, offsets[image]));
                table.len() as u32 - 1
            });
        }
        TextureTables { table, entries }
    }

    /// The table entry of a texture use, or -1 where there is none.
    fn entry(&self, r: &Option<TextureRef>) -> i32 {
        r.map_or(-1, |r| self.entries[&TextureKey::of(&r)] as i32)
    }
}

/// The entry of image `t`'s use `r`, whose texels start at texel `offset`.
fn gpu_texture(t: &Texture, r: &TextureRef, offset: u32) -> GpuTexture {
    let wrap = |w: WrapMode| match w {
        WrapMode::Repeat => WRAP_REPEAT,
        WrapMode::MirroredRepeat => WRAP_MIRRORED_REPEAT,
        WrapMode::ClampToEdge => WRAP_CLAMP_TO_EDGE,
    };
    let [u, v] = r.transform;
    GpuTexture {
        width: t.width,
        height: t.height,
        offset,
        flags: wrap(t.wrap_s)
            | wrap(t.wrap_t) << WRAP_T_SHIFT
            | if t.srgb { TEXTURE_SRGB } else { 0 }
            | if r.uv_set == 1 { TEXTURE_UV1 } else { 0 },
        transform_u: [u[0], u[1], u[2], 0.0],
        transform_v: [v[0], v[1], v[2], 0.0],
    }
}

/// Texel images the stages bind ("texels0".. in wavefront::resources), each of
/// TEXEL_IMAGE_LAYERS layers of gpu::table::LAYER_ROWS rows (four texels to a row): 2 GiB an
/// image, the most lavapipe binds to one image, and 8 GiB of texels in all.
pub const TEXEL_IMAGES: usize = 4;
/// Layers of one texel image.
pub const TEXEL_IMAGE_LAYERS: u32 = 8;
/// Texels in one texel image (a power of two: the shader splits an index with shifts).
pub const TEXELS_PER_IMAGE: u64 = TEXEL_IMAGE_LAYERS as u64 * crate::gpu::table::LAYER_ROWS * 4;
const _: () = assert!(TEXELS_PER_IMAGE.is_power_of_two());

/// The scene in the GPU's layout, ready to upload.
pub struct SceneData {
    /// The camera and the scene-wide constants (`paths_in_flight` left 0 for the caller to set).
    pub params: GpuParams,
    /// Per scene triangle: its three vertex indices and its material index.
    pub tri_info: Vec<[u32; 4]>,
    /// Every mesh vertex, indexed by `tri_info`.
    pub vertices: Vec<GpuVertex>,
    /// The scene's materials, in the scene's order.
    pub materials: Vec<GpuMaterial>,
    /// One entry per distinct use of an image by the materials and emitters.
    pub textures: Vec<GpuTexture>,
    /// The area emitters, in `Emitters::triangles` order.
    pub emitters: Vec<GpuEmitter>,
    /// The punctual lights, in `Emitters::punctual` order.
    pub lights: Vec<GpuPunctualLight>,
    /// The emitter selection cdf: area emitters, then punctual lights, then the environment when
    /// present (`Distribution1D::cdf`, one more entry than emitters).
    pub emitter_cdf: Vec<f32>,
    /// Per scene triangle: its area emitter's index, or `NOT_EMISSIVE`.
    pub emitter_of_triangle: Vec<u32>,
    /// The environment map's radiance, one row per texel (rgb, w unused).
    pub environment: Vec<[f32; 4]>,
    /// Its row cdf, column cdfs and cell densities, one after the other.
    pub environment_cdf: Vec<f32>,
}

impl SceneData {
    /// The render's sampler, as the shaders read it (shared/sampler.wgsl).
    pub fn set_sampler(&mut self, sampler: &crate::sampling::Sampler) {
        self.params.seed = sampler.seed;
        self.params.sampler = [sampler.kind.code(), sampler.log2_budget, 0, 0];
    }

    /// The scene and its BVH in the GPU's layout, for paths of up to `max_depth` segments and the
    /// render's `seed` (under the independent sampler: `set_sampler` sets another).
    pub fn new(scene: &Scene, bvh: &Bvh, max_depth: u32, seed: u32) -> SceneData {
        let cam = &scene.camera;
        let em = &scene.emitters;
        let env = em.environment.as_ref();
        let environment = EnvironmentTables::of(env.and_then(|e| e.map.as_deref()));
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
            scene_sphere: v4(em.scene_center, em.scene_radius),
            env_map: environment.map,
            env_rotation: environment.rotation,
            lights: [em.punctual.len() as u32, 0, 0, 0],
            bdpt: [strategy_copy_words(max_depth), 0, 0, 0],
            sampler: [0; 4],
            adaptive: [0; 4],
            merge: [0.0; 4],
            merge_grid: [0; 4],
        };
        let textures = TextureTables::of(scene);
        let materials = scene
            .materials
            .iter()
            .map(|m| gpu_material(m, &textures))
            .collect();
        let emitters = gpu_emitters(em, &textures);
        SceneData {
            params,
            tri_info: scene
                .triangles
                .iter()
                .zip(&scene.triangle_material)
                .map(|(t, &m)| [t[0], t[1], t[2], m])
                .collect(),
            vertices: gpu_vertices(scene),
            materials,
            textures: textures.table,
            emitters,
            lights: gpu_lights(em),
            emitter_cdf: em.distribution.cdf().to_vec(),
            emitter_of_triangle: em.emitter_of_triangle.clone(),
            environment: environment.radiance,
            environment_cdf: environment.cdf,
        }
    }
}

/// The environment map's radiance and sampling tables (none without a map), and the words of
/// `GpuParams` that locate and turn them.
struct EnvironmentTables {
    /// `SceneData::environment`.
    radiance: Vec<[f32; 4]>,
    /// `SceneData::environment_cdf`.
    cdf: Vec<f32>,
    /// `GpuParams::env_map`.
    map: [u32; 4],
    /// `GpuParams::env_rotation`.
    rotation: [f32; 4],
}

impl EnvironmentTables {
    fn of(map: Option<&EnvironmentMap>) -> EnvironmentTables {
        let Some(m) = map else {
            return EnvironmentTables {
                radiance: Vec::new(),
                cdf: Vec::new(),
                map: [0; 4],
                rotation: [1.0, 0.0, 0.0, 0.0],
            };
        };
        // The row cdf, then the column cdfs, then the cell densities.
        let mut cdf = m.rows.cdf().to_vec();
        let columns = cdf.len() as u32;
        cdf.extend_from_slice(&m.column_cdfs);
        let cells = cdf.len() as u32;
        cdf.extend_from_slice(&m.cell_pdf);
        let (sin, cos) = m.rotation.sin_cos();
        EnvironmentTables {
            radiance: m.texels.iter().map(|t| v4(*t, 0.0)).collect(),
            cdf,
            map: [m.width, m.height, columns, cells],
            rotation: [cos, sin, 0.0, 0.0],
        }
    }
}

/// Every mesh vertex of `scene`, in its order.
fn gpu_vertices(scene: &Scene) -> Vec<GpuVertex> {
    (0..scene.positions.len())
        .map(|i| GpuVertex {
            position: v4(scene.positions[i], scene.uvs[i].x),
            normal: v4(scene.normals[i], scene.uvs[i].y),
            color: scene.colors[i].to_array(),
            tangent: scene.tangents[i].to_array(),
            uv1: match scene.uvs1.get(i) {
                Some(t) => [t.x, t.y, 0.0, 0.0],
                None => [0.0; 4],
            },
        })
        .collect()
}

/// Material `m`, its textures as entries of `textures`.
fn gpu_material(m: &Material, textures: &TextureTables) -> GpuMaterial {
    GpuMaterial {
        base_color: v4(m.base_color, m.metallic),
        emission: v4(m.emission, 0.0),
        texture: textures.entry(&m.base_color_texture),
        metallic_roughness_texture: textures.entry(&m.metallic_roughness_texture),
        flags: material_flags(m),
        roughness: m.roughness,
        transmission: m.transmission,
        ior: m.ior,
        normal_texture: textures.entry(&m.normal_texture),
        normal_scale: m.normal_scale,
        transmission_texture: textures.entry(&m.transmission_texture),
        alpha: m.base_alpha,
        alpha_cutoff: match m.alpha_mode {
            AlphaMode::Mask(c) => c,
            _ => 0.0,
        },
        unused: 0,
        absorption: v4(
            if m.absorbs() {
                m.absorption
            } else {
                glam::Vec3::ZERO
            },
            0.0,
        ),
        ..gpu_extensions(m, textures)
    }
}

/// The `scene::Extensions` fields of `GpuMaterial` (the rest zero).
fn gpu_extensions(m: &Material, textures: &TextureTables) -> GpuMaterial {
    let e = &m.extensions;
    let entry = |r: &Option<crate::scene::TextureRef>| textures.entry(r);
    GpuMaterial {
        specular: v4(e.ior_f0(m.ior) * e.specular_color, e.specular),
        layer_factors: [
            e.clearcoat,
            e.clearcoat_roughness,
            e.sheen_roughness,
            e.iridescence,
        ],
        sheen: v4(e.sheen_color, e.iridescence_ior),
        layer_factors_2: [
            e.iridescence_thickness[0],
            e.iridescence_thickness[1],
            e.clearcoat_normal_scale,
            0.0,
        ],
        layer_textures: [
            entry(&e.specular_texture),
            entry(&e.specular_color_texture),
            entry(&e.clearcoat_texture),
            entry(&e.clearcoat_roughness_texture),
        ],
        layer_textures_2: [
            entry(&e.sheen_color_texture),
            entry(&e.sheen_roughness_texture),
            entry(&e.iridescence_texture),
            entry(&e.iridescence_thickness_texture),
        ],
        layer_textures_3: [
            entry(&e.sheen_albedo_table),
            entry(&m.coat_normal_texture()),
            -1,
            -1,
        ],
        ..GpuMaterial::default()
    }
}

/// `GpuMaterial::flags` of `m` (MATERIAL_*).
fn material_flags(m: &Material) -> u32 {
    let bit = |on: bool, flag: u32| if on { flag } else { 0 };
    bit(m.two_sided(), MATERIAL_TWO_SIDED)
        | bit(m.is_lambertian(), MATERIAL_LAMBERTIAN)
        | bit(m.thin_walled, MATERIAL_THIN)
        | bit(m.extended(), MATERIAL_EXTENDED)
        | match m.alpha_mode {
            AlphaMode::Opaque => 0,
            AlphaMode::Mask(_) => MATERIAL_ALPHA_MASK,
            AlphaMode::Blend => MATERIAL_ALPHA_BLEND,
        }
}

/// The area emitters of `em`, their emissive textures as entries of `textures`.
fn gpu_emitters(em: &Emitters, textures: &TextureTables) -> Vec<GpuEmitter> {
    em.triangles
        .iter()
        .enumerate()
        .map(|(i, e)| GpuEmitter {
            triangle: e.triangle,
            two_sided: e.two_sided as u32,
            area: e.area,
            pdf_select: em.pdf_select(i as u32),
            // The entry's i32 bits in the w of a vec4<f32>.
            radiance: v4(
                e.radiance,
                f32::from_bits(textures.entry(&e.texture) as u32),
            ),
        })
        .collect()
}

/// The punctual lights of `em`.
fn gpu_lights(em: &Emitters) -> Vec<GpuPunctualLight> {
    em.punctual
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let (kind, cos_inner, cos_outer) = match l.kind {
                PunctualKind::Point => (LIGHT_POINT, 1.0, -1.0),
                PunctualKind::Spot {
                    cos_inner,
                    cos_outer,
                } => (LIGHT_SPOT, cos_inner, cos_outer),
                PunctualKind::Directional => (LIGHT_DIRECTIONAL, 1.0, 1.0),
            };
            GpuPunctualLight {
                position: v4(l.position, em.pdf_select_punctual(i as u32)),
                direction: v4(l.direction, f32::from_bits(kind)),
                intensity: v4(l.intensity, 0.0),
                cos_inner,
                cos_outer,
                unused0: 0,
                unused1: 0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The wide nodes hold every binary leaf once, with its box and triangle range, and every
    /// wide node is reached once from the root.
    #[test]
    fn the_wide_bvh_holds_every_leaf_once() {
        let tri = |i: u32| {
            let c = Vec3::new((i % 7) as f32, (i / 7 % 5) as f32, (i * 37 % 11) as f32);
            [c, c + Vec3::X, c + Vec3::Y * 0.5]
        };
        for n in [1, 5, 300, 2000] {
            let bvh = crate::bvh::build(&(0..n).map(tri).collect::<Vec<_>>());
            let (wide, depth) = wide_bvh(&bvh).unwrap();
            assert!(
                depth <= bvh.depth() + 1,
                "{depth} wide levels for {}",
                bvh.depth()
            );
            let leaves: Vec<_> = bvh.nodes.iter().filter(|n| n.is_leaf()).collect();
            let mut found = Vec::new();
            let mut reached = vec![0; wide.len()];
            reached[0] = 1;
            for node in &wide {
                for k in 0..4 {
                    let r = node.children[k];
                    if r == EMPTY_CHILD {
                        continue;
                    }
                    let min = [node.min_x[k], node.min_y[k], node.min_z[k]];
                    let max = [node.max_x[k], node.max_y[k], node.max_z[k]];
                    if r & LEAF_BIT != 0 {
                        found.push(((r & !LEAF_BIT) >> 4, r & 15, min, max));
                    } else {
                        reached[r as usize] += 1;
                    }
                }
            }
            assert!(
                reached.iter().all(|&r| r == 1),
                "each wide node reached once"
            );
            found.sort_by_key(|f| f.0);
            let mut expected: Vec<_> = leaves
                .iter()
                .map(|l| (l.left_or_first, l.count, l.min, l.max))
                .collect();
            expected.sort_by_key(|f| f.0);
            assert_eq!(found, expected);
            assert_eq!(found.iter().map(|f| f.1).sum::<u32>(), n);
        }
    }
}
