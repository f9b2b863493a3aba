//! The wavefront path tracer on Vulkan: the stage graph and its schedule.
//!
//! Per pass (one sample of every pixel of a tile):
//! ```text
//! generate ─▶ dispatch_setup ─▶ for each bounce: extend ─▶ shade ─▶ dispatch_setup ─▶ connect
//!          ─▶ accumulate
//! ```
//! `generate` fills the first ray queue; `shade` appends surviving paths to the next queue and
//! emitter samples to the shadow-ray queue (both two-ended, shared/queue.wgsl); `dispatch_setup`
//! turns queue counters into indirect dispatch arguments, one setup for both the connect and the
//! next extend after it, so the host never reads anything back between stages. The host records
//! whole passes into one command buffer (a batch) and waits once per batch.

pub mod layout;

use crate::bvh::Bvh;
use crate::film::Film;
use crate::gpu::pipeline::{Binding, BindingKind};
use crate::gpu::timing::Timestamps;
use crate::gpu::{BindingTable, Buffer, Gpu, Kernel, Resource, Table};
use crate::render::{Integrator, RenderSettings, Rendered};
use crate::scene::Scene;
use crate::{Error, Result};
use ash::vk;
use layout::SceneData;
use serde::Serialize;
use std::time::Instant;

/// Threads per workgroup of every stage by default (the WGSL `WORKGROUP_SIZE` override).
pub const WORKGROUP_SIZE: u32 = 64;
/// Bounces a pass records at most (the counter layout in types.wgsl).
pub const MAX_BOUNCES: u32 = 64;
/// Counter layout: ray queue sizes per bounce, shadow-ray counts per bounce, the count of
/// non-finite samples dropped, then bdpt's strategy queue sizes (the WGSL gets these in its
/// prelude).
const SHADOW_COUNTERS: u32 = MAX_BOUNCES;
const INVALID_COUNTER: u32 = 2 * MAX_BOUNCES;
/// bdpt: the sizes of the four strategy queues (one per kind) of each path length.
const STRATEGY_COUNTERS: u32 = INVALID_COUNTER + 1;
/// The back ends' counts of the ray and shadow-ray queues (shared/queue.wgsl), in the order of
/// their fronts'.
const TAIL_COUNTERS: u32 = STRATEGY_COUNTERS + STRATEGY_KINDS * MAX_BOUNCES;
/// The items claimed so far by each queue stage and bounce, two counters each (the halves of
/// shared/queue_cpu.wgsl): extend, shade, connect, then bdpt_connect's kinds (shared/queue.wgsl's
/// CLAIM_* stages).
const CLAIM_COUNTERS: u32 = TAIL_COUNTERS + INVALID_COUNTER;
const CLAIM_STAGES: u32 = 3 + STRATEGY_KINDS;
const COUNTERS: usize = (CLAIM_COUNTERS + 2 * CLAIM_STAGES * MAX_BOUNCES) as usize;
/// Counter c is word COUNTER_STRIDE · c of its buffer: each on its own 64-byte cache line, so
/// lavapipe's two threads, one appending to a queue while the other reads the counts of the
/// queue it works on, do not pass a shared line back and forth.
const COUNTER_STRIDE: u32 = 16;
/// A batch aims at this much device time, well under the ~2 s after which drivers reset.
const BATCH_TARGET_SECONDS: f64 = 0.25;
const MAX_TIMESTAMPS: u32 = 8192;
/// dispatch_setup's second (counter, entry) pair is unused.
const NO_ENTRY: u32 = u32::MAX;

/// Kinds of bdpt strategy, one pipeline each (bdpt_connect.wgsl's STRATEGY_KIND).
const STRATEGY_KINDS: u32 = 4;
const _: () = assert!(
    STRATEGY_KINDS.is_multiple_of(2),
    "dispatch_setup sizes two kinds at once"
);

/// Per-stage figures of a render.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StageStats {
    pub name: String,
    pub seconds: f64,
    pub dispatches: u64,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct GpuStats {
    pub device: String,
    pub paths_in_flight: u32,
    pub workgroup_size: u32,
    pub stages: Vec<StageStats>,
    /// Paths extended at each bounce, summed over the render (bounce 0 = camera rays); the
    /// megakernel reports one entry, all its rays.
    pub rays_per_bounce: Vec<u64>,
    /// Shadow rays traced at each bounce.
    pub shadow_rays_per_bounce: Vec<u64>,
    /// Sum of the stage times (timestamps).
    pub gpu_seconds: f64,
    /// Host time from submit to fence, summed over batches.
    pub batch_wall_seconds: f64,
    pub batches: u32,
    pub path_state_bytes: u64,
    /// Workgroups of every queue stage's dispatch where the stages claim their items in chunks
    /// (CPU devices, see `claim_groups`); none where dispatch_setup sizes them to the queues.
    pub claim_groups: Option<u32>,
}

struct Kernels {
    generate: Kernel,
    /// The staged schedule's own extend (the wavefront's shade traces its rays).
    extend: Option<Kernel>,
    shade: Kernel,
    connect: Kernel,
    accumulate: Kernel,
    /// Where the queue stages take indirect dispatches (not where they claim their items).
    dispatch_setup: Option<Kernel>,
    megakernel: Option<Kernel>,
    /// bdpt: the strategy evaluation, one pipeline per kind of strategy (bdpt_connect.wgsl).
    strategies: Vec<Kernel>,
    /// bdpt: the strategy queues of a path length.
    enqueue: Option<Kernel>,
}

