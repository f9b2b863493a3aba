//! A bdpt pass: both subpaths of every path slot, bounce by bounce, their vertices kept; then,
//! path length by path length, the strategies each path can make (one queue per kind), their
//! contributions and MIS weights, and the shadow rays, which splat.

use super::{MergeStep, Piece, Recorder, Timeline};
use crate::wavefront::kernels::MergeKernel;
use crate::wavefront::layout;
use crate::wavefront::prelude::{NO_ENTRY, SHADOW_COUNTERS, STRATEGY_COUNTERS, STRATEGY_KINDS};
use crate::wavefront::stats::Stage;

impl Recorder<'_> {
    /// One bdpt pass (the piece's share): both subpaths of every slot (rays r < count camera,
    /// r ≥ count light, so generate, extend and shade see 2 × count rays), then every strategy,
    /// path length by path length: evaluation, then the shadow rays, which splat. Vertex
    /// merging's steps (MergeStep) store the light vertices and merge with them besides; a
    /// split iteration's StoreLights pass traces the light subpaths alone.
    pub(super) fn record_bdpt_pass(&self, t: &mut Timeline, piece: &Piece) {
        let (sample, first_pixel, count) = (piece.sample, piece.tile.first_pixel, piece.tile.count);
        let rays = 2 * count;
        if piece.starts {
            let lights_only = (piece.merge == MergeStep::StoreLights) as u32;
            let push = [sample, lights_only, first_pixel, rays];
            self.dispatch_items(t, &self.k.generate, push, count, Stage::Generate);
        }
        for bounce in piece.bounces.clone() {
            self.size_dispatches(t, [bounce, 0, 0, NO_ENTRY]);
            self.extend_and_shade(t, [sample, bounce, first_pixel, rays]);
        }
        if !piece.ends {
            return;
        }
        if self.plan.merging().is_some() {
            if piece.merge != MergeStep::Gather {
                self.record_merge_store(t, piece);
            }
            if piece.merge == MergeStep::StoreLights {
                return;
            }
            if piece.merge == MergeStep::Whole {
                self.record_merge_grid(t, sample);
            }
            let push = [sample, 0, first_pixel, count];
            self.dispatch_items(
                t,
                self.k.merge(MergeKernel::Gather),
                push,
                count,
                Stage::Merge,
            );
        }
        self.record_bdpt_strategies(t, piece);
    }

    /// Workgroups of a grid-striding merge stage over `items`: one per WORKGROUP_SIZE items, up
    /// to the device's limit.
    fn merge_groups(&self, items: u32) -> u32 {
        let most = self.gpu.limits.max_compute_work_group_count[0];
        self.groups(items).clamp(1, most)
    }

    /// The tile's light vertices into the iteration's (merge_store).
    fn record_merge_store(&self, t: &mut Timeline, piece: &Piece) {
        let (sample, first_pixel, count) = (piece.sample, piece.tile.first_pixel, piece.tile.count);
        let vertices = count * self.plan.max_depth.max(2).saturating_sub(1);
        let push = [sample, 0, first_pixel, count];
        let groups = self.merge_groups(vertices);
        self.dispatch(
            t.cb,
            self.k.merge(MergeKernel::Store),
            push,
            Some(groups),
            0,
        );
        t.mark(Stage::MergeStore);
    }

    /// The hashed grid of the iteration's light vertices (shared/merge.wgsl): its counts
    /// cleared, counted, summed and scattered.
    pub(super) fn record_merge_grid(&self, t: &mut Timeline, sample: u32) {
        let (slots, points) = layout::merge_grid_size(self.plan.pixels, self.plan.max_depth);
        // SAFETY: `t.cb` is recording (`record`); the grid is a live storage buffer (transfer
        // destination) of 2 × (slots + points) words, of which the first `slots` are filled.
        unsafe {
            self.gpu
                .device
                .cmd_fill_buffer(t.cb, self.merge_grid.raw, 0, 4 * slots as u64, 0);
        }
        self.gpu.barrier(t.cb);
        let push = [sample, 0, 0, 0];
        let groups = self.merge_groups(points);
        self.dispatch(
            t.cb,
            self.k.merge(MergeKernel::Count),
            push,
            Some(groups),
            0,
        );
        self.dispatch(t.cb, self.k.merge(MergeKernel::Scan), push, Some(1), 0);
        self.dispatch(
            t.cb,
            self.k.merge(MergeKernel::Scatter),
            push,
            Some(groups),
            0,
        );
        t.mark(Stage::MergeGrid);
    }

    /// The strategies of every path length the pass's subpaths can make: after R bounces each
    /// subpath has at most R + 1 vertices, so no path is longer than 2R + 1 segments.
    fn record_bdpt_strategies(&self, t: &mut Timeline, piece: &Piece) {
        let (sample, first_pixel, count) = (piece.sample, piece.tile.first_pixel, piece.tile.count);
        let longest = self.plan.max_depth.min(2 * piece.bounces.end + 1);
        let enqueue = self.k.enqueue.as_ref().expect("bdpt kernels");
        for k in 1..=longest {
            // push.b = k - 1 picks the queue and shadow-ray counters of this path length.
            let push = [sample, k - 1, first_pixel, count];
            self.dispatch_items(t, enqueue, push, count, Stage::BdptEnqueue);
            // The strategy queues are complete: one dispatch_setup sizes two kinds.
            let counter = |kind: u32| STRATEGY_COUNTERS + STRATEGY_KINDS * (k - 1) + kind;
            for kind in (0..STRATEGY_KINDS).step_by(2) {
                self.size_dispatches(t, [counter(kind), 2 + kind, counter(kind + 1), 3 + kind]);
            }
            for (kind, kernel) in self.k.strategies.iter().enumerate() {
                self.dispatch_queue(t.cb, kernel, push, 2 + kind as u32);
                t.mark(Stage::BdptConnect);
            }
            self.size_dispatches(t, [SHADOW_COUNTERS + k - 1, 1, 0, NO_ENTRY]);
            // light_connect's push.count is the capacity of the shadow queue's two ends.
            let shadow_push = [
                sample,
                k - 1,
                first_pixel,
                (self.plan.max_depth + 1) * count,
            ];
            self.dispatch_queue(t.cb, &self.k.connect, shadow_push, 1);
            t.mark(Stage::Connect);
        }
        // The splats are in; accumulate only adds the pass's counters to the totals.
        self.accumulate(t, piece.tile, sample, 0, 0);
    }
}
