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

use super::features::Features;
use super::layout::WindowLayout;
use super::metric::Metric;

/// Sees every streamed row `a` of the distance matrix (`+inf` where not compared).
pub(crate) type RowSink<'a> = &'a mut dyn FnMut(usize, &[f32]);

/// Rows per GEMM block.
const BLOCK: usize = 64;
/// Every `SAMPLE`-th row and column contributes to the distance sample.
pub(crate) const SAMPLE: usize = 16;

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
}

/// What the stream found.
#[derive(Debug, Default)]
pub(crate) struct StreamResult {
    pub minima: Vec<LocalMinimum>,
    pub samples: Vec<f32>,
    pub cells: u64,
}

struct PointCloudStats {
    x: Vec<f32>,
    z: Vec<f32>,
    s: Vec<f32>,
    /// Per window: a bound on |terms| for the rounding estimate.
    mag: Vec<f32>,
}

fn point_cloud_stats(f: &Features) -> PointCloudStats {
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

/// Streams the windowed distance matrix of `features` and returns its local minima: strict
/// ones everywhere, and, below `screen_cap`, cells within the f32 rounding bound of their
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
    screen_cap: f32,
    threads: usize,
    progress: &mut dyn FnMut(f32),
    mut row_sink: Option<RowSink<'_>>,
) -> StreamResult {
    let n = layout.n;
    let k = layout.k;
    if n < k + 2 {
        return StreamResult::default();
    }
    let shared = Shared::new(features, metric, layout, screen_cap);
    let chunks: Vec<std::ops::Range<usize>> = (0..=n - k)
        .step_by(CHUNK)
        .map(|a0| a0..(a0 + CHUNK).min(n - k + 1))
        .collect();
    let rows_done = std::sync::atomic::AtomicUsize::new(0);
    let threads = threads.clamp(1, chunks.len());
    let mut parts: Vec<StreamResult> = if threads == 1 || row_sink.is_some() {
        let mut parts = Vec::with_capacity(chunks.len());
        let mut buffers = Buffers::new(&shared);
        for rows in &chunks {
            let mut report = |a: usize| progress(a as f32 / n as f32);
            let sink = row_sink
                .as_mut()
                .map(|s| &mut **s as &mut dyn FnMut(usize, &[f32]));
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
    let mut result = StreamResult::default();
    for part in &mut parts {
        result.minima.append(&mut part.minima);
        result.samples.append(&mut part.samples);
        result.cells += part.cells;
    }
    progress(1.0);
    result
}

/// Rows per chunk of the stream (a multiple of [`RESTART`] and [`BLOCK`]): each chunk recomputes
/// one block of GEMM rows and one row of context, a few per cent of its work.
const CHUNK: usize = 2048;

/// A chunk reports progress every this many rows.
const REPORT_EVERY: usize = 256;

/// What one thread's chunks write: the ring of GEMM rows, the running diagonal sums and three
/// rows of distances. Reused from chunk to chunk without clearing: every cell a chunk reads it
/// has written first.
struct Buffers {
    ring: Vec<f32>,
    e_prev: Vec<f32>,
    e_cur: Vec<f32>,
    d_rows: Vec<f32>,
}

impl Buffers {
    fn new(shared: &Shared) -> Self {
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
struct Shared<'a> {
    features: &'a Features,
    metric: Metric,
    layout: &'a WindowLayout,
    screen_cap: f32,
    stats: Option<PointCloudStats>,
    operands: Option<GemmOperands>,
    col_ok: Vec<bool>,
    ok_prefix: Vec<usize>,
    mag_max: f32,
}

impl<'a> Shared<'a> {
    fn new(
        features: &'a Features,
        metric: Metric,
        layout: &'a WindowLayout,
        screen_cap: f32,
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
            screen_cap,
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
    fn chunk(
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
                    if a % SAMPLE == 0 {
                        let first = lo.div_ceil(SAMPLE) * SAMPLE;
                        result.samples.extend(
                            (first..=last)
                                .step_by(SAMPLE)
                                .map(|b| row_d[b])
                                .filter(|v| v.is_finite()),
                        );
                    }
                }
            }
            if owned && let Some(sink) = row_sink.as_deref_mut() {
                sink(a, &d_rows[slot * n..(slot + 1) * n]);
            }
            if a >= 2 && rows.contains(&(a - 1)) {
                let mag = stats.as_ref().map(|s| &s.mag);
                find_minima(
                    d_rows,
                    n,
                    a - 1,
                    layout,
                    mag,
                    self.mag_max,
                    rounding,
                    self.screen_cap,
                    &mut result.minima,
                );
            }
            std::mem::swap(e_prev, e_cur);
        }
        result
    }
}

/// Rows between full recomputations of the window sums (bounds the f32 drift of the running
/// sums to this many additions).
const RESTART: usize = 256;

/// One GEMM of a block: (plane, A column offset, inner size, B matrix, B offset, B row stride).
type Gemm<'a> = (usize, usize, usize, &'a [f32], usize, isize);

