//! The fast path for transition points: the windowed frame distance matrix streamed in row
//! blocks, never stored.
//!
//! For the point-cloud metric the per-frame cross terms are products of position matrices, so
//! each block of rows is three GEMMs (`matrixmultiply::sgemm`): `Σw(x x′ + z z′)`, `Σw y y′`
//! and `Σw(x z′ − z x′)`. Window sums then run along diagonals,
//! `E(a, b) = E(a−1, b−1) + G(a+k−1, b+k−1) − G(a−1, b−1)`, O(1) per cell, restarted every
//! few hundred rows to bound f32 drift; windows that cross clips are masked out. The distance
//! is symmetric, so only `b ≥ a` is computed. The joint-angle metric (not a product form)
//! fills the per-frame costs directly, O(J) per cell, and shares the rest. Only local minima leave
//! the stream (with a sparse sample of all distances for quantile thresholds); they are
//! re-evaluated exactly in f64 afterwards, because the f32 form cancels exactly where minima
//! are.
//!
//! The stream's parts: [`chunk`] streams a range of rows (the window sums and the distances),
//! [`gemm`] lays out and multiplies the point-cloud operands, [`minima`] screens a row for
//! local minima; this file hands chunks to threads and joins what they found.

mod chunk;
mod gemm;
mod minima;
mod plan;
mod window_stats;

use super::features::Features;
use super::layout::WindowLayout;
use super::metric::Metric;
use chunk::{Buffers, Shared};
#[cfg(test)]
use plan::MIN_TILE;
pub(crate) use plan::TilePlan;
use std::sync::atomic::{AtomicBool, Ordering};

/// Sees every streamed row `a` of the distance matrix, a tile at a time: `(a, b0, cells)` gives
/// the cells of columns `b0..b0 + cells.len()` (`+inf` where not compared). Rows come in order
/// within a tile; a row's tiles in column order.
pub(crate) type RowSink<'a> = &'a mut dyn FnMut(usize, usize, &[f32]);

/// Rows per GEMM block.
pub(super) const BLOCK: usize = 64;
/// Every `SAMPLE`-th row and column contributes to the distance sample (on databases of up to
/// `SAMPLE × MAX_SAMPLE_SIDE` frames; see [`sample_every`]).
pub(crate) const SAMPLE: usize = 16;

/// The most rows (and columns) of the matrix the distance sample reads: the sample stays at
/// most `MAX_SAMPLE_SIDE² / 2` cells (4.2 million, 17 MB) however large the database (at
/// every 16th row and column, 500,000 frames would sample 490 million).
const MAX_SAMPLE_SIDE: usize = 2896;

/// Every how many rows and columns of an `n`-frame matrix the distance sample reads.
pub(crate) fn sample_every(n: usize) -> usize {
    SAMPLE.max(n.div_ceil(MAX_SAMPLE_SIDE))
}

/// What the stream keeps besides strict local minima.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Screen<'a> {
    /// Below this f32 value, cells within the rounding bound of their neighbours are kept
    /// too (so no true minimum under the threshold is lost to f32 noise).
    pub cap: f32,
    /// Every this many rows and columns, a cell joins the distance sample.
    pub sample_every: usize,
    /// The most minima a row keeps (its cheapest); `usize::MAX` for all.
    pub row_cap: usize,
    /// Once set, no further chunk is streamed (the build was cancelled; what was found is
    /// returned, and the caller discards it).
    pub cancel: Option<&'a AtomicBool>,
    /// The most bytes the threads' stream buffers take together
    /// ([`crate::graph::BuildOptions::stream_memory`]): the tiles of diagonals are as wide as
    /// fits, and no more threads run than fit with tiles of at least [`plan::MIN_TILE`] diagonals.
    pub memory: usize,
    /// A fixed tile width in diagonals instead of the one the budget gives (tests: the result
    /// must not depend on it).
    pub tile: Option<usize>,
}

impl Screen<'_> {
    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

/// A local minimum of the streamed matrix.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LocalMinimum {
    pub a: u32,
    pub b: u32,
    /// The f32 distance.
    pub d: f32,
    /// How far the nearest neighbour lies above it, in units of the cell's rounding bound:
    /// below 1 the f32 ordering cannot be trusted and the minimum is checked in f64.
    pub margin: f32,
    /// A strict f32 minimum (else within the rounding bound of a lower neighbour).
    pub strict: bool,
    /// Found on a subsampled copy of the database (coarse-to-fine search): its frames lie
    /// only near the full-rate minimum, which a descent finds.
    pub approximate: bool,
}

/// What the stream found.
#[derive(Debug, Default)]
pub(crate) struct StreamResult {
    pub minima: Vec<LocalMinimum>,
    pub samples: Vec<f32>,
    pub cells: u64,
}

