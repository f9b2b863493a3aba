//! The pipelines a render dispatches: one per stage its schedule runs, built with the prelude of
//! its scene's features (only these are compiled: each costs an LLVM compile on lavapipe).

use super::options::{Plan, Schedule};
use super::prelude::{prelude, SceneFeatures, STRATEGY_KINDS};
use crate::gpu::{BindingTable, Gpu, Kernel};
use crate::render::Integrator;
use crate::scene::Scene;
use crate::Result;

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

impl Kernels {
    /// The kernels of `plan`'s schedule for `scene`, whose wide BVH is `wide_depth` levels deep.
    pub fn new(
        gpu: &Gpu,
        table: &BindingTable,
        plan: &Plan,
        scene: &Scene,
        wide_depth: u32,
    ) -> Result<Kernels> {
        let workgroup_size = plan.workgroup_size;
        let float_splats = plan.float_splats;
        let (splats, bdpt, light) = (plan.splats(), plan.bdpt(), plan.light());
        let megakernel = plan.schedule == Schedule::Megakernel;
        let fused_extend = plan.schedule == Schedule::Wavefront;
        let wg = [("WORKGROUP_SIZE", workgroup_size as f64)];
        let pre = prelude(
            wide_depth,
            SceneFeatures::of(scene),
            plan.claim_groups.is_some(),
        );
        let kernel = |name| Kernel::new(gpu, table, &pre, name, &wg);
        let splat_mode = [
            ("WORKGROUP_SIZE", workgroup_size as f64),
            ("SPLAT_FLOAT", float_splats as u32 as f64),
        ];
        let (generate, shade, connect) = match plan.integrator {
            Integrator::Path => ("generate", "shade", "connect"),
            Integrator::Light => ("light_generate", "light_shade", "light_connect"),
            // bdpt's connections are splats too: light_connect tests and splats them.
            Integrator::Bdpt => ("bdpt_generate", "bdpt_shade", "light_connect"),
        };
        Ok(Kernels {
            generate: kernel(generate)?,
            extend: if plan.schedule == Schedule::Staged {
                Some(kernel("extend")?)
            } else {
                None
            },
            shade: Kernel::new(
                gpu,
                table,
                &pre,
                shade,
                &[
                    ("WORKGROUP_SIZE", workgroup_size as f64),
                    ("EXTEND", f64::from(u8::from(fused_extend))),
                ],
            )?,
            connect: if splats {
                Kernel::new(gpu, table, &pre, connect, &splat_mode)?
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
                        Kernel::new(gpu, table, &pre, "bdpt_connect", &constants)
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
            aov: if plan.aovs {
                Some(kernel("aov")?)
            } else {
                None
            },
            dispatch_setup: if plan.claim_groups.is_some() {
                None
            } else {
                Some(kernel("dispatch_setup")?)
            },
            megakernel: match (megakernel, light) {
                (false, _) => None,
                (true, false) => Some(kernel("megakernel")?),
                (true, true) => Some(Kernel::new(
                    gpu,
                    table,
                    &pre,
                    "light_megakernel",
                    &splat_mode,
                )?),
            },
        })
    }
}