/// Every binding of the schedule, in binding order (the WGSL declarations are generated).
fn bindings() -> Vec<Binding> {
    let b = |name, ty, read_only| Binding {
        name,
        ty,
        kind: if read_only {
            BindingKind::ReadOnly
        } else {
            BindingKind::ReadWrite
        },
    };
    // The scene's read-only data are tables (see src/gpu/table.rs).
    let table = |name| Binding {
        name,
        ty: "",
        kind: BindingKind::Table,
    };
    vec![
        b("params", "Params", true),
        table("nodes"),
        table("triangles"),
        table("tri_info"),
        table("vertices"),
        table("materials"),
        table("textures"),
        table("texels"),
        table("emitters"),
        table("emitter_cdf"),
        table("emitter_of_triangle"),
        b("ray_origin", "array<vec4<f32>>", false),
        b("ray_dir", "array<vec4<f32>>", false),
        b("throughput", "array<vec4<f32>>", false),
        b("radiance", "array<vec4<f32>>", false),
        b("prev_position", "array<vec4<f32>>", false),
        b("hits", "array<vec4<f32>>", false),
        b("ray_queue", "array<u32>", false),
        b("shadow_origin", "array<vec4<f32>>", false),
        b("shadow_dir", "array<vec4<f32>>", false),
        b("shadow_value", "array<vec4<f32>>", false),
        b("counters", "array<atomic<u32>>", false),
        b("dispatch_args", "array<u32>", false),
        b("film", "array<vec4<f32>>", false),
        b("counter_totals", "array<atomic<u32>>", false),
        b("splat_film", "array<atomic<u32>>", false),
        b("bdpt_vertices", "array<BdptVertex>", false),
        b("bdpt_lengths", "array<u32>", false),
        b("strategy_counts", "array<atomic<u32>>", false),
        b("strategy_queue", "array<u32>", false),
    ]
}

/// What a scene has, as constants of every stage: code for what it lacks folds away. lavapipe
/// runs every branch of a kernel for every lane, so an untaken branch is not free there (the
/// texture lookup alone was 15% of `shade` on the Cornell box, which has no texture).
#[derive(Clone, Copy, Debug)]
pub struct SceneFeatures {
    pub textures: bool,
    pub environment: bool,
    pub area_emitters: bool,
    /// Some vertex has a colour other than white (COLOR_0).
    pub vertex_colors: bool,
}

impl SceneFeatures {
    /// Everything: what the shader tests compile.
    pub const ALL: SceneFeatures = SceneFeatures {
        textures: true,
        environment: true,
        area_emitters: true,
        vertex_colors: true,
    };

