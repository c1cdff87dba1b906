//! Toe ends kept above the floor the database's planted toes stand on, a step of the
//! offline foot-skate cleanup ([`super::clean_foot_skate`]). Under a player's stick, an
//! inertialized jump from a leg reaching for the ground to one already planted carries the
//! old reach into the new stance, and the foot went through the floor (CMU 16: toe ends 6.4 cm
//! below the capture's lowest; docs/measurements.md, "Toes kept above the floor").

use glam::Vec3;

/// The frame rate at which the cleanup's ramp frames are the lift's ease: the ease is the lock
/// ramp's time (8 frames at 120 fps, 2 at 30). On Bandai's 30 fps, 8 frames (0.27 s) raised
/// p99 joint acceleration under a stick 1.83 -> 1.94x; 2 frames, 1.85x.
const LIFT_RAMP_FPS: f64 = 120.0;

/// Frames over which a lift eases in and out at `fps`, `frames` being the ease at 120 fps.
pub(crate) fn lift_ramp(frames: usize, fps: f64) -> usize {
    (frames as f64 * fps / LIFT_RAMP_FPS).round() as usize
}

/// The weight `d` frames from a correction's full weight, over a ramp of `r` frames: a half
/// cosine from 1 down toward 0.
pub(crate) fn ease_weight(d: usize, r: usize) -> f32 {
    let x = 1.0 - d as f32 / (r + 1) as f32;
    (1.0 - (std::f32::consts::PI * x).cos()) / 2.0
}

/// Adds to `delta` (foot `k`'s toe corrections per frame, `toes[frame * nf + k]` the toe ends
/// before them) the lift that keeps the toe at or above `floor`, planted or not (a landing
/// foot the source has not planted yet sinks too). Each frame's lift is eased in and out over
/// `ramp` frames around it, so a toe lifted over the floor does not start and stop rising at
/// once; the lift is never less than what the frame needs.
pub(crate) fn lift_to_floor(
    toes: &[Vec3],
    nf: usize,
    k: usize,
    floor: f32,
    ramp: usize,
    delta: &mut [Vec3],
) {
    let n = delta.len();
    let need: Vec<f32> = (0..n)
        .map(|i| (floor - (toes[i * nf + k].y + delta[i].y)).max(0.0))
        .collect();
    if !need.iter().any(|&x| x > 0.0) {
        return;
    }
    let weights: Vec<f32> = (0..=ramp).map(|d| ease_weight(d, ramp)).collect();
    for (i, d) in delta.iter_mut().enumerate() {
        let (a, b) = (i.saturating_sub(ramp), (i + ramp).min(n - 1));
        let lift = (a..=b)
            .map(|j| need[j] * weights[i.abs_diff(j)])
            .fold(0.0, f32::max);
        d.y += lift;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lift_is_at_least_what_each_frame_needs_and_eases_around_it() {
        // One toe (nf = 1) 2 cm under a floor at 0 for frames 10-12, at 5 cm elsewhere.
        let toes: Vec<Vec3> = (0..30)
            .map(|i| Vec3::new(0.0, if (10..13).contains(&i) { -0.02 } else { 0.05 }, 0.0))
            .collect();
        let mut delta = vec![Vec3::ZERO; 30];
        lift_to_floor(&toes, 1, 0, 0.0, 4, &mut delta);
        for (i, d) in delta.iter().enumerate().take(13).skip(10) {
            assert!((d.y - 0.02).abs() < 1e-7, "frame {i}: {}", d.y);
        }
        // Eased: less the farther from the sunk frames, none beyond the ramp.
        assert!(delta[9].y < 0.02 && delta[9].y > delta[8].y && delta[8].y > delta[7].y);
        assert!(delta[13].y < 0.02 && delta[13].y > delta[14].y);
        assert_eq!(delta[5].y, 0.0);
        assert_eq!(delta[17].y, 0.0);
        assert!(delta.iter().all(|d| d.x == 0.0 && d.z == 0.0));
        // Nothing under the floor, nothing lifted.
        let mut none = vec![Vec3::ZERO; 30];
        lift_to_floor(&toes, 1, 0, -0.05, 4, &mut none);
        assert!(none.iter().all(|d| *d == Vec3::ZERO));
    }
}
