//! Thresholds relative to how fast the motion itself changes.
//!
//! Two windows of the same running cycle taken a frame apart differ far more than two windows
//! of a walk a frame apart: the distance between near-identical motions grows with the square
//! of how fast their poses change (a phase error of δ frames costs about δ²·v², v the pose's
//! speed). A single threshold (Kovar et al. 2002 §3.2) therefore keeps the slow motions and
//! drops every transition between fast ones. The threshold of a window pair is scaled by
//! `v_a · v_b / v_ref²` (at least 1, at most [`MAX_SCALE`]), `v` the window's RMS pose speed with
//! the root's ground motion taken out (what the metric's alignment removes) and `v_ref` the
//! median over the database, so slow motion keeps the plain threshold and a run gets a threshold
//! in proportion to its own pose change.

use crate::graph::features::{Features, MetricFeatures};

/// The largest factor a pair's threshold is scaled by.
pub(crate) const MAX_SCALE: f64 = 16.0;

/// Per-window threshold scales.
pub(crate) struct Pace {
    /// RMS pose speed of each window (`n` values; 0 where no window starts), over the median.
    relative: Vec<f64>,
}

impl Pace {
    /// The pace of every window of `f`.
    pub(crate) fn new(f: &Features) -> Self {
        let (n, j, k) = (f.n, f.joints, f.window);
        // Squared pose speed between frame i and i + 1 (0 across clip ends is harmless: the
        // window mean below never spans one, as windows never cross clips).
        let mut step = vec![0.0f64; n];
        for (i, s) in step.iter_mut().enumerate().take(n.saturating_sub(1)) {
            *s = match &f.metric {
                MetricFeatures::PointCloud(c) => {
                    let [r0, r1] = [i, i + 1].map(|i| f.root_ground[i].map(f64::from));
                    let [s0, s1] = [i, i + 1].map(|i| c.shift[i].map(f64::from));
                    let dx = (r1[0] - s1[0]) - (r0[0] - s0[0]);
                    let dz = (r1[1] - s1[1]) - (r0[1] - s0[1]);
                    (0..j)
                        .map(|q| {
                            let d =
                                (c.positions[(i + 1) * j + q] - c.positions[i * j + q]).as_dvec3();
                            f.weights[q] * ((d.x - dx).powi(2) + d.y.powi(2) + (d.z - dz).powi(2))
                        })
                        .sum()
                }
                MetricFeatures::JointAngle(a) => (0..j)
                    .map(|q| {
                        let angle =
                            a.rotations[i * j + q].angle_between(a.rotations[(i + 1) * j + q]);
                        f.weights[q] * (angle as f64).powi(2)
                    })
                    .sum(),
            };
        }
        let mut prefix = vec![0.0f64; n + 1];
        for i in 0..n {
            prefix[i + 1] = prefix[i] + step[i];
        }
        let mut speed: Vec<f64> = (0..n)
            .map(|a| {
                if a + k > n {
                    return 0.0;
                }
                // The window's k − 1 steps.
                ((prefix[a + k - 1] - prefix[a]) / (k - 1).max(1) as f64).sqrt()
            })
            .collect();
        let mut sorted: Vec<f64> = speed.iter().copied().filter(|v| *v > 0.0).collect();
        sorted.sort_by(f64::total_cmp);
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(1.0);
        if median > 0.0 {
            speed.iter_mut().for_each(|v| *v /= median);
        }
        Self { relative: speed }
    }

    /// The plain threshold everywhere.
    pub(crate) fn none(n: usize) -> Self {
        Self {
            relative: vec![1.0; n],
        }
    }

    /// The factor the threshold of window pair `(a, b)` is scaled by.
    pub(crate) fn scale(&self, a: usize, b: usize) -> f64 {
        (self.relative[a] * self.relative[b]).clamp(1.0, MAX_SCALE)
    }
}
