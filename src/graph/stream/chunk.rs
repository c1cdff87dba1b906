//! One chunk of rows of the streamed distance matrix: GEMM rows into a ring, running window
//! sums along the diagonals, the distances of each row, and its minima and samples.

use super::gemm::GemmOperands;
use super::minima::find_minima;
use super::{BLOCK, REPORT_EVERY, RowSink, Screen, StreamResult};
use crate::graph::features::Features;
use crate::graph::layout::WindowLayout;
use crate::graph::metric::Metric;

pub(super) struct PointCloudStats {
    x: Vec<f32>,
    z: Vec<f32>,
    s: Vec<f32>,
    /// Per window: a bound on |terms| for the rounding estimate.
    mag: Vec<f32>,
}

pub(super) fn point_cloud_stats(f: &Features) -> PointCloudStats {
    let (n, j, k) = (f.n, f.joints, f.window);
    // Per-frame weighted sums, then window sums by prefix sums (f64).
    let mut px = vec![0.0f64; n + 1];
    let mut pz = vec![0.0f64; n + 1];
    let mut ps = vec![0.0f64; n + 1];
    let mut py = vec![0.0f64; n + 1];
    for fr in 0..n {
        let (mut x, mut z, mut s, mut y) = (0.0, 0.0, 0.0, 0.0);
        for (p, &w) in f.cloud().positions[fr * j..(fr + 1) * j]
            .iter()
            .zip(&f.weights)
        {
            let p = p.as_dvec3();
            x += w * p.x;
            z += w * p.z;
            s += w * p.length_squared();
            y += w * p.y * p.y;
        }
        px[fr + 1] = px[fr] + x;
        pz[fr + 1] = pz[fr] + z;
        ps[fr + 1] = ps[fr] + s;
        py[fr + 1] = py[fr] + y;
    }
    let mut st = PointCloudStats {
        x: vec![0.0; n],
        z: vec![0.0; n],
        s: vec![0.0; n],
        mag: vec![0.0; n],
    };
    for a in 0..n.saturating_sub(k - 1) {
        let x = px[a + k] - px[a];
        let z = pz[a + k] - pz[a];
        let s = ps[a + k] - ps[a];
        st.x[a] = x as f32;
        st.z[a] = z as f32;
        st.s[a] = (s - (x * x + z * z)) as f32;
        st.mag[a] = (s + py[a + k] - py[a]) as f32;
    }
    st
}

/// What one thread's chunks write: the ring of GEMM rows, the running diagonal sums and three
/// rows of distances. Reused from chunk to chunk without clearing: every cell a chunk reads it
/// has written first.
pub(super) struct Buffers {
    ring: Vec<f32>,
    e_prev: Vec<f32>,
    e_cur: Vec<f32>,
    d_rows: Vec<f32>,
}

impl Buffers {
    /// What one thread's buffers take (bytes).
    pub(super) fn bytes(shared: &Shared) -> usize {
        let n = shared.layout.n;
        4 * (shared.planes() * shared.ring_rows() * n + 2 * shared.planes() * n + 3 * n)
    }

    pub(super) fn new(shared: &Shared) -> Self {
        let n = shared.layout.n;
        Self {
            ring: vec![0.0; shared.planes() * shared.ring_rows() * n],
            e_prev: vec![0.0; shared.planes() * n],
            e_cur: vec![0.0; shared.planes() * n],
            d_rows: vec![f32::INFINITY; 3 * n],
        }
    }
}

/// What every chunk of a stream reads.
pub(super) struct Shared<'a> {
    features: &'a Features,
    metric: Metric,
    layout: &'a WindowLayout,
    screen: Screen<'a>,
    stats: Option<PointCloudStats>,
    operands: Option<GemmOperands>,
    col_ok: Vec<bool>,
    ok_prefix: Vec<usize>,
    mag_max: f32,
}

impl<'a> Shared<'a> {
    pub(super) fn new(
        features: &'a Features,
        metric: Metric,
        layout: &'a WindowLayout,
        screen: Screen<'a>,
    ) -> Self {
        let n = layout.n;
        let stats = (metric == Metric::PointCloud).then(|| point_cloud_stats(features));
        let operands = (metric == Metric::PointCloud).then(|| GemmOperands::new(features));
        let col_ok: Vec<bool> = (0..n).map(|b| layout.valid(b)).collect();
        let mut ok_prefix = vec![0usize; n + 1];
        for (i, &ok) in col_ok.iter().enumerate() {
            ok_prefix[i + 1] = ok_prefix[i] + usize::from(ok);
        }
        let mag_max = stats
            .as_ref()
            .map_or(0.0, |s| s.mag.iter().fold(0.0f32, |m, &v| m.max(v)));
        Self {
            features,
            metric,
            layout,
            screen,
            stats,
            operands,
            col_ok,
            ok_prefix,
            mag_max,
        }
    }

