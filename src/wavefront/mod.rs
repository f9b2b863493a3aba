//! The wavefront on Vulkan: path tracing, light tracing and bdpt as stages with queues between
//! them, and the megakernel that runs the same shared functions as whole paths.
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

#[cfg(feature = "testkit")]
pub mod bvh_check;
pub mod films;
mod kernels;
pub mod layout;
pub mod options;
pub mod prelude;
#[cfg(feature = "testkit")]
pub mod probe;
pub mod ray_query;
mod resources;
mod run;
mod schedule;
pub mod stats;

pub use films::Films;
pub use options::{
    default_wavefront_size, GpuOptions, Queues, Schedule, Splat, Traversal, WORKGROUP_SIZE,
};
pub use prelude::{prelude, SceneFeatures, MAX_BOUNCES};
pub use stats::{GpuStats, Stage, StageStats};

use crate::bvh::Bvh;
use crate::film::adaptive::AdaptiveSums;
use crate::gpu::timing::Timestamps;
use crate::gpu::Gpu;
use crate::render::{RenderJob, Rendered};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::{Error, Result};
use kernels::Kernels;
use layout::SceneData;
use options::Plan;
use prelude::INVALID_COUNTER;
use resources::Resources;
use schedule::Recorder;
use std::time::Instant;

/// Renders with the wavefront path tracer or light tracer; `progress` hears finished samples.
pub fn render(
    gpu: &Gpu,
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderJob,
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
    settings: &RenderJob,
    options: &GpuOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Rendered, GpuStats)> {
    let start = Instant::now();
    let mut wavefront = Wavefront::new(gpu, scene, bvh, settings, options)?;
    let samples = settings.first_sample..settings.first_sample + settings.spp;
    let mut rendered = wavefront.render(samples, progress)?;
    rendered.seconds = start.elapsed().as_secs_f64();
    Ok((rendered, wavefront.finish()?))
}

/// The wavefront set up for one scene and settings: it renders sample ranges one after another
/// (a render in steps: checkpoints, a time limit) without compiling or uploading again.
pub struct Wavefront<'g> {
    gpu: &'g Gpu,
    plan: Plan,
    // Pipelines go before the binding table they use (fields drop in order).
    kernels: Kernels,
    res: Resources,
    timestamps: Timestamps,
    stats: GpuStats,
    totals: run::Totals,
    width: u32,
    height: u32,
    /// The parameters as uploaded (`set_view` rewrites the camera's and the sampler's words).
    params: layout::GpuParams,
}

impl<'g> Wavefront<'g> {
    /// Plans, uploads the scene and compiles the kernels for `settings` (whose sample range
    /// is left to `render`).
    pub fn new(
        gpu: &'g Gpu,
        scene: &Scene,
        bvh: &Bvh,
        settings: &RenderJob,
        options: &GpuOptions,
    ) -> Result<Wavefront<'g>> {
        settings.validate()?;
        let texels: u64 = scene.textures.iter().map(|t| t.texels.len() as u64).sum();
        let texel_limit = layout::TEXEL_IMAGES as u64 * layout::TEXELS_PER_IMAGE;
        if texels > texel_limit {
            return Err(crate::Error::Settings(format!(
                "the scene's textures hold {texels} texels ({} MiB), more than the {} MiB of texels the wavefront binds ({} images of {} MiB)",
                (texels * 4) >> 20,
                (texel_limit * 4) >> 20,
                layout::TEXEL_IMAGES,
                (layout::TEXELS_PER_IMAGE * 4) >> 20
            )));
        }
        if scene.materials.len() > layout::MAX_MATERIALS {
            return Err(crate::Error::Settings(format!(
                "the scene has {} materials, more than the {} the wavefront's bdpt vertices can name",
                scene.materials.len(),
                layout::MAX_MATERIALS
            )));
        }
        let (width, height) = (scene.camera.width, scene.camera.height);
        let plan = Plan::new(gpu, settings, options, width * height)?;

