//! Exact f64 values for the stream's f32 minima.

use super::super::features::Features;
use super::super::layout::WindowLayout;
use super::super::metric::Metric;
use super::super::stream::LocalMinimum;
use crate::ground::Alignment;
// Hashed many times per minimum: the fast (foldhash) maps, not SipHash.
use bevy::platform::collections::{HashMap, HashSet};

/// Exact f64 values for streamed minima. Where the f32 ordering is not trustworthy, a descent
/// in f64 finds the true local minimum nearby (the f32 form's rounding is larger than the
/// differences between neighbours at the bottom of a valley).
pub(super) struct Refiner<'a> {
    f: &'a Features,
    metric: Metric,
    /// Exact values asked for again (snaps, bridges), by window pair.
    memo: HashMap<(u32, u32), (f64, Alignment)>,
    /// The window pairs found so far: millions on large databases, so kept as `u32` pairs
    /// (frames are `u32` throughout the graph).
    seen: HashSet<(u32, u32)>,
}

/// A window pair as the refiner's sets key it.
fn key(a: usize, b: usize) -> (u32, u32) {
    (a as u32, b as u32)
}

impl<'a> Refiner<'a> {
    pub(super) fn new(f: &'a Features, metric: Metric) -> Self {
        Self {
            f,
            metric,
            memo: HashMap::new(),
            seen: HashSet::new(),
        }
    }

    pub(super) fn exact(&mut self, a: usize, b: usize) -> (f64, Alignment) {
        let (f, metric) = (self.f, self.metric);
        *self
            .memo
            .entry(key(a, b))
            .or_insert_with(|| f.exact(metric, a, b))
    }

    /// The exact value of a streamed minimum `m`: at its own cell, or, where it was found on a
    /// subsampled copy ([`LocalMinimum::approximate`]), at the full-rate minimum a descent
    /// finds from it (its own cell where the descent leaves the compared region).
    pub(super) fn settle(&mut self, layout: &WindowLayout, m: &LocalMinimum) -> Refined {
        let (a, b) = (m.a as usize, m.b as usize);
        if m.approximate
            && let Some(found) = descend(self.f, self.metric, layout, m)
        {
            return found;
        }
        let (d, al) = self.exact(a, b);
        (a, b, d, al)
    }

    /// Whether `m` lies within three cells of a minimum already found: tolerant candidates
    /// cluster around each true minimum, and its basin has been searched.
    pub(super) fn near_found(&self, m: &LocalMinimum) -> bool {
        let (a, b) = (m.a as usize, m.b as usize);
        (-3isize..=3).any(|da| {
            (-3isize..=3).any(|db| {
                let (na, nb) = (a as isize + da, b as isize + db);
                na >= 0 && nb >= 0 && self.seen.contains(&key(na as usize, nb as usize))
            })
        })
    }

    /// A descent's minimum, if it is at most `threshold` and not found before.
    pub(super) fn accept(&mut self, found: Option<Refined>, threshold: f64) -> Option<Refined> {
        let (a, b, d, al) = found?;
        (d <= threshold && self.seen.insert(key(a, b))).then_some((a, b, d, al))
    }

    /// The true local minimum near `m`, if it is at most `threshold` and not found before.
    ///
    /// With `skip_visited`, a candidate near a minimum already found is skipped (its basin has
    /// been searched): the builder's shortcut, not used when every minimum is wanted.
    #[cfg(test)]
    fn refine(
        &mut self,
        layout: &WindowLayout,
        m: &LocalMinimum,
        threshold: f64,
        skip_visited: bool,
    ) -> Option<Refined> {
        if skip_visited && self.near_found(m) {
            return None;
        }
        let found = descend(self.f, self.metric, layout, m);
        self.accept(found, threshold)
    }
}