/// Streams the windowed distance matrix of `features` and returns its local minima: strict
/// ones everywhere, and, below `screen.cap`, cells within the f32 rounding bound of their
/// neighbours (so no true minimum under the threshold is lost to f32 noise).
///
/// The rows are streamed in chunks of [`CHUNK`] rows on up to `threads` threads; each chunk
/// restarts its running sums, so the result is the same whatever the thread count.
/// `row_sink`, when given, sees every computed row `a` (`b ≥ a`; `+inf` where not compared),
/// in order, on one thread.
pub(crate) fn stream(
    features: &Features,
    metric: Metric,
    layout: &WindowLayout,
    screen: Screen<'_>,
    threads: usize,
    progress: &mut dyn FnMut(f32),
    mut row_sink: Option<RowSink<'_>>,
) -> StreamResult {
    let n = layout.n;
    let k = layout.k;
    if n < k + 2 {
        return StreamResult::default();
    }
    let chunks: Vec<std::ops::Range<usize>> = (0..=n - k)
        .step_by(CHUNK)
        .map(|a0| a0..(a0 + CHUNK).min(n - k + 1))
        .collect();
    // Each thread holds its own ring of GEMM rows (planes × ring rows × tile width floats):
    // as many threads as fit in the budget with tiles of at least MIN_TILE diagonals, each
    // tile as wide as the budget then allows (the whole matrix's diagonals when it fits). A
    // row sink is fed on one thread.
    let wanted = if row_sink.is_some() { 1 } else { threads };
    let plan = TilePlan::new(metric, layout, wanted.clamp(1, chunks.len()), screen.memory);
    let tile = screen.tile.map_or(plan.tile, |t| t.max(1));
    let threads = plan.threads;
    let shared = Shared::new(features, metric, layout, screen, tile);
    let rows_done = std::sync::atomic::AtomicUsize::new(0);
    let parts: Vec<StreamResult> = if threads == 1 || row_sink.is_some() {
        let mut parts = Vec::with_capacity(chunks.len());
        let mut buffers = Buffers::new(&shared);
        for rows in &chunks {
            if screen.cancelled() {
                break;
            }
            let mut report = |a: usize| progress(a as f32 / n as f32);
            let sink = row_sink
                .as_mut()
                .map(|s| &mut **s as &mut dyn FnMut(usize, usize, &[f32]));
            parts.push(shared.chunk(rows.clone(), &mut buffers, &mut report, sink));
        }
        parts
    } else {
        // Chunks go to whichever thread is free (early rows are longer); this thread reports
        // progress meanwhile.
        let next = std::sync::atomic::AtomicUsize::new(0);
        let done: std::sync::Mutex<Vec<(usize, StreamResult)>> = Default::default();
        std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|_| {
                    scope.spawn(|| {
                        use std::sync::atomic::Ordering::Relaxed;
                        let mut buffers = Buffers::new(&shared);
                        loop {
                            if screen.cancelled() {
                                break;
                            }
                            let i = next.fetch_add(1, Relaxed);
                            let Some(rows) = chunks.get(i) else { break };
                            let mut report = |_: usize| {
                                rows_done.fetch_add(1, Relaxed);
                            };
                            let part = shared.chunk(rows.clone(), &mut buffers, &mut report, None);
                            done.lock()
                                .unwrap_or_else(std::sync::PoisonError::into_inner)
                                .push((i, part));
                        }
                    })
                })
                .collect();
            while workers.iter().any(|w| !w.is_finished()) {
                let rows = rows_done.load(std::sync::atomic::Ordering::Relaxed);
                progress((rows * REPORT_EVERY) as f32 / n as f32);
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        });
        let mut done = done
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        done.sort_by_key(|(i, _)| *i);
        done.into_iter().map(|(_, part)| part).collect()
    };
    // Joined into vectors of the exact size, each part freed once copied: no doubling of the
    // minima (on large databases the largest vector of the build).
    let mut result = StreamResult {
        minima: Vec::with_capacity(parts.iter().map(|p| p.minima.len()).sum()),
        samples: Vec::with_capacity(parts.iter().map(|p| p.samples.len()).sum()),
        cells: 0,
    };
    for part in parts {
        result.minima.extend_from_slice(&part.minima);
        result.samples.extend_from_slice(&part.samples);
        result.cells += part.cells;
    }
    progress(1.0);
    result
}

/// Rows per chunk of the stream (a multiple of [`RESTART`] and [`BLOCK`]): each chunk recomputes
/// one block of GEMM rows and one row of context, a few per cent of its work.
const CHUNK: usize = 2048;

/// A chunk reports progress every this many rows.
pub(super) const REPORT_EVERY: usize = 256;

#[cfg(test)]
mod tests;
