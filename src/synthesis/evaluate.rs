//! Measures of synthesized motion against its source: joint accelerations, root steps and toe
//! sliding, from world joint positions (forward kinematics).

use crate::motion::detect_contacts_of;
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use crate::stats::quantile;
use glam::Vec3;
use serde::Serialize;

/// Smoothness and contact measures of a motion (all in metres per frame, at its frame rate).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct MotionStats {
    /// 99th percentile over frames of the largest joint acceleration `|p[t+1] − 2p[t] + p[t−1]|`.
    pub accel_p99: f32,
    /// 99.9th percentile of the horizontal root step between frames.
    pub root_step_p999: f32,
    /// Largest horizontal root step.
    pub root_step_max: f32,
    /// Mean horizontal toe movement per frame (m) over the frames a toe is planted
    /// ([`crate::motion::detect_contacts`]).
    pub toe_slide: f32,
    /// Frames measured.
    pub frames: usize,
}

fn percentile(mut v: Vec<f32>, q: f64) -> f32 {
    quantile(&mut v, q).unwrap_or(0.0)
}

/// Measures several pieces of motion together (e.g. every clip of a database), played at `fps`:
/// differences are taken within each piece, never across pieces. Toe sliding is measured over
/// the frames [`crate::motion::detect_contacts`] finds planted in each piece (scaled to the skeleton's size),
/// the contacts the cleanup locks.
pub fn motion_stats(skeleton: &Skeleton, pieces: &[Vec<Pose>], fps: f64) -> MotionStats {
    let toes: Vec<usize> = crate::skeleton::Foot::find(skeleton)
        .iter()
        .map(|f| f.toes + 1)
        .collect();
    let feet = toes.len();
    let mut accel = Vec::new();
    let mut steps = Vec::new();
    let (mut slide, mut contacts) = (0.0f64, 0usize);
    let mut fk = JointTransforms::default();
    let mut frames = 0;
    let mut toe_track: Vec<Vec3> = Vec::new();
    for poses in pieces {
        let mut history: Vec<Vec<Vec3>> = Vec::with_capacity(3);
        toe_track.clear();
        for pose in poses {
            forward_kinematics(skeleton, pose, &mut fk);
            toe_track.extend(toes.iter().map(|&t| fk.positions[t]));
            history.push(fk.positions.clone());
            if history.len() > 3 {
                history.remove(0);
            }
            frames += 1;
            let n = history.len();
            if n >= 2 {
                let d = history[n - 1][0] - history[n - 2][0];
                steps.push((d.x * d.x + d.z * d.z).sqrt());
            }
            if n == 3 {
                let worst = (0..history[0].len())
                    .map(|j| (history[2][j] - 2.0 * history[1][j] + history[0][j]).length())
                    .fold(0.0f32, f32::max);
                accel.push(worst);
            }
        }
        let planted = detect_contacts_of(skeleton, &toe_track, feet, fps as f32);
        for i in 1..poses.len() {
            for f in 0..feet {
                if planted[i * feet + f] {
                    let v = toe_track[i * feet + f] - toe_track[(i - 1) * feet + f];
                    slide += (v.x * v.x + v.z * v.z).sqrt() as f64;
                    contacts += 1;
                }
            }
        }
    }
    let root_step_max = steps.iter().copied().fold(0.0, f32::max);
    MotionStats {
        accel_p99: percentile(accel, 0.99),
        root_step_p999: percentile(steps, 0.999),
        root_step_max,
        toe_slide: if contacts > 0 {
            (slide / contacts as f64) as f32
        } else {
            0.0
        },
        frames,
    }
}

/// The root's ground speed (m/s) over consecutive windows of `seconds` of `poses` played at
/// `fps` (the half-second speeds): what a speed request or a speed histogram of
/// synthesized motion is judged by.
pub fn ground_speeds(poses: &[Pose], fps: f64, seconds: f64) -> Vec<f32> {
    let w = ((fps * seconds).round() as usize).max(1);
    poses
        .chunks_exact(w)
        .zip(poses.chunks_exact(w).skip(1))
        .map(|(a, b)| {
            let d = b[0].root_translation - a[0].root_translation;
            ((d.x * d.x + d.z * d.z).sqrt() as f64 / (w as f64 / fps)) as f32
        })
        .collect()
}