/// Slides from `(a, b)` along its diagonal while a neighbour there is lower, updating the
/// window sums two frames at a time. `None` when the valley leaves the compared region.
fn slide(
    f: &Features,
    layout: &WindowLayout,
    mut a: usize,
    mut b: usize,
    mut d: f64,
    mut al: Alignment,
) -> Option<(usize, usize, f64, Alignment)> {
    let k = f.window;
    let mut sums = f.point_cloud_sums(a, b, 0..k);
    let add = |s: &mut [f64; 9], t: &[f64; 9], sign: f64| {
        for (x, y) in s.iter_mut().zip(t) {
            *x += sign * y;
        }
    };
    let mut dir = 0isize;
    for _ in 0..4 * k {
        let mut moved = false;
        for step in [1isize, -1] {
            if dir != 0 && step != dir {
                continue;
            }
            let (na, nb) = (a as isize + step, b as isize + step);
            if na < 0 {
                continue;
            }
            let (na, nb) = (na as usize, nb as usize);
            if !layout.comparable(na, nb) {
                // The valley runs into the edge of the compared region this way: the
                // neighbour test below decides whether the cell reached is a minimum.
                continue;
            }
            let mut next = sums;
            if step == 1 {
                add(&mut next, &f.point_cloud_sums(a, b, 0..1), -1.0);
                add(&mut next, &f.point_cloud_sums(a, b, k..k + 1), 1.0);
            } else {
                add(&mut next, &f.point_cloud_sums(a, b, k - 1..k), -1.0);
                add(&mut next, &f.point_cloud_sums(na, nb, 0..1), 1.0);
            }
            let (nd, nal) = f.point_cloud_finish(&next, na, nb);
            if nd < d {
                (a, b, d, al, sums) = (na, nb, nd, nal, next);
                dir = step;
                moved = true;
                break;
            }
        }
        if !moved {
            break;
        }
    }
    Some((a, b, d, al))
}

/// A refined minimum: its window pair, exact distance and alignment.
pub(super) type Refined = (usize, usize, f64, Alignment);

/// The true (f64) local minimum of the basin a streamed minimum `m` lies in, found by descent
/// from it where its f32 margin is not trustworthy; `None` when the valley leaves the compared
/// region or the descent does not settle. Reads nothing but its arguments, so the build runs
/// many at once.
pub(super) fn descend(
    f: &Features,
    metric: Metric,
    layout: &WindowLayout,
    m: &LocalMinimum,
) -> Option<Refined> {
    let mut memo: HashMap<(usize, usize), (f64, Alignment)> = HashMap::new();
    let mut exact =
        |a: usize, b: usize| *memo.entry((a, b)).or_insert_with(|| f.exact(metric, a, b));
    let (mut a, mut b) = (m.a as usize, m.b as usize);
    let (mut d, mut al) = exact(a, b);
    if m.margin < 1.0 {
        for step in 0..=MAX_DESCENT {
            if step == MAX_DESCENT {
                // Still sliding: not near a minimum (its own candidate will find it).
                return None;
            }
            if metric == Metric::PointCloud {
                // Valleys run along diagonals: slide along ours first, two frames a step.
                (a, b, d, al) = slide(f, layout, a, b, d, al)?;
            }
            let mut best = (d, a, b, al);
            for (da, db) in NEIGHBOURS {
                let (na, nb) = (a as isize + da, b as isize + db);
                if na < 0 || nb < 0 {
                    return None;
                }
                let (na, nb) = (na as usize, nb as usize);
                let (na, nb) = (na.min(nb), na.max(nb));
                if !layout.comparable(na, nb) {
                    // The valley runs into the edge of the compared region.
                    return None;
                }
                let (nd, nal) = exact(na, nb);
                if nd < best.0 {
                    best = (nd, na, nb, nal);
                }
            }
            if best.1 == a && best.2 == b {
                break;
            }
            (d, a, b, al) = best;
        }
    }
    Some((a, b, d, al))
}

/// [`descend`] for every minimum of `minima`, on up to `threads` threads, in order.
pub(super) fn descend_all(
    f: &Features,
    metric: Metric,
    layout: &WindowLayout,
    minima: &[LocalMinimum],
    threads: usize,
) -> Vec<Option<Refined>> {
    let threads = threads.clamp(1, minima.len().div_ceil(64).max(1));
    if threads == 1 {
        return minima
            .iter()
            .map(|m| descend(f, metric, layout, m))
            .collect();
    }
    let per = minima.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let parts: Vec<_> = minima
            .chunks(per)
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|m| descend(f, metric, layout, m))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        parts
            .into_iter()
            .flat_map(|p| p.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}

/// Every refined local minimum at or below `threshold` (for tests against a naive search).
#[cfg(test)]
fn refine_all(
    f: &Features,
    metric: Metric,
    layout: &WindowLayout,
    minima: &[LocalMinimum],
    threshold: f64,
) -> Vec<(usize, usize, f64, Alignment)> {
    let mut r = Refiner::new(f, metric);
    let slack = threshold * 0.05 + 1e-5;
    minima
        .iter()
        .filter(|m| m.d as f64 <= threshold + slack)
        .filter_map(|m| r.refine(layout, m, threshold, false))
        .collect()
}

/// Most downhill steps from a streamed candidate to the true (f64) minimum: f32 rounding moves
/// a minimum by a cell or two, not more.
const MAX_DESCENT: usize = 8;

