//! Euler angles of rotations in a rotation order, and the choice between a rotation's two Euler
//! solutions that keeps channels continuous from frame to frame (used wherever poses are
//! written back as channels: AMC export, BVH conversion).

use super::{Axis, RotationOrder};
use glam::{EulerRot, Quat};

/// The Euler angles (radians, indexed by axis `[x, y, z]`) of `q` for a rotation order whose
/// first letter is applied first (the Acclaim reading; glam calls it extrinsic).
pub(crate) fn quat_to_euler(q: Quat, order: RotationOrder) -> [f64; 3] {
    use Axis::{X, Y, Z};
    let rot = match order.0 {
        [X, Y, Z] => EulerRot::XYZEx,
        [X, Z, Y] => EulerRot::XZYEx,
        [Y, X, Z] => EulerRot::YXZEx,
        [Y, Z, X] => EulerRot::YZXEx,
        [Z, X, Y] => EulerRot::ZXYEx,
        [Z, Y, X] => EulerRot::ZYXEx,
        _ => EulerRot::XYZEx,
    };
    let (a, b, c) = q.to_euler(rot);
    let mut out = [0.0f64; 3];
    for (axis, v) in order.0.iter().zip([a, b, c]) {
        out[*axis as usize] = v as f64;
    }
    out
}

/// Of the two Euler solutions of a rotation (`(θ1, θ2, θ3)` and `(θ1 + π, π − θ2, θ3 + π)` in
/// application order), each angle unwrapped by whole turns, the one closest to `previous`: so
/// channels stay continuous from frame to frame instead of flipping by 180°.
pub(crate) fn closest_euler(
    angles: [f64; 3],
    order: RotationOrder,
    previous: Option<[f64; 3]>,
) -> [f64; 3] {
    let Some(prev) = previous else {
        return angles;
    };
    let pi = std::f64::consts::PI;
    let [a1, a2, a3] = order.0.map(|a| a as usize);
    let mut alt = angles;
    alt[a1] += pi;
    alt[a2] = pi - alt[a2];
    alt[a3] += pi;
    let unwrap =
        |v: [f64; 3]| [0, 1, 2].map(|i| v[i] + ((prev[i] - v[i]) / (2.0 * pi)).round() * 2.0 * pi);
    let (u, w) = (unwrap(angles), unwrap(alt));
    let dist = |v: &[f64; 3]| v.iter().zip(&prev).map(|(a, b)| (a - b).abs()).sum::<f64>();
    if dist(&w) < dist(&u) { w } else { u }
}
