//! Rigid motions in the ground plane, shared by the graph build and synthesis.
//!
//! Kovar, Gleicher & Pighin (2002) §3.1 align two windows of motion by a rotation about the
//! vertical axis and a translation along the floor; the same 2D transform places each clip in
//! the world during synthesis (§4). Everything here is that transform, the facing angle it is
//! measured from, and the small helpers around it.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A rigid motion in the ground plane: `p ↦ R_y(angle) · p + (x, 0, z)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Alignment {
    /// Rotation about +Y, radians.
    pub angle: f64,
    /// Translation along X and Z, metres.
    pub translation: [f64; 2],
}

impl Alignment {
    /// The identity.
    pub const IDENTITY: Alignment = Alignment {
        angle: 0.0,
        translation: [0.0, 0.0],
    };

    /// Applies the alignment to a point.
    pub fn apply(&self, p: Vec3) -> Vec3 {
        let (s, c) = self.angle.sin_cos();
        let (x, z) = (p.x as f64, p.z as f64);
        Vec3::new(
            (c * x + s * z + self.translation[0]) as f32,
            p.y,
            (-s * x + c * z + self.translation[1]) as f32,
        )
    }

    /// The rotation as a quaternion.
    pub(crate) fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.angle as f32)
    }

    /// The inverse motion.
    pub(crate) fn inverse(&self) -> Alignment {
        let (s, c) = self.angle.sin_cos();
        let [tx, tz] = self.translation;
        // R(-θ) · (-t)
        Alignment {
            angle: -self.angle,
            translation: [-(c * tx - s * tz), -(s * tx + c * tz)],
        }
    }

    /// `self` applied first, then `outer`: `outer ∘ self`. Chains of clip placements read left
    /// to right: `clip.then(&placement)`.
    pub(crate) fn then(&self, outer: &Alignment) -> Alignment {
        let (s, c) = outer.angle.sin_cos();
        let [x, z] = self.translation;
        Alignment {
            angle: outer.angle + self.angle,
            translation: [
                c * x + s * z + outer.translation[0],
                -s * x + c * z + outer.translation[1],
            ],
        }
    }
}

/// The facing angle of a root rotation: the yaw of its forward (+Z) axis projected on the
/// ground, radians about +Y (0 = facing +Z).
pub fn facing_angle(root_rotation: Quat) -> f64 {
    let f = root_rotation * Vec3::Z;
    (f.x as f64).atan2(f.z as f64)
}

/// An angle brought into `[-π, π]` by whole turns.
pub(crate) fn wrap_angle(a: f64) -> f64 {
    let mut a = a % TAU;
    if a > PI {
        a -= TAU;
    } else if a < -PI {
        a += TAU;
    }
    a
}

/// [`wrap_angle`] in `f32`, into `[-π, π)`, for angles computed in `f32` (a knee's hinge angle).
pub(crate) fn wrap_angle_f32(a: f32) -> f32 {
    use std::f32::consts::{PI as PI32, TAU as TAU32};
    (a + PI32).rem_euclid(TAU32) - PI32
}

/// Distance between two ground points `(x, z)`, metres.
pub(crate) fn ground_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn then_is_composition() {
        let a = Alignment {
            angle: 0.7,
            translation: [1.0, -2.0],
        };
        let b = Alignment {
            angle: -1.9,
            translation: [0.3, 4.0],
        };
        let p = Vec3::new(0.5, 1.0, -1.5);
        let once = a.then(&b).apply(p);
        let twice = b.apply(a.apply(p));
        assert!((once - twice).length() < 1e-5, "{once} vs {twice}");
        let back = a.then(&a.inverse()).apply(p);
        assert!((back - p).length() < 1e-5);
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for k in -5..=5 {
            let a = 0.3 + k as f64 * TAU;
            assert!((wrap_angle(a) - 0.3).abs() < 1e-9);
        }
        assert!((wrap_angle(3.5) - (3.5 - TAU)).abs() < 1e-12);
        assert!((wrap_angle_f32(3.5) - (3.5 - std::f32::consts::TAU)).abs() < 1e-6);
        assert!((wrap_angle_f32(-0.3 - 2.0 * std::f32::consts::TAU) + 0.3).abs() < 1e-5);
    }
}