    pub fn of(scene: &Scene) -> SceneFeatures {
        SceneFeatures {
            textures: !scene.textures.is_empty(),
            environment: scene.emitters.environment.is_some(),
            area_emitters: !scene.emitters.triangles.is_empty(),
            vertex_colors: scene.colors.iter().any(|&c| c != glam::Vec3::ONE),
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
pub fn prelude(wide_depth: u32, features: SceneFeatures, cpu_queues: bool) -> String {
    // A visit stacks at most three children: the stack never holds more than three entries per
    // level of the path to the node being visited.
    let stack = 3 * wide_depth + 1;
    format!(
        "{}const STACK_SIZE: u32 = {stack}u;\nconst MAX_BOUNCES: u32 = {MAX_BOUNCES}u;\n\
         const SHADOW_COUNTERS: u32 = {SHADOW_COUNTERS}u;\nconst INVALID_COUNTER: u32 = {INVALID_COUNTER}u;\n\
         const STRATEGY_COUNTERS: u32 = {STRATEGY_COUNTERS}u;\nconst TAIL_COUNTERS: u32 = {TAIL_COUNTERS}u;\nconst CLAIM_COUNTERS: u32 = {CLAIM_COUNTERS}u;\nconst COUNTER_STRIDE: u32 = {COUNTER_STRIDE}u;\n\
         const SCENE_HAS_TEXTURES: bool = {};\nconst SCENE_HAS_ENVIRONMENT: bool = {};\n\
         const SCENE_HAS_AREA_EMITTERS: bool = {};\nconst SCENE_HAS_VERTEX_COLORS: bool = {};\n\
         const RR_DEPTH: u32 = {}u;\nconst LIGHT_BASE: u32 = {}u;\nconst TABLE_WIDTH: u32 = {}u;\nconst LEAF_BIT: u32 = {}u;\nconst EMPTY_CHILD: u32 = {}u;\nconst NO_ENTRY: u32 = {NO_ENTRY}u;\n\
         #import {}\n",
        crate::gpu::pipeline::declarations(&bindings()),
        features.textures,
        features.environment,
        features.area_emitters,
        features.vertex_colors,
        crate::reference::RR_DEPTH,
        crate::reference::bdpt::dims::LIGHT_BASE,
        crate::gpu::table::WIDTH,
        layout::LEAF_BIT,
        layout::EMPTY_CHILD,
        if cpu_queues { "queue_cpu" } else { "queue_gpu" },
    )
}

/// Workgroups of each queue stage's dispatch where the stages claim their items: one per
/// lavapipe thread, each of which claims chunks of the queue until none are left. None: an
/// indirect dispatch, one invocation per item.
fn claim_groups(gpu: &Gpu, queues: Queues) -> Result<Option<u32>> {
    let possible = gpu.info.device_type == "CPU" && gpu.info.subgroup_reductions;
    match queues {
        Queues::Indirect => return Ok(None),
        Queues::Auto if !possible => return Ok(None),
        Queues::Claimed if !possible => {
            return Err(Error::Settings(format!(
                "--queues claimed needs a CPU Vulkan device (lavapipe) with subgroup reductions \
                 in compute shaders; {} is a {} device{}",
                gpu.info.name,
                gpu.info.device_type,
                if gpu.info.subgroup_reductions {
                    ""
                } else {
                    " without them"
                }
            )))
        }
        _ => {}
    }
    // lavapipe runs LP_NUM_THREADS threads, by default one per core; a group more than it has
    // threads finds the queue used up and returns at once.
    let threads = std::env::var("LP_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get() as u32));
    Ok(Some(threads.max(1)))
}

/// The most bdpt paths in flight whose subpath vertices fit one storage buffer and whose strategy
/// queues (up to max_depth + 1 entries per path and path length) fit one dispatch.
fn bdpt_max_paths(gpu: &Gpu, max_depth: u32, workgroup_size: u32) -> u32 {
    let per_path = 2 * (max_depth as u64 + 1) * layout::BDPT_VERTEX_BYTES as u64;
    let by_memory = gpu.limits.max_storage_buffer_range as u64 / per_path;
    let by_groups = gpu.limits.max_compute_work_group_count[0] as u64 * workgroup_size as u64
        / (max_depth as u64 + 1);
    // Queue entries hold the slot in 24 bits (bdpt_enqueue.wgsl).
    by_memory.min(by_groups).clamp(1, 1 << 24) as u32
}

/// Paths in flight for a device when the user does not say: enough to fill it.
pub fn default_wavefront_size(gpu: &Gpu, pixels: u32) -> u32 {
    let per_device = if gpu.info.device_type == "CPU" {
        1 << 16
    } else {
        1 << 20
    };
    per_device.min(pixels)
}

/// How light-tracing splats accumulate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Splat {
    /// 32.32 fixed point in u32 word pairs: exact and bit-identical from run to run.
    #[default]
    Fixed,
    /// f32 added by compare-and-swap: the order of the adds changes the low bits.
    Float,
}

/// How the GPU runs the paths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// Stages in dispatches of their own, paths in queues between them; shade finds each ray's
    /// closest hit itself (extend and shade in one dispatch).
    #[default]
    Wavefront,
    /// As the wavefront, with extend in a dispatch of its own: every stage timed apart.
    Staged,
    /// Whole paths in one dispatch, with the same shared shader functions.
    Megakernel,
}

/// How the wavefront's queue stages share out their items.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Queues {
    /// Claimed on CPU devices that have the subgroup operations it needs, indirect elsewhere.
    #[default]
    Auto,
    /// A workgroup per lavapipe thread, claiming chunks of the queue until none are left (CPU
    /// devices only: shared/queue_cpu.wgsl relies on lavapipe's lockstep subgroups).
    Claimed,
    /// An indirect dispatch of one invocation per item, sized by dispatch_setup.
    Indirect,
}

/// Choices that only the GPU backend has.
#[derive(Clone, Copy, Debug, Default)]
pub struct GpuOptions {
    /// Paths in flight (default: chosen from the device).
    pub wavefront_size: Option<u32>,
    pub splat: Splat,
    pub schedule: Schedule,
    pub queues: Queues,
    /// Threads per workgroup (default `WORKGROUP_SIZE`).
    pub workgroup_size: Option<u32>,
}

/// Renders with the wavefront path tracer or light tracer; `progress` hears finished samples.
pub fn render(
    gpu: &Gpu,
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderSettings,
    wavefront_size: Option<u32>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Rendered, GpuStats)> {
    let options = GpuOptions {
        wavefront_size,
        ..Default::default()
    };
    render_with(gpu, scene, bvh, settings, &options, progress)
}

/// `render` with every GPU option.
pub fn render_with(
    gpu: &Gpu,
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderSettings,
    options: &GpuOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Rendered, GpuStats)> {
    settings.validate()?;
    let wavefront_size = options.wavefront_size;
    let workgroup_size = options.workgroup_size.unwrap_or(WORKGROUP_SIZE);
    if workgroup_size == 0 || workgroup_size > gpu.limits.max_compute_work_group_invocations {
        return Err(Error::Settings(format!(
            "workgroup size {workgroup_size} is outside 1..={} for this device",
            gpu.limits.max_compute_work_group_invocations
        )));
    }
    let float_splats = options.splat == Splat::Float;
    let megakernel = options.schedule == Schedule::Megakernel;
    let fused_extend = options.schedule == Schedule::Wavefront;
    let start = Instant::now();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let pixels = w * h;
    let mut capacity = wavefront_size
        .unwrap_or_else(|| default_wavefront_size(gpu, pixels))
        .clamp(1, pixels);
    if settings.integrator == Integrator::Bdpt && wavefront_size.is_none() {
        capacity = capacity.min(bdpt_max_paths(
            gpu,
            settings.max_depth.min(MAX_BOUNCES),
            workgroup_size,
        ));
    }
    if capacity.div_ceil(workgroup_size) > gpu.limits.max_compute_work_group_count[0] {
        return Err(Error::Settings(format!(
            "--wavefront-size {capacity} needs more workgroups than the device's limit of {}",
            gpu.limits.max_compute_work_group_count[0]
        )));
    }
    let light = settings.integrator == Integrator::Light;
    let bdpt = settings.integrator == Integrator::Bdpt;
    // Unbounded depth is cut at MAX_BOUNCES segments on the GPU (the counters have that many).
    let max_depth = settings.max_depth.min(MAX_BOUNCES);
    if megakernel && bdpt {
        return Err(Error::Settings(
            "bdpt runs as a wavefront only (--kernel wavefront)".into(),
        ));
    }
    // Extension rays per pass: camera paths extend once per segment; light paths once less, since
    // the camera connection makes the last segment (bdpt: both subpaths in the same bounces).
    let bounces = if light { max_depth - 1 } else { max_depth };
    let mut data = SceneData::new(scene, bvh, max_depth, settings.seed);
    data.params.paths_in_flight = capacity;

    // Scene, uploaded once.
    let params = Buffer::upload(gpu, "params", &[data.params])?;
    let (wide_nodes, wide_depth) = layout::wide_bvh(bvh);
    let nodes = Table::upload(gpu, "bvh nodes", &wide_nodes)?;
    let triangles = Table::upload(gpu, "bvh triangles", &bvh.triangles)?;
    let tri_info = Table::upload(gpu, "triangle vertices and materials", &data.tri_info)?;
    let vertices = Table::upload(gpu, "vertices", &data.vertices)?;
    let materials = Table::upload(gpu, "materials", &data.materials)?;
    let textures = Table::upload(gpu, "textures", &data.textures)?;
    let texels = Table::upload(gpu, "texels", &data.texels)?;
    let emitters = Table::upload(gpu, "emitters", &data.emitters)?;
    let emitter_cdf = Table::upload(gpu, "emitter cdf", &data.emitter_cdf)?;
    let emitter_of_triangle = Table::upload(gpu, "emitter of triangle", &data.emitter_of_triangle)?;

    // Path state, structure of arrays. bdpt has two rays per path (camera and light subpath),
    // and up to max_depth + 1 connections per path and path length.
    let n = capacity as u64;
    let rays_per_path = if bdpt { 2 } else { 1 };
    let connections_per_path = if bdpt { max_depth as u64 + 1 } else { 1 };
    let state = |name: &str| Buffer::new(gpu, name, n * 16, false);
    let ray_state = |name: &str| Buffer::new(gpu, name, rays_per_path * n * 16, false);
    let shadow_state = |name: &str| Buffer::new(gpu, name, connections_per_path * n * 16, false);
    let ray_origin = ray_state("ray origins")?;
    let ray_dir = ray_state("ray directions")?;
    let throughput = ray_state("throughput")?;
    let radiance = state("radiance")?;
    let prev_position = state("previous vertices")?;
    let hits = ray_state("hits")?;
    let ray_queue = Buffer::new(gpu, "ray queues", 2 * rays_per_path * n * 4, false)?;
    let shadow_origin = shadow_state("shadow ray origins")?;
    let shadow_dir = shadow_state("shadow ray directions")?;
    let shadow_value = shadow_state("shadow ray contributions")?;
    let (vertex_bytes, length_bytes, strategy_bytes) = if bdpt {
        let vertices = 2 * n * (max_depth as u64 + 1);
        let strategies = crate::reference::bdpt::strategy_count(max_depth) as u64;
        (
            vertices * layout::BDPT_VERTEX_BYTES as u64,
            2 * n * 4,
            strategies * 4,
        )
    } else {
        (16, 16, 16)
    };
    let bdpt_vertices = Buffer::new(gpu, "bdpt subpath vertices", vertex_bytes, false)?;
    // Per path length k: at most one strategy of each of kinds 0-2 and k - 2 of kind 3 per path.
    let queue_bytes = if bdpt {
        connections_per_path * n * 4
    } else {
        16
    };
    let strategy_queue = Buffer::new(gpu, "bdpt strategy queues", queue_bytes, false)?;
    let bdpt_lengths = Buffer::new(gpu, "bdpt subpath lengths", length_bytes, false)?;
    let strategy_counts = Buffer::new(gpu, "bdpt strategy counts", strategy_bytes, true)?;
    let counters = Buffer::new(
        gpu,
        "queue counters",
        COUNTERS as u64 * COUNTER_STRIDE as u64 * 4,
        false,
    )?;
    // Entries: 0 rays, 1 shadow rays, 2 + kind bdpt's strategy queues.
    let dispatch_args = Buffer::new(
        gpu,
        "indirect dispatch arguments",
        (2 + STRATEGY_KINDS as u64) * 12,
        false,
    )?;
    // Light tracing and bdpt splat every contribution; path tracing owns a film entry per pixel.
    let splats = light || bdpt;
    let film_bytes = if splats { 16 } else { pixels as u64 * 16 };
    let film = Buffer::new(gpu, "film", film_bytes, false)?;
    // 32.32 fixed point per channel, as two u32 words (shared/splat.wgsl).
    let splat_bytes = if splats { pixels as u64 * 24 } else { 16 };
    let splat_film = Buffer::new(gpu, "splat film", splat_bytes, false)?;
    let counter_totals = Buffer::new(gpu, "counter totals", COUNTERS as u64 * 4, true)?;
    let path_state = [
        &ray_origin,
        &ray_dir,
        &throughput,
        &radiance,
        &prev_position,
        &hits,
        &ray_queue,
        &shadow_origin,
        &shadow_dir,
        &shadow_value,
        &bdpt_vertices,
        &bdpt_lengths,
        &strategy_queue,
    ];
    let path_state_bytes = path_state.iter().map(|b| b.size).sum();

    let table = BindingTable::new(gpu, bindings())?;
    // In binding order (see `bindings`).
    use Resource::{Buffer as B, Table as T};
    let resources = [
        B(&params),
        T(&nodes),
        T(&triangles),
        T(&tri_info),
        T(&vertices),
        T(&materials),
        T(&textures),
        T(&texels),
        T(&emitters),
        T(&emitter_cdf),
        T(&emitter_of_triangle),
        B(&ray_origin),
        B(&ray_dir),
        B(&throughput),
        B(&radiance),
        B(&prev_position),
        B(&hits),
        B(&ray_queue),
        B(&shadow_origin),
        B(&shadow_dir),
        B(&shadow_value),
        B(&counters),
        B(&dispatch_args),
        B(&film),
        B(&counter_totals),
        B(&splat_film),
        B(&bdpt_vertices),
        B(&bdpt_lengths),
        B(&strategy_counts),
        B(&strategy_queue),
    ];
    table.bind(&resources);
    let wg = [("WORKGROUP_SIZE", workgroup_size as f64)];
    let claim_groups = claim_groups(gpu, options.queues)?;
    let pre = prelude(wide_depth, SceneFeatures::of(scene), claim_groups.is_some());
    let kernel = |name| Kernel::new(gpu, &table, &pre, name, &wg);
    let splat_mode = [
        ("WORKGROUP_SIZE", workgroup_size as f64),
        ("SPLAT_FLOAT", float_splats as u32 as f64),
    ];
    let (generate, shade, connect) = match settings.integrator {
        Integrator::Path => ("generate", "shade", "connect"),
        Integrator::Light => ("light_generate", "light_shade", "light_connect"),
        // bdpt's connections are splats too: light_connect tests and splats them.
        Integrator::Bdpt => ("bdpt_generate", "bdpt_shade", "light_connect"),
    };
    let k = Kernels {
        generate: kernel(generate)?,
        extend: if options.schedule == Schedule::Staged {
            Some(kernel("extend")?)
        } else {
            None
        },
        shade: Kernel::new(
            gpu,
            &table,
            &pre,
            shade,
            &[
                ("WORKGROUP_SIZE", workgroup_size as f64),
                ("EXTEND", f64::from(u8::from(fused_extend))),
            ],
        )?,
        connect: if splats {
            Kernel::new(gpu, &table, &pre, connect, &splat_mode)?
        } else {
            kernel(connect)?
        },
        strategies: if bdpt {
            (0..STRATEGY_KINDS)
                .map(|kind| {
                    let constants = [
                        ("WORKGROUP_SIZE", workgroup_size as f64),
                        ("SPLAT_FLOAT", float_splats as u32 as f64),
                        ("STRATEGY_KIND", kind as f64),
                    ];
                    Kernel::new(gpu, &table, &pre, "bdpt_connect", &constants)
                })
                .collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        },
        enqueue: if bdpt {
            Some(kernel("bdpt_enqueue")?)
        } else {
            None
        },
        accumulate: kernel("accumulate")?,
        dispatch_setup: if claim_groups.is_some() {
            None
        } else {
            Some(kernel("dispatch_setup")?)
        },
        megakernel: match (megakernel, light) {
            (false, _) => None,
            (true, false) => Some(kernel("megakernel")?),
            (true, true) => Some(Kernel::new(
                gpu,
                &table,
                &pre,
                "light_megakernel",
                &splat_mode,
            )?),
        },
    };
    // At most, for path and light tracing: a setup after generate (and light's first connect),
    // then extend, shade, a setup and connect per bounce (the wavefront schedule merges extend
    // into shade, and claimed queues need no setups). bdpt per path length: enqueue, two setups,
    // an evaluation per kind, a setup, the shadow rays.
    let timestamps_per_pass = 4 + 4 * bounces + if bdpt { 9 * max_depth } else { 0 };
    let timestamps = Timestamps::new(gpu, MAX_TIMESTAMPS)?;
    let max_passes_per_batch = (MAX_TIMESTAMPS - 1) / timestamps_per_pass;
    let cb = gpu.allocate_command_buffer()?;

    let mut stats = GpuStats {
        device: gpu.info.name.clone(),
        paths_in_flight: capacity,
        workgroup_size,
        path_state_bytes,
        claim_groups,
        ..Default::default()
    };
    let mut stage_times: Vec<StageStats> = [
        "generate",
        "dispatch_setup",
        "extend",
        "shade",
        "connect",
        "accumulate",
        "megakernel",
        "bdpt_connect",
        "bdpt_enqueue",
        "extend_shade",
    ]
    .iter()
    .map(|n| StageStats {
        name: n.to_string(),
        ..Default::default()
    })
    .collect();
    let mut totals = vec![0u64; COUNTERS];
    let mut strategy_totals = vec![0u64; crate::reference::bdpt::strategy_count(max_depth)];
    let recorder = Recorder {
        gpu,
        table: &table,
        k: &k,
        timestamps: &timestamps,
        counters: &counters,
        dispatch_args: &dispatch_args,
        bounces,
        light,
        max_depth,
        workgroup_size,
        claim_groups,
    };

    let result = (|| -> Result<()> {
        recorder.clear(cb, &[&film, &splat_film, &counter_totals, &strategy_counts])?;
        let mut first_pixel = 0;
        while first_pixel < pixels {
            let count = capacity.min(pixels - first_pixel);
            let mut sample = 0;
            let mut passes = 1u32;
            while sample < settings.spp {
                let batch = passes.min(settings.spp - sample).min(max_passes_per_batch);
                let labels = recorder.record(cb, first_pixel, count, sample..sample + batch)?;
                let t = Instant::now();
                gpu.submit_and_wait(cb, "wavefront batch")?;
                let wall = t.elapsed().as_secs_f64();
                stats.batch_wall_seconds += wall;
                stats.batches += 1;
                let ns = timestamps.read_ns(gpu, labels.len() as u32 + 1)?;
                for (i, label) in labels.iter().enumerate() {
                    let s = &mut stage_times[*label];
                    s.seconds += (ns[i + 1] - ns[i]) * 1e-9;
                    s.dispatches += 1;
                }
                for (t, c) in totals.iter_mut().zip(counter_totals.read::<u32>(COUNTERS)) {
                    *t += c as u64;
                }
                counter_totals.write(&[0u32; COUNTERS]);
                if bdpt {
                    let n = crate::reference::bdpt::strategy_count(max_depth);
                    for (t, c) in strategy_totals
                        .iter_mut()
                        .zip(strategy_counts.read::<u32>(n))
                    {
                        *t += c as u64;
                    }
                    strategy_counts.write(&vec![0u32; n]);
                }
                progress(batch as u64 * count as u64);
                sample += batch;
                // Size the next batch from this one's time per pass.
                let per_pass = wall / batch as f64;
                passes = ((BATCH_TARGET_SECONDS / per_pass.max(1e-6)) as u32).clamp(1, 1024);
            }
            first_pixel += count;
        }
        Ok(())
    })();
    gpu.free_command_buffer(cb);
    result?;

    let mut out = Film::new(w, h);
    if splats {
        let words: Vec<[u32; 6]> = splat_film.download(gpu, pixels as usize)?;
        let fixed = |lo: u32, hi: u32| ((hi as u64) << 32 | lo as u64) as f64 / 4294967296.0;
        let scale = crate::reference::light::splat_scale(settings.spp) as f64;
        for (p, s) in out.pixels.iter_mut().zip(&words) {
            let rgb = if float_splats {
                [0, 1, 2].map(|c| f32::from_bits(s[c]) as f64)
            } else {
                [fixed(s[0], s[1]), fixed(s[2], s[3]), fixed(s[4], s[5])]
            };
            *p = glam::Vec3::new(
                (rgb[0] * scale) as f32,
                (rgb[1] * scale) as f32,
                (rgb[2] * scale) as f32,
            );
        }
    } else {
        let sums: Vec<[f32; 4]> = film.download(gpu, pixels as usize)?;
        for (p, s) in out.pixels.iter_mut().zip(&sums) {
            *p = glam::Vec3::new(s[0], s[1], s[2]) / settings.spp as f32;
        }
    }
    stats.gpu_seconds = stage_times.iter().map(|s| s.seconds).sum();
    stats.stages = stage_times
        .into_iter()
        .filter(|s| s.dispatches > 0)
        .collect();
    if megakernel {
        // The megakernel counts rays, not queue sizes: one entry each, the totals.
        stats.rays_per_bounce = vec![totals[0]];
        stats.shadow_rays_per_bounce = vec![totals[SHADOW_COUNTERS as usize]];
    } else {
        stats.rays_per_bounce = totals[..bounces as usize].to_vec();
        // Light paths connect one more vertex than they extend (y0 on the emitter); bdpt counts
        // the connections of each path length.
        let connections = if bdpt {
            max_depth
        } else {
            bounces + light as u32
        };
        stats.shadow_rays_per_bounce =
            totals[SHADOW_COUNTERS as usize..(SHADOW_COUNTERS + connections) as usize].to_vec();
    }
    let rays: u64 = stats.rays_per_bounce.iter().sum::<u64>()
        + stats.shadow_rays_per_bounce.iter().sum::<u64>();
    if crate::gpu::validation_errors() > 0 {
        return Err(Error::Vulkan(format!(
            "the validation layer reported {} errors",
            crate::gpu::validation_errors()
        )));
    }
    Ok((
        Rendered {
            film: out,
            rays,
            seconds: start.elapsed().as_secs_f64(),
            samples: settings.spp as u64 * pixels as u64,
            invalid_samples: totals[INVALID_COUNTER as usize],
            strategies: crate::render::strategy_counts(&strategy_totals, max_depth),
        },
        stats,
    ))
}

/// Records passes into a command buffer.
struct Recorder<'a> {
    gpu: &'a Gpu,
    table: &'a BindingTable,
    k: &'a Kernels,
    timestamps: &'a Timestamps,
    counters: &'a Buffer,
    dispatch_args: &'a Buffer,
    bounces: u32,
    light: bool,
    max_depth: u32,
    workgroup_size: u32,
    claim_groups: Option<u32>,
}

