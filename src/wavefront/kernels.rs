//! The pipelines a render dispatches: one per stage its schedule runs, built with the prelude of
//! its scene's features (only these are compiled: each costs an LLVM compile on lavapipe).
//!
//! They are compiled before the first pass, in parallel: worker threads run naga and
//! vkCreateComputePipelines, and each pipeline, once made, is dispatched over zero workgroups.
//! Drivers that compile at the first dispatch (lavapipe's LLVM, on its queue thread) then
//! compile it while the workers make the next one, and the render's first pass and its timings
//! hold no compile. On lavapipe a second device compiles a share of the kernels that Mesa's
//! cache does not hold yet, on a queue thread of its own (gpu::driver::compile_helper).

use super::options::{Plan, Schedule};
use super::prelude::{prelude, SceneFeatures, STRATEGY_KINDS};

/// bdpt_connect's kernels, in the order of their kinds (shared/strategy.wgsl).
const STRATEGY_STAGES: [&str; STRATEGY_KINDS as usize] = [
    "bdpt_connect_s0",
    "bdpt_connect_t1",
    "bdpt_connect_s1",
    "bdpt_connect_st",
];
/// Vertex merging's kernels, in the order a pass runs them (shared/merge.wgsl).
const MERGE_STAGES: [&str; 5] = [
    "merge_store",
    "merge_grid_count",
    "merge_grid_scan",
    "merge_grid_scatter",
    "merge_gather",
];
/// Vertex merging's kernels, by their place in MERGE_STAGES.
#[derive(Clone, Copy)]
pub enum MergeKernel {
    Store,
    Count,
    Scan,
    Scatter,
    Gather,
}
use crate::gpu::driver::compile_helper::{self, CompiledList};
use crate::gpu::{BindingTable, Gpu, Kernel, WarmUp};
use crate::render::Integrator;
use crate::scene::Scene;
use crate::Result;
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
    /// bdpt: the strategy evaluation, one pipeline per kind of strategy (shared/strategy.wgsl).
    pub strategies: Vec<Kernel>,
    /// bdpt: the strategy queues of a path length.
    pub enqueue: Option<Kernel>,
    /// Vertex merging: the light vertices stored, the grid's counts, their prefix sums, the
    /// sorted points, the merges (`MERGE_STAGES`, `Kernels::merge`).
    pub merges: Vec<Kernel>,
    /// How many were compiled on a second device (compile_helper).
    pub on_second_device: u32,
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
    Merge,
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
        // bdpt's connections are splats too: light_connect tests and splats them; vertex
        // merging runs bdpt's subpaths and strategies, and its merges besides.
        Integrator::Bdpt | Integrator::Vcm | Integrator::Bpm | Integrator::Ppm => {
            ("bdpt_generate", "bdpt_shade", "light_connect")
        }
    };
    let fused_extend = plan.schedule == Schedule::Wavefront;
    let mut out = vec![spec(
        Slot::Shade,
        shade,
        &[wg, ("EXTEND", f64::from(u8::from(fused_extend)))],
    )];
    if plan.bdpt() {
        for stage in STRATEGY_STAGES {
            out.push(spec(Slot::Strategy, stage, &[wg, splat_float]));
        }
    }
    if plan.schedule == Schedule::Megakernel {
        let megakernel = if plan.light() {
            "light_megakernel"
        } else {
            "megakernel"
        };
        out.push(spec(Slot::Megakernel, megakernel, &[wg, splat_float]));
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
    if plan.merging().is_some() {
        // Only the gather splats.
        for stage in MERGE_STAGES {
            let splats = stage == "merge_gather";
            let constants: &[_] = if splats { &[wg, splat_float] } else { &[wg] };
            out.push(spec(Slot::Merge, stage, constants));
        }
    }
    // Path tracing's accumulate splats its paths' radiance (and so does its megakernel).
    out.push(spec(Slot::Accumulate, "accumulate", &[wg, splat_float]));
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
            &plan.films,
            plan.ray_query,
        );
        let specs = specs(plan);
        let list = compile_helper::available(gpu).then(CompiledList::open);
        let shares = Shares::of(gpu, list.as_ref(), &pre, &specs)?;
        let job = Job {
            gpu,
            table,
            pre: &pre,
            specs: &specs,
            spirv: &shares.spirv,
        };
        let (made, on_second_device) = job.make_all(&shares.second)?;
        if let Some(list) = &list {
            list.record(&shares.new_keys);
        }
        gpu.save_pipeline_cache();
        Ok(Kernels::of_slots(&specs, made, on_second_device))
    }

    /// Vertex merging's kernel `k` (a merging plan has them all).
    pub fn merge(&self, k: MergeKernel) -> &Kernel {
        &self.merges[k as usize]
    }

    /// The pipelines `made` of `specs` (each spec's, in order), in the slots of their specs.
    fn of_slots(specs: &[Spec], made: Vec<Option<Kernel>>, on_second_device: u32) -> Kernels {
        let (mut generate, mut extend, mut shade, mut connect) = (None, None, None, None);
        let (mut accumulate, mut dispatch_setup, mut megakernel) = (None, None, None);
        let (mut aov, mut strategies, mut enqueue) = (None, Vec::new(), None);
        let mut merges = Vec::new();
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
                // In the order of MERGE_STAGES.
                Slot::Merge => merges.push(kernel),
            }
        }
        let every_schedule = "every schedule has this stage";
        Kernels {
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
            merges,
            on_second_device,
        }
    }
}

