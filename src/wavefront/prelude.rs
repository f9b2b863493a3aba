//! What every stage is composed with: the counter layout, the scene's features, and the WGSL
//! prelude that carries them with the bindings, the shared structs and the constants the shaders
//! share with the CPU reference (one definition each, on this side).

use super::{layout, resources};
use crate::film::sums::MAX_SAMPLE_VALUE;
use crate::scene::Scene;

/// Bounces a pass records at most (the counter layout in types.wgsl): what "unbounded" means
/// on the GPU. 64 lost 0.4% of a faceted glass sphere's light in the white furnace (paths
/// trapped by total internal reflection); at 256 it reads the CPU's image.
pub const MAX_BOUNCES: u32 = 256;
/// Counter layout: ray queue sizes per bounce, shadow-ray counts per bounce, the count of
/// non-finite samples dropped, then bdpt's strategy queue sizes (the WGSL gets these in its
/// prelude).
pub const SHADOW_COUNTERS: u32 = MAX_BOUNCES;
pub const INVALID_COUNTER: u32 = 2 * MAX_BOUNCES;
/// bdpt: the sizes of the four strategy queues (one per kind) of each path length.
pub const STRATEGY_COUNTERS: u32 = INVALID_COUNTER + 1;
/// The back ends' counts of the ray, shadow-ray and strategy queues (shared/queue.wgsl), in the
/// order of their fronts': the tail of counter c < TAIL_COUNTERS is TAIL_COUNTERS + c.
pub const TAIL_COUNTERS: u32 = STRATEGY_COUNTERS + STRATEGY_KINDS * MAX_BOUNCES;
/// The items claimed so far by each queue stage and bounce, two counters each (the halves of
/// shared/queue_cpu.wgsl): extend, shade, connect, then bdpt_connect's kinds (shared/queue.wgsl's
/// CLAIM_* stages).
pub const CLAIM_COUNTERS: u32 = 2 * TAIL_COUNTERS;
pub const CLAIM_STAGES: u32 = 3 + STRATEGY_KINDS;
/// Items a subgroup of a claiming stage takes at once (shared/queue_cpu.wgsl): 8 rounds of
/// lavapipe's 8 lanes.
pub const CLAIM_CHUNK: u32 = 64;
/// Totals only: film adds that saturated the fixed-point range (shared/film.wgsl).
pub const SATURATED_COUNTER: u32 = CLAIM_COUNTERS + 2 * CLAIM_STAGES * MAX_BOUNCES;
pub const COUNTERS: usize = SATURATED_COUNTER as usize + 1;
/// Counter c is word COUNTER_STRIDE · c of its buffer: each on its own 64-byte cache line, so
/// lavapipe's two threads, one appending to a queue while the other reads the counts of the
/// queue it works on, do not pass a shared line back and forth.
pub const COUNTER_STRIDE: u32 = 16;
/// dispatch_setup's second (counter, entry) pair is unused.
pub const NO_ENTRY: u32 = u32::MAX;

/// bdpt's strategy queue entries are slot | s << STRATEGY_SLOT_BITS (bdpt_enqueue.wgsl), so at
/// most 2^STRATEGY_SLOT_BITS paths are in flight.
pub const STRATEGY_SLOT_BITS: u32 = 24;
/// The film holds 32.32 fixed point: the low word counts units of 1 / SPLAT_FRACTION
/// (shared/film.wgsl, film::sums).
pub const SPLAT_FRACTION: f64 = crate::film::sums::FIXED_ONE;

/// Kinds of bdpt strategy, one pipeline each (shared/strategy.wgsl).
pub const STRATEGY_KINDS: u32 = 4;
const _: () = assert!(
    STRATEGY_KINDS.is_multiple_of(2),
    "dispatch_setup sizes two kinds at once"
);

