//! What motion matching compares, per frame (Clavet, *Motion Matching and The Road to
//! Next-Gen Animation*, GDC 2016; Holden et al., *Learned Motion Matching*, SIGGRAPH 2020,
//! §3): the root's future ground positions and facing directions at ⅓, ⅔ and 1 s, the feet's
//! positions and velocities and the hips' velocity, all in the character's frame (root on
//! the ground, turned to its facing), each group normalised by its spread and weighted; and
//! where the root was and faced ⅓ s before (Unreal's Pose Search queries hold history samples
//! beside the predicted ones), so that a jump lands at the same point of a turn as the one
//! playing, not halfway through another: the two halves would turn faster than anyone
//! captured.

use super::super::table::PoseTable;
use crate::ground::facing_angle;
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use glam::{Quat, Vec3};

/// How much each feature group counts in a match (after normalisation, each group's typical
/// spread is 1 per dimension).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchWeights {
    /// Future root ground positions.
    pub trajectory_positions: f32,
    /// Future facing directions.
    pub trajectory_directions: f32,
    /// Feet positions relative to the root.
    pub foot_positions: f32,
    /// Feet velocities.
    pub foot_velocities: f32,
    /// The hips' (root's) velocity.
    pub hip_velocity: f32,
    /// The root's ground position and facing ⅓ s before: with 1, the spin on CMU 16 under a
    /// random stick (ten 5-minute seeds) falls from 1.45× the capture's to 1.30× (median seed
    /// 1.32× → 1.24×); 0 leaves them out, for a faster search on a very large database
    /// (docs/measurements.md, "A player's stick").
    pub past_trajectory: f32,
}

impl Default for MatchWeights {
    /// Holden's controller's balance (feet positions 0.75, the rest 1, future facings 1.5)
    /// with the trajectory doubled: on CMU 16 under a random stick that halves the commands
    /// missed and answers turns 0.1 s sooner, at 0.1× more joint acceleration
    /// (`examples/stick.rs --weights`, docs/measurements.md "A player's stick").
    fn default() -> Self {
        Self {
            trajectory_positions: 2.0,
            trajectory_directions: 3.0,
            foot_positions: 0.75,
            foot_velocities: 1.0,
            hip_velocity: 1.0,
            past_trajectory: 1.0,
        }
    }
}

/// The future sample times (s): Holden's controller uses 20, 40 and 60 frames at 60 Hz.
pub(crate) const FUTURE_TIMES: [f64; 3] = [1.0 / 3.0, 2.0 / 3.0, 1.0];

/// The past sample time (s).
const PAST_TIME: f64 = 1.0 / 3.0;

/// Dimensions of the past trajectory part (a ground position and a direction), the last of
/// a frame's features when compared.
const PAST_DIMS: usize = 4;

/// Dimensions of the trajectory part (3 ground positions, 3 directions, 2 numbers each).
pub const TRAJECTORY_DIMS: usize = 12;

/// Every frame's matching features, normalised: `values[row * dims + d]`.
#[derive(Debug, Clone)]
pub struct MatchFeatures {
    /// Numbers per frame: 12 trajectory numbers, 6 per foot, 3 for the hips, and 4 for the
    /// past (a ground position and a direction) unless its weight is 0.
    pub dims: usize,
    /// The normalised features of every table row.
    pub values: Vec<f32>,
    /// Per dimension: the mean subtracted.
    pub mean: Vec<f32>,
    /// Per dimension: what the centred value is divided by (the group's spread over its weight).
    pub scale: Vec<f32>,
    /// Frames to each future sample at the table's rate.
    pub future_frames: [usize; 3],
    /// The direction of travel minus the facing angle, typical over the frames that move
    /// (radians): 0 where the root's +Z is the body's forward (CMU), not in every rig. A
    /// desired facing "along the travel" is the travel's direction minus this.
    pub facing_offset: f64,
}

