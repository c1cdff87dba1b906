//! The local-minimum screen of one streamed row.

use super::LocalMinimum;
use crate::graph::layout::WindowLayout;

/// Appends the local minima of row `a` (its 8 neighbours all compared, and not lower by more
/// than the rounding bound).
#[inline(always)]
#[allow(
    clippy::too_many_arguments,
    reason = "the innermost screen, inlined into the stream: its inputs stay in registers"
)]
pub(super) fn find_minima(
    d_rows: &[f32],
    n: usize,
    a: usize,
    layout: &WindowLayout,
    mag: Option<&Vec<f32>>,
    mag_max: f32,
    rounding: f32,
    cap: f32,
    out: &mut Vec<LocalMinimum>,
) {
    if !layout.valid(a) {
        return;
    }
    let row = |r: usize| &d_rows[(r % 3) * n..(r % 3 + 1) * n];
    let (up, mid, down) = (row(a - 1), row(a), row(a + 1));
    let mut mask: Vec<u8> = Vec::new();
    for (_, lo, hi) in layout.ranges(a) {
        let (lo, hi) = (lo.max(1), hi.min(n - 2));
        if lo > hi {
            continue;
        }
        // A branch-free first pass (vectorises): no neighbour left, right, up or down lower by
        // more than the f32 rounding bound. The tolerance keeps minima that f32 noise shifts or
        // flattens; the f64 descent afterwards finds the true minimum of each basin.
        let tol = rounding * mag.map_or(1.0, |m| m[a] + mag_max);
        let m = &mid[lo..=hi];
        let (l, r) = (&mid[lo - 1..hi], &mid[lo + 1..=hi + 1]);
        let (u, dn) = (&up[lo..=hi], &down[lo..=hi]);
        mask.clear();
        mask.extend(
            m.iter()
                .zip(l)
                .zip(r)
                .zip(u)
                .zip(dn)
                .map(|((((&d, &l), &r), &u), &dn)| {
                    let strict = (d <= l) & (d <= r) & (d <= u) & (d <= dn);
                    let t = d - tol;
                    let tolerant = (t <= l) & (t <= r) & (t <= u) & (t <= dn) & (d <= cap);
                    u8::from(strict | tolerant)
                }),
        );
        let hits = mask.chunks(8).enumerate().flat_map(|(c, chunk)| {
            let any = chunk.iter().fold(0u8, |acc, &v| acc | v);
            let base = c * 8;
            chunk
                .iter()
                .enumerate()
                .filter(move |(_, v)| any != 0 && **v != 0)
                .map(move |(i, _)| base + i)
        });
        // A flat cell (every neighbour within the rounding bound of it) is one of a plateau:
        // a pose held still compared with itself or another still stretch, where every cell
        // passes the test. One per row and clip is kept, so a held pose costs a candidate per
        // frame, not one per pair of frames (a 20,000-frame stand made 200 million).
        let mut flat_kept = false;
        for i in hits {
            let b = lo + i;
            let d = mid[b];
            let neighbours = [
                up[b - 1],
                up[b],
                up[b + 1],
                mid[b - 1],
                mid[b + 1],
                down[b - 1],
                down[b],
                down[b + 1],
            ];
            let slack = if d <= cap { tol } else { 0.0 };
            if neighbours.iter().all(|&v| d - slack <= v && v.is_finite()) {
                // Flat: the neighbours within a few f32 ulps of the cell's terms (what adding
                // and taking off the same products leaves), or the cell itself no further from
                // 0 than rounding: far tighter than any real valley's floor.
                let terms = mag.map_or(1.0, |m| m[a] + m[b]);
                if d <= terms * rounding
                    || neighbours.iter().all(|&v| v - d <= terms * FLAT_ROUNDING)
                {
                    if flat_kept {
                        continue;
                    }
                    flat_kept = true;
                }
                let next = neighbours.iter().fold(f32::INFINITY, |m, &v| m.min(v));
                // The f32 ordering is trusted only beyond a conservative bound (40× the
                // screening tolerance): the f32 error at a cell can exceed the tolerance.
                let scale = mag.map_or(1.0, |m| m[a] + m[b]).max(1e-6) * rounding * 40.0;
                out.push(LocalMinimum {
                    a: a as u32,
                    b: b as u32,
                    d,
                    margin: (next - d) / scale,
                    strict: next >= d,
                    approximate: false,
                });
            }
        }
    }
}

/// Relative f32 rounding of a cell whose neighbours count as equal to it (a plateau).
const FLAT_ROUNDING: f32 = 1e-7;