const NEIGHBOURS: [(isize, isize); 8] = [
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, -1),
    (0, 1),
    (1, -1),
    (1, 0),
    (1, 1),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::metric::default_joint_weights;
    use crate::graph::stream::{Screen, stream};
    use crate::graph::test_data::small_db;

    /// The fast path (f32 GEMM stream, then f64 refinement) against a naive search: every
    /// compared cell evaluated exactly, local minima by the same 8-neighbour rule.
    #[test]
    fn fast_path_equals_a_naive_search() {
        let db = small_db();
        let k = 16;
        let weights = default_joint_weights(&db.skeleton);
        let (poses, positions) = db.poses_and_positions();
        let features = Features::new(&db, Metric::PointCloud, &weights, k, &positions, &poses);
        let starts = db.clip_starts();
        let layout = WindowLayout::new(&starts, k, k);
        let n = layout.n;
        // Naive: the whole upper triangle in f64.
        let mut full = vec![f64::INFINITY; n * n];
        for a in 0..n {
            for b in a..n {
                if layout.comparable(a, b) {
                    full[a * n + b] = features.point_cloud(a, b).0;
                }
            }
        }
        let at = |a: isize, b: isize| -> f64 {
            if a < 0 || b < 0 || a as usize >= n || b as usize >= n {
                return f64::INFINITY;
            }
            let (a, b) = (a.min(b) as usize, a.max(b) as usize);
            full[a * n + b]
        };
        let mut naive_minima = Vec::new();
        for a in 0..n as isize {
            for b in a..n as isize {
                let d = at(a, b);
                if d.is_finite()
                    && NEIGHBOURS.iter().all(|(da, db)| {
                        let v = at(a + da, b + db);
                        v.is_finite() && d <= v
                    })
                {
                    naive_minima.push((a as usize, b as usize, d));
                }
            }
        }
        let mut values: Vec<f64> = naive_minima.iter().map(|m| m.2).collect();
        values.sort_by(f64::total_cmp);
        let threshold = values[values.len() / 3];
        let mut naive: Vec<(usize, usize)> = naive_minima
            .iter()
            .filter(|m| m.2 <= threshold)
            .map(|m| (m.0, m.1))
            .collect();
        naive.sort();

        // Fast: the streamed f32 values, close to the exact ones everywhere.
        let mut mean = 0.0;
        let mut count = 0.0;
        for v in full.iter().filter(|v| v.is_finite()) {
            mean += v;
            count += 1.0;
        }
        mean /= count;
        let mut worst = 0.0f64;
        let mut seen = vec![false; n * n];
        let mut sink = |a: usize, b0: usize, cells: &[f32]| {
            for (b, &v) in (b0..).zip(cells) {
                seen[a * n + b] = true;
                let exact = full[a * n + b];
                if exact.is_finite() {
                    assert!(v.is_finite(), "cell ({a}, {b}) not streamed");
                    worst = worst.max((v as f64 - exact).abs() / exact.max(mean));
                } else {
                    assert!(
                        !v.is_finite(),
                        "cell ({a}, {b}) streamed but not comparable"
                    );
                }
            }
        };
        let found = stream(
            &features,
            Metric::PointCloud,
            &layout,
            Screen {
                cap: f32::INFINITY,
                sample_every: crate::graph::stream::SAMPLE,
                row_cap: usize::MAX,
                cancel: None,
                memory: crate::graph::build::STREAM_MEMORY,
                tile: None,
            },
            1,
            &mut |_| {},
            Some(&mut sink),
        );
        // The f32 screen is within 1e-3 of each value (relative to it, or to the mean distance
        // for values below the mean); the transitions themselves are exact.
        assert!(
            worst <= 1e-3,
            "f32 stream off by {worst:e} relative (mean distance {mean:e})"
        );
        eprintln!("f32 screen: worst relative error {worst:e}");
        for a in 0..n {
            for b in a..n {
                assert!(
                    seen[a * n + b] || !full[a * n + b].is_finite(),
                    "cell ({a}, {b}) never reached the sink"
                );
            }
        }
        let refined = refine_all(
            &features,
            Metric::PointCloud,
            &layout,
            &found.minima,
            threshold,
        );
        let mut fast: Vec<(usize, usize)> = refined.iter().map(|r| (r.0, r.1)).collect();
        fast.sort();
        assert!(naive.len() > 20, "only {} naive transitions", naive.len());
        assert_eq!(fast, naive, "the fast path found other transitions");
        for r in &refined {
            let exact = full[r.0 * n + r.1];
            assert!((r.2 - exact).abs() <= 1e-4 * exact.abs().max(1e-12));
        }
    }
}
