//! Inertialization: at a jump from one pose to another, the difference between them (each
//! joint's rotation, the root's position) and between their velocities is kept as an offset
//! added to the new motion, and the offset decays to nothing with a critically damped spring
//! (Bollo, *Inertialization: High-Performance Animation Transitions in Gears of War*, GDC 2018;
//! the spring form of Holden's motion-matching controller, `decay_spring_damper_exact`). Unlike
//! a crossfade, only the new motion plays from the jump on: nothing of the old clip's future
//! (a foot about to land elsewhere) is mixed in, and the jump takes no window of frames.

use crate::skeleton::Pose;
use glam::{Quat, Vec3};

/// Offsets decaying after a jump.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Inertia {
    /// Frames since the jump.
    age: f64,
    /// The spring's `y` per frame (`2 ln 2 / halflife`).
    y: f64,
    /// The root position's own `y` (its half-life may be longer: the direction of travel
    /// then turns no faster than the capture's).
    root_y: f64,
    /// Root position offset and its velocity (m, m/frame).
    root: (Vec3, Vec3),
    /// Each joint's rotation offset (scaled axis, left-multiplied) and its velocity.
    rotations: Vec<(Vec3, Vec3)>,
}

/// How long an offset is kept: after ten half-lives what is left is under 1 % of it.
const HALFLIVES_KEPT: f64 = 10.0;

/// A joint's rotation offset below this (radians, 0.006°) is left out.
const NEGLIGIBLE: f32 = 1e-4;

/// The rotation of scaled axis `w`: [`Quat::from_scaled_axis`], by a few terms of the sine's
/// and cosine's series below 0.2 rad (an error under 1e-7), where most decaying offsets are:
/// a sine and a cosine per joint per frame were a tenth of a stick character's cost.
fn rotation_of(w: Vec3) -> Quat {
    let t2 = w.length_squared();
    if t2 > SERIES_BELOW * SERIES_BELOW {
        return Quat::from_scaled_axis(w);
    }
    // Half angle h = |w| / 2: sin h / |w| = (1 - h²/6 + h⁴/120) / 2, cos h = 1 - h²/2 + h⁴/24.
    let h2 = t2 * 0.25;
    let s = 0.5 * (1.0 - h2 / 6.0 * (1.0 - h2 / 20.0));
    let c = 1.0 - h2 * 0.5 * (1.0 - h2 / 12.0);
    Quat::from_xyzw(w.x * s, w.y * s, w.z * s, c)
}

/// Below this angle (radians) [`rotation_of`] uses the series.
const SERIES_BELOW: f32 = 0.2;

/// The rotation taking `b` to `a` (`a · b⁻¹`) as a scaled axis, the short way.
fn log_between(a: Quat, b: Quat) -> Vec3 {
    let d = a * b.conjugate();
    let d = if d.w < 0.0 { -d } else { d };
    d.to_scaled_axis()
}

/// Offsets and their velocities from a pose pair (`now`, one frame on) to another.
fn offsets(src: [&Pose; 2], dst: [&Pose; 2], out: &mut Vec<(Vec3, Vec3)>) {
    out.clear();
    for j in 0..dst[0].rotations.len().min(src[0].rotations.len()) {
        let x = log_between(src[0].rotations[j], dst[0].rotations[j]);
        let ws = log_between(src[1].rotations[j], src[0].rotations[j]);
        let wd = log_between(dst[1].rotations[j], dst[0].rotations[j]);
        out.push((x, ws - wd));
    }
}

impl Inertia {
    /// Starts offsets from `src` (the pose shown now and one frame on, as it would have gone)
    /// to `dst` (the new motion's, now and one frame on), decaying with `halflife` frames.
    pub(crate) fn start(
        &mut self,
        src: [&Pose; 2],
        dst: [&Pose; 2],
        halflife: f64,
        root_halflife: f64,
    ) {
        self.age = 0.0;
        self.y = 2.0 * std::f64::consts::LN_2 / halflife.max(1e-3);
        self.root_y = 2.0 * std::f64::consts::LN_2 / root_halflife.max(1e-3);
        let x = src[0].root_translation - dst[0].root_translation;
        let v = (src[1].root_translation - src[0].root_translation)
            - (dst[1].root_translation - dst[0].root_translation);
        self.root = (x, v);
        offsets(src, dst, &mut self.rotations);
    }

