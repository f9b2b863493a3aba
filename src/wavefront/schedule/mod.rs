//! Recording passes into a command buffer: the dispatches every schedule shares (`Recorder`), and
//! one pass per integrator (`path`, `light`, `bdpt`; the megakernel's is here). No stage reads a
//! counter on the host: dispatch_setup turns queue counters into indirect dispatch arguments, or
//! the queue stages claim their items.

mod bdpt;
mod light;
mod path;

use super::kernels::Kernels;
use super::options::Plan;
use super::prelude::{COUNTERS, COUNTER_STRIDE, NO_ENTRY, SHADOW_COUNTERS, TAIL_COUNTERS};
use super::stats::Stage;
use crate::gpu::timing::Timestamps;
use crate::gpu::{BindingTable, Buffer, Gpu, Kernel};
use crate::render::Integrator;
use crate::Result;
use ash::vk;

/// The pixels of one tile of the wavefront.
#[derive(Clone, Copy, Debug)]
pub struct Tile {
    pub first_pixel: u32,
    pub count: u32,
}

/// A pass, or a piece of one: a tile at a sample, the bounces it runs, and whether it starts
/// the pass (generate) and ends it (accumulate; bdpt's strategies). A deep pass runs in pieces,
/// so that the host can end it once no ray is left (run.rs).
#[derive(Clone, Debug)]
pub struct Piece {
    pub tile: Tile,
    pub sample: u32,
    pub bounces: std::ops::Range<u32>,
    pub starts: bool,
    pub ends: bool,
    /// Vertex merging's share of its iteration (`MergeStep::Whole` for the other estimators).
    pub merge: MergeStep,
}

/// What a vertex-merging pass does of its iteration (bdpt.rs). Where the image is one tile, the
/// pass is the iteration; where it is split, every tile's light subpaths are traced and stored
/// first, then the grid is built over them, then each tile's pass runs again with its merges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MergeStep {
    /// The whole iteration, in one tile (and every pass of the other estimators).
    Whole,
    /// A tile's light subpaths alone, their vertices stored for the iteration.
    StoreLights,
    /// The grid over the stored light vertices of every tile (no tile of its own).
    BuildGrid,
    /// A tile's subpaths again (the same light subpaths), their strategies and merges.
    Gather,
}

impl Piece {
    /// The whole pass of `tile` at `sample`: every bounce of the plan.
    pub fn whole(plan: &Plan, tile: Tile, sample: u32) -> Piece {
        Piece {
            tile,
            sample,
            bounces: 0..plan.bounces,
            starts: true,
            ends: true,
            merge: MergeStep::Whole,
        }
    }

    /// Whether the piece finishes its tile's samples (a split iteration's light subpaths and
    /// grid do not).
    pub fn finishes_samples(&self) -> bool {
        self.ends && matches!(self.merge, MergeStep::Whole | MergeStep::Gather)
    }
}

/// The timestamps of a command buffer being recorded, and the stage of each interval.
struct Timeline<'t> {
    timestamps: &'t Timestamps,
    cb: vk::CommandBuffer,
    written: u32,
    stages: Vec<Stage>,
    device: &'t ash::Device,
    marker: vk::Buffer,
}

impl Timeline<'_> {
    /// Closes the interval since the last timestamp as `stage`'s, and records that it finished
    /// in the stage marker (after the dispatch's barrier).
    fn mark(&mut self, stage: Stage) {
        self.written += 1;
        self.timestamps.write(self.cb, self.written);
        self.stages.push(stage);
        let done = self.written.to_le_bytes();
        // SAFETY: a Timeline lives only inside `Recorder::record`, between `begin` and `end`, so
        // `cb` is recording; the marker is a live storage buffer (transfer destination) of 16
        // bytes, and the 4 bytes go at offset 0 (both multiples of 4, under vkCmdUpdateBuffer's
        // 65536).
        unsafe {
            self.device
                .cmd_update_buffer(self.cb, self.marker, 0, &done)
        };
    }
}

/// Records passes into a command buffer.
pub struct Recorder<'a> {
    pub gpu: &'a Gpu,
    pub table: &'a BindingTable,
    pub k: &'a Kernels,
    pub timestamps: &'a Timestamps,
    pub counters: &'a Buffer,
    /// Where a piece that does not end its pass leaves the count of rays for its next bounce.
    pub live_rays: &'a Buffer,
    pub dispatch_args: &'a Buffer,
    /// How many of the batch's stages have finished (`Timeline::mark`).
    pub marker: &'a Buffer,
    /// Vertex merging's grid, whose counts each pass clears.
    pub merge_grid: &'a Buffer,
    pub plan: &'a Plan,
}