/// What a scene has, as constants of every stage: code for what it lacks folds away. Mesa 22.3's
/// lavapipe ran every branch of a kernel for every lane, so an untaken branch was not free there
/// (the texture lookup alone was 15% of `shade` on the Cornell box, which has no texture);
/// Mesa 25's skips a block no lane takes, and the constants still spare every kernel the code
/// and registers (and each pipeline the LLVM compile) of what the scene lacks.
#[derive(Clone, Copy, Debug)]
pub struct SceneFeatures {
    pub textures: bool,
    pub environment: bool,
    /// The environment is an image (not a constant).
    pub environment_map: bool,
    /// Some punctual light (KHR_lights_punctual).
    pub punctual: bool,
    pub area_emitters: bool,
    /// Some vertex has a colour other than white (COLOR_0).
    pub vertex_colors: bool,
    /// Some material is not Lambertian (metals, glossy dielectrics, glass).
    pub glossy: bool,
    /// Some material transmits (glass).
    pub transmission: bool,
    /// Some emitter has an emissive texture.
    pub emissive_textures: bool,
    /// Some material has a normal texture.
    pub normal_maps: bool,
    /// Some texture reads TEXCOORD_1.
    pub uv1: bool,
    /// Some material bounds an absorbing volume (Material::absorbs).
    pub volumes: bool,
    /// Texel images that hold texels (1 to layout::TEXEL_IMAGES): the lookup's choice among
    /// them folds away for the others.
    pub texel_images: u32,
    /// Some material is cut out (alphaMode MASK) or stochastically opaque (BLEND): the
    /// traversal tests alpha.
    pub alpha: bool,
}

impl SceneFeatures {
    /// Everything: what the shader tests compile.
    pub const ALL: SceneFeatures = SceneFeatures {
        textures: true,
        environment: true,
        environment_map: true,
        punctual: true,
        area_emitters: true,
        vertex_colors: true,
        glossy: true,
        transmission: true,
        emissive_textures: true,
        normal_maps: true,
        uv1: true,
        alpha: true,
        volumes: true,
        texel_images: layout::TEXEL_IMAGES as u32,
    };

    pub fn of(scene: &Scene) -> SceneFeatures {
        SceneFeatures {
            textures: !scene.textures.is_empty(),
            environment: scene.emitters.environment.is_some(),
            environment_map: scene
                .emitters
                .environment
                .as_ref()
                .is_some_and(|e| e.map.is_some()),
            punctual: !scene.emitters.punctual.is_empty(),
            area_emitters: !scene.emitters.triangles.is_empty(),
            vertex_colors: scene.colors.iter().any(|&c| c != glam::Vec4::ONE),
            glossy: scene.materials.iter().any(|m| !m.is_lambertian()),
            transmission: scene.materials.iter().any(|m| m.transmission > 0.0),
            emissive_textures: scene.emitters.triangles.iter().any(|e| e.texture.is_some()),
            normal_maps: scene.materials.iter().any(|m| m.normal_texture.is_some()),
            uv1: scene.uses_uv1(),
            alpha: scene.has_alpha(),
            volumes: scene.materials.iter().any(|m| m.absorbs()),
            texel_images: scene
                .textures
                .iter()
                .map(|t| t.texels.len() as u64)
                .sum::<u64>()
                .div_ceil(layout::TEXELS_PER_IMAGE)
                .clamp(1, layout::TEXEL_IMAGES as u64) as u32,
        }
    }
}

