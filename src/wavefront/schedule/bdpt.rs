//! A bdpt pass: both subpaths of every path slot, bounce by bounce, their vertices kept; then,
//! path length by path length, the strategies each path can make (one queue per kind), their
//! contributions and MIS weights, and the shadow rays, which splat.

use super::{Piece, Recorder, Timeline};
use crate::wavefront::layout;
use crate::wavefront::prelude::{NO_ENTRY, SHADOW_COUNTERS, STRATEGY_COUNTERS, STRATEGY_KINDS};
use crate::wavefront::stats::Stage;

impl Recorder<'_> {
    /// One bdpt pass (the piece's share): both subpaths of every slot (rays r < count camera,
    /// r ≥ count light, so generate, extend and shade see 2 × count rays), then every strategy,
    /// path length by path length: evaluation, then the shadow rays, which splat.
    pub(super) fn record_bdpt_pass(&self, t: &mut Timeline, piece: &Piece) {
        let (sample, first_pixel, count) = (piece.sample, piece.tile.first_pixel, piece.tile.count);
        let rays = 2 * count;
        if piece.starts {
            let push = [sample, 0, first_pixel, rays];
            self.dispatch_items(t, &self.k.generate, push, count, Stage::Generate);
        }
        for bounce in piece.bounces.clone() {
            self.size_dispatches(t, [bounce, 0, 0, NO_ENTRY]);
            self.extend_and_shade(t, [sample, bounce, first_pixel, rays]);
        }
        if piece.ends {
            if self.plan.merging().is_some() {
                self.record_merges(t, piece);
            }
            self.record_bdpt_strategies(t, piece);
        }
    }

    /// Vertex merging's share of the pass (shared/merge.wgsl): the hashed grid of the tile's
    /// light vertices (its counts cleared, counted, summed and scattered), then the merges.
    fn record_merges(&self, t: &mut Timeline, piece: &Piece) {
        let (sample, first_pixel, count) = (piece.sample, piece.tile.first_pixel, piece.tile.count);
        let (slots, points) = layout::merge_grid_size(self.plan.capacity, self.plan.max_depth);
        // SAFETY: `t.cb` is recording (`record`); the grid is a live storage buffer (transfer
        // destination) of 2 × (slots + points) words, of which the first `slots` are filled.
        unsafe {
            self.gpu
                .device
                .cmd_fill_buffer(t.cb, self.merge_grid.raw, 0, 4 * slots as u64, 0);
        }
        self.gpu.barrier(t.cb);
        let [grid_count, scan, scatter, gather] = &self.k.merges[..] else {
            unreachable!("a merging plan has the four merge kernels")
        };
        let push = [sample, 0, first_pixel, count];
        self.dispatch(t.cb, grid_count, push, Some(self.groups(points)), 0);
        self.dispatch(t.cb, scan, push, Some(1), 0);
        self.dispatch(t.cb, scatter, push, Some(self.groups(points)), 0);
        t.mark(Stage::MergeGrid);
        self.dispatch_items(t, gather, push, count, Stage::Merge);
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
