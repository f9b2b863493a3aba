//! The GPU's traversal on its own (our 4-wide BVH or the device's ray queries): random rays
//! through it (shaders/bvh_test.wgsl), so that a test can hold its hits to the CPU BVH's, and
//! given rays in a given order (shaders/bvh_order.wgsl), so that a bench can time the order.

use super::layout::{self, SceneData};
use super::options::{GpuOptions, Plan, Traversal};
use super::prelude::{prelude, SceneFeatures};
use super::resources::Resources;
use crate::bvh::Bvh;
use crate::gpu::{Buffer, Gpu, Kernel};
use crate::render::{Integrator, RenderJob};
use crate::scene::Scene;
use crate::Result;
use ash::vk;

/// One random ray and what the GPU found along it.
#[derive(Clone, Copy, Debug)]
pub struct TracedRay {
    /// Where the ray starts (world space).
    pub origin: glam::Vec3,
    /// Its unit direction (world space).
    pub dir: glam::Vec3,
    /// The closest hit: distance, barycentrics and scene triangle; `None` for a miss.
    pub hit: Option<(f32, f32, f32, u32)>,
    /// any_hit found a surface before half the closest hit's distance (false on a miss).
    pub any_before_half: bool,
    /// any_hit found a surface before 1.001 × the closest hit's distance (false on a miss).
    pub any_before_end: bool,
}

/// One of the check's kernels with a scene's tables and `slots` rays' worth of buffers.
struct Check {
    res: Resources,
    kernel: Kernel,
    workgroup_size: u32,
}

impl Check {
    fn new(
        gpu: &Gpu,
        scene: &Scene,
        bvh: &Bvh,
        slots: u32,
        seed: u32,
        traversal: Traversal,
        // The stage and its override constants (beside WORKGROUP_SIZE).
        (stage, constants): (&'static str, &[(&'static str, f64)]),
    ) -> Result<Check> {
        let settings = RenderJob {
            integrator: Integrator::Path,
            spp: 1,
            max_depth: 1,
            seed,
            first_sample: 0,
            ..Default::default()
        };
        let options = GpuOptions {
            wavefront_size: Some(slots),
            traversal,
            ..Default::default()
        };
        // One path slot per ray: the plan of a render with `slots` pixels.
        let plan = Plan::new(gpu, &settings, &options, slots.max(1))?;
        let mut data = SceneData::new(scene, bvh, 1, seed);
        let bounds = scene.bounds();
        let c = bounds.center();
        data.params.scene_sphere = [c.x, c.y, c.z, 0.5 * bounds.extent().length()];
        let (res, wide_depth) = Resources::for_scene(gpu, &plan, scene, bvh, &data)?;
        let features = SceneFeatures::of(scene);
        let pre = prelude(wide_depth, features, false, &plan.films, plan.ray_query);
        let wg = ("WORKGROUP_SIZE", plan.workgroup_size as f64);
        let constants: Vec<_> = std::iter::once(wg)
            .chain(constants.iter().copied())
            .collect();
        let kernel = Kernel::new(gpu, &res.table, &pre, stage, &constants)?;
        Ok(Check {
            res,
            kernel,
            workgroup_size: plan.workgroup_size,
        })
    }

    /// `passes` dispatches of the kernel over `count` items, one after the other, and a wait.
    fn run(&self, gpu: &Gpu, count: u32, passes: u32, what: &str) -> Result<()> {
        let table = &self.res.table;
        // SAFETY: `cb` is recording (run_once begins it and submits it after); the table's
        // layout and set and the kernel's pipeline live as long as `self`, which outlives the
        // wait run_once ends with; the push constants are the 16 bytes the layout declares.
        gpu.run_once(what, |cb| unsafe {
            let d = &gpu.device;
            let compute = vk::PipelineBindPoint::COMPUTE;
            d.cmd_bind_descriptor_sets(cb, compute, table.layout, 0, &[table.set], &[]);
            d.cmd_bind_pipeline(cb, compute, self.kernel.pipeline);
            let push = [0u32, 0, 0, count];
            let stages = vk::ShaderStageFlags::COMPUTE;
            d.cmd_push_constants(cb, table.layout, stages, 0, bytemuck::cast_slice(&push));
            for _ in 0..passes {
                d.cmd_dispatch(cb, count.div_ceil(self.workgroup_size), 1, 1);
                gpu.barrier(cb);
            }
        })
    }
}

