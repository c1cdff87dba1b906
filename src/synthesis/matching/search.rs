//! The nearest frame to a query, exactly, without comparing every frame: a k-d tree of boxes.
//! The candidates are measured along their principal axes (`principal.rs`), split in halves at
//! the median of the dimension where they spread most, down to a few frames per leaf, and each
//! node keeps the box around its frames (as Holden's motion-matching controller keeps boxes
//! around blocks of frames, `orangeduck/Motion-Matching`, `database.h`; a tree of them over
//! single frames rather than two flat levels over runs of 16 frames cuts the p99 by 8–17×,
//! docs/measurements.md). The search descends nearer box first and skips a box farther than
//! the best frame so far. A box's distance never exceeds any of its frames' (each term is at
//! most the frame's and the sums run in the same order), and a frame replaces the best when
//! nearer, or as near with a lower row, so the answer is the brute-force scan's first nearest
//! frame, ties included.

use super::features::MatchFeatures;
use super::principal::PrincipalAxes;
use crate::graph::MotionGraph;
use crate::synthesis::PoseTable;

/// At most this many frames in a leaf (4, 8 and 16 measured: 16 has the lowest p99;
/// docs/measurements.md, "A cheaper box").
const LEAF: usize = 16;

/// The most candidate frames a second of capture gives (see [`MatchIndex::new`]).
const MAX_CANDIDATE_RATE: f64 = 60.0;

/// The frames matching may jump to, their features, and the tree of boxes over them.
#[derive(Debug, Clone)]
pub struct MatchIndex {
    /// Every row's features.
    pub features: MatchFeatures,
    /// Candidate rows, as `(first, end)` row ranges (end exclusive), in row order, every
    /// `stride`th row of each from its first.
    ranges: Vec<(u32, u32)>,
    stride: u32,
    /// The graph node each range lies in (empty for [`Self::over_ranges`]).
    nodes: Vec<u32>,
    /// The candidates' principal axes, in which the search measures.
    axes: PrincipalAxes,
    /// The candidates' table rows, in the order of the tree's leaves.
    rows: Vec<u32>,
    /// The candidates' features along `axes`, in the same order ([`Self::width`] each: the
    /// dimensions, then zeros to a whole number of lanes, so no sum has a scalar tail).
    projected: Vec<f32>,
    /// The tree, root first, numbered breadth first (a split's children side by side).
    tree: Vec<TreeNode>,
    /// Each tree node's box, `2 × width` numbers laid out as [`interleaved`] says.
    bounds: Vec<f32>,
}

/// A node of the tree.
#[derive(Debug, Clone, Copy)]
enum TreeNode {
    /// The candidates `first..end` (in leaf order).
    Leaf { first: u32, end: u32 },
    /// Two children: `first` and the node after it.
    Split { first: u32 },
}

/// The nearest candidate frame to a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    /// Its table row.
    pub row: usize,
    /// The squared feature distance.
    pub cost: f32,
}

impl Match {
    /// Whether a frame at `cost` in `row` is the better answer: nearer, or as near and
    /// earlier (the brute-force scan's first nearest).
    fn beaten_by(&self, cost: f32, row: usize) -> bool {
        cost < self.cost || (cost == self.cost && row < self.row)
    }
}

impl MatchIndex {
    /// The index over the frames of `graph`'s nodes whose whole future trajectory (1 s) lies
    /// inside their clip (a frame nearer its clip's end would be compared on a future the
    /// capture does not hold), at most 60 of them a second of capture.
    pub fn new(features: MatchFeatures, graph: &MotionGraph, table: &PoseTable) -> Self {
        let horizon = features.future_frames[2];
        let mut ranges: Vec<(u32, u32, u32)> = graph
            .nodes
            .iter()
            .enumerate()
            .filter_map(|(i, n)| {
                let c = n.clip as usize;
                let len = table.clip_len[c];
                let last = (n.end as usize).min(len.checked_sub(horizon + 1)?);
                (n.start as usize <= last).then(|| {
                    let first = table.clip_start[c] + n.start as usize;
                    (
                        first as u32,
                        (table.clip_start[c] + last + 1) as u32,
                        i as u32,
                    )
                })
            })
            .collect();
        ranges.sort_unstable();
        let nodes = ranges.iter().map(|r| r.2).collect();
        // Candidates at most 60 a second (every second frame of 120 fps capture): Holden's
        // controller's rate. A jump lands within 1/120 s of where it would have, and the
        // search has half the frames to look through (on CMU 16 under a random stick: turns,
        // paces, spin and acceleration as with every frame; docs/measurements.md).
        let stride = (table.fps / MAX_CANDIDATE_RATE).round().max(1.0) as u32;
        let ranges = ranges.iter().map(|r| (r.0, r.1)).collect();
        let mut index = Self::over_strided_ranges(features, ranges, stride);
        index.nodes = nodes;
        index
    }