        // The scene, uploaded once; the path state, structure of arrays; the films.
        let mut data = SceneData::new(scene, bvh, plan.max_depth, settings.seed);
        data.params.paths_in_flight = plan.capacity;
        data.set_sampler(&settings.sampler(width, height));
        data.params.adaptive = plan.adaptive_params();
        if let Some(estimator) = plan.merging() {
            let r1 = crate::render::vcm::first_radius(scene, &settings.merging);
            let exponent = (settings.merging.alpha - 1.0) / 2.0;
            data.params.merge = [r1, exponent, plan.pixels as f32, 0.0];
            let (slots, points) = layout::merge_grid_size(plan.pixels, plan.max_depth);
            data.params.merge_grid = [slots, points, estimator.code(), plan.pixels];
        }
        let upload = Instant::now();
        let (res, wide_depth) = Resources::for_scene(gpu, &plan, scene, bvh, &data)?;
        let upload_seconds = upload.elapsed().as_secs_f64();
        let compile = Instant::now();
        let kernels = Kernels::new(gpu, &res.table, &plan, scene, wide_depth)?;
        let compile_seconds = compile.elapsed().as_secs_f64();
        let timestamps = Timestamps::new(gpu, run::MAX_TIMESTAMPS)?;
        let merges = plan.merging().is_some();
        let stats = GpuStats {
            device: gpu.info.name.clone(),
            compile_seconds,
            kernels_on_second_device: kernels.on_second_device,
            upload_seconds,
            traversal: plan.traversal(),
            paths_in_flight: plan.capacity,
            workgroup_size: plan.workgroup_size,
            path_state_bytes: res.path_state_bytes,
            merge_grid_bytes: if merges {
                res.buffer("merge_grid").size
            } else {
                0
            },
            vertex_table_bytes: if merges {
                res.table_bytes("bdpt_vertices")
            } else {
                0
            },
            merge_points_bytes: if merges {
                res.table_bytes("merge_points")
            } else {
                0
            },
            claim_groups: plan.claim_groups,
            ..Default::default()
        };
        let totals = run::Totals::new(plan.max_depth);
        Ok(Wavefront {
            gpu,
            plan,
            kernels,
            res,
            timestamps,
            stats,
            totals,
            width,
            height,
            params: data.params,
        })
    }

    /// Renders samples `samples` of every pixel (one pass each, every tile); the film's sums
    /// are those samples' alone. `progress` hears finished samples.
    pub fn render(
        &mut self,
        samples: std::ops::Range<u32>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Rendered> {
        self.render_pixels(samples, None, progress)
    }

    /// `render` of the pixels `pixels` alone (ascending; None: all), the step of an adaptive
    /// render (a wavefront made for one: `RenderJob::adaptive`).
    pub fn render_pixels(
        &mut self,
        samples: std::ops::Range<u32>,
        pixels: Option<&[u32]>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Rendered> {
        if !self.plan.adaptive && pixels.is_some_and(|p| !p.is_empty()) {
            return Err(Error::Settings(
                "a wavefront renders listed pixels only where it was made adaptive".into(),
            ));
        }
        // Paired tiles (`Plan::paired`) take their pixels from a list: every pixel, unless
        // adaptive sampling gave some.
        let all: Vec<u32>;
        let listed = match pixels {
            Some(p) if self.plan.adaptive => Some(p),
            _ if self.plan.paired => {
                all = (0..self.plan.pixels).collect();
                Some(&all[..])
            }
            _ => None,
        };
        let start = Instant::now();
        let recorder = Recorder {
            gpu: self.gpu,
            table: &self.res.table,
            k: &self.kernels,
            timestamps: &self.timestamps,
            counters: self.res.buffer("counters"),
            live_rays: self.res.buffer("live_rays"),
            dispatch_args: self.res.buffer("dispatch_args"),
            marker: self.res.buffer("stage_marker"),
            merge_grid: self.res.buffer("merge_grid"),
            plan: &self.plan,
        };
        let before = self.totals.clone_counts();
        let spp = samples.end - samples.start;
        run::batches(
            self.gpu,
            &recorder,
            &self.res,
            samples,
            listed,
            &mut self.stats,
            &mut self.totals,
            progress,
        )?;
        let sums = run::read_sums(self.gpu, &self.plan, &self.res, self.width, self.height)?;
        if crate::gpu::validation_errors() > 0 {
            return Err(Error::Vulkan(format!(
                "the validation layer reported {} errors",
                crate::gpu::validation_errors()
            )));
        }
        let step = self.totals.since(&before);
        let rays = self.stats.count_rays(&self.plan, &step.counters);
        let (w, h) = (self.width, self.height);
        let (sums, adaptive) = match listed.filter(|_| self.plan.adaptive) {
            Some(list) => {
                let (sums, a) = AdaptiveSums::from_regions(&sums, w, h, Some(list), spp);
                (sums, Some(a))
            }
            None => (sums, None),
        };
        let rendered_pixels = listed.map_or(self.plan.pixels as u64, |l| l.len() as u64);
        Ok(Rendered {
            film: match &adaptive {
                Some(a) => a.image(&sums),
                None => sums.to_film(spp as u64),
            },
            sums,
            adaptive,
            rays,
            seconds: start.elapsed().as_secs_f64(),
            samples: spp as u64 * rendered_pixels,
            invalid_samples: step.counters[INVALID_COUNTER as usize],
            saturated: step.counters[prelude::SATURATED_COUNTER as usize],
            strategies: crate::render::strategy_counts(&step.strategies, self.plan.max_depth),
        })
    }

    /// The AOV sums of the range `render` rendered last, where the options asked for them.
    pub fn aovs(&self) -> Result<Option<crate::film::part::AovSums>> {
        if !self.plan.aovs {
            return Ok(None);
        }
        run::read_aovs(self.gpu, &self.plan, &self.res, self.width, self.height).map(Some)
    }

    /// The figures of every range rendered.
    pub fn finish(mut self) -> Result<GpuStats> {
        Ok(self.take_stats())
    }

    /// The figures of the ranges rendered since `new` or the last call, keeping the wavefront
    /// for more renders: the compile and the upload count in the first figures only.
    pub fn take_stats(&mut self) -> GpuStats {
        let totals = std::mem::replace(&mut self.totals, run::Totals::new(self.plan.max_depth));
        (self.stats.gpu_seconds, self.stats.stages) = totals.stage_times.finish();
        self.stats.count_rays(&self.plan, &totals.counters);
        let taken = self.stats.clone();
        self.stats = GpuStats {
            compile_seconds: 0.0,
            kernels_on_second_device: 0,
            upload_seconds: 0.0,
            stages: Vec::new(),
            rays_per_bounce: Vec::new(),
            shadow_rays_per_bounce: Vec::new(),
            gpu_seconds: 0.0,
            batch_wall_seconds: 0.0,
            batches: 0,
            ..taken.clone()
        };
        taken
    }

    /// Renders from `camera` (at the wavefront's resolution) with `sampler`'s seed and layout
    /// from now on, without uploading the scene or compiling again: only the parameters'
    /// words for them are written.
    pub fn set_view(&mut self, camera: &crate::scene::Camera, sampler: &Sampler) -> Result<()> {
        if (camera.width, camera.height) != (self.width, self.height) {
            return Err(Error::Settings(format!(
                "the camera renders {}x{}, the wavefront {}x{}",
                camera.width, camera.height, self.width, self.height
            )));
        }
        // The words `SceneData::new` and `SceneData::set_sampler` fill.
        let (c, p) = (camera, &mut self.params);
        p.cam_position = [c.position.x, c.position.y, c.position.z, c.tan_half_fov_y];
        p.cam_right = [c.right.x, c.right.y, c.right.z, c.tan_half_fov_x()];
        p.cam_up = [c.up.x, c.up.y, c.up.z, 0.0];
        p.cam_forward = [c.forward.x, c.forward.y, c.forward.z, 0.0];
        p.seed = sampler.seed;
        p.sampler = [sampler.kind.code(), sampler.log2_budget, 0, 0];
        let size = std::mem::size_of::<layout::GpuParams>() as u64;
        let staging = crate::gpu::Buffer::new(self.gpu, "params (staging)", size, true)?;
        staging.write(&[self.params]);
        let params = self.res.buffer("params");
        self.gpu
            .copy(&staging, params, size, "upload of the camera's parameters")
    }
}