impl MatchFeatures {
    /// The features of every row of `table` (whose skeleton is `skeleton`), normalised over
    /// all rows, weighted by `weights`.
    pub fn new(skeleton: &Skeleton, table: &PoseTable, weights: MatchWeights) -> Self {
        let feet = table.feet.len();
        let past = has_past(weights);
        let dims = TRAJECTORY_DIMS + 6 * feet + 3 + if past { PAST_DIMS } else { 0 };
        let rows = table.roots.len();
        let fps = table.fps;
        let future_frames = FUTURE_TIMES.map(|t| ((t * fps).round() as usize).max(1));
        let past_frames = ((PAST_TIME * fps).round() as usize).max(1);
        let mut raw = vec![0.0f32; rows * dims];
        // Feet positions in the world, row by row (forward kinematics once per row).
        let mut foot_world = vec![Vec3::ZERO; rows * feet];
        let mut pose = Pose::rest(skeleton);
        let mut fk = JointTransforms::default();
        if feet > 0 {
            for row in 0..rows {
                table.pose_into(row, &mut pose);
                forward_kinematics(skeleton, &pose, &mut fk);
                for (f, foot) in table.feet.iter().enumerate() {
                    foot_world[row * feet + f] = fk.positions[foot.toes + 1];
                }
            }
        }
        let dt = (1.0 / fps) as f32;
        for (&start, &len) in table.clip_start.iter().zip(&table.clip_len) {
            for i in 0..len {
                let row = start + i;
                let at = |k: usize| start + (i + k).min(len - 1);
                let prev = start + i.saturating_sub(1);
                let next = at(1);
                let span = (next - prev).max(1) as f32 * dt;
                let (origin, facing) = frame_of(table, row);
                let to_local = Quat::from_rotation_y(-facing);
                let out = &mut raw[row * dims..(row + 1) * dims];
                for (s, &k) in future_frames.iter().enumerate() {
                    let (p, a) = frame_of(table, at(k));
                    let d = to_local * (p - origin);
                    out[2 * s] = d.x;
                    out[2 * s + 1] = d.z;
                    let dir = to_local * (Quat::from_rotation_y(a) * Vec3::Z);
                    out[6 + 2 * s] = dir.x;
                    out[6 + 2 * s + 1] = dir.z;
                }
                for f in 0..feet {
                    let p = foot_world[row * feet + f];
                    let local = to_local * (p - origin);
                    let v = to_local
                        * ((foot_world[next * feet + f] - foot_world[prev * feet + f]) / span);
                    let base = TRAJECTORY_DIMS + 6 * f;
                    out[base..base + 3].copy_from_slice(&local.to_array());
                    out[base + 3..base + 6].copy_from_slice(&v.to_array());
                }
                let hips = to_local * ((table.roots[next] - table.roots[prev]) / span);
                let h = TRAJECTORY_DIMS + 6 * feet;
                out[h..h + 3].copy_from_slice(&hips.to_array());
                if !past {
                    continue;
                }
                let (p, a) = frame_of(table, start + i.saturating_sub(past_frames));
                let d = to_local * (p - origin);
                let dir = to_local * (Quat::from_rotation_y(a) * Vec3::Z);
                out[dims - PAST_DIMS..].copy_from_slice(&[d.x, d.z, dir.x, dir.z]);
            }
        }
        let facing_offset = travel_minus_facing(table, fps);
        let groups = groups(feet, weights);
        let (mean, scale) = normalisation(&raw, dims, &groups);
        for v in raw.chunks_exact_mut(dims) {
            for d in 0..dims {
                v[d] = (v[d] - mean[d]) / scale[d];
            }
        }
        MatchFeatures {
            dims,
            values: raw,
            mean,
            scale,
            future_frames,
            facing_offset,
        }
    }

    /// The normalised features of `row`.
    pub fn row(&self, row: usize) -> &[f32] {
        &self.values[row * self.dims..(row + 1) * self.dims]
    }

    /// Writes a raw trajectory part (3 local ground positions, then 3 local directions, as
    /// `x, z` pairs) normalised into `out[..TRAJECTORY_DIMS]`.
    pub fn normalise_trajectory(&self, raw: &[f32; TRAJECTORY_DIMS], out: &mut [f32]) {
        for d in 0..TRAJECTORY_DIMS {
            out[d] = (raw[d] - self.mean[d]) / self.scale[d];
        }
    }
}

