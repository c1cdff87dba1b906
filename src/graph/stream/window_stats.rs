//! The one-window terms of the point-cloud distance, per window start: `Σw x`, `Σw z`, the
//! centred `Σw|p|²` and a magnitude bound for the f32 rounding estimate (Kovar et al. 2002
//! §3.1, eq. 2–4, in the trig-free form the stream evaluates).

use crate::graph::features::Features;

/// Per window start `a`: the weighted sums of window `a` the distance needs besides the cross
/// terms.
pub(super) struct PointCloudStats {
    pub x: Vec<f32>,
    pub z: Vec<f32>,
    pub s: Vec<f32>,
    /// Per window: a bound on |terms| for the rounding estimate.
    pub mag: Vec<f32>,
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
