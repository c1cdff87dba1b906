//! Where a leg can reach, for the runtime's foot placement ([`super::place_feet`]): the hip's
//! frame a leg hangs from, how far the pelvis must come down for a foot to reach the ground,
//! and a target brought back within a leg's reach.

use super::cleanup::Chain;
use crate::skeleton::{Pose, Skeleton};
use glam::{Quat, Vec3};

/// The steepest lean (radians from the vertical) of a leg the pelvis is lowered for.
const MAX_DROP_LEAN: f32 = 0.7;

/// How far (m, at least 0) the hip must come down for an ankle `goal` (from the hip) to be
/// within `reach` of it. Only a leg short of the ground below it is helped by a lower pelvis:
/// one reaching farther out to the side or behind than [`MAX_DROP_LEAN`] would have the body
/// sink to its hip's height, and asks for nothing.
pub(crate) fn drop_needed(goal: Vec3, reach: f32) -> f32 {
    let across = goal.x * goal.x + goal.z * goal.z;
    let steep = reach * MAX_DROP_LEAN.sin();
    if across < steep * steep {
        let d = -(reach * reach - across).sqrt() - goal.y;
        if d.is_finite() { d.max(0.0) } else { 0.0 }
    } else {
        0.0
    }
}

/// Joints between the root and a hip, at most (CMU has two: `lhipjoint`'s parent is the root).
const MAX_HIP_DEPTH: usize = 32;

/// `target` for the toe of leg `ch` (hip at `hip`, ankle at most `reach` from it), brought
/// back horizontally toward where the toe is until the ankle can get there: out of reach, a
/// foot keeps its height (on the ground) and falls short along it, rather than short of the
/// ground. A target whose height alone is out of reach is left for the solve to shorten.
pub(super) fn within_reach(target: Vec3, ch: &Chain, hip: Vec3, reach: f32) -> Vec3 {
    let delta = target - ch.toe;
    let from_hip = ch.ankle - hip;
    if (from_hip + delta).length_squared() <= reach * reach {
        return target;
    }
    let up = Vec3::new(from_hip.x, from_hip.y + delta.y, from_hip.z);
    if up.length_squared() >= reach * reach {
        return target;
    }
    // |up + s·(δx, 0, δz)| = reach for s in [0, 1].
    let across = delta.with_y(0.0);
    let (a, b, c) = (
        across.length_squared(),
        2.0 * up.dot(across),
        up.length_squared() - reach * reach,
    );
    let disc = b * b - 4.0 * a * c;
    if a <= 0.0 || disc < 0.0 {
        return target;
    }
    let s = ((-b + disc.sqrt()) / (2.0 * a)).clamp(0.0, 1.0);
    ch.toe + Vec3::new(delta.x * s, delta.y, delta.z * s)
}

/// The world position and rotation of the joint a thigh hangs from (its hip).
pub(super) fn hip_frame(sk: &Skeleton, pose: &Pose, femur: usize) -> (Vec3, Quat) {
    let bones = sk.bones();
    let mut up = [0usize; MAX_HIP_DEPTH];
    let mut depth = 0;
    let mut b = bones[femur].parent;
    while let Some(i) = b {
        if depth == MAX_HIP_DEPTH {
            break;
        }
        up[depth] = i;
        depth += 1;
        b = bones[i].parent;
    }
    let (mut position, mut rotation) = (pose.root_translation, pose.rotations[0]);
    for &i in up[..depth].iter().rev() {
        rotation *= pose.rotations[i + 1];
        let offset = if pose.offsets.is_empty() {
            sk.bone_offset(i)
        } else {
            pose.offsets[i]
        };
        position += rotation * offset;
    }
    (position, rotation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_reach_a_foot_keeps_its_height() {
        let ch = Chain {
            knee: Vec3::new(0.0, 0.5, 0.0),
            ankle: Vec3::new(0.0, 0.1, 0.0),
            ball: Vec3::new(0.0, 0.02, 0.1),
            toe: Vec3::new(0.0, 0.0, 0.15),
            m_femur: Quat::IDENTITY,
            m_tibia: Quat::IDENTITY,
            m_foot: Quat::IDENTITY,
        };
        let hip = Vec3::new(0.0, 0.9, 0.0);
        // Reach 0.85: a target 0.5 m ahead and 5 cm down is out of it.
        let target = ch.toe + Vec3::new(0.0, -0.05, 0.5);
        let got = within_reach(target, &ch, hip, 0.85);
        assert!((got.y - target.y).abs() < 1e-6, "height kept: {got}");
        assert!(
            got.z < target.z && got.z > ch.toe.z,
            "short along the ground: {got}"
        );
        let ankle = ch.ankle + (got - ch.toe);
        assert!(((ankle - hip).length() - 0.85).abs() < 1e-4);
        // Within reach nothing changes.
        let near = ch.toe + Vec3::new(0.0, 0.0, 0.05);
        assert_eq!(within_reach(near, &ch, hip, 0.85), near);
    }

    #[test]
    fn a_straight_leg_at_its_reach_still_moves_toward_a_target_beyond_it() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = crate::database::Database::load_dir(&dir, None, 120.0).unwrap();
        let sk = &db.skeleton;
        let f = &crate::skeleton::Foot::find(sk)[0];
        // The left knee straight: the ankle as far from the hip as the leg goes.
        let mut pose = db.clips[0].pose(0);
        pose.rotations[f.tibia + 1] = Quat::IDENTITY;
        let mut fk = crate::skeleton::JointTransforms::default();
        crate::skeleton::forward_kinematics(sk, &pose, &mut fk);
        let hip_joint = sk.bones()[f.femur].parent.map_or(0, |p| p + 1);
        let (hip, m_hip) = (fk.positions[hip_joint], fk.rotations[hip_joint]);
        let ch = super::super::cleanup::chain(sk, f, &pose, hip, m_hip);
        // Its reach a hair short of the straight leg's length: as `Reach::at_least` gives a
        // runtime leg straighter than the margin, up to rounding on either side.
        let straight = (ch.ankle - hip).length();
        let leg = super::super::cleanup::leg_reach(sk, f, &ch, hip).at_least(straight * 0.999_999);
        // A target 30 cm aside (square to the leg) and 2 cm toward the hip: out of reach, but
        // the way there first goes inward.
        let along = (ch.ankle - hip).normalize();
        let aside = along.cross(Vec3::Y).normalize();
        let target = ch.toe - along * 0.02 + aside * 0.3;
        let before = (ch.toe - target).length();
        super::super::cleanup::solve_chain(sk, f, &mut pose, (hip, m_hip), &ch, &leg, target, None);
        crate::skeleton::forward_kinematics(sk, &pose, &mut fk);
        let after = (fk.positions[f.toes + 1] - target).length();
        assert!(
            after < before - 0.05,
            "the toe went from {before} to {after} m from it"
        );
        // Still no farther from the hip than the reach.
        assert!((fk.positions[f.tibia + 1] - hip).length() <= leg.reach + 1e-4);
    }
}
