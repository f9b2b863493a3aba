//! The choices a wavefront render takes, and what they and the device make of it (`Plan`).

use super::films::{Films, AOV_PIXEL_BYTES, FILM_PIXEL_BYTES};
use super::layout;
use super::prelude::{MAX_BOUNCES, STRATEGY_SLOT_BITS};
use crate::gpu::{table, DeviceKind, Gpu};
use crate::render::{Integrator, RenderJob};
use crate::{Error, Result};
use serde::Serialize;

/// Threads per workgroup of every stage by default (the WGSL `WORKGROUP_SIZE` override).
pub const WORKGROUP_SIZE: u32 = 64;
/// Workgroups of each queue stage's dispatch where the stages claim their items: as many as
/// the driver's profile says (`Profile::claiming_groups`), each of which claims chunks of the
/// queue until none are left. None: an indirect dispatch, one invocation per item.
fn claim_groups(gpu: &Gpu, queues: Queues) -> Result<Option<u32>> {
    let groups = gpu.profile().claiming_groups();
    let possible = groups.is_some() && gpu.info.subgroup_reductions;
    match queues {
        Queues::Indirect => return Ok(None),
        Queues::Auto if !possible => return Ok(None),
        Queues::Claimed if !possible => {
            return Err(Error::Settings(format!(
                "--queues claimed needs a CPU Vulkan device (lavapipe) with subgroup reductions \
                 in compute shaders; {} is a {} device{}",
                gpu.info.name,
                gpu.info.kind,
                if gpu.info.subgroup_reductions {
                    ""
                } else {
                    " without them"
                }
            )))
        }
        _ => {}
    }
    Ok(groups)
}

/// The most bdpt paths in flight whose subpath vertices fit one table (a 2D image), whose MIS
/// sums (4 bytes a vertex) fit one storage buffer and whose strategy queues (up to max_depth + 1
/// entries per path and path length) fit one dispatch.
fn bdpt_max_paths(gpu: &Gpu, max_depth: u32, workgroup_size: u32) -> u32 {
    let vertices = 2 * (max_depth as u64 + 1);
    let table_rows = table::WIDTH as u64 * gpu.limits.max_image_dimension2_d as u64;
    let by_table = table_rows / (vertices * layout::BDPT_VERTEX_BYTES as u64 / 16);
    let by_memory = by_table.min(gpu.limits.max_storage_buffer_range as u64 / (vertices * 4));
    let by_groups = gpu.limits.max_compute_work_group_count[0] as u64 * workgroup_size as u64
        / (max_depth as u64 + 1);
    by_memory.min(by_groups).clamp(1, 1 << STRATEGY_SLOT_BITS) as u32
}

/// Vertex merging on the wavefront: one light subpath per pixel in an iteration, whose light
/// vertices (the grid's points) and hashed grid must fit the device.
fn check_merging(gpu: &Gpu, settings: &RenderJob, pixels: u32, max_depth: u32) -> Result<()> {
    let name = settings.integrator.name();
    if let Some(n) = settings.merging.light_paths.filter(|&n| n != pixels) {
        return Err(Error::Settings(format!(
            "--light-paths {n}: {name} on the wavefront traces one light path per pixel \
             ({pixels}); use --backend cpu for other counts"
        )));
    }
    let points = pixels as u64 * max_depth.saturating_sub(1).max(1) as u64;
    let grid_bytes = 2 * (points.next_power_of_two() + points) * 4;
    let range = gpu.limits.max_storage_buffer_range as u64;
    let table_rows = table::WIDTH as u64 * gpu.limits.max_image_dimension2_d as u64;
    let point_rows = points * layout::MERGE_POINT_BYTES as u64 / 16;
    if grid_bytes > range || point_rows > table_rows || points > u32::MAX as u64 / 2 {
        return Err(Error::Settings(format!(
            "{name} on the wavefront keeps {points} light vertices an iteration ({pixels} \
             light paths of up to {} vertices that can merge): their grid needs {grid_bytes} \
             bytes of one storage buffer (the device's maxStorageBufferRange is {range}) and \
             their table {point_rows} rows (it holds {table_rows}): render a smaller image, a \
             lower --max-depth, or with --backend cpu",
            max_depth.saturating_sub(1).max(1)
        )));
    }
    Ok(())
}

