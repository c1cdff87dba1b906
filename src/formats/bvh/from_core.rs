//! Poses of a skeleton (the format-neutral core) as BVH: the same world joint positions in
//! BVH's hierarchy and convention.
//!
//! BVH places a joint at the *start* of its bone and rotates its children's offsets; the core
//! (as Acclaim) names a joint by the *end* of its bone
//! (`p_i = p_parent + M_i · length_i · direction_i`).
//! So each bone becomes a BVH joint at its parent's end, whose world rotation is the bone's
//! `M_i`; a child's `OFFSET` is its parent bone's rest vector `length · direction` (constant,
//! since `M_i` rotates exactly that vector), a bone without children gets it as its
//! `End Site`, and the local rotation channels are `M_parent⁻¹ · M_i`. The root keeps its
//! translation and world rotation. Rotations are written as `Zrotation Xrotation Yrotation`
//! (`Rz · Rx · Ry`), continuous from frame to frame; lengths in centimetres.

use super::{Bvh, BvhChannel, BvhJoint};
use crate::formats::asf::{Axis, RotationOrder, closest_euler};
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use glam::{DQuat, EulerRot};

/// How far (m) a pose's bone offset may be from its rest offset and still be written as BVH's
/// fixed one (a glTF exporter writes every joint's translation, the rest's to float rounding).
const OFFSET_TOLERANCE: f32 = 1e-5;

/// The channels' rotation order in application order: `Zrotation Xrotation Yrotation` is
/// `Rz · Rx · Ry`, Y first.
const YXZ: RotationOrder = RotationOrder([Axis::Y, Axis::X, Axis::Z]);

/// Centimetres per metre: BVH files are most often written in centimetres.
const CM: f64 = 100.0;

/// Why a clip cannot be written as BVH.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToBvhError {
    /// Bones that translate or stretch (Acclaim's `tx ty tz l` channels, a glTF clip's moving
    /// joints) change length or position per frame, which BVH's fixed offsets cannot hold.
    #[error("bone `{0}` has translation or length channels, which BVH's fixed offsets cannot hold")]
    BoneTranslation(String),
    /// The poses are not this skeleton's.
    #[error("the clip has {clip} joints, the skeleton {skeleton}")]
    Mismatch {
        /// The clip's joints.
        clip: usize,
        /// The skeleton's.
        skeleton: usize,
    },
}

/// `poses` of `skeleton` as BVH with the same world joint positions, in centimetres at `fps`
/// frames a second. A pose whose bones translate or stretch (per-pose offsets more than
/// 0.01 mm from the rest's) cannot be: BVH's offsets are fixed.
pub fn poses_to_bvh(skeleton: &Skeleton, poses: &[Pose], fps: f64) -> Result<Bvh, ToBvhError> {
    let bones = skeleton.bones();
    for pose in poses {
        if pose.rotations.len() != skeleton.joint_count()
            || !(pose.offsets.is_empty() || pose.offsets.len() == bones.len())
        {
            return Err(ToBvhError::Mismatch {
                clip: pose.rotations.len(),
                skeleton: skeleton.joint_count(),
            });
        }
        let moved = pose
            .offsets
            .iter()
            .zip(bones)
            .position(|(o, b)| (*o - b.offset).length() > OFFSET_TOLERANCE);
        if let Some(i) = moved {
            return Err(ToBvhError::BoneTranslation(bones[i].name.clone()));
        }
    }
    let rotation = vec![
        BvhChannel::Zrotation,
        BvhChannel::Xrotation,
        BvhChannel::Yrotation,
    ];
    let mut root_channels = vec![
        BvhChannel::Xposition,
        BvhChannel::Yposition,
        BvhChannel::Zposition,
    ];
    root_channels.extend(&rotation);
    let mut joints = vec![BvhJoint {
        name: "root".into(),
        parent: None,
        offset: [0.0; 3],
        channels: root_channels,
        first_channel: 0,
        end_site: None,
    }];
    // BVH index of each Acclaim joint (0 = root, 1 + i = bone i), depth first as a BVH file
    // nests them, so the value is the one its own text parses back to.
    let mut index = vec![0usize; skeleton.joint_count()];
    let mut kids: Vec<Vec<usize>> = vec![Vec::new(); bones.len() + 1];
    for &i in skeleton.topological_order() {
        kids[bones[i].parent.map_or(0, |p| p + 1)].push(i);
    }
    let has_children: Vec<bool> = (0..bones.len()).map(|i| !kids[i + 1].is_empty()).collect();
    let mut stack: Vec<usize> = kids[0].iter().rev().copied().collect();
    while let Some(i) = stack.pop() {
        let (parent, offset) = match bones[i].parent {
            Some(p) => (index[1 + p], skeleton.bone_offset(p).as_dvec3() * CM),
            None => (0, glam::DVec3::ZERO),
        };
        index[1 + i] = joints.len();
        joints.push(BvhJoint {
            name: bones[i].name.clone(),
            parent: Some(parent),
            offset: offset.to_array(),
            channels: rotation.clone(),
            first_channel: 3 * joints.len() + 3,
            end_site: None,
        });
        stack.extend(kids[i + 1].iter().rev());
    }
    for (i, &children) in has_children.iter().enumerate() {
        if !children {
            let e = skeleton.bone_offset(i).as_dvec3() * CM;
            joints[index[1 + i]].end_site = Some(e.to_array());
        }
    }
    let width = 3 + 3 * joints.len();
    let mut data = Vec::with_capacity(width * poses.len());
    let mut fk = JointTransforms::with_joints(skeleton.joint_count());
    let mut world = vec![DQuat::IDENTITY; joints.len()];
    let mut row = vec![0.0; width];
    let mut previous: Vec<Option<[f64; 3]>> = vec![None; joints.len()];
    for pose in poses {
        forward_kinematics(skeleton, pose, &mut fk);
        for (j, &b) in index.iter().enumerate() {
            world[b] = fk.rotations[j].as_dquat().normalize();
        }
        let root = fk.positions[0].as_dvec3() * CM;
        row[..3].copy_from_slice(&root.to_array());
        for (b, joint) in joints.iter().enumerate() {
            let local = match joint.parent {
                Some(p) => world[p].inverse() * world[b],
                None => world[b],
            };
            // Extrinsic Y, then X, then Z: `Rz · Rx · Ry`, the order the channels list; of
            // the two solutions, unwrapped by whole turns, the one nearest the last frame's.
            let (y, x, z) = local.to_euler(EulerRot::YXZEx);
            let [x, y, z] = closest_euler([x, y, z], YXZ, previous[b]);
            previous[b] = Some([x, y, z]);
            let at = joint.first_channel + if joint.parent.is_none() { 3 } else { 0 };
            row[at] = z.to_degrees();
            row[at + 1] = x.to_degrees();
            row[at + 2] = y.to_degrees();
        }
        data.extend_from_slice(&row);
    }
    Ok(Bvh {
        joints,
        frame_time: 1.0 / fps,
        data,
    })
}
