//! What every stage is composed with: the counter layout, the scene's features, and the WGSL
//! prelude that carries them with the bindings, the shared structs and the constants the shaders
//! share with the CPU reference (one definition each, on this side).

use super::films::{Films, FILM_PIXEL_WORDS};
use super::{layout, resources};
use crate::film::sums::MAX_SAMPLE_VALUE;
use crate::scene::Scene;
use crate::wgsl::Constants;

/// Bounces a pass records at most (the counter layout in types.wgsl): what "unbounded" means
/// on the GPU. 64 lost 0.4% of a faceted glass sphere's light in the white furnace (paths
/// trapped by total internal reflection); at 256 it reads the CPU's image.
pub const MAX_BOUNCES: u32 = 256;
/// Counter layout: ray queue sizes per bounce, shadow-ray counts per bounce, the count of
/// non-finite samples dropped, then bdpt's strategy queue sizes (the WGSL gets these in its
/// prelude).
pub const SHADOW_COUNTERS: u32 = MAX_BOUNCES;
/// The counter of non-finite samples dropped.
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
/// Queue stages that claim their items: extend, shade, connect, and one per strategy kind.
pub const CLAIM_STAGES: u32 = 3 + STRATEGY_KINDS;
/// Items a subgroup of a claiming stage takes at once (shared/queue_cpu.wgsl): 8 rounds of
/// lavapipe's 8 lanes.
pub const CLAIM_CHUNK: u32 = 64;
/// Totals only: film adds that saturated the fixed-point range (shared/film.wgsl).
pub const SATURATED_COUNTER: u32 = CLAIM_COUNTERS + 2 * CLAIM_STAGES * MAX_BOUNCES;
/// Counters in all (the saturation counter is the last).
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
pub const STRATEGY_KINDS: u32 = StrategyKind::ALL.len() as u32;

/// bdpt's kinds of strategy, by what joins the subpaths; each has a queue and a pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StrategyKind {
    /// s = 0: the camera subpath hits an emitter.
    S0 = 0,
    /// t = 1: a light subpath vertex joined to the camera (a splat).
    T1 = 1,
    /// s = 1: a camera subpath vertex joined to a light sample.
    S1 = 2,
    /// s, t ≥ 2: two subpath vertices joined.
    St = 3,
}

impl StrategyKind {
    /// In the order of their codes.
    pub const ALL: [StrategyKind; 4] = [
        StrategyKind::S0,
        StrategyKind::T1,
        StrategyKind::S1,
        StrategyKind::St,
    ];