impl Recorder<'_> {
    fn begin(&self, cb: vk::CommandBuffer) -> Result<()> {
        // SAFETY: `cb` comes from the device's pool, made with RESET_COMMAND_BUFFER, and is not
        // pending: every submission of it (`clear`, run::batches) is waited for before it is
        // recorded again, on this thread alone. The table's layout and set live as long as the
        // table this Recorder borrows, which outlives the batch it records.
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
        // SAFETY: `cb` is recording (`begin`, then only commands on this thread), and no query
        // or render pass is left open in it.
        unsafe { self.gpu.device.end_command_buffer(cb) }
            .map_err(crate::gpu::vk_err("vkEndCommandBuffer"))
    }

    /// Zeroes the films and the counter totals.
    pub fn clear(&self, cb: vk::CommandBuffer, buffers: &[&Buffer]) -> Result<()> {
        self.begin(cb)?;
        for b in buffers {
            // SAFETY: `cb` is recording (`begin` above); each buffer is alive (borrowed) and a
            // transfer destination (every Buffer is), and its whole size from offset 0 is filled.
            unsafe {
                self.gpu
                    .device
                    .cmd_fill_buffer(cb, b.raw, 0, vk::WHOLE_SIZE, 0)
            };
        }
        self.end(cb)?;
        self.gpu.submit_and_wait(cb, "clearing the film")
    }

    /// `kernel` with push constants [a, b, first_pixel, count] (`GpuPush`): `groups` workgroups,
    /// or the indirect dispatch at `indirect_entry` of dispatch_args.
    fn dispatch(
        &self,
        cb: vk::CommandBuffer,
        kernel: &Kernel,
        push: [u32; 4],
        groups: Option<u32>,
        indirect_entry: u32,
    ) {
        let d = &self.gpu.device;
        // SAFETY: `cb` is recording (every caller is inside `record`). `kernel` was made for
        // this table's layout, whose push-constant range is PUSH_BYTES, the 16 bytes of `push`;
        // both outlive the batch (the Wavefront holds them and waits for every batch). An
        // indirect dispatch reads 12 bytes at `indirect_entry` < 2 + STRATEGY_KINDS, inside
        // dispatch_args (an indirect buffer of that many entries), at an offset that is a
        // multiple of 4, written by dispatch_setup before the barrier that follows it.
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
        self.dispatch(cb, kernel, push, self.plan.claim_groups, entry);
    }

    /// Workgroups for one invocation per item.
    fn groups(&self, items: u32) -> u32 {
        items.div_ceil(self.plan.workgroup_size)
    }

    /// A dispatch of one invocation per item, timed as `stage`.
    fn dispatch_items(
        &self,
        t: &mut Timeline,
        kernel: &Kernel,
        push: [u32; 4],
        items: u32,
        stage: Stage,
    ) {
        self.dispatch(t.cb, kernel, push, Some(self.groups(items)), 0);
        t.mark(stage);
    }

    /// The closest hits of a bounce's rays and the vertices they find: in one dispatch, or extend
    /// and then shade in the staged schedule.
    fn extend_and_shade(&self, t: &mut Timeline, push: [u32; 4]) {
        match &self.k.extend {
            None => {
                self.dispatch_queue(t.cb, &self.k.shade, push, 0);
                t.mark(Stage::ExtendShade);
            }
            Some(extend) => {
                self.dispatch_queue(t.cb, extend, push, 0);
                t.mark(Stage::Extend);
                self.dispatch_queue(t.cb, &self.k.shade, push, 0);
                t.mark(Stage::Shade);
            }
        }
    }

    /// dispatch_setup with `push` ([counter, entry, counter, entry]), unless the queue stages
    /// claim their items and need no sizes.
    fn size_dispatches(&self, t: &mut Timeline, push: [u32; 4]) {
        // Built only where the queue stages take indirect dispatches.
        if let Some(setup) = &self.k.dispatch_setup {
            self.dispatch(t.cb, setup, push, Some(1), 0);
            t.mark(Stage::DispatchSetup);
        }
    }

    /// One dispatch_setup for both dispatches that follow it: connect for shadow-ray (path) or
    /// camera-connection (light) set `k` from entry 1, and extend for the rays of `bounce` from
    /// entry 0 (none after the last bounce).
    fn size_connect_and_extend(&self, t: &mut Timeline, k: Option<u32>, bounce: u32) {
        let mut pairs = k
            .map(|k| [SHADOW_COUNTERS + k, 1])
            .into_iter()
            .chain((bounce < self.plan.bounces).then_some([bounce, 0]));
        let Some(first) = pairs.next() else { return };
        let second = pairs.next().unwrap_or([0, NO_ENTRY]);
        self.size_dispatches(t, [first[0], first[1], second[0], second[1]]);
    }

    /// The shadow rays (path) or camera connections (light) of set `k`.
    fn connect(&self, t: &mut Timeline, tile: Tile, sample: u32, k: u32) {
        let push = [sample, k, tile.first_pixel, tile.count];
        self.dispatch_queue(t.cb, &self.k.connect, push, 1);
        t.mark(Stage::Connect);
    }

    /// Adds the pass's counters to the totals and, for `count` > 0, its radiance to the film; at
    /// least one thread per counter, and one per `items`.
    fn accumulate(&self, t: &mut Timeline, tile: Tile, sample: u32, items: u32, count: u32) {
        let groups = self.groups(items.max(COUNTERS as u32));
        let push = [sample, 0, tile.first_pixel, count];
        self.dispatch(t.cb, &self.k.accumulate, push, Some(groups), 0);
        t.mark(Stage::Accumulate);
    }

    fn record_piece(&self, t: &mut Timeline, piece: &Piece) {
        let (tile, sample, cb) = (piece.tile, piece.sample, t.cb);
        if piece.merge == MergeStep::BuildGrid {
            self.record_merge_grid(t, sample);
            return;
        }
        if piece.starts {
            let aov = self.k.aov.as_ref();
            if let Some(aov) = aov.filter(|_| piece.merge != MergeStep::StoreLights) {
                let push = [sample, 0, tile.first_pixel, tile.count];
                self.dispatch_items(t, aov, push, tile.count, Stage::Aov);
            }
            if let Some(mega) = &self.k.megakernel {
                // Whole paths in one dispatch: no queues, no counters to clear.
                let push = [sample, 0, tile.first_pixel, tile.count];
                self.dispatch_items(t, mega, push, tile.count, Stage::Megakernel);
                return;
            }
            // SAFETY: `cb` is recording (`record`); the counters are a live storage buffer
            // (transfer destination), filled whole from offset 0.
            unsafe {
                self.gpu
                    .device
                    .cmd_fill_buffer(cb, self.counters.raw, 0, vk::WHOLE_SIZE, 0);
            }
            self.gpu.barrier(cb);
        }
        match self.plan.integrator {
            Integrator::Path => self.record_path_pass(t, piece),
            Integrator::Light => self.record_light_pass(t, piece),
            Integrator::Bdpt | Integrator::Vcm | Integrator::Bpm | Integrator::Ppm => {
                self.record_bdpt_pass(t, piece)
            }
        }
        if !piece.ends {
            // Both ends of the next bounce's ray queue (shared/queue.wgsl).
            let next = piece.bounces.end;
            let copy = |counter: u32, at: u64| vk::BufferCopy {
                src_offset: 4 * (COUNTER_STRIDE * counter) as u64,
                dst_offset: at,
                size: 4,
            };
            let ends = [copy(next, 0), copy(TAIL_COUNTERS + next, 4)];
            // SAFETY: `cb` is recording; both buffers are alive (borrowed), `counters` a
            // transfer source and `live_rays` (16 bytes) a destination; both counters lie inside
            // `counters` (COUNTERS words of stride COUNTER_STRIDE, bounces < MAX_BOUNCES), and
            // the last dispatch's barrier orders their writes before the copy.
            unsafe {
                self.gpu
                    .device
                    .cmd_copy_buffer(cb, self.counters.raw, self.live_rays.raw, &ends)
            };
        }
    }

    /// Records `pieces` of passes, each a tile at a sample (an adaptive render's tiles carry
    /// their samples in `pixel_list`); returns the stage of each timed interval.
    pub fn record(&self, cb: vk::CommandBuffer, pieces: &[Piece]) -> Result<Vec<Stage>> {
        self.begin(cb)?;
        self.timestamps.reset(cb);
        self.timestamps.write(cb, 0);
        // SAFETY: `cb` is recording (`begin` above); the stage marker is a live storage buffer
        // (transfer destination) of 16 bytes, and 4 bytes go at offset 0.
        unsafe {
            self.gpu
                .device
                .cmd_update_buffer(cb, self.marker.raw, 0, &0u32.to_le_bytes())
        };
        let mut t = Timeline {
            timestamps: self.timestamps,
            cb,
            written: 0,
            stages: Vec::new(),
            device: &self.gpu.device,
            marker: self.marker.raw,
        };
        for piece in pieces {
            self.record_piece(&mut t, piece);
        }
        self.gpu.barrier_to_host(cb);
        self.end(cb)?;
        Ok(t.stages)
    }
}