    /// Whether an offset is still applied.
    pub(crate) fn active(&self) -> bool {
        self.y > 0.0
            && self.age * self.y.min(self.root_y) < HALFLIVES_KEPT * 2.0 * std::f64::consts::LN_2
    }

    /// Ages the offsets by `frames`.
    pub(crate) fn advance(&mut self, frames: f64) {
        if self.y > 0.0 {
            self.age += frames;
            if !self.active() {
                *self = Inertia::default();
            }
        }
    }

    /// The factor `e^{-yt}` and the time `t` (frames) `extra` frames from now.
    fn decay(&self, y: f64, extra: f64) -> (f32, f32, f32) {
        let t = self.age + extra;
        ((-y * t).exp() as f32, t as f32, y as f32)
    }

    /// Adds the offsets, `extra` frames from now, to `pose`.
    pub(crate) fn apply(&self, pose: &mut Pose, extra: f64) {
        if !self.active() {
            return;
        }
        let at = |(e, t, y): (f32, f32, f32), (x, v): (Vec3, Vec3)| e * (x + (v + x * y) * t);
        pose.root_translation += at(self.decay(self.root_y, extra), self.root);
        let joints = self.decay(self.y, extra);
        let at = |o| at(joints, o);
        for (q, &o) in pose.rotations.iter_mut().zip(&self.rotations) {
            let w = at(o);
            // An offset under NEGLIGIBLE is not worth a sine, a cosine and a product: most
            // joints' offsets are gone long before the ten half-lives the root's may need.
            // Not renormalised: the product of two unit quaternions is one to rounding, and
            // each frame's is made afresh from the sampled pose (nothing accumulates).
            if w.length_squared() >= NEGLIGIBLE * NEGLIGIBLE {
                *q = rotation_of(w) * *q;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(root: Vec3, angle: f32) -> Pose {
        Pose {
            root_translation: root,
            rotations: vec![Quat::from_rotation_y(angle), Quat::from_rotation_x(angle)],
            offsets: Vec::new(),
        }
    }

    #[test]
    fn the_series_rotation_is_the_exact_one() {
        for k in 0..=400 {
            let angle = k as f32 * 0.001;
            for axis in [Vec3::X, Vec3::new(0.3, -0.8, 0.52).normalize()] {
                let w = axis * angle;
                let (a, b) = (rotation_of(w), Quat::from_scaled_axis(w));
                assert!((a - b).length() < 2e-7, "{angle}: {a:?} against {b:?}");
            }
        }
    }

    #[test]
    fn the_offset_starts_at_the_old_pose_and_velocity_and_decays_to_the_new() {
        // Old motion: root moving +X 0.01 m/frame, joints turning 0.02 rad/frame; new: still.
        let src = [
            pose(Vec3::new(0.0, 1.0, 0.0), 0.5),
            pose(Vec3::new(0.01, 1.0, 0.0), 0.52),
        ];
        let dst = [
            pose(Vec3::new(0.0, 0.9, 0.0), 0.1),
            pose(Vec3::new(0.0, 0.9, 0.0), 0.1),
        ];
        let mut inertia = Inertia::default();
        inertia.start([&src[0], &src[1]], [&dst[0], &dst[1]], 6.0, 6.0);
        let shown = |extra: f64| {
            let mut p = dst[0].clone();
            inertia.apply(&mut p, extra);
            p
        };
        let now = shown(0.0);
        assert!((now.root_translation - src[0].root_translation).length() < 1e-6);
        assert!(now.rotations[1].angle_between(src[0].rotations[1]) < 1e-5);
        // One frame on it has kept the old velocity (to first order).
        let next = shown(1.0);
        let moved = next.root_translation.x - now.root_translation.x;
        assert!((moved - 0.01).abs() < 0.004, "{moved}");
        // After 10 half-lives the new pose is shown.
        let mut late = inertia.clone();
        late.advance(61.0);
        assert!(!late.active());
        let mut p = dst[0].clone();
        late.apply(&mut p, 0.0);
        assert_eq!(p, dst[0]);
        // Halfway through, the offset has shrunk but not flipped sign.
        let mid = shown(12.0);
        let y = mid.root_translation.y;
        assert!(y > 0.9 && y < 0.95, "{y}");
    }
}
