//! Forward kinematics: each bone turned relative to its parent, a joint at its bone's end.

use super::{Pose, Skeleton};
use glam::{Quat, Vec3};

/// World positions and rotations of every joint (index 0 = root, `1 + i` = end of bone `i`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointTransforms {
    /// World position of each joint, in metres.
    pub positions: Vec<Vec3>,
    /// World rotation `M_j` of each joint's bone (the root's for joint 0).
    pub rotations: Vec<Quat>,
}

impl JointTransforms {
    /// Storage for a skeleton with `joints` joints.
    pub fn with_joints(joints: usize) -> Self {
        Self {
            positions: vec![Vec3::ZERO; joints],
            rotations: vec![Quat::IDENTITY; joints],
        }
    }
}

/// Poses `skeleton` with `pose` and writes every joint's world transform into `out`.
///
/// For bone `j` with parent `p`: `M_j = M_p · L_j` and `p_j = p_p + M_j · offset_j`, where `L_j`
/// is the pose's rotation of the bone relative to its parent and `offset_j` the bone's rest
/// vector ([`crate::skeleton::Bone::offset`]; a joint is the end of its bone, and a bone's
/// rotation turns the bone itself, as in the CMU viewer); the root has
/// `M_0 = pose.rotations[0]` and `p_0 = pose.root_translation`.
pub fn forward_kinematics(skeleton: &Skeleton, pose: &Pose, out: &mut JointTransforms) {
    let n = skeleton.joint_count();
    out.positions.resize(n, Vec3::ZERO);
    out.rotations.resize(n, Quat::IDENTITY);
    out.positions[0] = pose.root_translation;
    out.rotations[0] = pose.rotations[0];
    let translated = !pose.offsets.is_empty();
    for &i in &skeleton.order {
        let bone = &skeleton.bones[i];
        let parent = bone.parent.map_or(0, |p| p + 1);
        let m = out.rotations[parent] * pose.rotations[i + 1];
        let offset = if translated {
            pose.offsets[i]
        } else {
            bone.offset
        };
        out.rotations[i + 1] = m;
        out.positions[i + 1] = out.positions[parent] + m * offset;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::{AmcOptions, parse_amc, parse_asf};

    fn positions(frame: usize) -> Vec<Vec3> {
        let s = parse_asf(include_str!("../../tests/fixtures/tiny.asf")).unwrap();
        let c = parse_amc(
            include_str!("../../tests/fixtures/tiny.amc"),
            &s,
            &AmcOptions::default(),
        )
        .unwrap();
        let mut out = JointTransforms::default();
        forward_kinematics(&s, &c.to_clip(&s).pose(frame), &mut out);
        out.positions.iter().map(|p| *p / 0.0254).collect()
    }

    fn close(a: Vec3, b: [f32; 3]) -> bool {
        (a - Vec3::from_array(b)).length() < 1e-4
    }

    /// Worked by hand: the root order `RY TX TY TZ RX RZ` puts ry first; the arm's `axis 90 0 90
    /// ZYX` turns its rx into a rotation about world Z; the hand's `dof rz rx ry` applies rz
    /// before rx.
    #[test]
    fn non_xyz_orders_match_hand_worked_positions() {
        let p = positions(0);
        assert!(close(p[0], [1.0, 2.0, 3.0]), "root {:?}", p[0]);
        assert!(close(p[1], [1.0, -8.0, 3.0]), "hip {:?}", p[1]);
        assert!(close(p[2], [1.0, 22.0, 3.0]), "arm {:?}", p[2]);
        assert!(close(p[3], [1.0, 17.0, 3.0]), "hand {:?}", p[3]);
    }

    #[test]
    fn zero_channels_give_the_rest_pose() {
        let p = positions(1);
        assert!(close(p[0], [0.0, 0.0, 0.0]));
        assert!(close(p[1], [0.0, -10.0, 0.0]));
        assert!(close(p[2], [20.0, 0.0, 0.0]));
        assert!(close(p[3], [20.0, 5.0, 0.0]));
    }

    #[test]
    fn bone_translation_and_length_dofs_move_the_bone_end() {
        let text = include_str!("../../tests/fixtures/tiny.asf").replace(
            "     axis 0 0 0 XYZ\n  end",
            "     axis 0 0 0 XYZ\n    dof tx l\n  end",
        );
        let s = parse_asf(&text).unwrap();
        let mut channels = vec![0.0; s.channel_count()];
        // root (6), hip tx l (2), arm rx, hand rz rx ry.
        channels[6] = 4.0;
        channels[7] = 2.0;
        let mut pose = Pose::rest(&s);
        crate::formats::pose_from_channels(&s, &channels, s.units.angle, &mut pose);
        let mut out = JointTransforms::default();
        forward_kinematics(&s, &pose, &mut out);
        let hip = out.positions[1] / 0.0254;
        assert!(close(hip, [4.0, -12.0, 0.0]), "hip {hip:?}");
    }
}