    /// The WGSL constant of the kind's code.
    pub fn wgsl_name(self) -> &'static str {
        match self {
            StrategyKind::S0 => "STRATEGY_S0",
            StrategyKind::T1 => "STRATEGY_T1",
            StrategyKind::S1 => "STRATEGY_S1",
            StrategyKind::St => "STRATEGY_ST",
        }
    }
}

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
    /// The scene has some texture image.
    pub textures: bool,
    /// The scene has an environment (constant or image).
    pub environment: bool,
    /// The environment is an image (not a constant).
    pub environment_map: bool,
    /// Some punctual light (KHR_lights_punctual).
    pub punctual: bool,
    /// Some triangle emits.
    pub area_emitters: bool,
    /// Some vertex has a colour other than white (COLOR_0).
    pub vertex_colors: bool,
    /// Some material is not Lambertian (metals, glossy dielectrics, glass).
    pub glossy: bool,
    /// Some material transmits (glass).
    pub transmission: bool,
    /// Some emitter has an emissive texture.
    pub emissive_textures: bool,
    /// Some material has a normal texture (the base's, or its coat's: both need tangents).
    pub normal_maps: bool,
    /// Some texture reads TEXCOORD_1.
    pub uv1: bool,
    /// Some material bounds an absorbing volume (Material::absorbs).
    pub volumes: bool,
    /// Some material's extensions change its BSDF (Material::extended).
    pub extensions: bool,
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
        extensions: true,
        texel_images: layout::TEXEL_IMAGES as u32,
    };

    /// What `scene` has.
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
            normal_maps: scene
                .materials
                .iter()
                .any(|m| m.tangent_texture().is_some()),
            uv1: scene.uses_uv1(),
            alpha: scene.has_alpha(),
            volumes: scene.materials.iter().any(|m| m.absorbs()),
            extensions: scene.materials.iter().any(|m| m.extended()),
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
/// `films`: the film's and the AOV film's buffers, and the functions that reach a pixel
/// through them (`Films::wgsl`).
///
/// `ray_query`: closest_hit and any_hit through the device's acceleration structure
/// (shared/traverse_ray_query.wgsl, with its two bindings) instead of our BVH
/// (shared/traverse_bvh.wgsl).
pub fn prelude(
    wide_depth: u32,
    features: SceneFeatures,
    cpu_queues: bool,
    films: &Films,
    ray_query: bool,
) -> String {
    let mut text = String::new();
    // An enable directive goes before everything else.
    if ray_query {
        text += "enable wgpu_ray_query;\n";
    }
    text += &crate::gpu::pipeline::declarations(&resources::bindings(films, ray_query));
    text += &constants(wide_depth, features).wgsl();
    text += &films.wgsl();
    text += &random_number_layout();
    text += &layout::wgsl();
    let queues = if cpu_queues { "queue_cpu" } else { "queue_gpu" };
    let traversal = if ray_query {
        "traverse_ray_query"
    } else {
        "traverse_bvh"
    };
    text + &format!("#import {queues}\n#import {traversal}\n")
}

/// Every constant of the prelude, by name: the counter layout, the scene's features, and the
/// values the shaders share with the rest of the crate (one definition each, on this side).
pub fn constants(wide_depth: u32, features: SceneFeatures) -> Constants {
    let mut c = Constants::new();
    // A visit stacks at most three children: the stack never holds more than three entries per
    // level of the path to the node being visited.
    c.u32("STACK_SIZE", 3 * wide_depth + 1);
    counter_constants(&mut c);
    feature_constants(&mut c, features);
    encoding_constants(&mut c);
    integrator_constants(&mut c);
    c.u32("FILM_PIXEL_WORDS", FILM_PIXEL_WORDS)
        .u32("FILM_CHANNEL_WORDS", FILM_PIXEL_WORDS / 3)
        .u32("AOV_PIXEL_WORDS", super::films::AOV_PIXEL_WORDS)
        .f32("SPLAT_FRACTION", SPLAT_FRACTION as f32)
        .f32("MAX_SAMPLE_VALUE", MAX_SAMPLE_VALUE)
        .u32("AOV_CHANNELS", crate::film::part::AOV_CHANNELS as u32)
        .u32("TABLE_WIDTH", crate::gpu::table::WIDTH)
        .u32("TEXEL_LAYER_HEIGHT", crate::gpu::table::LAYER_HEIGHT)
        .u32("TEXELS_PER_IMAGE", layout::TEXELS_PER_IMAGE as u32)
        .f32("PI", std::f32::consts::PI)
        .f32("FRAC_1_PI", std::f32::consts::FRAC_1_PI);
    c
}

/// The counter layout (see `COUNTERS`) and the queues' constants.
fn counter_constants(c: &mut Constants) {
    c.u32("MAX_BOUNCES", MAX_BOUNCES)
        .u32("SHADOW_COUNTERS", SHADOW_COUNTERS)
        .u32("INVALID_COUNTER", INVALID_COUNTER)
        .u32("SATURATED_COUNTER", SATURATED_COUNTER)
        .u32("STRATEGY_COUNTERS", STRATEGY_COUNTERS)
        .u32("TAIL_COUNTERS", TAIL_COUNTERS)
        .u32("CLAIM_COUNTERS", CLAIM_COUNTERS)
        .u32("CLAIM_CHUNK", CLAIM_CHUNK)
        .u32("COUNTER_STRIDE", COUNTER_STRIDE)
        .u32("NO_ENTRY", NO_ENTRY)
        .u32("STRATEGY_KINDS", STRATEGY_KINDS)
        .u32("STRATEGY_SLOT_BITS", STRATEGY_SLOT_BITS);
    for kind in StrategyKind::ALL {
        c.u32(kind.wgsl_name(), kind as u32);
    }
}

