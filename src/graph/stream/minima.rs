//! The local-minimum screen of one streamed row.

use super::LocalMinimum;
use crate::graph::layout::WindowLayout;

/// Which cells of a row a tile screens: row `a`, columns `[first, end)` (the tile's own
/// diagonals). The tile's rows hold column `b` of row `r` at index `b + 2 − r − (first − a)`.
#[derive(Debug, Clone, Copy)]
pub(super) struct TileRow {
    pub a: usize,
    pub first: usize,
    pub end: usize,
}

/// Appends the local minima of row `tile.a` among columns `[tile.first, tile.end)` (its 8
/// neighbours all compared, and not lower by more than the rounding bound). `rows` are the
/// tile's rows `a − 1`, `a` and `a + 1`; `bound` is the rounding bound's terms (each window's
/// magnitude, their largest, the relative rounding); `flat_kept` is the clip (its first frame)
/// whose one plateau cell the row kept last, perhaps in an earlier tile.
#[inline(always)]
pub(super) fn find_minima(
    rows: [&[f32]; 3],
    tile: TileRow,
    layout: &WindowLayout,
    bound: (Option<&Vec<f32>>, f32, f32),
    cap: f32,
    flat_kept: &mut Option<usize>,
    out: &mut Vec<LocalMinimum>,
) {
    let (mag, mag_max, rounding) = bound;
    let a = tile.a;
    let n = layout.n;
    if !layout.valid(a) {
        return;
    }
    let [up, mid, down] = rows;
    // Index of column b in row a; the row above holds it one further on, the row below one
    // before.
    let d0 = tile.first - a;
    let at = |b: usize| b + 2 - a - d0;
    let mut mask: Vec<u8> = Vec::new();
    for (clip, lo, hi) in layout.ranges(a) {
        let (lo, hi) = (lo.max(1).max(tile.first), hi.min(n - 2).min(tile.end - 1));
        if lo > hi {
            continue;
        }
        // A branch-free first pass (vectorises): no neighbour left, right, up or down lower by
        // more than the f32 rounding bound. The tolerance keeps minima that f32 noise shifts or
        // flattens; the f64 descent afterwards finds the true minimum of each basin.
        let tol = rounding * mag.map_or(1.0, |m| m[a] + mag_max);
        let (il, ih) = (at(lo), at(hi));
        let m = &mid[il..=ih];
        let (l, r) = (&mid[il - 1..ih], &mid[il + 1..=ih + 1]);
        let (u, dn) = (&up[il + 1..=ih + 1], &down[il - 1..ih]);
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
        for i in hits {
            let b = lo + i;
            let ib = at(b);
            let d = mid[ib];
            let neighbours = [
                up[ib],
                up[ib + 1],
                up[ib + 2],
                mid[ib - 1],
                mid[ib + 1],
                down[ib - 2],
                down[ib - 1],
                down[ib],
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
                    if *flat_kept == Some(clip) {
                        continue;
                    }
                    *flat_kept = Some(clip);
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