/// The WGSL prelude every stage is composed with: the bindings, the traversal stack size for a
/// wide BVH of `wide_depth` levels, the scene's features, how the queues are shared out, and the
/// constants the shaders share with the CPU reference (one definition each, on this side).
///
/// `cpu_queues` (lavapipe; see `claim_groups`): shared/queue_cpu.wgsl, where appends take one
/// atomic per subgroup and the queue stages claim their items in chunks, instead of
/// shared/queue_gpu.wgsl, one atomic per append and one item per invocation.
///
/// `ray_query`: closest_hit and any_hit through the device's acceleration structure
/// (shared/traverse_ray_query.wgsl, with its two bindings) instead of our BVH
/// (shared/traverse_bvh.wgsl).
pub fn prelude(
    wide_depth: u32,
    features: SceneFeatures,
    cpu_queues: bool,
    film_split_words: Option<u32>,
    ray_query: bool,
) -> String {
    // A visit stacks at most three children: the stack never holds more than three entries per
    // level of the path to the node being visited.
    let stack = 3 * wide_depth + 1;
    format!(
        "{}{}const STACK_SIZE: u32 = {stack}u;\nconst MAX_BOUNCES: u32 = {MAX_BOUNCES}u;\n\
         const SHADOW_COUNTERS: u32 = {SHADOW_COUNTERS}u;\nconst INVALID_COUNTER: u32 = {INVALID_COUNTER}u;\nconst SATURATED_COUNTER: u32 = {SATURATED_COUNTER}u;\n\
         const STRATEGY_COUNTERS: u32 = {STRATEGY_COUNTERS}u;\nconst TAIL_COUNTERS: u32 = {TAIL_COUNTERS}u;\nconst CLAIM_COUNTERS: u32 = {CLAIM_COUNTERS}u;\nconst CLAIM_CHUNK: u32 = {CLAIM_CHUNK}u;\nconst COUNTER_STRIDE: u32 = {COUNTER_STRIDE}u;\n\
         const SCENE_HAS_TEXTURES: bool = {};\nconst SCENE_HAS_ENVIRONMENT: bool = {};\n\
         const SCENE_HAS_AREA_EMITTERS: bool = {};\nconst SCENE_HAS_VERTEX_COLORS: bool = {};\n\
         const SCENE_HAS_GLOSSY: bool = {};\nconst SCENE_HAS_TRANSMISSION: bool = {};\nconst SCENE_HAS_EMISSIVE_TEXTURES: bool = {};\nconst SCENE_HAS_NORMAL_MAPS: bool = {};\n\
         const MATERIAL_TWO_SIDED: u32 = {}u;\nconst MATERIAL_LAMBERTIAN: u32 = {}u;\nconst MATERIAL_THIN: u32 = {}u;\nconst DELTA: f32 = {:?};\nconst MIN_ALPHA: f32 = {:?};\n\
         const RR_DEPTH: u32 = {}u;\nconst LIGHT_BASE: u32 = {}u;\nconst TABLE_WIDTH: u32 = {}u;\nconst LEAF_BIT: u32 = {}u;\nconst EMPTY_CHILD: u32 = {}u;\nconst NO_ENTRY: u32 = {NO_ENTRY}u;\n\
         const STRATEGY_KINDS: u32 = {STRATEGY_KINDS}u;\nconst NOT_EMISSIVE: u32 = {}u;\nconst MISS: u32 = {}u;\n\
         const STRATEGY_SLOT_BITS: u32 = {STRATEGY_SLOT_BITS}u;\nconst PI: f32 = {:?};\nconst FRAC_1_PI: f32 = {:?};\nconst SPLAT_FRACTION: f32 = {SPLAT_FRACTION:.1};\nconst MAX_SAMPLE_VALUE: f32 = {MAX_SAMPLE_VALUE:.1};\n\
         const WRAP_REPEAT: u32 = {}u;\nconst WRAP_CLAMP_TO_EDGE: u32 = {}u;\nconst WRAP_T_SHIFT: u32 = {}u;\n{}{}\
         {}#import {}\n#import {}\n",
        // An enable directive goes before everything else.
        if ray_query { "enable wgpu_ray_query;\n" } else { "" },
        crate::gpu::pipeline::declarations(&resources::bindings(ray_query)),
        features.textures,
        features.environment,
        features.area_emitters,
        features.vertex_colors,
        features.glossy,
        features.transmission,
        features.emissive_textures,
        features.normal_maps,
        layout::MATERIAL_TWO_SIDED,
        layout::MATERIAL_LAMBERTIAN,
        layout::MATERIAL_THIN,
        crate::reference::bdpt::DELTA,
        crate::bsdf::microfacet::MIN_ALPHA,
        crate::reference::RR_DEPTH,
        crate::reference::bdpt::dims::LIGHT_BASE,
        crate::gpu::table::WIDTH,
        layout::LEAF_BIT,
        layout::EMPTY_CHILD,
        crate::scene::emitters::NOT_EMISSIVE,
        layout::MISS,
        std::f32::consts::PI,
        std::f32::consts::FRAC_1_PI,
        layout::WRAP_REPEAT,
        layout::WRAP_CLAMP_TO_EDGE,
        layout::WRAP_T_SHIFT,
        random_number_layout(),
        layout::wgsl(),
        texture_constants(features) + &film_constants(film_split_words),
        if cpu_queues { "queue_cpu" } else { "queue_gpu" },
        if ray_query {
            "traverse_ray_query"
        } else {
            "traverse_bvh"
        },
    )
}