    /// The index over explicit row ranges (end exclusive, in row order, not overlapping).
    pub fn over_ranges(features: MatchFeatures, ranges: Vec<(u32, u32)>) -> Self {
        Self::over_strided_ranges(features, ranges, 1)
    }

    /// The index over every `stride`th row of each range, from its first.
    fn over_strided_ranges(features: MatchFeatures, ranges: Vec<(u32, u32)>, stride: u32) -> Self {
        let dims = features.dims;
        let stride = stride.max(1);
        let rows: Vec<u32> = ranges
            .iter()
            .flat_map(|&(a, b)| (a..b).step_by(stride as usize))
            .collect();
        let candidates: Vec<&[f32]> = rows.iter().map(|&r| features.row(r as usize)).collect();
        let axes = PrincipalAxes::of(dims, &candidates);
        let width = dims.next_multiple_of(LANES);
        let mut projected = vec![0.0f32; rows.len() * width];
        for (&r, out) in rows.iter().zip(projected.chunks_mut(width)) {
            axes.project(features.row(r as usize), out);
        }
        let mut order: Vec<u32> = (0..rows.len() as u32).collect();
        let mut index = MatchIndex {
            features,
            ranges,
            stride,
            nodes: Vec::new(),
            axes,
            rows: Vec::new(),
            projected: Vec::new(),
            tree: Vec::new(),
            bounds: Vec::new(),
        };
        if !order.is_empty() {
            index.build(&mut order, &projected, width);
        }
        index.rows = order.iter().map(|&i| rows[i as usize]).collect();
        index.projected = order
            .iter()
            .flat_map(|&i| &projected[i as usize * width..(i as usize + 1) * width])
            .copied()
            .collect();
        index
    }

    /// The tree over the candidates `order` (`points` holds their projected features by
    /// candidate number, `dims` each), reordering `order` as its leaves hold it. Nodes are
    /// numbered breadth first, so a split's two children, whose boxes the search reads
    /// together, lie side by side in memory.
    fn build(&mut self, order: &mut [u32], points: &[f32], dims: usize) {
        let point = |i: u32| &points[i as usize * dims..(i as usize + 1) * dims];
        // Each node's candidates, as a range of `order` (which is leaf order).
        let mut spans = vec![(0usize, order.len())];
        let mut n = 0;
        while n < spans.len() {
            let (a, b) = spans[n];
            let bounds = bounds_of(order[a..b].iter().map(|&i| point(i)), dims);
            self.bounds.extend(interleaved(&bounds, dims));
            if b - a <= LEAF {
                self.tree.push(TreeNode::Leaf {
                    first: a as u32,
                    end: b as u32,
                });
            } else {
                // Halves at the median of the dimension whose frames spread most.
                let widest = (0..dims)
                    .max_by(|&i, &j| {
                        (bounds[dims + i] - bounds[i]).total_cmp(&(bounds[dims + j] - bounds[j]))
                    })
                    .unwrap_or(0);
                let half = (b - a) / 2;
                order[a..b].select_nth_unstable_by(half, |&x, &y| {
                    point(x)[widest].total_cmp(&point(y)[widest])
                });
                self.tree.push(TreeNode::Split {
                    first: spans.len() as u32,
                });
                spans.push((a, a + half));
                spans.push((a + half, b));
            }
            n += 1;
        }
    }

    /// Candidate frames.
    pub fn candidates(&self) -> usize {
        self.ranges.iter().map(|&(a, b)| (b - a) as usize).sum()
    }

    /// The candidate range holding `row`.
    fn range_of(&self, row: usize) -> Option<usize> {
        let i = self.ranges.partition_point(|&(_, b)| b as usize <= row);
        self.ranges
            .get(i)
            .is_some_and(|&(a, b)| a as usize <= row && row < b as usize)
            .then_some(i)
    }

