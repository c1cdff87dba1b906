//! What the transform writes put on one joint, computed by sampling (and by a rig's
//! retarget): kept apart so the playback state and the rig code both use it.

use glam::{Quat, Vec3};

/// One joint's transforms: in its parent's frame (its `Transform`) and relative to the
/// character entity (for its `GlobalTransform`, with a uniform scale: 1 but under a rig's
/// scaled armature).
#[derive(Debug, Clone, Copy)]
pub(crate) struct JointOut {
    pub(crate) rotation: Quat,
    pub(crate) rel_rotation: Quat,
    pub(crate) translation: Vec3,
    pub(crate) rel_translation: Vec3,
    pub(crate) rel_scale: f32,
}

impl Default for JointOut {
    fn default() -> Self {
        JointOut {
            rotation: Quat::IDENTITY,
            rel_rotation: Quat::IDENTITY,
            translation: Vec3::ZERO,
            rel_translation: Vec3::ZERO,
            rel_scale: 1.0,
        }
    }
}