/// Where the film's second buffer starts (shared/film.wgsl), where there is one: a constant,
/// so that a film of one buffer compiles without the test.
fn film_constants(split_words: Option<u32>) -> String {
    format!(
        "const FILM_SPLIT: bool = {};\nconst FILM_SPLIT_WORDS: u32 = {}u;\n",
        split_words.is_some(),
        split_words.unwrap_or(0)
    )
}

/// The texture and alpha features and flags (a second block: format! takes only so many).
fn texture_constants(features: SceneFeatures) -> String {
    format!(
        "const SCENE_HAS_UV1: bool = {};\nconst SCENE_HAS_ALPHA: bool = {};\n\
         const MATERIAL_ALPHA_MASK: u32 = {}u;\nconst MATERIAL_ALPHA_BLEND: u32 = {}u;\n\
         const TEXTURE_SRGB: u32 = {}u;\nconst TEXTURE_UV1: u32 = {}u;\nconst VERTEX_DELTA: u32 = {}u;\n\
         const TEXEL_LAYER_HEIGHT: u32 = {}u;\nconst TRIANGLE_ALPHA: u32 = {}u;\nconst SCENE_HAS_VOLUMES: bool = {};\nconst SCENE_HAS_ENVIRONMENT_MAP: bool = {};\nconst SCENE_HAS_PUNCTUAL: bool = {};\n\
         const LIGHT_POINT: u32 = {}u;\nconst LIGHT_SPOT: u32 = {}u;\nconst LIGHT_DIRECTIONAL: u32 = {}u;\n\
         const VERTEX_BACK: u32 = {}u;\nconst VERTEX_MATERIAL_SHIFT: u32 = {}u;\nconst TEXELS_PER_IMAGE: u32 = {}u;\nconst TEXEL_IMAGES_USED: u32 = {}u;\n",
        features.uv1,
        features.alpha,
        layout::MATERIAL_ALPHA_MASK,
        layout::MATERIAL_ALPHA_BLEND,
        layout::TEXTURE_SRGB,
        layout::TEXTURE_UV1,
        layout::VERTEX_DELTA,
        crate::gpu::table::LAYER_HEIGHT,
        crate::bvh::TRIANGLE_ALPHA,
        features.volumes,
        features.environment_map,
        features.punctual,
        layout::LIGHT_POINT,
        layout::LIGHT_SPOT,
        layout::LIGHT_DIRECTIONAL,
        layout::VERTEX_BACK,
        layout::VERTEX_MATERIAL_SHIFT,
        layout::TEXELS_PER_IMAGE,
        features.texel_images,
    )
}

/// The integrators' random-number groups per vertex (reference::{path, light}::dims), as WGSL.
fn random_number_layout() -> String {
    use crate::reference::{light, path};
    format!(
        "const PATH_DIM_CAMERA: u32 = {}u;\n{}{}const LIGHT_DIM_EMITTER: u32 = {}u;\n\
         const LIGHT_DIM_EMISSION_DIR: u32 = {}u;\n{}",
        path::dims::CAMERA,
        path::dims::EMITTER.wgsl("path_dim_emitter"),
        path::dims::BSDF.wgsl("path_dim_bsdf"),
        light::dims::EMITTER,
        light::dims::EMISSION_DIR,
        light::dims::BSDF.wgsl("light_dim_bsdf"),
    )
}