/// What the scene has: code for what it lacks folds away.
fn feature_constants(c: &mut Constants, f: SceneFeatures) {
    c.bool("SCENE_HAS_TEXTURES", f.textures)
        .bool("SCENE_HAS_ENVIRONMENT", f.environment)
        .bool("SCENE_HAS_AREA_EMITTERS", f.area_emitters)
        .bool("SCENE_HAS_VERTEX_COLORS", f.vertex_colors)
        .bool("SCENE_HAS_GLOSSY", f.glossy)
        .bool("SCENE_HAS_TRANSMISSION", f.transmission)
        .bool("SCENE_HAS_EMISSIVE_TEXTURES", f.emissive_textures)
        .bool("SCENE_HAS_NORMAL_MAPS", f.normal_maps)
        .bool("SCENE_HAS_UV1", f.uv1)
        .bool("SCENE_HAS_ALPHA", f.alpha)
        .bool("SCENE_HAS_VOLUMES", f.volumes)
        .bool("SCENE_HAS_EXTENSIONS", f.extensions)
        .bool("SCENE_HAS_ENVIRONMENT_MAP", f.environment_map)
        .bool("SCENE_HAS_PUNCTUAL", f.punctual)
        .u32("TEXEL_IMAGES_USED", f.texel_images);
}

/// The bits and codes of the scene's tables (`layout`, `bvh::wide`, `bvh`).
fn encoding_constants(c: &mut Constants) {
    use crate::bvh::wide;
    c.u32("MATERIAL_TWO_SIDED", layout::MATERIAL_TWO_SIDED)
        .u32("MATERIAL_LAMBERTIAN", layout::MATERIAL_LAMBERTIAN)
        .u32("MATERIAL_THIN", layout::MATERIAL_THIN)
        .u32("MATERIAL_ALPHA_MASK", layout::MATERIAL_ALPHA_MASK)
        .u32("MATERIAL_ALPHA_BLEND", layout::MATERIAL_ALPHA_BLEND)
        .u32("MATERIAL_EXTENDED", layout::MATERIAL_EXTENDED)
        .u32("SHEEN_ALBEDO_SIZE", crate::bsdf::sheen::ALBEDO_SIZE as u32)
        .f32("SHEEN_MIN_ROUGHNESS", crate::bsdf::sheen::MIN_ROUGHNESS)
        .f32("SHEEN_ALBEDO_MAX", crate::bsdf::sheen::ALBEDO_MAX)
        .u32("TEXTURE_SRGB", layout::TEXTURE_SRGB)
        .u32("TEXTURE_UV1", layout::TEXTURE_UV1)
        .u32("VERTEX_DELTA", layout::VERTEX_DELTA)
        .u32("VERTEX_BACK", layout::VERTEX_BACK)
        .u32("VERTEX_MATERIAL_SHIFT", layout::VERTEX_MATERIAL_SHIFT)
        .u32("MERGE_POINT_MERGEABLE", layout::MERGE_POINT_MERGEABLE)
        .u32("MERGE_POINT_DELTA_LIGHT", layout::MERGE_POINT_DELTA_LIGHT)
        .u32("MERGE_POINT_DELTA_BEFORE", layout::MERGE_POINT_DELTA_BEFORE)
        .u32("MERGE_POINT_DELTA_THIRD", layout::MERGE_POINT_DELTA_THIRD)
        .u32("WRAP_REPEAT", layout::WRAP_REPEAT)
        .u32("WRAP_CLAMP_TO_EDGE", layout::WRAP_CLAMP_TO_EDGE)
        .u32("WRAP_T_SHIFT", layout::WRAP_T_SHIFT)
        .u32("LIGHT_POINT", layout::LIGHT_POINT)
        .u32("LIGHT_SPOT", layout::LIGHT_SPOT)
        .u32("LIGHT_DIRECTIONAL", layout::LIGHT_DIRECTIONAL)
        .u32("LEAF_BIT", wide::LEAF_BIT)
        .u32("EMPTY_CHILD", wide::EMPTY_CHILD)
        .u32("LEAF_COUNT_BITS", wide::LEAF_COUNT_BITS)
        .u32("LEAF_COUNT_MASK", wide::LEAF_COUNT_MASK)
        .u32("TRIANGLE_ALPHA", crate::bvh::TRIANGLE_ALPHA)
        .u32("MISS", layout::MISS)
        .u32("NOT_EMISSIVE", crate::scene::emitters::NOT_EMISSIVE);
}