/// How the pipelines are shared out between this device and a second one (compile_helper).
/// With a second device to compile on, every kernel's SPIR-V comes first: its key says whether
/// Mesa's cache has it, and its size what it costs to compile.
struct Shares {
    /// Each spec's SPIR-V where it was compiled beforehand (none without a second device).
    spirv: Vec<Option<Vec<u32>>>,
    /// The specs the second device compiles, into Mesa's cache.
    second: Vec<usize>,
    /// The keys of the kernels Mesa's cache did not hold, to record once they are compiled.
    new_keys: Vec<String>,
}

impl Shares {
    /// The shares of `specs` (with prelude `pre`), where `list` (the kernels Mesa's cache holds)
    /// is open because a second device can compile.
    fn of(gpu: &Gpu, list: Option<&CompiledList>, pre: &str, specs: &[Spec]) -> Result<Shares> {
        let n = specs.len();
        let Some(list) = list else {
            return Ok(Shares {
                spirv: vec![None; n],
                second: Vec::new(),
                new_keys: Vec::new(),
            });
        };
        let compiled = specs
            .par_iter()
            .map(|s| Kernel::spirv(gpu, pre, s.stage, &s.constants))
            .collect::<Result<Vec<_>>>()?;
        let keys: Vec<String> = compiled
            .iter()
            .map(|(spv, _)| CompiledList::key(gpu, spv))
            .collect();
        let uncached: Vec<usize> = (0..n).filter(|&i| !list.contains(&keys[i])).collect();
        let mut second = Vec::new();
        if uncached.len() > 1 {
            let costs: Vec<usize> = uncached.iter().map(|&i| compiled[i].1).collect();
            second = compile_helper::second_share(&costs)
                .into_iter()
                .map(|k| uncached[k])
                .collect();
        }
        Ok(Shares {
            spirv: compiled.into_iter().map(|(spv, _)| Some(spv)).collect(),
            second,
            new_keys: uncached.iter().map(|&i| keys[i].clone()).collect(),
        })
    }
}

/// What the pipelines of a render are made from.
struct Job<'a> {
    gpu: &'a Gpu,
    table: &'a BindingTable,
    pre: &'a str,
    specs: &'a [Spec],
    /// Each spec's SPIR-V where it was compiled beforehand.
    spirv: &'a [Option<Vec<u32>>],
}

impl Job<'_> {
    /// Makes every pipeline, the `second_share` of the specs compiled on a second device
    /// meanwhile, each dispatched over zero workgroups; returns them in the specs' order and how
    /// many the second device compiled.
    fn make_all(&self, second_share: &[usize]) -> Result<(Vec<Option<Kernel>>, u32)> {
        let n = self.specs.len();
        let second = (!second_share.is_empty()).then(|| {
            let share = second_share
                .iter()
                .map(|&i| {
                    let spv = self.spirv[i].clone().expect("compiled beforehand");
                    (self.specs[i].stage, spv)
                })
                .collect();
            compile_helper::spawn(self.gpu, self.table.bindings.clone(), share)
        });
        let first_share: Vec<usize> = (0..n).filter(|i| !second_share.contains(i)).collect();
        let mut made: Vec<Option<Kernel>> = (0..n).map(|_| None).collect();
        let mut warm = WarmUp::new(self.gpu, self.table);
        // The second device's share is made here first, while this device's queue is idle
        // (making a pipeline waits for lavapipe's queue while it compiles), and dispatched
        // once that share is in Mesa's cache.
        let mut first_error = self.make(second_share, None, &mut made);
        let e = self.make(&first_share, Some(&mut warm), &mut made);
        first_error = first_error.or(e);
        let mut on_second_device = 0;
        if let Some(handle) = second {
            // The second device's share, found in Mesa's cache once that device is gone (or
            // compiled here, where it failed).
            if let Ok(Ok(())) = handle.join() {
                on_second_device = second_share.len() as u32;
            }
            for &i in second_share {
                if let Some(k) = &made[i] {
                    if let Err(e) = warm.dispatch(k) {
                        first_error.get_or_insert(e);
                    }
                }
            }
        }
        let waited = warm.wait();
        if let Some(e) = first_error {
            return Err(e);
        }
        waited?;
        Ok((made, on_second_device))
    }
    /// Makes the pipelines of specs `which` on worker threads into `made`, each dispatched over
    /// zero workgroups as soon as it exists where there is a `warm`; returns the first error.
    fn make(
        &self,
        which: &[usize],
        mut warm: Option<&mut WarmUp>,
        made: &mut [Option<Kernel>],
    ) -> Option<crate::Error> {
        let mut first_error = None;
        std::thread::scope(|s| {
            let (tx, rx) = std::sync::mpsc::channel();
            s.spawn(move || {
                which.par_iter().for_each_with(tx, |tx, &i| {
                    let spec = &self.specs[i];
                    let kernel = match &self.spirv[i] {
                        Some(spv) => Kernel::from_spirv(self.gpu, self.table, spec.stage, spv),
                        None => {
                            Kernel::new(self.gpu, self.table, self.pre, spec.stage, &spec.constants)
                        }
                    };
                    // The receiver takes every result (it keeps the first error).
                    let _ = tx.send((i, kernel));
                })
            });
            for (i, kernel) in rx {
                let dispatched = |k: Kernel| match warm.as_mut() {
                    Some(w) => w.dispatch(&k).map(|()| k),
                    None => Ok(k),
                };
                match kernel.and_then(dispatched) {
                    Ok(k) => made[i] = Some(k),
                    Err(e) => {
                        first_error.get_or_insert(e);
                    }
                }
            }
        });
        first_error
    }
}