// Indices into the stage list of `render`.
const GENERATE: usize = 0;
const SETUP: usize = 1;
const EXTEND: usize = 2;
const SHADE: usize = 3;
const CONNECT: usize = 4;
const ACCUMULATE: usize = 5;
const MEGAKERNEL: usize = 6;
const STRATEGIES: usize = 7;
const ENQUEUE: usize = 8;
const EXTEND_SHADE: usize = 9;

impl Recorder<'_> {
    fn begin(&self, cb: vk::CommandBuffer) -> Result<()> {
        unsafe {
            self.gpu
                .device
                .reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())
                .map_err(crate::gpu::vk_err("vkResetCommandBuffer"))?;
            self.gpu
                .device
                .begin_command_buffer(
                    cb,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .map_err(crate::gpu::vk_err("vkBeginCommandBuffer"))?;
            self.gpu.device.cmd_bind_descriptor_sets(
                cb,
                vk::PipelineBindPoint::COMPUTE,
                self.table.layout,
                0,
                &[self.table.set],
                &[],
            );
        }
        Ok(())
    }

    fn end(&self, cb: vk::CommandBuffer) -> Result<()> {
        unsafe { self.gpu.device.end_command_buffer(cb) }
            .map_err(crate::gpu::vk_err("vkEndCommandBuffer"))
    }

    /// Zeroes the films and the counter totals.
    fn clear(&self, cb: vk::CommandBuffer, buffers: &[&Buffer]) -> Result<()> {
        self.begin(cb)?;
        for b in buffers {
            unsafe {
                self.gpu
                    .device
                    .cmd_fill_buffer(cb, b.raw, 0, vk::WHOLE_SIZE, 0)
            };
        }
        self.end(cb)?;
        self.gpu.submit_and_wait(cb, "clearing the film")
    }

    fn dispatch(
        &self,
        cb: vk::CommandBuffer,
        kernel: &Kernel,
        push: [u32; 4],
        groups: Option<u32>,
        indirect_entry: u32,
    ) {
        let d = &self.gpu.device;
        unsafe {
            d.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, kernel.pipeline);
            d.cmd_push_constants(
                cb,
                self.table.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                bytemuck::cast_slice(&push),
            );
            match groups {
                Some(g) => d.cmd_dispatch(cb, g, 1, 1),
                None => {
                    d.cmd_dispatch_indirect(cb, self.dispatch_args.raw, 12 * indirect_entry as u64)
                }
            }
        }
        self.gpu.barrier(cb);
    }

    /// A stage that works through a queue: claim_groups workgroups that claim the items, or an
    /// indirect dispatch from dispatch_setup's `entry`.
    fn dispatch_queue(&self, cb: vk::CommandBuffer, kernel: &Kernel, push: [u32; 4], entry: u32) {
        self.dispatch(cb, kernel, push, self.claim_groups, entry);
    }

    /// The closest hits of a bounce's rays and the vertices they find: in one dispatch, or extend
    /// and then shade in the staged schedule.
    fn extend_and_shade(
        &self,
        cb: vk::CommandBuffer,
        push: [u32; 4],
        labels: &mut Vec<usize>,
        timed: &mut dyn FnMut(usize, &mut Vec<usize>),
    ) {
        match &self.k.extend {
            None => {
                self.dispatch_queue(cb, &self.k.shade, push, 0);
                timed(EXTEND_SHADE, labels);
            }
            Some(extend) => {
                self.dispatch_queue(cb, extend, push, 0);
                timed(EXTEND, labels);
                self.dispatch_queue(cb, &self.k.shade, push, 0);
                timed(SHADE, labels);
            }
        }
    }

    /// dispatch_setup with `push`, unless the queue stages claim their items and need no sizes.
    fn size_dispatches(
        &self,
        cb: vk::CommandBuffer,
        push: [u32; 4],
        labels: &mut Vec<usize>,
        timed: &mut dyn FnMut(usize, &mut Vec<usize>),
    ) {
        // Built only where the queue stages take indirect dispatches.
        if let Some(setup) = &self.k.dispatch_setup {
            self.dispatch(cb, setup, push, Some(1), 0);
            timed(SETUP, labels);
        }
    }

    /// Records the passes of `samples` for the tile; returns the stage of each timed interval.
    fn record(
        &self,
        cb: vk::CommandBuffer,
        first_pixel: u32,
        count: u32,
        samples: std::ops::Range<u32>,
    ) -> Result<Vec<usize>> {
        self.begin(cb)?;
        self.timestamps.reset(cb);
        let mut labels = Vec::new();
        let mut q = 0;
        self.timestamps.write(cb, q);
        let mut timed = |stage: usize, labels: &mut Vec<usize>| {
            q += 1;
            self.timestamps.write(cb, q);
            labels.push(stage);
        };
        let groups = count.div_ceil(self.workgroup_size);
        // One dispatch_setup sizes both dispatches that follow it: connect for shadow-ray (path)
        // or camera-connection (light) set k from entry 1, and extend for the rays of `bounce`
        // from entry 0 (none after the last bounce).
        let setup = |k: Option<u32>,
                     bounce: u32,
                     labels: &mut Vec<usize>,
                     timed: &mut dyn FnMut(usize, &mut Vec<usize>)| {
            // (counter, entry) pairs; the second is NO_ENTRY when there is one.
            let mut pairs = k
                .map(|k| [SHADOW_COUNTERS + k, 1])
                .into_iter()
                .chain((bounce < self.bounces).then_some([bounce, 0]));
            let Some(first) = pairs.next() else { return };
            let second = pairs.next().unwrap_or([0, NO_ENTRY]);
            let push = [first[0], first[1], second[0], second[1]];
            self.size_dispatches(cb, push, labels, timed);
        };
        let connect = |sample: u32,
                       k: u32,
                       labels: &mut Vec<usize>,
                       timed: &mut dyn FnMut(usize, &mut Vec<usize>)| {
            let push = [sample, k, first_pixel, count];
            self.dispatch_queue(cb, &self.k.connect, push, 1);
            timed(CONNECT, labels);
        };
        if let Some(mega) = &self.k.megakernel {
            for sample in samples {
                let push = [sample, 0, first_pixel, count];
                self.dispatch(cb, mega, push, Some(groups), 0);
                timed(MEGAKERNEL, &mut labels);
            }
            self.gpu.barrier_to_host(cb);
            self.end(cb)?;
            return Ok(labels);
        }
        for sample in samples {
            unsafe {
                self.gpu
                    .device
                    .cmd_fill_buffer(cb, self.counters.raw, 0, vk::WHOLE_SIZE, 0);
            }
            self.gpu.barrier(cb);
            if !self.k.strategies.is_empty() {
                self.record_bdpt_pass(cb, first_pixel, count, sample, &mut labels, &mut timed);
                continue;
            }
            let push = [sample, 0, first_pixel, count];
            self.dispatch(cb, &self.k.generate, push, Some(groups), 0);
            timed(GENERATE, &mut labels);
            if self.light {
                // The camera connections of the emitter vertices.
                setup(Some(0), 0, &mut labels, &mut timed);
                connect(sample, 0, &mut labels, &mut timed);
            } else {
                setup(None, 0, &mut labels, &mut timed);
            }
            for bounce in 0..self.bounces {
                let push = [sample, bounce, first_pixel, count];
                self.extend_and_shade(cb, push, &mut labels, &mut timed);
                // Path tracing: this bounce's shadow rays; light tracing: the camera connections
                // of the vertex just shaded (y_{bounce+1}).
                let k = bounce + self.light as u32;
                setup(Some(k), bounce + 1, &mut labels, &mut timed);
                connect(sample, k, &mut labels, &mut timed);
            }
            // At least one thread per counter, which accumulate also adds to the totals; light
            // paths have splatted already, so there it only adds the counters (count 0).
            let acc_groups = groups.max((COUNTERS as u32).div_ceil(self.workgroup_size));
            let acc_count = if self.light { 0 } else { count };
            let push = [sample, 0, first_pixel, acc_count];
            self.dispatch(cb, &self.k.accumulate, push, Some(acc_groups), 0);
            timed(ACCUMULATE, &mut labels);
        }
        self.gpu.barrier_to_host(cb);
        self.end(cb)?;
        Ok(labels)
    }

    /// One bdpt pass: both subpaths of every slot (rays r < count camera, r ≥ count light, so
    /// generate, extend and shade see 2 × count rays), then every strategy, path length by path
    /// length: evaluation, then the shadow rays, which splat.
    fn record_bdpt_pass(
        &self,
        cb: vk::CommandBuffer,
        first_pixel: u32,
        count: u32,
        sample: u32,
        labels: &mut Vec<usize>,
        timed: &mut dyn FnMut(usize, &mut Vec<usize>),
    ) {
        let wg = self.workgroup_size;
        let rays = 2 * count;
        let push = [sample, 0, first_pixel, rays];
        self.dispatch(cb, &self.k.generate, push, Some(count.div_ceil(wg)), 0);
        timed(GENERATE, labels);
        for bounce in 0..self.bounces {
            self.size_dispatches(cb, [bounce, 0, 0, NO_ENTRY], labels, timed);
            let push = [sample, bounce, first_pixel, rays];
            self.extend_and_shade(cb, push, labels, timed);
        }
        let enqueue = self.k.enqueue.as_ref().expect("bdpt kernels");
        for k in 1..=self.max_depth {
            // push.b = k - 1 picks the queue and shadow-ray counters of this path length.
            let push = [sample, k - 1, first_pixel, count];
            self.dispatch(cb, enqueue, push, Some(count.div_ceil(wg)), 0);
            timed(ENQUEUE, labels);
            // The strategy queues are complete: one dispatch_setup sizes two kinds.
            let counter = |kind: u32| STRATEGY_COUNTERS + STRATEGY_KINDS * (k - 1) + kind;
            for kind in (0..STRATEGY_KINDS).step_by(2) {
                let setup = [counter(kind), 2 + kind, counter(kind + 1), 3 + kind];
                self.size_dispatches(cb, setup, labels, timed);
            }
            for (kind, kernel) in self.k.strategies.iter().enumerate() {
                self.dispatch_queue(cb, kernel, push, 2 + kind as u32);
                timed(STRATEGIES, labels);
            }
            self.size_dispatches(cb, [SHADOW_COUNTERS + k - 1, 1, 0, NO_ENTRY], labels, timed);
            self.dispatch_queue(cb, &self.k.connect, push, 1);
            timed(CONNECT, labels);
        }
        // The splats are in; accumulate only adds the pass's counters to the totals.
        let acc_groups = (COUNTERS as u32).div_ceil(wg);
        self.dispatch(
            cb,
            &self.k.accumulate,
            [sample, 0, first_pixel, 0],
            Some(acc_groups),
            0,
        );
        timed(ACCUMULATE, labels);
    }
}
