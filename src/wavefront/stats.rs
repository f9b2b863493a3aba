//! The figures of a wavefront render: each stage's time and dispatches (timestamp queries), the
//! queue sizes per bounce, and the batches.

use super::options::{Plan, Schedule, Traversal};
use super::prelude::SHADOW_COUNTERS;
use serde::Serialize;

/// Per-stage figures of a render.
#[derive(Clone, Debug, Serialize)]
pub struct StageStats {
    /// The stage (in the JSON, its name: `Stage::name`).
    pub name: Stage,
    /// GPU time of its dispatches (timestamps), summed.
    pub seconds: f64,
    /// Its dispatches.
    pub dispatches: u64,
}

/// The figures of a wavefront render (`Wavefront::finish`), for bench mode and `--stats`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct GpuStats {
    /// The device's name.
    pub device: String,
    /// Compiling the kernels (naga, pipeline creation and, on drivers that compile at the
    /// first dispatch, that compile: kernels.rs).
    pub compile_seconds: f64,
    /// Kernels a second device compiled into Mesa's shader cache for this render (lavapipe,
    /// cold: gpu::driver::compile_helper).
    pub kernels_on_second_device: u32,
    /// Uploading the scene and making the path state and films (with the device's build of its
    /// acceleration structure, where the rays go through ray queries).
    pub upload_seconds: f64,
    /// How the rays found their hits: `Bvh` (ours) or `RayQuery` (the device's), never `Auto`
    /// (in the JSON "bvh" or "ray-query").
    pub traversal: Traversal,
    /// Path slots per tile (`Plan::capacity`).
    pub paths_in_flight: u32,
    /// Threads per workgroup of every stage.
    pub workgroup_size: u32,
    /// Each stage that ran, in `Stage::ALL` order.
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
    /// Command buffer submissions (batches of passes) waited for.
    pub batches: u32,
    /// Bytes of path state on the device (rays, queues, subpath vertices; vertex merging's
    /// grid among them).
    pub path_state_bytes: u64,
    /// Vertex merging: the bytes of its grid (`merge_grid`), 0 for the other estimators.
    pub merge_grid_bytes: u64,
    /// Vertex merging: the bytes of the subpath vertex table, which holds a tile's camera and
    /// light subpaths; 0 for the other estimators.
    pub vertex_table_bytes: u64,
    /// Vertex merging: the bytes of the iteration's light vertices (`merge_points`), which
    /// every tile's camera subpaths merge with; 0 for the other estimators.
    pub merge_points_bytes: u64,
    /// Workgroups of every queue stage's dispatch where the stages claim their items in chunks
    /// (CPU devices, see `claim_groups`); none where dispatch_setup sizes them to the queues.
    pub claim_groups: Option<u32>,
}

/// The stages a pass times, in the order `GpuStats::stages` lists them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The start of every path of the tile (light tracing: light paths; bdpt: both subpaths)
    /// and the first ray queue.
    Generate,
    /// The queue counts turned into the next queue stages' indirect dispatch arguments.
    DispatchSetup,
    /// Closest hits of a bounce's queued rays (the staged schedule).
    Extend,
    /// The vertices the rays found: emission, the emitter sample, the next direction (the staged
    /// schedule; the wavefront's is `ExtendShade`).
    Shade,
    /// Shadow rays (light tracing: camera connections), their contributions added or splatted.
    Connect,
    /// Each path's radiance into the film, and the pass's counters into the totals.
    Accumulate,
    /// Whole paths in one dispatch (`Schedule::Megakernel`).
    Megakernel,
    /// bdpt's strategies evaluated, one dispatch per strategy kind and path length.
    BdptConnect,
    /// bdpt's strategies of one path length, queued by kind.
    BdptEnqueue,
    /// The wavefront schedule's shade, which finds the closest hits itself.
    ExtendShade,
    /// The AOVs of the camera samples.
    Aov,
    /// Vertex merging: a tile's light vertices kept for the iteration (merge_store).
    MergeStore,
    /// Vertex merging: the hashed grid of the light vertices (count, scan, scatter).
    MergeGrid,
    /// Vertex merging: each camera vertex merged with the light vertices near it.
    Merge,
}

