//! The reference pose a rig's bone rotations are measured from.
//!
//! A rig's rest pose (every rotation zero) is a standing T- or A-pose in Acclaim files, CMU's
//! BVH and glTF characters, but not in every BVH: Bandai's joints carry rotated local frames, so
//! at zero rotation its legs point along the spine. Measured from such a pose, a bone's twist
//! means nothing, and a one-dof knee on the other rig would bend sideways. So a rig whose rest
//! pose does not stand is measured from its most upright frame of motion instead (straightest
//! legs, closest to vertical), which is a real standing or walking pose.

use super::parts::BodyParts;
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use glam::Vec3;

/// How far (radians, summed over thigh and shin) each leg of a pose is from hanging straight
/// down along the pelvis-to-chest axis; `None` without legs.
fn leg_tilt(skeleton: &Skeleton, parts: &BodyParts, fk: &JointTransforms) -> Option<f32> {
    let p = &fk.positions;
    let up = parts
        .spine
        .last()
        .and_then(|&c| (p[c + 1] - p[0]).try_normalize())
        .unwrap_or(Vec3::Y);
    let mut tilt = 0.0;
    let mut legs = 0;
    for leg in parts.legs.iter().flatten() {
        let hip = skeleton.bones()[leg.thigh]
            .parent
            .map_or(p[0], |b| p[b + 1]);
        let (knee, ankle) = (p[leg.thigh + 1], p[leg.shin + 1]);
        for d in [knee - hip, ankle - knee] {
            if let Some(d) = d.try_normalize() {
                tilt += d.dot(-up).clamp(-1.0, 1.0).acos();
            }
        }
        legs += 1;
    }
    (legs > 0).then_some(tilt / legs as f32)
}

/// Whether `skeleton`'s rest pose stands: each leg's thigh and shin within 50° of straight
/// down in all (CMU's rest is about 15°; Bandai's rest legs lie along the spine).
pub(crate) fn rest_stands(skeleton: &Skeleton) -> bool {
    let parts = BodyParts::find(skeleton);
    let mut fk = JointTransforms::default();
    forward_kinematics(skeleton, &Pose::rest(skeleton), &mut fk);
    leg_tilt(skeleton, &parts, &fk).is_none_or(|t| t < 50f32.to_radians())
}

/// The pose `skeleton`'s rotations are measured from: the rest pose where it stands (each
/// leg's thigh and shin within 50° of straight down), else the most upright of `poses` (frames
/// of its own motion), else rest.
pub fn reference_pose(skeleton: &Skeleton, poses: &[Pose]) -> Pose {
    if rest_stands(skeleton) || poses.is_empty() {
        return Pose::rest(skeleton);
    }
    let parts = BodyParts::find(skeleton);
    let mut fk = JointTransforms::default();
    let best = poses
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            forward_kinematics(skeleton, p, &mut fk);
            Some((i, leg_tilt(skeleton, &parts, &fk)?))
        })
        .filter(|(_, t)| t.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(i, _)| i);
    poses[best].clone()
}