/// The circular mean of the direction of travel minus the facing angle over frames moving
/// faster than 0.5 m/s (over 0.25 s, within each clip); 0 when nothing moves.
pub(crate) fn travel_minus_facing(table: &PoseTable, fps: f64) -> f64 {
    let k = ((0.25 * fps).round() as usize).max(1);
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for (&start, &len) in table.clip_start.iter().zip(&table.clip_len) {
        for i in 0..len.saturating_sub(k) {
            let (a, b) = (table.roots[start + i], table.roots[start + i + k]);
            let (dx, dz) = ((b.x - a.x) as f64, (b.z - a.z) as f64);
            if dx.hypot(dz) * fps / (k as f64) < 0.5 {
                continue;
            }
            let d = dx.atan2(dz) - facing_angle(table.rotations(start + i)[0]);
            s += d.sin();
            c += d.cos();
        }
    }
    if s == 0.0 && c == 0.0 {
        0.0
    } else {
        s.atan2(c)
    }
}

/// The root's ground point (y = 0) and facing angle at `row`.
fn frame_of(table: &PoseTable, row: usize) -> (Vec3, f32) {
    let r = table.roots[row];
    (
        Vec3::new(r.x, 0.0, r.z),
        facing_angle(table.rotations(row)[0]) as f32,
    )
}

/// Whether the past trajectory is compared (a weight of 0 leaves its four numbers out, and
/// the search is as fast as without them: on generated motion they slow it 1.3-2×).
fn has_past(w: MatchWeights) -> bool {
    w.past_trajectory > 0.0 && w.past_trajectory.is_finite()
}

/// The feature groups as (first dimension, dimensions, weight).
fn groups(feet: usize, w: MatchWeights) -> Vec<(usize, usize, f32)> {
    let mut g = vec![
        (0, 6, w.trajectory_positions),
        (6, 6, w.trajectory_directions),
    ];
    // Each foot's positions form a group, its velocities another.
    if feet > 0 {
        let base = TRAJECTORY_DIMS;
        let mut pos = Vec::new();
        for f in 0..feet {
            pos.push((base + 6 * f, 3, w.foot_positions));
            pos.push((base + 6 * f + 3, 3, w.foot_velocities));
        }
        g.extend(pos);
    }
    let hips = TRAJECTORY_DIMS + 6 * feet;
    g.push((hips, 3, w.hip_velocity));
    if has_past(w) {
        g.push((hips + 3, 2, w.past_trajectory));
        g.push((hips + 5, 2, w.past_trajectory));
    }
    g
}

/// Per-dimension means, and per-dimension scales: each group's mean standard deviation
/// (Holden's controller's normalisation), divided by the group's weight; a weight of 0 drops
/// the group (its scale is infinite, its normalised values 0).
fn normalisation(raw: &[f32], dims: usize, groups: &[(usize, usize, f32)]) -> (Vec<f32>, Vec<f32>) {
    let n = (raw.len() / dims.max(1)).max(1) as f64;
    let mut mean = vec![0.0f64; dims];
    for v in raw.chunks_exact(dims) {
        for d in 0..dims {
            mean[d] += v[d] as f64;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = vec![0.0f64; dims];
    for v in raw.chunks_exact(dims) {
        for d in 0..dims {
            var[d] += (v[d] as f64 - mean[d]).powi(2);
        }
    }
    let mut scale = vec![1.0f32; dims];
    for &(first, len, weight) in groups {
        let spread = (first..first + len)
            .map(|d| (var[d] / n).sqrt())
            .sum::<f64>()
            / len as f64;
        // A group that never varies (a still database's velocities) keeps unit scale.
        let spread = if spread > 1e-6 { spread } else { 1.0 };
        let s = if weight > 0.0 && weight.is_finite() {
            (spread / weight as f64) as f32
        } else {
            f32::INFINITY
        };
        scale[first..first + len].iter_mut().for_each(|x| *x = s);
    }
    (mean.into_iter().map(|m| m as f32).collect(), scale)
}
