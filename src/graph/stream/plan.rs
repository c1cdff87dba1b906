//! How a stream splits its memory budget between threads and tile widths: each thread holds
//! one tile's buffers, so the budget bounds the stream's memory whatever the database's size.

use super::chunk::{Buffers, all_diagonals, planes_of, ring_rows_of};
use crate::graph::layout::WindowLayout;
use crate::graph::metric::Metric;

/// The narrowest tile of diagonals more threads may split a budget into: a tile recomputes a
/// GEMM block's worth of skew (64 columns) and two halo diagonals, so narrower ones cost more
/// than a thread gains. A single thread takes this width even when the budget is smaller.
pub(crate) const MIN_TILE: usize = 4096;

/// How a stream splits its buffer budget: threads, and the tile width of each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TilePlan {
    pub threads: usize,
    /// Diagonals per tile.
    pub tile: usize,
    /// Bytes of one thread's buffers.
    pub bytes_per_thread: usize,
}

impl TilePlan {
    /// The plan for streaming `layout`'s matrix under `metric`.
    pub(super) fn new(
        metric: Metric,
        layout: &WindowLayout,
        threads: usize,
        memory: usize,
    ) -> Self {
        Self::for_shape(
            planes_of(metric),
            ring_rows_of(layout.k),
            all_diagonals(layout),
            threads,
            memory,
        )
    }

    /// The plan for `planes` GEMM planes, `ring_rows` rows of ring, `diagonals` to cover, up
    /// to `threads` threads and `memory` bytes.
    pub(crate) fn for_shape(
        planes: usize,
        ring_rows: usize,
        diagonals: usize,
        threads: usize,
        memory: usize,
    ) -> Self {
        let per_diagonal =
            Buffers::bytes(planes, ring_rows, 1) - Buffers::bytes(planes, ring_rows, 0);
        let fixed = Buffers::bytes(planes, ring_rows, 0);
        let widest = |t: usize| (memory / t).saturating_sub(fixed) / per_diagonal;
        let floor = MIN_TILE.min(diagonals);
        let mut threads = threads.max(1);
        while threads > 1 && widest(threads) < floor {
            threads -= 1;
        }
        let tile = widest(threads).clamp(floor, diagonals.max(1));
        Self {
            threads,
            tile,
            bytes_per_thread: Buffers::bytes(planes, ring_rows, tile),
        }
    }
}
