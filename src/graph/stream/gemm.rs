//! The point-cloud cross terms of a block of rows as three GEMMs (`matrixmultiply::sgemm`).

use crate::graph::features::Features;

/// One GEMM of a block: (plane, A column offset, inner size, B matrix, B offset, B row stride).
type Gemm<'a> = (usize, usize, usize, &'a [f32], usize, isize);

/// The point-cloud positions laid out for three GEMMs: per frame `[x… z… y…]` and
/// `[z… −x…]` over the used joints.
pub(super) struct GemmOperands {
    j: usize,
    xzy: Vec<f32>,
    zx: Vec<f32>,
}

impl GemmOperands {
    pub(super) fn new(f: &Features) -> Self {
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

    /// G rows `[r0, r1)`, columns `cols`, of the three planes: `Σw(x x′ + z z′)` (inner
    /// 2J), `Σw y y′` (J) and `Σw(x z′ − z x′)` (2J), written from the start of the rows'
    /// slots in the ring (rows of `width` floats).
    #[allow(
        clippy::too_many_arguments,
        reason = "a GEMM block is its bounds: r0, r1, the columns and the ring's shape"
    )]
    pub(super) fn fill(
        &self,
        f: &Features,
        ring: &mut [f32],
        ring_rows: usize,
        width: usize,
        r0: usize,
        r1: usize,
        cols: std::ops::Range<usize>,
    ) {
        if cols.is_empty() {
            return;
        }
        let c0 = cols.start;
        let j = self.j;
        let m = r1 - r0;
        let mut w = Vec::with_capacity(m * 3 * j);
        for r in r0..r1 {
            let row = &self.xzy[r * 3 * j..(r + 1) * 3 * j];
            for (i, &v) in row.iter().enumerate() {
                w.push(v * f.weights[i % j] as f32);
            }
        }
        let cols = cols.len();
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
            let c_off = (plane * ring_rows + slot) * width;
            assert!(cols <= width && c_off + (m - 1) * width + cols <= ring.len());
            assert!(b_off + (cols - 1) * b_stride as usize + inner <= bm.len());
            // SAFETY: checked above: `w` holds m rows of 3j values (row stride 3j, columns
            // a_off..a_off+inner read); `bm` has rows c0..n (row stride b_stride, `inner`
            // values from the offset read); ring rows slot..slot+m are contiguous (blocks are
            // aligned to BLOCK, ring_rows is a multiple of it), `cols` values of each written.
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
                    width as isize,
                    1,
                );
            }
        }
    }
}