/// Paths in flight for a device when the user does not say: enough to fill it.
pub fn default_wavefront_size(gpu: &Gpu, pixels: u32) -> u32 {
    let per_device = if gpu.info.kind == DeviceKind::Cpu {
        1 << 16
    } else {
        1 << 20
    };
    per_device.min(pixels)
}

/// How light-tracing splats accumulate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Splat {
    /// 32.32 fixed point in u32 word pairs: exact and bit-identical from run to run.
    #[default]
    Fixed,
    /// f32 added by compare-and-swap: the order of the adds changes the low bits.
    Float,
}

/// How the GPU runs the paths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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

/// How the GPU finds where rays hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Traversal {
    /// Ray queries on GPUs that have them (their ray-tracing units traverse), our BVH
    /// elsewhere and on CPU devices: lavapipe's ray queries measured 2.5-23x slower than our
    /// BVH (BENCHMARKS.md).
    #[default]
    Auto,
    /// Our 4-wide BVH in storage images (shared/traverse_bvh.wgsl), as the CPU reference's.
    Bvh,
    /// Ray queries through an acceleration structure that the device builds from our triangles
    /// (VK_KHR_ray_query; shared/traverse_ray_query.wgsl).
    RayQuery,
}

/// Choices that only the GPU backend has.
#[derive(Clone, Copy, Debug, Default)]
pub struct GpuOptions {
    /// Paths in flight (default: chosen from the device).
    pub wavefront_size: Option<u32>,
    /// How light-tracing and bdpt splats accumulate.
    pub splat: Splat,
    /// How the GPU runs the paths.
    pub schedule: Schedule,
    /// How the queue stages share out their items.
    pub queues: Queues,
    /// Threads per workgroup (default `WORKGROUP_SIZE`).
    pub workgroup_size: Option<u32>,
    /// Also sum the AOVs of every camera sample (aov.wgsl).
    pub aovs: bool,
    /// Pixels in each of the films' buffers at most (default: what one storage buffer holds
    /// on the device); smaller splits a smaller film over more buffers, so that tests can
    /// check the split (`films::Films`).
    pub film_buffer_pixels: Option<u32>,
    /// How the GPU finds where rays hit.
    pub traversal: Traversal,
}

/// What the settings, the options and the device make of a render: its sizes and its schedule.
#[derive(Clone, Copy, Debug)]
pub struct Plan {
    /// The integrator the render runs.
    pub integrator: Integrator,
    /// The schedule the render runs.
    pub schedule: Schedule,
    /// Splats add f32 by compare-and-swap (`Splat::Float`) rather than fixed point.
    pub float_splats: bool,
    /// The render sums the AOVs too.
    pub aovs: bool,
    /// Threads per workgroup of every stage.
    pub workgroup_size: u32,
    /// Path slots per tile.
    pub capacity: u32,
    /// Segments, cut at MAX_BOUNCES (the counters have that many).
    pub max_depth: u32,
    /// Extension rays per pass: camera paths extend once per segment; light paths once less,
    /// since the camera connection makes the last segment (bdpt: both subpaths in the same
    /// bounces).
    pub bounces: u32,
    /// Workgroups of each queue stage where the stages claim their items (`claim_groups`).
    pub claim_groups: Option<u32>,
    /// Pixels of the image.
    pub pixels: u32,
    /// Adaptive sampling: the film holds the even and odd samples apart (`regions`).
    pub adaptive: bool,
    /// The tiles are (pixel, sample) pairs from a list (`pixel_list`): adaptive sampling's, or
    /// every pixel's where the image is smaller than the wavefront (see `Plan::new`).
    pub paired: bool,
    /// Films of the image the film holds: `film::adaptive::regions` where adaptive, else 1.
    pub regions: u32,
    /// How the film and the AOV film are split over storage buffers (lavapipe's 128 MiB hold
    /// 5.6 M film pixels each).
    pub films: Films,
    /// Rays go through the device's acceleration structure (`Traversal::RayQuery`).
    pub ray_query: bool,
}