    /// Whether `row` is a candidate.
    pub fn is_candidate(&self, row: usize) -> bool {
        self.range_of(row)
            .is_some_and(|i| (row - self.ranges[i].0 as usize).is_multiple_of(self.stride as usize))
    }

    /// The graph node a candidate `row` lies in (`None` for other rows, and for an index made
    /// by [`Self::over_ranges`]).
    pub fn node_of(&self, row: usize) -> Option<usize> {
        self.nodes.get(self.range_of(row)?).map(|&n| n as usize)
    }

    /// The nearest candidate to `query` (normalised features, [`MatchFeatures::dims`] long);
    /// `None` without candidates or for a query with a non-finite number.
    pub fn search(&self, query: &[f32]) -> Option<Match> {
        self.search_below(query, f32::INFINITY)
    }

    /// [`Self::search`]'s answer if it costs less than `bound`, else `None`. A character
    /// jumps only to a frame cheaper than playing on by a margin, and most searches find
    /// none: starting from that bound, the tree proves it after a few boxes.
    pub fn search_below(&self, query: &[f32], bound: f32) -> Option<Match> {
        if !self.accepts(query) {
            return None;
        }
        self.search_projected_below(&self.project(query), bound)
    }

    /// [`Self::search_below`] `factor` times playing on's cost ([`Self::cost`] of `row`): what
    /// a steering character asks, with the query projected once.
    pub fn search_beating(&self, query: &[f32], row: usize, factor: f32) -> Option<Match> {
        if !self.accepts(query) {
            return None;
        }
        let query = self.project(query);
        let playing = distance(&query, &self.project(self.features.row(row)), f32::INFINITY);
        self.search_projected_below(&query, playing * factor)
    }

    /// Whether `query` can be searched for: as long as a frame's features, every number
    /// finite, and candidates to compare.
    fn accepts(&self, query: &[f32]) -> bool {
        query.len() == self.features.dims
            && query.iter().all(|v| v.is_finite())
            && !self.tree.is_empty()
    }

    /// [`Self::search_below`] for a query already along the principal axes.
    fn search_projected_below(&self, query: &[f32], bound: f32) -> Option<Match> {
        let dims = self.width();
        let mut best = Match {
            row: usize::MAX,
            cost: bound,
        };
        let bounds = |n: u32| &self.bounds[n as usize * 2 * dims..(n as usize + 1) * 2 * dims];
        // Nodes still to visit, with their boxes' distances; the nearer child is popped first.
        let mut stack: Vec<(u32, f32)> = Vec::with_capacity(64);
        stack.push((0, box_distance(query, bounds(0), f32::INFINITY)));
        while let Some((n, near)) = stack.pop() {
            if near > best.cost {
                continue;
            }
            match self.tree[n as usize] {
                TreeNode::Leaf { first, end } => {
                    for k in first as usize..end as usize {
                        let c = distance(query, self.point(k), best.cost);
                        let row = self.rows[k] as usize;
                        if best.beaten_by(c, row) {
                            best = Match { row, cost: c };
                        }
                    }
                }
                TreeNode::Split { first } => {
                    let a = (first, box_distance(query, bounds(first), best.cost));
                    let b = (first + 1, box_distance(query, bounds(first + 1), best.cost));
                    let (near, far) = if a.1 <= b.1 { (a, b) } else { (b, a) };
                    for child in [far, near] {
                        if child.1 <= best.cost {
                            stack.push(child);
                        }
                    }
                }
            }
        }
        // A frame at exactly `bound` may have been taken (a tie with no row): not below it.
        (best.row != usize::MAX && best.cost < bound).then_some(best)
    }

    /// [`Self::search`] by comparing every candidate (the reference the tests hold it to).
    pub fn search_brute_force(&self, query: &[f32]) -> Option<Match> {
        if !self.accepts(query) {
            return None;
        }
        let query = &self.project(query);
        let mut best: Option<Match> = None;
        for (k, &row) in self.rows.iter().enumerate() {
            let c = distance(query, self.point(k), f32::INFINITY);
            if best.is_none_or(|m| m.beaten_by(c, row as usize)) {
                best = Some(Match {
                    row: row as usize,
                    cost: c,
                });
            }
        }
        best
    }