/// Traces `count` random rays (from `seed`) that start inside the scene's bounding sphere, with
/// `traversal`.
pub fn trace_random_rays(
    gpu: &Gpu,
    scene: &Scene,
    bvh: &Bvh,
    count: u32,
    seed: u32,
    traversal: Traversal,
) -> Result<Vec<TracedRay>> {
    let check = Check::new(gpu, scene, bvh, count, seed, traversal, ("bvh_test", &[]))?;
    check.run(gpu, count, 1, "tracing the test rays")?;
    let res = &check.res;
    let n = count as usize;
    let origins: Vec<[f32; 4]> = res.buffer("ray_origin").download(gpu, n)?;
    let dirs: Vec<[f32; 4]> = res.buffer("ray_dir").download(gpu, n)?;
    let hits: Vec<[f32; 4]> = res.buffer("hits").download(gpu, n)?;
    let any: Vec<[f32; 4]> = res.buffer("shadow_value").download(gpu, n)?;
    Ok((0..n)
        .map(|i| {
            let triangle = hits[i][3].to_bits();
            TracedRay {
                origin: glam::Vec4::from(origins[i]).truncate(),
                dir: glam::Vec4::from(dirs[i]).truncate(),
                hit: (triangle != layout::MISS)
                    .then_some((hits[i][0], hits[i][1], hits[i][2], triangle)),
                any_before_half: any[i][0] != 0.0,
                any_before_end: any[i][1] != 0.0,
            }
        })
        .collect())
}

/// Rays to trace in a given order: slots `queue` (in that order) of `origins` and `dirs`.
pub struct OrderedRays<'a> {
    /// Per slot, the ray's origin in xyz (w unused).
    pub origins: &'a [[f32; 4]],
    /// Per slot, the ray's direction in xyz (w unused).
    pub dirs: &'a [[f32; 4]],
    /// The slots to trace, in the order given.
    pub queue: &'a [u32],
}

impl OrderedRays<'_> {
    /// bvh_order over these rays (our BVH), with `constants`, the rays uploaded.
    fn check(
        &self,
        gpu: &Gpu,
        scene: &Scene,
        bvh: &Bvh,
        constants: &[(&'static str, f64)],
    ) -> Result<Check> {
        let slots = self.origins.len() as u32;
        let check = Check::new(
            gpu,
            scene,
            bvh,
            slots,
            0,
            Traversal::Bvh,
            ("bvh_order", constants),
        )?;
        let fill = |name: &str, bytes: &[u8]| -> Result<()> {
            let staging = Buffer::new(gpu, "ray staging", bytes.len() as u64, true)?;
            staging.write(bytes);
            gpu.copy(
                &staging,
                check.res.buffer(name),
                bytes.len() as u64,
                "ray upload",
            )
        };
        fill("ray_origin", bytemuck::cast_slice(self.origins))?;
        fill("ray_dir", bytemuck::cast_slice(self.dirs))?;
        fill("ray_queue", bytemuck::cast_slice(self.queue))?;
        Ok(check)
    }

    /// Seconds per pass of closest-hit traversal over the rays, after one pass that compiles;
    /// `passes` passes in one submission.
    pub fn time(&self, gpu: &Gpu, scene: &Scene, bvh: &Bvh, passes: u32) -> Result<f64> {
        let check = self.check(gpu, scene, bvh, &[])?;
        let count = self.queue.len() as u32;
        check.run(gpu, count, 1, "tracing the ordered rays")?;
        let t = std::time::Instant::now();
        check.run(gpu, count, passes, "tracing the ordered rays")?;
        Ok(t.elapsed().as_secs_f64() / passes.max(1) as f64)
    }

    /// How many iterations closest_hit's loop took for each ray, in the queue's order.
    pub fn iterations(&self, gpu: &Gpu, scene: &Scene, bvh: &Bvh) -> Result<Vec<u32>> {
        let check = self.check(gpu, scene, bvh, &[("COUNT_ITERATIONS", 1.0)])?;
        check.run(
            gpu,
            self.queue.len() as u32,
            1,
            "counting traversal iterations",
        )?;
        let counts: Vec<[f32; 4]> = check
            .res
            .buffer("shadow_value")
            .download(gpu, self.origins.len())?;
        Ok(self
            .queue
            .iter()
            .map(|&s| counts[s as usize][0] as u32)
            .collect())
    }
}