/// Whether `traversal` means ray queries on `gpu`; an error where it asks for them and the
/// device has none.
fn ray_query(gpu: &Gpu, traversal: Traversal) -> Result<bool> {
    match traversal {
        Traversal::Auto => Ok(gpu.info.ray_query && gpu.info.kind != DeviceKind::Cpu),
        Traversal::Bvh => Ok(false),
        Traversal::RayQuery if gpu.info.ray_query => Ok(true),
        Traversal::RayQuery => Err(Error::Settings(format!(
            "--traversal ray-query needs VK_KHR_ray_query and VK_KHR_acceleration_structure \
             with buffer device addresses; device {} lacks them (use --traversal bvh)",
            gpu.info.name
        ))),
    }
}

/// The films of an image of `pixels` pixels on `gpu`, each split over as many storage buffers
/// of at most maxStorageBufferRange (or `options.film_buffer_pixels` pixels) as it needs; an
/// error where they and the other bindings need more storage buffers than the device binds.
fn films(gpu: &Gpu, options: &GpuOptions, pixels: u32, regions: u32) -> Result<Films> {
    let range = gpu.limits.max_storage_buffer_range as u64;
    let films = Films::with_regions(
        pixels,
        regions,
        range,
        options.film_buffer_pixels,
        options.aovs,
    )?;
    let limit = crate::gpu::pipeline::storage_buffer_limit(gpu);
    let others = super::resources::storage_buffers_besides_films();
    if !films.named() || others + films.buffers() > limit {
        let aovs = if options.aovs {
            format!(
                ", and the AOVs {} more, {} bytes a pixel (without --aov the image may be \
                 larger)",
                films.aov.buffers(),
                AOV_PIXEL_BYTES
            )
        } else {
            String::new()
        };
        return Err(Error::Settings(format!(
            "the image has {pixels} pixels; its film needs {} storage buffers of at most \
             {} pixels each (maxStorageBufferRange is {range} bytes, a pixel \
             {FILM_PIXEL_BYTES}){aovs}; with the wavefront's other {others} that is more than \
             the {limit} storage buffers the device binds to a stage: render a smaller image, \
             or with --backend cpu",
            films.film.buffers(),
            films.film.buffer_pixels,
        )));
    }
    Ok(films)
}

