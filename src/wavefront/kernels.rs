//! The pipelines a render dispatches: one per stage its schedule runs, built with the prelude of
//! its scene's features (only these are compiled: each costs an LLVM compile on lavapipe).
//!
//! They are compiled before the first pass, in parallel: worker threads run naga and
//! vkCreateComputePipelines, and each pipeline, once made, is dispatched over zero workgroups.
//! Drivers that compile at the first dispatch (lavapipe's LLVM, on its queue thread) then
//! compile it while the workers make the next one, and the render's first pass and its timings
//! hold no compile.

use super::options::{Plan, Schedule};
use super::prelude::{prelude, SceneFeatures, STRATEGY_KINDS};
use crate::gpu::{BindingTable, Gpu, Kernel};
use crate::render::Integrator;
use crate::scene::Scene;
use crate::Result;
use ash::vk;
use rayon::prelude::*;

pub struct Kernels {
    pub generate: Kernel,
    /// The staged schedule's own extend (the wavefront's shade traces its rays).
    pub extend: Option<Kernel>,
    pub shade: Kernel,
    pub connect: Kernel,
    pub accumulate: Kernel,
    /// Where the queue stages take indirect dispatches (not where they claim their items).
    pub dispatch_setup: Option<Kernel>,
    pub megakernel: Option<Kernel>,
    /// The AOVs of each camera sample, where they are asked for.
    pub aov: Option<Kernel>,
    /// bdpt: the strategy evaluation, one pipeline per kind of strategy (bdpt_connect.wgsl).
    pub strategies: Vec<Kernel>,
    /// bdpt: the strategy queues of a path length.
    pub enqueue: Option<Kernel>,
}

/// Which kernel a compiled pipeline becomes.
#[derive(Clone, Copy)]
enum Slot {
    Generate,
    Extend,
    Shade,
    Connect,
    Accumulate,
    DispatchSetup,
    Megakernel,
    Aov,
    Strategy,
    Enqueue,
}