/// The conventions of `crate::integrator` and the CPU reference that the kernels follow.
fn integrator_constants(c: &mut Constants) {
    use crate::reference::bdpt::Kind;
    use crate::reference::vcm::Estimator;
    use crate::sampling::{sampler, SamplerKind};
    c.u32("MERGE_NONE", 0)
        .u32("MERGE_VCM", Estimator::Vcm.code())
        .u32("MERGE_BPM", Estimator::Bpm.code())
        .u32("MERGE_PPM", Estimator::Ppm.code());
    let [px, py, pz] = crate::reference::vcm::grid::HASH_PRIMES;
    c.u32("GRID_PRIME_X", px)
        .u32("GRID_PRIME_Y", py)
        .u32("GRID_PRIME_Z", pz);
    c.f32("DELTA", crate::integrator::DELTA)
        .f32("MIN_ALPHA", crate::bsdf::microfacet::MIN_ALPHA)
        .u32("RR_DEPTH", crate::integrator::RR_DEPTH)
        .u32("SAMPLER_INDEPENDENT", SamplerKind::Independent.code())
        .u32("SAMPLER_SOBOL", SamplerKind::Sobol.code())
        .u32("SAMPLER_ZSOBOL", SamplerKind::ZSobol.code())
        .u32("TAG_SOBOL", sampler::TAG_SOBOL)
        .u32("TAG_ZSOBOL", sampler::TAG_ZSOBOL)
        .u32("TAG_LIGHT", sampler::TAG_LIGHT)
        .u32("LIGHT_SALT", sampler::LIGHT_SALT)
        .u32("LIGHT_BASE", crate::integrator::bdpt_dims::LIGHT_BASE)
        .u32("PATH_DIM_CAMERA", crate::integrator::path_dims::CAMERA)
        .u32("LIGHT_DIM_EMITTER", crate::integrator::light_dims::EMITTER)
        .u32(
            "LIGHT_DIM_EMISSION_DIR",
            crate::integrator::light_dims::EMISSION_DIR,
        );
    for (name, kind) in [
        ("KIND_CAMERA", Kind::Camera),
        ("KIND_SURFACE", Kind::Surface { emitter: 0 }),
        ("KIND_EMITTER", Kind::Emitter { emitter: 0 }),
        ("KIND_ENVIRONMENT", Kind::Environment),
        ("KIND_POINT", Kind::Point { light: 0 }),
        ("KIND_DIRECTIONAL", Kind::Directional { light: 0 }),
    ] {
        c.u32(name, kind.code());
    }
}

/// The integrators' random-number groups per vertex (`integrator::{path_dims, light_dims}`),
/// as WGSL functions.
fn random_number_layout() -> String {
    use crate::reference::{light, path};
    path::dims::EMITTER.wgsl("path_dim_emitter")
        + &path::dims::BSDF.wgsl("path_dim_bsdf")
        + &light::dims::BSDF.wgsl("light_dim_bsdf")
}