impl Plan {
    /// The plan for a render of `pixels` pixels with `settings` and `options` on `gpu`; an
    /// error where the device cannot run it (limits, missing features, bdpt as a megakernel).
    pub fn new(gpu: &Gpu, settings: &RenderJob, options: &GpuOptions, pixels: u32) -> Result<Plan> {
        let workgroup_size = options.workgroup_size.unwrap_or(WORKGROUP_SIZE);
        if workgroup_size == 0 || workgroup_size > gpu.limits.max_compute_work_group_invocations {
            return Err(Error::Settings(format!(
                "workgroup size {workgroup_size} is outside 1..={} for this device",
                gpu.limits.max_compute_work_group_invocations
            )));
        }
        let max_depth = settings.max_depth.min(MAX_BOUNCES);
        let merges = settings.integrator.merges();
        let light = settings.integrator == Integrator::Light;
        // An image of fewer pixels than the device's wavefront would leave most path slots
        // empty in a pass of one sample a pixel, and lavapipe's cost per dispatch is the same
        // for a small pass as for a full one: such a render fills the wavefront with (pixel,
        // sample) pairs, several samples of each pixel (the same sums: the film's are exact).
        // An adaptive render's steps are such pairs already, and take the same wavefront.
        // Light tracing's light paths are (index, sample) pairs alike. Where the passes are
        // those of the other schedules, of merges or of the AOVs, it renders pixel by pixel.
        let per_device = default_wavefront_size(gpu, u32::MAX);
        let small = pixels < per_device
            && !merges
            && options.wavefront_size.is_none()
            && options.schedule == Schedule::Wavefront
            && !options.aovs;
        // Vertex merging's tile is the whole image where the device holds it, so that its
        // light subpaths are traced once; a larger image runs in tiles of the usual size, and
        // each iteration traces its light subpaths twice (schedule::bdpt).
        let default_size = match merges {
            true => pixels,
            false if small => per_device,
            false => default_wavefront_size(gpu, pixels),
        };
        let mut capacity = options
            .wavefront_size
            .unwrap_or(default_size)
            .clamp(1, if small { per_device } else { pixels });
        let bdpt = settings.integrator == Integrator::Bdpt || merges;
        if bdpt && options.wavefront_size.is_none() {
            capacity = capacity.min(bdpt_max_paths(gpu, max_depth, workgroup_size));
            if merges && capacity < pixels {
                capacity = capacity.min(default_wavefront_size(gpu, pixels));
            }
        }
        if merges {
            check_merging(gpu, settings, pixels, max_depth)?;
        }
        if capacity.div_ceil(workgroup_size) > gpu.limits.max_compute_work_group_count[0] {
            return Err(Error::Settings(format!(
                "--wavefront-size {capacity} needs more workgroups than the device's limit of {}",
                gpu.limits.max_compute_work_group_count[0]
            )));
        }
        if options.schedule == Schedule::Megakernel && bdpt {
            return Err(Error::Settings(format!(
                "{} runs as a wavefront only (--kernel wavefront)",
                settings.integrator.name()
            )));
        }
        let regions = settings
            .adaptive
            .map_or(1, |_| crate::film::adaptive::regions(bdpt));
        let films = films(gpu, options, pixels, regions)?;
        Ok(Plan {
            integrator: settings.integrator,
            schedule: options.schedule,
            float_splats: options.splat == Splat::Float,
            aovs: options.aovs,
            workgroup_size,
            capacity,
            max_depth,
            bounces: if light { max_depth - 1 } else { max_depth },
            claim_groups: claim_groups(gpu, options.queues)?,
            pixels,
            adaptive: settings.adaptive.is_some(),
            paired: settings.adaptive.is_some() || small,
            regions,
            films,
            ray_query: ray_query(gpu, options.traversal)?,
        })
    }

    /// How the render's rays find their hits: `Traversal::Bvh` or `Traversal::RayQuery`, as
    /// `ray_query` says (never `Auto`).
    pub fn traversal(&self) -> Traversal {
        if self.ray_query {
            Traversal::RayQuery
        } else {
            Traversal::Bvh
        }
    }

    /// Whether the render is light tracing.
    pub fn light(&self) -> bool {
        self.integrator == Integrator::Light
    }

    /// Whether the render runs bdpt's subpaths and strategies: bdpt, and vertex merging
    /// (which adds its merges to them).
    pub fn bdpt(&self) -> bool {
        self.integrator == Integrator::Bdpt || self.integrator.merges()
    }

    /// The estimator of a vertex-merging render (None for the others).
    pub fn merging(&self) -> Option<crate::reference::vcm::Estimator> {
        crate::reference::vcm::Estimator::of(self.integrator)
    }

    /// `Params::adaptive` (shared/tile.wgsl): the strides between the film's regions, and
    /// whether tiles list their pixels.
    pub fn adaptive_params(&self) -> [u32; 4] {
        if !self.paired {
            return [0; 4];
        }
        if !self.adaptive {
            return [0, 0, 1, 0];
        }
        let light = if self.regions > 2 { 2 * self.pixels } else { 0 };
        [self.pixels, light, 1, 0]
    }

    /// Light tracing and bdpt splat every contribution; path tracing owns a film entry per pixel.
    pub fn splats(&self) -> bool {
        self.light() || self.bdpt()
    }
}
