//! One frame's step for the runtime's foot placement ([`super::place_feet`]), the same for
//! every character: the frame's length, each half-life's decay over it and the tilt's limit,
//! worked out once per frame rather than per character (four exponentials and a cosine each);
//! and the tilt of a planted foot to its ground, within that limit.

use glam::{Quat, Vec3};

/// Half-life (s) in which a swinging foot's ground follows the ground under it.
const SWING_HALF_LIFE: f32 = 0.05;
/// Half-life (s) in which a lowered pelvis rises again once the legs reach.
const DROP_RISE_HALF_LIFE: f32 = 0.12;

/// One frame's step for the feet of every character: its length (s), each half-life's decay
/// over it and the tilt's limit, worked out once per frame (four exponentials and a cosine
/// fewer per character).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FeetStep {
    pub(super) dt: f32,
    pub(super) blend: f32,
    pub(super) swing: f32,
    pub(super) rise: f32,
    pub(super) body: f32,
    pub(super) max_tilt: MaxTilt,
}

impl FeetStep {
    /// The step of `dt` seconds (not finite or negative: none) under the foot lock's
    /// half-lives and tilt limit ([`super::FootLock`]'s fields of these names).
    pub(crate) fn new(dt: f32, blend_half_life: f32, body_half_life: f32, max_tilt: f32) -> Self {
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        let decay = |half_life: f32| {
            if half_life > 0.0 {
                (-std::f32::consts::LN_2 * dt / half_life).exp()
            } else {
                0.0
            }
        };
        FeetStep {
            dt,
            blend: decay(blend_half_life),
            swing: decay(SWING_HALF_LIFE),
            rise: decay(DROP_RISE_HALF_LIFE),
            body: decay(body_half_life),
            max_tilt: MaxTilt::new(max_tilt),
        }
    }
}

/// The rotation taking +Y to `normal`, at most `max` radians.
pub(super) fn limited_tilt(normal: Vec3, max: MaxTilt) -> Quat {
    // `normal` is a unit vector: its y is the cosine of its tilt.
    if normal.y >= max.cos {
        return Quat::from_rotation_arc(Vec3::Y, normal);
    }
    let axis = Vec3::Y.cross(normal).normalize_or_zero();
    if axis == Vec3::ZERO {
        return Quat::IDENTITY;
    }
    Quat::from_axis_angle(axis, max.angle)
}

/// [`FootLock::max_tilt`] within a quarter turn, and its cosine.
#[derive(Debug, Clone, Copy)]
pub(super) struct MaxTilt {
    angle: f32,
    cos: f32,
}

impl MaxTilt {
    fn new(angle: f32) -> Self {
        let angle = angle.clamp(0.0, std::f32::consts::FRAC_PI_2);
        MaxTilt {
            angle,
            cos: angle.cos(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilt_stops_at_its_limit() {
        let steep = Vec3::new(1.0, 1.0, 0.0).normalize();
        let t = limited_tilt(steep, MaxTilt::new(30f32.to_radians()));
        assert!((t.angle_between(Quat::IDENTITY) - 30f32.to_radians()).abs() < 1e-5);
        // Tilted toward the slope's normal: +Y leans toward +X.
        assert!((t * Vec3::Y).x > 0.4);
        let gentle = Vec3::new(0.1, 1.0, 0.0).normalize();
        assert!(((limited_tilt(gentle, MaxTilt::new(0.5)) * Vec3::Y) - gentle).length() < 1e-5);
        assert_eq!(limited_tilt(Vec3::Y, MaxTilt::new(0.5)), Quat::IDENTITY);
    }
}