    fn planes(&self) -> usize {
        match self.metric {
            Metric::PointCloud => 3,
            Metric::JointAngle => 1,
        }
    }

    /// GEMM rows the ring holds: a window's rows, the row before, and a block being filled.
    fn ring_rows(&self) -> usize {
        BLOCK * (self.layout.k.div_ceil(BLOCK) + 1)
    }

    /// Streams rows `rows` (their minima, samples and cell counts), reading one row before and
    /// after for the minima test.
    pub(super) fn chunk(
        &self,
        rows: std::ops::Range<usize>,
        buffers: &mut Buffers,
        report: &mut dyn FnMut(usize),
        row_sink: Option<RowSink<'_>>,
    ) -> StreamResult {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { self.chunk_avx2(rows, buffers, report, row_sink) };
        }
        self.chunk_impl(rows, buffers, report, row_sink)
    }

    /// [`Shared::chunk_impl`] compiled for AVX2 (8-wide f32 loops), chosen at run time.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn chunk_avx2(
        &self,
        rows: std::ops::Range<usize>,
        buffers: &mut Buffers,
        report: &mut dyn FnMut(usize),
        row_sink: Option<RowSink<'_>>,
    ) -> StreamResult {
        self.chunk_impl(rows, buffers, report, row_sink)
    }

    #[inline(always)]
    fn chunk_impl(
        &self,
        rows: std::ops::Range<usize>,
        buffers: &mut Buffers,
        report: &mut dyn FnMut(usize),
        mut row_sink: Option<RowSink<'_>>,
    ) -> StreamResult {
        let (features, layout) = (self.features, self.layout);
        let n = layout.n;
        let k = layout.k;
        let mut result = StreamResult::default();
        let planes = self.planes();
        // Window starts b run to n − k; diagonals start at b = a + g0.
        let last = n - k;
        let g0 = layout.gap.min(k).max(1);
        let ring_rows = self.ring_rows();
        let Buffers {
            ring,
            e_prev,
            e_cur,
            d_rows,
        } = buffers;
        let (stats, col_ok, ok_prefix) = (&self.stats, &self.col_ok, &self.ok_prefix);
        let rounding = 5e-7f32;
        // One row of context before the chunk (its minima test reads the row above).
        let first = rows.start.saturating_sub(1);
        let end = rows.end.min(last);
        // G rows [first_block, computed_until) are in the ring; GEMM blocks stay aligned.
        let mut computed_until = first / BLOCK * BLOCK;

        let g = |p: usize, r: usize| -> usize { (p * ring_rows + r % ring_rows) * n };

        for a in first..=end {
            let owned = rows.contains(&a);
            if owned && a % REPORT_EVERY == 0 {
                report(a);
            }
            while computed_until < (a + k).min(n) {
                let r0 = computed_until;
                let r1 = (r0 + BLOCK).min(n);
                let c0 = r0.saturating_sub(1);
                match &self.operands {
                    Some(ops) => ops.fill(features, ring, ring_rows, n, r0, r1, c0),
                    None => {
                        for r in r0..r1 {
                            let row = &mut ring[g(0, r)..g(0, r) + n];
                            for (c, v) in row.iter_mut().enumerate().skip(c0) {
                                *v = features.joint_angle_frame(r, c) as f32;
                            }
                        }
                    }
                }
                computed_until = r1;
            }
            let lo = a + g0;
            // Running sums along every diagonal of the whole database (windows that cross
            // clips are computed too, then masked), restarted every RESTART rows to bound f32
            // drift, and at the chunk's first row.
            if lo <= last {
                let restart = a == first || a % RESTART == 0;
                for p in 0..planes {
                    let cur = &mut e_cur[p * n..(p + 1) * n];
                    if restart {
                        let cur = &mut cur[lo..=last];
                        cur.fill(0.0);
                        for f in 0..k {
                            let row = &ring[g(p, a + f) + lo + f..g(p, a + f) + last + f + 1];
                            for (c, &v) in cur.iter_mut().zip(row) {
                                *c += v;
                            }
                        }
                    } else {
                        let mut sum = 0.0f32;
                        for f in 0..k {
                            sum += ring[g(p, a + f) + lo + f];
                        }
                        cur[lo] = sum;
                        let from = lo + 1;
                        if from <= last {
                            let len = last + 1 - from;
                            let prev = &e_prev[p * n + from - 1..p * n + from - 1 + len];
                            let gnew = &ring[g(p, a + k - 1) + from + k - 1..][..len];
                            let gold = &ring[g(p, a - 1) + from - 1..][..len];
                            let cur = &mut cur[from..from + len];
                            for (((c, &pv), &nv), &ov) in
                                cur.iter_mut().zip(prev).zip(gnew).zip(gold)
                            {
                                *c = pv + nv - ov;
                            }
                        }
                    }
                }
            }
            let slot = a % 3;
            let row_d = &mut d_rows[slot * n..(slot + 1) * n];
            // Rows a-1..a+1 are read at columns ≥ a − 2 only; columns lo..=last are written
            // below when the row is compared at all.
            let compared_row = layout.valid(a) && lo <= last;
            if compared_row {
                row_d[a.saturating_sub(2)..lo].fill(f32::INFINITY);
                row_d[last + 1..].fill(f32::INFINITY);
            } else {
                row_d[a.saturating_sub(2)..].fill(f32::INFINITY);
            }
            if compared_row {
                let d = &mut row_d[lo..=last];
                match stats {
                    Some(st) => {
                        let (xa, za, sa) = (st.x[a], st.z[a], st.s[a]);
                        let e1 = &e_cur[lo..=last];
                        let e2 = &e_cur[n + lo..=n + last];
                        let e3 = &e_cur[2 * n + lo..=2 * n + last];
                        let (xb, zb, sb) = (&st.x[lo..=last], &st.z[lo..=last], &st.s[lo..=last]);
                        let ok = &col_ok[lo..=last];
                        let cols = e1.iter().zip(e2).zip(e3).zip(xb).zip(zb).zip(sb).zip(ok);
                        for (out, ((((((&e1, &e2), &e3), &xb), &zb), &sb), &ok)) in
                            d.iter_mut().zip(cols)
                        {
                            let ca = e1 - (xa * xb + za * zb);
                            let cb = e3 - (xa * zb - za * xb);
                            let v = (sa + sb - 2.0 * (e2 + (ca * ca + cb * cb).sqrt())).max(0.0);
                            *out = if ok { v } else { f32::INFINITY };
                        }
                    }
                    None => {
                        for ((out, &e), &ok) in
                            d.iter_mut().zip(&e_cur[lo..=last]).zip(&col_ok[lo..=last])
                        {
                            *out = if ok { e } else { f32::INFINITY };
                        }
                    }
                }
                // Same-clip pairs closer than the gap are not compared.
                let end_a = layout.clip_end[layout.clip_of[a] as usize];
                let band_end = (a + layout.gap).min(end_a).min(last + 1);
                if band_end > lo {
                    row_d[lo..band_end].fill(f32::INFINITY);
                }
                if owned {
                    let valid_cols = ok_prefix[last + 1] - ok_prefix[lo];
                    let banned = ok_prefix[band_end.max(lo)] - ok_prefix[lo];
                    result.cells += (valid_cols - banned) as u64;
                    let every = self.screen.sample_every.max(1);
                    if a % every == 0 {
                        // Cells no further from 0 than rounding (a held pose against itself)
                        // are left out: in a long stand they would be most of the sample and
                        // pull a quantile threshold down to noise.
                        let mag = stats.as_ref().map(|s| &s.mag);
                        let noise = |b: usize| mag.map_or(0.0, |m| (m[a] + m[b]) * rounding);
                        let first = lo.div_ceil(every) * every;
                        result.samples.extend(
                            (first..=last)
                                .step_by(every)
                                .filter(|&b| row_d[b].is_finite() && row_d[b] > noise(b))
                                .map(|b| row_d[b]),
                        );
                    }
                }
            }
            if owned && let Some(sink) = row_sink.as_deref_mut() {
                sink(a, &d_rows[slot * n..(slot + 1) * n]);
            }
            if a >= 2 && rows.contains(&(a - 1)) {
                let mag = stats.as_ref().map(|s| &s.mag);
                let before = result.minima.len();
                find_minima(
                    d_rows,
                    n,
                    a - 1,
                    layout,
                    mag,
                    self.mag_max,
                    rounding,
                    self.screen.cap,
                    &mut result.minima,
                );
                // The row's cheapest minima only (`GraphParams::minima_per_row`), in column
                // order as found, so the result does not depend on the selection's order.
                let cap = self.screen.row_cap;
                let row = &mut result.minima[before..];
                if row.len() > cap {
                    row.select_nth_unstable_by(cap - 1, |x, y| {
                        x.d.total_cmp(&y.d).then(x.b.cmp(&y.b))
                    });
                    row[..cap].sort_unstable_by_key(|m| m.b);
                    result.minima.truncate(before + cap);
                }
            }
            std::mem::swap(e_prev, e_cur);
        }
        result
    }
}

/// Rows between full recomputations of the window sums (bounds the f32 drift of the running
/// sums to this many additions).
const RESTART: usize = 256;