/// One pipeline to compile: its stage and its override constants.
struct Spec {
    slot: Slot,
    stage: &'static str,
    constants: Vec<(&'static str, f64)>,
}

/// The pipelines `plan`'s schedule runs, largest first (they take longest to compile).
fn specs(plan: &Plan) -> Vec<Spec> {
    let wg = ("WORKGROUP_SIZE", plan.workgroup_size as f64);
    let splat_float = ("SPLAT_FLOAT", plan.float_splats as u32 as f64);
    let spec = |slot, stage, constants: &[(&'static str, f64)]| Spec {
        slot,
        stage,
        constants: constants.to_vec(),
    };
    let (generate, shade, connect) = match plan.integrator {
        Integrator::Path => ("generate", "shade", "connect"),
        Integrator::Light => ("light_generate", "light_shade", "light_connect"),
        // bdpt's connections are splats too: light_connect tests and splats them.
        Integrator::Bdpt => ("bdpt_generate", "bdpt_shade", "light_connect"),
    };
    let fused_extend = plan.schedule == Schedule::Wavefront;
    let mut out = vec![spec(
        Slot::Shade,
        shade,
        &[wg, ("EXTEND", f64::from(u8::from(fused_extend)))],
    )];
    if plan.bdpt() {
        for kind in 0..STRATEGY_KINDS {
            out.push(spec(
                Slot::Strategy,
                "bdpt_connect",
                &[wg, splat_float, ("STRATEGY_KIND", kind as f64)],
            ));
        }
    }
    if plan.schedule == Schedule::Megakernel {
        out.push(if plan.light() {
            spec(Slot::Megakernel, "light_megakernel", &[wg, splat_float])
        } else {
            spec(Slot::Megakernel, "megakernel", &[wg])
        });
    }
    if plan.schedule == Schedule::Staged {
        out.push(spec(Slot::Extend, "extend", &[wg]));
    }
    if plan.splats() {
        out.push(spec(Slot::Connect, connect, &[wg, splat_float]));
    } else {
        out.push(spec(Slot::Connect, connect, &[wg]));
    }
    out.push(spec(Slot::Generate, generate, &[wg]));
    if plan.aovs {
        out.push(spec(Slot::Aov, "aov", &[wg]));
    }
    if plan.bdpt() {
        out.push(spec(Slot::Enqueue, "bdpt_enqueue", &[wg]));
    }
    out.push(spec(Slot::Accumulate, "accumulate", &[wg]));
    if plan.claim_groups.is_none() {
        out.push(spec(Slot::DispatchSetup, "dispatch_setup", &[wg]));
    }
    out
}

impl Kernels {
    /// The kernels of `plan`'s schedule for `scene`, whose wide BVH is `wide_depth` levels deep,
    /// compiled (see the module's comment) when this returns.
    pub fn new(
        gpu: &Gpu,
        table: &BindingTable,
        plan: &Plan,
        scene: &Scene,
        wide_depth: u32,
    ) -> Result<Kernels> {
        let pre = prelude(
            wide_depth,
            SceneFeatures::of(scene),
            plan.claim_groups.is_some(),
            plan.film_split_words(),
            plan.ray_query,
        );
        let specs = specs(plan);
        let mut made: Vec<Option<Kernel>> = (0..specs.len()).map(|_| None).collect();
        let mut warm = WarmUp::new(gpu, table);
        let mut first_error = None;
        std::thread::scope(|s| {
            let (tx, rx) = std::sync::mpsc::channel();
            let (specs, pre) = (&specs, &pre);
            s.spawn(move || {
                specs
                    .par_iter()
                    .enumerate()
                    .for_each_with(tx, |tx, (i, spec)| {
                        let constants = &spec.constants;
                        // The receiver takes every result (it keeps the first error).
                        let _ = tx.send((i, Kernel::new(gpu, table, pre, spec.stage, constants)));
                    })
            });
            for (i, kernel) in rx {
                match kernel.and_then(|k| warm.dispatch(&k).map(|()| k)) {
                    Ok(k) => made[i] = Some(k),
                    Err(e) => {
                        first_error.get_or_insert(e);
                    }
                }
            }
        });
        let waited = warm.wait();
        if let Some(e) = first_error {
            return Err(e);
        }
        waited?;
        gpu.save_pipeline_cache();
        let (mut generate, mut extend, mut shade, mut connect) = (None, None, None, None);
        let (mut accumulate, mut dispatch_setup, mut megakernel) = (None, None, None);
        let (mut aov, mut strategies, mut enqueue) = (None, Vec::new(), None);
        for (spec, kernel) in specs.iter().zip(made) {
            let kernel = kernel.expect("every pipeline was made, or an error returned");
            match spec.slot {
                Slot::Generate => generate = Some(kernel),
                Slot::Extend => extend = Some(kernel),
                Slot::Shade => shade = Some(kernel),
                Slot::Connect => connect = Some(kernel),
                Slot::Accumulate => accumulate = Some(kernel),
                Slot::DispatchSetup => dispatch_setup = Some(kernel),
                Slot::Megakernel => megakernel = Some(kernel),
                Slot::Aov => aov = Some(kernel),
                // In the order of their kinds.
                Slot::Strategy => strategies.push(kernel),
                Slot::Enqueue => enqueue = Some(kernel),
            }
        }
        let every_schedule = "every schedule has this stage";
        Ok(Kernels {
            generate: generate.expect(every_schedule),
            extend,
            shade: shade.expect(every_schedule),
            connect: connect.expect(every_schedule),
            accumulate: accumulate.expect(every_schedule),
            dispatch_setup,
            megakernel,
            aov,
            strategies,
            enqueue,
        })
    }
}

/// Zero-workgroup dispatches of new pipelines, each submitted as soon as its pipeline exists.
struct WarmUp<'a> {
    gpu: &'a Gpu,
    table: &'a BindingTable,
    command_buffers: Vec<vk::CommandBuffer>,
}

impl<'a> WarmUp<'a> {
    fn new(gpu: &'a Gpu, table: &'a BindingTable) -> WarmUp<'a> {
        WarmUp {
            gpu,
            table,
            command_buffers: Vec::new(),
        }
    }

    fn dispatch(&mut self, kernel: &Kernel) -> Result<()> {
        let (gpu, device) = (self.gpu, &self.gpu.device);
        let cb = gpu.allocate_command_buffer()?;
        self.command_buffers.push(cb);
        let err = |call: &'static str| {
            move |r| crate::gpu::vk_err(&format!("{call} (compiling {})", kernel.name))(r)
        };
        unsafe {
            device
                .begin_command_buffer(
                    cb,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .map_err(err("vkBeginCommandBuffer"))?;
            device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, kernel.pipeline);
            device.cmd_bind_descriptor_sets(
                cb,
                vk::PipelineBindPoint::COMPUTE,
                self.table.layout,
                0,
                &[self.table.set],
                &[],
            );
            device.cmd_push_constants(
                cb,
                self.table.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                &[0; crate::gpu::pipeline::PUSH_BYTES as usize],
            );
            device.cmd_dispatch(cb, 0, 1, 1);
            device
                .end_command_buffer(cb)
                .map_err(err("vkEndCommandBuffer"))?;
            let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
            device
                .queue_submit2(gpu.queue, &submit, vk::Fence::null())
                .map_err(err("vkQueueSubmit2"))?;
        }
        Ok(())
    }

    /// Waits for every warm-up dispatch (a fence signals after all earlier submissions).
    fn wait(self) -> Result<()> {
        let waited = if self.command_buffers.is_empty() {
            Ok(())
        } else {
            self.gpu.run_once("compiling the kernels", |_| {})
        };
        for cb in self.command_buffers {
            self.gpu.free_command_buffer(cb);
        }
        waited
    }
}
