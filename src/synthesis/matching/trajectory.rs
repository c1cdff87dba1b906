//! The future a player's input asks for: the root's ground velocity and facing move toward
//! the desired ones as critically damped springs, and the positions and facings they reach at
//! the feature times are what the search compares each frame's future with (Holden, *Spring-It-
//! On: The Game Developer's Spring-Roll-Call*, 2021, "Controllers"; the same closed forms as
//! his motion-matching controller's `simulation_positions_update` and
//! `simulation_rotations_update`).

use super::features::{FUTURE_TIMES, TRAJECTORY_DIMS};
use crate::ground::wrap_angle;
use glam::{Quat, Vec3};

/// What a character is asked to do now, in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesiredMotion {
    /// Ground velocity (x, z), m/s; zero asks the character to stand.
    pub velocity: [f64; 2],
    /// Facing angle (radians about +Y, 0 = +Z); `None` faces the direction of travel (or keeps
    /// the current facing when standing).
    pub facing: Option<f64>,
}

/// The root's state the prediction starts from: where it is, how it moves, where it faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootState {
    /// Ground position (x, z), m.
    pub position: [f64; 2],
    /// Ground velocity (x, z), m/s.
    pub velocity: [f64; 2],
    /// Facing angle.
    pub facing: f64,
    /// Turning rate, rad/s.
    pub turning: f64,
}

/// `ln 2`-based damping of a critically damped spring whose error halves every `halflife` s,
/// halved (the `y` of Holden's closed forms).
fn spring_y(halflife: f64) -> f64 {
    2.0 * std::f64::consts::LN_2 / halflife.max(1e-3)
}

/// The predicted ground offsets and facings at ⅓, ⅔ and 1 s, in the frame of `now`
/// (its position at the origin, its facing along +Z): the raw trajectory features
/// (`x, z` of each position, then `x, z` of each facing direction).
///
/// `facing_offset` is the data's direction of travel minus its facing angle
/// ([`super::MatchFeatures::facing_offset`]): a facing along the travel is the travel's
/// direction minus it.
pub fn predicted_trajectory(
    now: RootState,
    desired: DesiredMotion,
    halflife: f64,
    facing_offset: f64,
) -> [f32; TRAJECTORY_DIMS] {
    let y = spring_y(halflife);
    let speed = (desired.velocity[0].powi(2) + desired.velocity[1].powi(2)).sqrt();
    let goal_facing = desired.facing.unwrap_or(if speed > 0.05 {
        desired.velocity[0].atan2(desired.velocity[1]) - facing_offset
    } else {
        now.facing
    });
    let to_local = Quat::from_rotation_y(-now.facing as f32);
    let mut out = [0.0f32; TRAJECTORY_DIMS];
    for (s, &t) in FUTURE_TIMES.iter().enumerate() {
        let e = (-y * t).exp();
        // Position of a critically damped velocity spring, starting without acceleration.
        let p = [0, 1].map(|k| {
            let j0 = now.velocity[k] - desired.velocity[k];
            let j1 = j0 * y;
            e * (-j1 / (y * y) - (j0 + j1 * t) / y)
                + j1 / (y * y)
                + j0 / y
                + desired.velocity[k] * t
        });
        let j0 = wrap_angle(now.facing - goal_facing);
        let j1 = now.turning + j0 * y;
        let facing = goal_facing + e * (j0 + j1 * t);
        let d = to_local * Vec3::new(p[0] as f32, 0.0, p[1] as f32);
        out[2 * s] = d.x;
        out[2 * s + 1] = d.z;
        let dir = to_local * (Quat::from_rotation_y(facing as f32) * Vec3::Z);
        out[6 + 2 * s] = dir.x;
        out[6 + 2 * s + 1] = dir.z;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_velocity_predicts_a_straight_line_and_a_new_one_bends_toward_it() {
        let now = RootState {
            position: [3.0, 4.0],
            velocity: [0.0, 1.5],
            facing: 0.0,
            turning: 0.0,
        };
        let same = predicted_trajectory(
            now,
            DesiredMotion {
                velocity: [0.0, 1.5],
                facing: None,
            },
            0.25,
            0.0,
        );
        for (s, &t) in FUTURE_TIMES.iter().enumerate() {
            assert!(same[2 * s].abs() < 1e-5);
            assert!((same[2 * s + 1] - 1.5 * t as f32).abs() < 1e-4);
            assert!((same[6 + 2 * s + 1] - 1.0).abs() < 1e-5);
        }
        // Asked to go right (+X in the world is +X locally when facing +Z): the path bends
        // right and the facing turns most of the way within a second.
        let right = predicted_trajectory(
            now,
            DesiredMotion {
                velocity: [1.5, 0.0],
                facing: None,
            },
            0.25,
            0.0,
        );
        assert!(right[0] > 0.0 && right[4] > right[2] && right[2] > right[0]);
        let last_dir_x = right[6 + 4];
        assert!(last_dir_x > 0.95, "{right:?}");
        // Carried on along the old direction by its speed over about two damping times
        // (2 j0 / y = 0.54 m), then no further.
        assert!(right[5] > 0.45 && right[5] < 0.56, "{right:?}");
    }
}
