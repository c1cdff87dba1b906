//! Forward kinematics of a BVH frame, in BVH's convention (as Blender's importer and
//! fairmotion read it).
//!
//! A joint's local transform is `T · R`. `T` is its `OFFSET`, except that each position channel
//! it has replaces that component of the offset (the channel is the joint's position in its
//! parent's frame, not an addition to the offset). `R` is the product of its rotation channels
//! in the listed order on column vectors: `Zrotation Xrotation Yrotation` is `Rz · Rx · Ry`, so
//! the last listed rotation applies first. Angles are degrees. World transforms compose from
//! the root down; an `End Site` is its offset in its joint's frame.

use super::Bvh;
use glam::{DQuat, DVec3};

/// World positions (file units) and rotations of every joint of one frame, and of each joint's
/// `End Site`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BvhPose {
    /// Joint origins, in joint order.
    pub positions: Vec<DVec3>,
    /// Joint world rotations, in joint order.
    pub rotations: Vec<DQuat>,
    /// `End Site` positions: `(joint index, position)`, in joint order.
    pub end_sites: Vec<(usize, DVec3)>,
}

/// The local translation and rotation of joint `j` in frame `row` (`row`: that frame's values).
pub(crate) fn local_transform(bvh: &Bvh, j: usize, row: &[f64]) -> (DVec3, DQuat) {
    let joint = &bvh.joints[j];
    let mut t = joint.offset;
    let mut r = DQuat::IDENTITY;
    for (k, c) in joint.channels.iter().enumerate() {
        let v = row[joint.first_channel + k];
        match c.axis() {
            (axis, false) => t[axis] = v,
            (0, true) => r *= DQuat::from_rotation_x(v.to_radians()),
            (1, true) => r *= DQuat::from_rotation_y(v.to_radians()),
            (_, true) => r *= DQuat::from_rotation_z(v.to_radians()),
        }
    }
    (DVec3::from_array(t), r)
}

/// Forward kinematics of frame `frame` into `out` (its buffers reused).
pub fn bvh_forward_kinematics(bvh: &Bvh, frame: usize, out: &mut BvhPose) {
    let row = bvh.frame(frame);
    out.positions.clear();
    out.rotations.clear();
    out.end_sites.clear();
    for (j, joint) in bvh.joints.iter().enumerate() {
        let (t, r) = local_transform(bvh, j, row);
        let (p, q) = match joint.parent {
            Some(parent) => {
                let (pp, pq) = (out.positions[parent], out.rotations[parent]);
                (pp + pq * t, pq * r)
            }
            None => (t, r),
        };
        out.positions.push(p);
        out.rotations.push(q);
        if let Some(e) = joint.end_site {
            out.end_sites.push((j, p + q * DVec3::from_array(e)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse_bvh;
    use super::*;

    /// Two joints: a root turned 90° about Z, a child 10 up; positions worked by hand.
    #[test]
    fn rotation_order_and_position_channels_follow_the_convention() {
        let text = "HIERARCHY\nROOT a\n{\nOFFSET 100 100 100\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\nJOINT b\n{\nOFFSET 0 10 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 1 0 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n1 2 3 90 0 90\n";
        let b = parse_bvh(text).unwrap();
        let mut pose = BvhPose::default();
        bvh_forward_kinematics(&b, 0, &mut pose);
        // Position channels replace the offset.
        assert!((pose.positions[0] - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-12);
        // Rz(90) · Ry(90): Y stays Y under Ry, then Rz turns +Y to −X.
        assert!((pose.positions[1] - DVec3::new(1.0 - 10.0, 2.0, 3.0)).length() < 1e-9);
        // +X under Ry(90) is −Z, and Rz leaves Z alone.
        let (_, end) = pose.end_sites[0];
        assert!((end - DVec3::new(-9.0, 2.0, 3.0 - 1.0)).length() < 1e-9);
    }
}
