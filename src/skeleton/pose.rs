//! Poses: a root translation and every joint's rotation at one instant.

use super::Skeleton;
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// The configuration of a skeleton at one instant.
///
/// `rotations[0]` is the root's world rotation; `rotations[1 + i]` is bone `i`'s rotation
/// relative to its parent's, `L_i = M_parent⁻¹ · M_i` (identity at rest), whatever frame a
/// file format writes its angles in: a bone's world rotation is its parent's times its own,
/// `M_i = M_parent · L_i`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// World position of the root, in metres.
    pub root_translation: Vec3,
    /// One rotation per joint (see the type's doc).
    pub rotations: Vec<Quat>,
    /// Per-bone offsets (metres, in the bone's rotated frame), replacing the rest offsets of
    /// [`Skeleton::bone_offset`]. Empty unless the skeleton's bones translate or stretch (Acclaim
    /// `tx`/`ty`/`tz`/`l` bone dofs).
    pub offsets: Vec<Vec3>,
}

impl Pose {
    /// The rest pose: the root at its rest position and rotation, every bone unrotated.
    pub fn rest(skeleton: &Skeleton) -> Self {
        let mut rotations = vec![Quat::IDENTITY; skeleton.joint_count()];
        rotations[0] = skeleton.rest_orientation();
        let offsets = if skeleton.has_bone_translation() {
            (0..skeleton.bone_count())
                .map(|i| skeleton.bone_offset(i))
                .collect()
        } else {
            Vec::new()
        };
        Self {
            root_translation: skeleton.rest_translation(),
            rotations,
            offsets,
        }
    }
}