    /// The squared distance from `query` to `row`'s features (measured along the principal
    /// axes, as the search measures).
    pub fn cost(&self, query: &[f32], row: usize) -> f32 {
        distance(
            &self.project(query),
            &self.project(self.features.row(row)),
            f32::INFINITY,
        )
    }

    /// `x` along the principal axes.
    fn project(&self, x: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; self.width()];
        self.axes.project(x, &mut out);
        out
    }

    /// Numbers per projected candidate: the dimensions rounded up to whole lanes.
    fn width(&self) -> usize {
        self.features.dims.next_multiple_of(LANES)
    }

    /// The projected features of the `k`th candidate in leaf order.
    fn point(&self, k: usize) -> &[f32] {
        let dims = self.width();
        &self.projected[k * dims..(k + 1) * dims]
    }
}

/// Numbers summed side by side: a distance's terms go to eight running sums (dimension `d`
/// to sum `d % 8`), which the compiler keeps in vector registers, and the eight are added in a
/// fixed order. [`distance`] and [`box_distance`] sum the same way, so a box's distance stays
/// at most any of its points'.
const LANES: usize = 8;

/// The sum of the running sums, in a fixed order.
#[inline(always)]
fn total(acc: &[f32; LANES]) -> f32 {
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
}

/// Squared distance, stopping (with a value > `limit`) once it passes `limit`.
fn distance(q: &[f32], x: &[f32], limit: f32) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (qs, qr) = q.as_chunks::<LANES>();
    let (xs, xr) = x.as_chunks::<LANES>();
    for (a, b) in qs.iter().zip(xs) {
        for j in 0..LANES {
            let d = a[j] - b[j];
            acc[j] += d * d;
        }
        let sum = total(&acc);
        if sum > limit {
            return sum;
        }
    }
    for (j, (u, v)) in qr.iter().zip(xr).enumerate() {
        let d = u - v;
        acc[j] += d * d;
    }
    total(&acc)
}

/// Squared distance from `q` to the box `bounds` ([`interleaved`]): a lower bound on the
/// distance to every point in it. Each term is at most the point's (rounding is monotone),
/// and the terms are summed as [`distance`] sums them, so it never exceeds the point's.
fn box_distance(q: &[f32], bounds: &[f32], limit: f32) -> f32 {
    // The positive one of the two gaps (at most one is, lo ≤ hi), or 0. Written as
    // comparisons, which compile to the processor's max (`f32::max` adds NaN handling, and no
    // number here is NaN).
    let max = |a: f32, b: f32| if a > b { a } else { b };
    let gap = |v: f32, lo: f32, hi: f32| max(max(lo - v, v - hi), 0.0);
    let mut acc = [0.0f32; LANES];
    let (qs, _) = q.as_chunks::<LANES>();
    let (bs, _) = bounds.as_chunks::<{ 2 * LANES }>();
    for (a, b) in qs.iter().zip(bs) {
        for j in 0..LANES {
            let g = gap(a[j], b[j], b[LANES + j]);
            acc[j] += g * g;
        }
        let sum = total(&acc);
        if sum > limit {
            return sum;
        }
    }
    total(&acc)
}

/// A box (`dims` minima, then `dims` maxima; `dims` a whole number of lanes) as the search
/// reads it: each lane's worth of minima followed by the same dimensions' maxima, so a
/// distance that stops after its first lanes reads one stretch of memory.
fn interleaved(bounds: &[f32], dims: usize) -> impl Iterator<Item = f32> + '_ {
    (0..dims).step_by(LANES).flat_map(move |c| {
        bounds[c..c + LANES]
            .iter()
            .chain(&bounds[dims + c..dims + c + LANES])
            .copied()
    })
}

/// The box around `points` (each `dims` long): `dims` minima, then `dims` maxima.
fn bounds_of<'a>(points: impl Iterator<Item = &'a [f32]>, dims: usize) -> Vec<f32> {
    let mut out = [vec![f32::INFINITY; dims], vec![f32::NEG_INFINITY; dims]].concat();
    for x in points {
        for d in 0..dims {
            out[d] = out[d].min(x[d]);
            out[dims + d] = out[dims + d].max(x[d]);
        }
    }
    out
}