impl Stage {
    /// Every stage, in the order `GpuStats::stages` lists them.
    pub const ALL: [Stage; 14] = [
        Stage::Generate,
        Stage::DispatchSetup,
        Stage::Extend,
        Stage::Shade,
        Stage::Connect,
        Stage::Accumulate,
        Stage::Megakernel,
        Stage::BdptConnect,
        Stage::BdptEnqueue,
        Stage::ExtendShade,
        Stage::Aov,
        Stage::MergeStore,
        Stage::MergeGrid,
        Stage::Merge,
    ];

    /// Its name in the stats (the kernel's, for the stages that have one).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Generate => "generate",
            Stage::DispatchSetup => "dispatch_setup",
            Stage::Extend => "extend",
            Stage::Shade => "shade",
            Stage::Connect => "connect",
            Stage::Accumulate => "accumulate",
            Stage::Megakernel => "megakernel",
            Stage::BdptConnect => "bdpt_connect",
            Stage::BdptEnqueue => "bdpt_enqueue",
            Stage::ExtendShade => "extend_shade",
            Stage::Aov => "aov",
            Stage::MergeStore => "merge_store",
            Stage::MergeGrid => "merge_grid",
            Stage::Merge => "merge_gather",
        }
    }
}

/// A stage is written as its name, in the JSON as in text.
impl Serialize for Stage {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // pad, not write: a width or alignment given applies to the name.
        f.pad(self.name())
    }
}

/// Each stage's time and dispatches so far, by `Stage`.
pub struct StageTimes(Vec<StageStats>);

impl Default for StageTimes {
    fn default() -> StageTimes {
        StageTimes(
            Stage::ALL
                .iter()
                .map(|&name| StageStats {
                    name,
                    seconds: 0.0,
                    dispatches: 0,
                })
                .collect(),
        )
    }
}

impl StageTimes {
    /// Adds the intervals between consecutive timestamps `ns`, the i-th to `stages[i]`.
    pub fn add(&mut self, stages: &[Stage], ns: &[f64]) {
        for (i, stage) in stages.iter().enumerate() {
            let s = &mut self.0[Stage::ALL.iter().position(|x| x == stage).expect("a stage")];
            s.seconds += (ns[i + 1] - ns[i]) * 1e-9;
            s.dispatches += 1;
        }
    }

    /// Their sum, and the stages that ran.
    pub fn finish(self) -> (f64, Vec<StageStats>) {
        let total = self.0.iter().map(|s| s.seconds).sum();
        (
            total,
            self.0.into_iter().filter(|s| s.dispatches > 0).collect(),
        )
    }
}

impl GpuStats {
    /// Fills the queue sizes per bounce from the summed `counters`; returns the rays traced.
    pub fn count_rays(&mut self, plan: &Plan, counters: &[u64]) -> u64 {
        let shadow = SHADOW_COUNTERS as usize;
        if plan.schedule == Schedule::Megakernel {
            // The megakernel counts rays, not queue sizes: one entry each, the totals.
            self.rays_per_bounce = vec![counters[0]];
            self.shadow_rays_per_bounce = vec![counters[shadow]];
        } else {
            self.rays_per_bounce = counters[..plan.bounces as usize].to_vec();
            // Light paths connect one more vertex than they extend (y0 on the emitter); bdpt
            // counts the connections of each path length.
            let connections = if plan.bdpt() {
                plan.max_depth
            } else {
                plan.bounces + plan.light() as u32
            };
            self.shadow_rays_per_bounce = counters[shadow..shadow + connections as usize].to_vec();
        }
        self.rays_per_bounce.iter().sum::<u64>() + self.shadow_rays_per_bounce.iter().sum::<u64>()
    }
}