/// The point-cloud positions laid out for three GEMMs: per frame `[x… z… y…]` and
/// `[z… −x…]` over the used joints.
struct GemmOperands {
    j: usize,
    xzy: Vec<f32>,
    zx: Vec<f32>,
}

impl GemmOperands {
    fn new(f: &Features) -> Self {
        let (n, j) = (f.n, f.joints);
        let mut xzy = Vec::with_capacity(n * 3 * j);
        let mut zx = Vec::with_capacity(n * 2 * j);
        for r in 0..n {
            let p = &f.cloud().positions[r * j..(r + 1) * j];
            xzy.extend(p.iter().map(|v| v.x));
            xzy.extend(p.iter().map(|v| v.z));
            xzy.extend(p.iter().map(|v| v.y));
            zx.extend(p.iter().map(|v| v.z));
            zx.extend(p.iter().map(|v| -v.x));
        }
        Self { j, xzy, zx }
    }

    /// G rows `[r0, r1)`, columns `[c0, n)`, of the three planes: `Σw(x x′ + z z′)` (inner
    /// 2J), `Σw y y′` (J) and `Σw(x z′ − z x′)` (2J).
    #[allow(
        clippy::too_many_arguments,
        reason = "a GEMM block is its bounds: r0, r1, c0 and the ring's shape, nothing to group"
    )]
    fn fill(
        &self,
        f: &Features,
        ring: &mut [f32],
        ring_rows: usize,
        n: usize,
        r0: usize,
        r1: usize,
        c0: usize,
    ) {
        let j = self.j;
        let m = r1 - r0;
        let mut w = Vec::with_capacity(m * 3 * j);
        for r in r0..r1 {
            let row = &self.xzy[r * 3 * j..(r + 1) * 3 * j];
            for (i, &v) in row.iter().enumerate() {
                w.push(v * f.weights[i % j] as f32);
            }
        }
        let cols = n - c0;
        let slot = r0 % ring_rows;
        let s3 = 3 * j as isize;
        let s2 = 2 * j as isize;
        // (plane, a offset, inner, b matrix, b offset, b row stride)
        let gemms: [Gemm<'_>; 3] = [
            (0, 0, 2 * j, &self.xzy, c0 * 3 * j, s3),
            (1, 2 * j, j, &self.xzy, c0 * 3 * j + 2 * j, s3),
            (2, 0, 2 * j, &self.zx, c0 * 2 * j, s2),
        ];
        for (plane, a_off, inner, bm, b_off, b_stride) in gemms {
            let c_off = (plane * ring_rows + slot) * n + c0;
            assert!(c_off + (m - 1) * n + cols <= ring.len());
            assert!(b_off + (cols - 1) * b_stride as usize + inner <= bm.len());
            // SAFETY: checked above: `w` holds m rows of 3j values (row stride 3j, columns
            // a_off..a_off+inner read); `bm` has rows c0..n (row stride b_stride, `inner`
            // values from the offset read); ring rows slot..slot+m are contiguous (blocks are
            // aligned to BLOCK, ring_rows is a multiple of it), columns c0..n written.
            unsafe {
                matrixmultiply::sgemm(
                    m,
                    inner,
                    cols,
                    1.0,
                    w.as_ptr().add(a_off),
                    s3,
                    1,
                    bm.as_ptr().add(b_off),
                    1,
                    b_stride,
                    0.0,
                    ring.as_mut_ptr().add(c_off),
                    n as isize,
                    1,
                );
            }
        }
    }
}

/// Appends the local minima of row `a` (its 8 neighbours all compared, and not lower by more
/// than the rounding bound).
#[inline(always)]
#[allow(
    clippy::too_many_arguments,
    reason = "the innermost screen, inlined into the stream: its inputs stay in registers"
)]
fn find_minima(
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
                });
            }
        }
    }
}
