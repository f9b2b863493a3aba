//! A light-tracing pass: emitter samples, then per bounce the closest hits and their vertices;
//! every vertex is connected to the camera and splatted (light_connect).

use super::{Piece, Recorder, Timeline};
use crate::wavefront::stats::Stage;

impl Recorder<'_> {
    /// light_generate → connect (y0) → for each bounce: shade (with extend) → connect →
    /// accumulate (the counters only: the paths have splatted already); the piece's share.
    pub(super) fn record_light_pass(&self, t: &mut Timeline, piece: &Piece) {
        let (tile, sample) = (piece.tile, piece.sample);
        if piece.starts {
            let push = [sample, 0, tile.first_pixel, tile.count];
            self.dispatch_items(t, &self.k.generate, push, tile.count, Stage::Generate);
            // The camera connections of the emitter vertices.
            self.size_connect_and_extend(t, Some(0), 0);
            self.connect(t, tile, sample, 0);
        }
        for bounce in piece.bounces.clone() {
            self.extend_and_shade(t, [sample, bounce, tile.first_pixel, tile.count]);
            // The camera connections of the vertex just shaded (y_{bounce+1}), and the next
            // bounce's rays.
            self.size_connect_and_extend(t, Some(bounce + 1), bounce + 1);
            self.connect(t, tile, sample, bounce + 1);
        }
        if piece.ends {
            self.accumulate(t, tile, sample, tile.count, 0);
        }
    }
}
