//! A path-tracing pass: camera rays, then per bounce the closest hits and their vertices
//! (emission, an emitter sample, the next direction) and the emitter samples' shadow rays.

use super::{Piece, Recorder, Timeline};
use crate::wavefront::stats::Stage;

impl Recorder<'_> {
    /// generate → for each bounce: shade (with extend) → connect → accumulate (the piece's
    /// share of it).
    pub(super) fn record_path_pass(&self, t: &mut Timeline, piece: &Piece) {
        let (tile, sample) = (piece.tile, piece.sample);
        if piece.starts {
            let push = [sample, 0, tile.first_pixel, tile.count];
            self.dispatch_items(t, &self.k.generate, push, tile.count, Stage::Generate);
            self.size_connect_and_extend(t, None, 0);
        }
        for bounce in piece.bounces.clone() {
            self.extend_and_shade(t, [sample, bounce, tile.first_pixel, tile.count]);
            // This bounce's shadow rays, and the next bounce's rays.
            self.size_connect_and_extend(t, Some(bounce), bounce + 1);
            self.connect(t, tile, sample, bounce);
        }
        if piece.ends {
            self.accumulate(t, tile, sample, tile.count, tile.count);
        }
    }
}
