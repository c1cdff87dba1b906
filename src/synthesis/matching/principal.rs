//! The principal axes of the features: an orthonormal basis, most spread first. Distances are
//! the same in any orthonormal basis, but boxes are not: along the data's own axes a block's
//! box is far tighter (the future positions at ⅓, ⅔ and 1 s move together, and a box around
//! correlated numbers is mostly empty), so the search skips more; and the early exit of a
//! distance sees the largest terms first.

/// An orthonormal basis: `axes[k * dims + d]` is axis `k`'s component along dimension `d`,
/// axes by decreasing variance.
#[derive(Debug, Clone)]
pub(crate) struct PrincipalAxes {
    pub dims: usize,
    axes: Vec<f64>,
}

impl PrincipalAxes {
    /// The principal axes of `rows` (each `dims` long), from the covariance of every k-th row,
    /// k = `rows.len() / 65,536` (at least 1): the axes need only be near the data's, not
    /// exact, for the search to stay exact.
    pub(crate) fn of(dims: usize, rows: &[&[f32]]) -> Self {
        let step = (rows.len() / 65_536).max(1);
        let sampled: Vec<&[f32]> = rows.iter().step_by(step).copied().collect();
        let n = sampled.len().max(1) as f64;
        let mut mean = vec![0.0f64; dims];
        for x in &sampled {
            for (m, &v) in mean.iter_mut().zip(*x) {
                *m += v as f64 / n;
            }
        }
        let mut cov = vec![0.0f64; dims * dims];
        for x in &sampled {
            for i in 0..dims {
                let a = x[i] as f64 - mean[i];
                for j in i..dims {
                    cov[i * dims + j] += a * (x[j] as f64 - mean[j]);
                }
            }
        }
        for i in 0..dims {
            for j in 0..i {
                cov[i * dims + j] = cov[j * dims + i];
            }
        }
        let (values, vectors) = jacobi_eigen(cov, dims);
        let mut order: Vec<usize> = (0..dims).collect();
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
        // Eigenvectors are the columns of `vectors`; an axis is a row of the basis.
        let axes = order
            .iter()
            .flat_map(|&k| (0..dims).map(move |d| (d, k)))
            .map(|(d, k)| vectors[d * dims + k])
            .collect();
        PrincipalAxes { dims, axes }
    }

    /// `x` in the axes' coordinates.
    pub(crate) fn project(&self, x: &[f32], out: &mut [f32]) {
        for (k, o) in out.iter_mut().enumerate().take(self.dims) {
            let axis = &self.axes[k * self.dims..(k + 1) * self.dims];
            *o = axis.iter().zip(x).map(|(a, &v)| a * v as f64).sum::<f64>() as f32;
        }
    }
}

/// The eigenvalues and eigenvectors (columns, `n × n` row-major) of the symmetric `n × n`
/// matrix `a`, by cyclic Jacobi rotations (Golub & Van Loan, *Matrix Computations*, §8.5):
/// a few sweeps for the 20–40 dimensions matching has.
fn jacobi_eigen(mut a: Vec<f64>, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0f64; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
    for _sweep in 0..64 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j] * a[i * n + j])
            .sum();
        let total: f64 = a.iter().map(|x| x * x).sum();
        if off <= 1e-24 * total.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                // signum(0) is 1: equal diagonal terms rotate by 45°.
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i * n + i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points along a tilted line: the first axis is the line, and projecting keeps lengths.
    #[test]
    fn axes_follow_the_data_and_keep_distances() {
        let rows: Vec<[f32; 3]> = (0..200)
            .map(|i| {
                let t = i as f32 * 0.1;
                let wobble = if i % 2 == 0 { 0.01 } else { -0.01 };
                [t, 2.0 * t + wobble, -t]
            })
            .collect();
        let rows: Vec<&[f32]> = rows.iter().map(|r| &r[..]).collect();
        let axes = PrincipalAxes::of(3, &rows);
        let line = [1.0f32, 2.0, -1.0].map(|v| v / 6.0f32.sqrt());
        let first = &axes.axes[..3];
        let along: f64 = first.iter().zip(line).map(|(a, l)| a * l as f64).sum();
        assert!(along.abs() > 0.9999, "{along}");
        let (x, y) = ([0.3f32, -1.2, 4.0], [-2.0f32, 0.5, 1.0]);
        let (mut px, mut py) = ([0.0f32; 3], [0.0f32; 3]);
        axes.project(&x, &mut px);
        axes.project(&y, &mut py);
        let d =
            |a: &[f32], b: &[f32]| -> f32 { a.iter().zip(b).map(|(u, v)| (u - v) * (u - v)).sum() };
        assert!((d(&x, &y) - d(&px, &py)).abs() < 1e-5 * d(&x, &y));
    }
}
