//! The probe kernel on the device, with the resources of a bdpt render that it borrows.

use super::{
    overrides, IN_ROWS, MAX_DEPTH, OUT_ROWS, PHASE_CASES, PHASE_MIS_SUMS, PHASE_VERTICES, SEED,
    SLOTS,
};
use crate::bvh::Bvh;
use crate::gpu::{Buffer, Gpu, Kernel};
use crate::render::{Integrator, RenderJob};
use crate::scene::Scene;
use crate::wavefront::layout::SceneData;
use crate::wavefront::options::{GpuOptions, Plan, Traversal};
use crate::wavefront::prelude::{prelude, SceneFeatures};
use crate::wavefront::resources::Resources;
use crate::{Error, Result};
use ash::vk;

/// The probe's kernels with the resources of a bdpt render of the scene.
pub(super) struct Device {
    res: Resources,
    /// The phases and every case but bdpt's strategies.
    kernel: Kernel,
    /// The strategies' cases, a kernel per connection (shaders/probe.wgsl's PROBE_CONNECT_*).
    strategy_kernels: Vec<Kernel>,
    workgroup_size: u32,
}

/// The overrides that pick each strategy kernel's connection.
const CONNECTIONS: [&str; 4] = [
    "PROBE_CONNECT_S0",
    "PROBE_CONNECT_T1",
    "PROBE_CONNECT_S1",
    "PROBE_CONNECT_ST",
];

impl Device {
    pub(super) fn new(gpu: &Gpu, scene: &Scene, bvh: &Bvh) -> Result<Device> {
        let settings = RenderJob {
            integrator: Integrator::Bdpt,
            spp: 1,
            max_depth: MAX_DEPTH,
            seed: SEED,
            first_sample: 0,
            ..Default::default()
        };
        let options = GpuOptions {
            wavefront_size: Some(SLOTS),
            traversal: Traversal::Bvh,
            ..Default::default()
        };
        let plan = Plan::new(gpu, &settings, &options, SLOTS)?;
        let mut data = SceneData::new(scene, bvh, MAX_DEPTH, SEED);
        data.params.paths_in_flight = plan.capacity;
        // The plan traces our BVH (Traversal::Bvh): no acceleration structure is built.
        let (res, wide_depth) = Resources::for_scene(gpu, &plan, scene, bvh, &data)?;
        // The glossy and glass code stays in whatever the scene's materials: the probe's own
        // BSDFs need it.
        let features = SceneFeatures {
            glossy: true,
            transmission: true,
            extensions: true,
            ..SceneFeatures::of(scene)
        };
        let pre = prelude(wide_depth, features, false, &plan.films, false);
        let overrides = overrides(plan.workgroup_size);
        let kernel = Kernel::new(gpu, &res.table, &pre, "probe", &overrides)?;
        let strategy_kernels = CONNECTIONS
            .iter()
            .map(|&connection| {
                let mut o = overrides.clone();
                o.push((connection, 1.0));
                Kernel::new(gpu, &res.table, &pre, "probe", &o)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Device {
            res,
            kernel,
            strategy_kernels,
            workgroup_size: plan.workgroup_size,
        })
    }

    /// Uploads `rows` into buffer `name` (an error where they do not fit).
    fn fill(&self, gpu: &Gpu, name: &str, rows: &[[f32; 4]]) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(rows);
        let buffer = self.res.buffer(name);
        if bytes.len() as u64 > buffer.size {
            return Err(Error::Settings(format!(
                "the probe's {} bytes do not fit {name} ({} bytes)",
                bytes.len(),
                buffer.size
            )));
        }
        if bytes.is_empty() {
            return Ok(());
        }
        let staging = Buffer::new(gpu, "probe staging", bytes.len() as u64, true)?;
        staging.write(bytes);
        gpu.copy(&staging, buffer, bytes.len() as u64, "probe upload")
    }

    /// The three phases over `inputs` (IN_ROWS per case) and the vertices of `pairs` pairs:
    /// the cases' output rows.
    pub(super) fn run(
        &self,
        gpu: &Gpu,
        inputs: &[[f32; 4]],
        vertices: &[[f32; 4]],
        pairs: usize,
    ) -> Result<Vec<[f32; 4]>> {
        let cases = inputs.len() / IN_ROWS;
        let out_rows = cases * OUT_ROWS;
        if out_rows as u64 * 16 > self.res.buffer("shadow_value").size {
            return Err(Error::Settings(format!(
                "{cases} probe cases do not fit shadow_value"
            )));
        }
        self.fill(gpu, "shadow_origin", inputs)?;
        self.fill(gpu, "shadow_dir", vertices)?;
        let table = &self.res.table;
        let cases = cases as u32;
        let mut phases = vec![
            (&self.kernel, PHASE_VERTICES, vertices.len() as u32),
            (&self.kernel, PHASE_MIS_SUMS, 2 * pairs as u32),
            (&self.kernel, PHASE_CASES, cases),
        ];
        phases.extend(
            self.strategy_kernels
                .iter()
                .map(|k| (k, PHASE_CASES, cases)),
        );
        // SAFETY: `cb` is recording (run_once begins it, then submits and waits); the table's
        // layout and set and the kernels' pipelines live as long as `self`, past that wait; the
        // push constants are the 16 bytes the layout declares, and a barrier separates phases.
        gpu.run_once("running the shader probe", |cb| unsafe {
            let d = &gpu.device;
            let compute = vk::PipelineBindPoint::COMPUTE;
            d.cmd_bind_descriptor_sets(cb, compute, table.layout, 0, &[table.set], &[]);
            for (kernel, phase, count) in phases {
                d.cmd_bind_pipeline(cb, compute, kernel.pipeline);
                let push = [phase, 0, 0, count];
                let stages = vk::ShaderStageFlags::COMPUTE;
                d.cmd_push_constants(cb, table.layout, stages, 0, bytemuck::cast_slice(&push));
                d.cmd_dispatch(cb, count.div_ceil(self.workgroup_size), 1, 1);
                gpu.barrier(cb);
            }
        })?;
        if crate::gpu::validation_errors() > 0 {
            return Err(Error::Vulkan(format!(
                "the validation layer reported {} errors",
                crate::gpu::validation_errors()
            )));
        }
        self.res.buffer("shadow_value").download(gpu, out_rows)
    }
}
