//! What one AMC frame's channels mean on an `.asf` skeleton, as a [`Pose`].

use super::Asf;
use super::channels::{AngleUnit, Axis, Dof, axis_quat};
use crate::skeleton::Pose;
use glam::{Quat, Vec3};

/// Converts one frame of AMC channels (root channels first, then each bone's dof in bone order,
/// as [`crate::Clip`] stores them) into `pose`, reusing its storage.
///
/// Rotations are applied in the order their tokens appear (`dof rz rx` means `Rx · Rz`), both for
/// bones and for the root's `order`; the root's rest `orientation` is applied after its motion
/// rotation. Translations are scaled to metres by [`Asf::scale`]. A bone's `tx ty tz` move
/// its end within its `axis` frame and `l` lengthens it along its direction.
pub fn pose_from_channels(skeleton: &Asf, channels: &[f64], unit: AngleUnit, pose: &mut Pose) {
    let n = skeleton.joint_count();
    pose.rotations.resize(n, Quat::IDENTITY);
    let scale = skeleton.scale;
    let mut at = 0;
    let mut t = [0.0f64; 3];
    let mut q = Quat::IDENTITY;
    for &dof in &skeleton.root.order {
        let v = channels[at];
        at += 1;
        if let Some(axis) = dof.rotation_axis() {
            q = axis_quat(axis, unit.to_radians(v)) * q;
        } else if let Some(axis) = dof.translation_axis() {
            t[axis as usize] = v * scale;
        }
    }
    pose.root_translation = Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32);
    pose.rotations[0] = skeleton.rest_orientation() * q;

    let translated = skeleton.has_bone_translation();
    if translated {
        pose.offsets.resize(skeleton.bones.len(), Vec3::ZERO);
    } else {
        pose.offsets.clear();
    }
    for (i, bone) in skeleton.bones.iter().enumerate() {
        let mut q = Quat::IDENTITY;
        let mut t = [0.0f64; 3];
        let mut stretch = 0.0f64;
        for &dof in &bone.dof {
            let v = channels[at];
            at += 1;
            match dof {
                Dof::Rx | Dof::Ry | Dof::Rz => {
                    let axis = dof.rotation_axis().unwrap_or(Axis::X);
                    q = axis_quat(axis, unit.to_radians(v)) * q;
                }
                Dof::Tx | Dof::Ty | Dof::Tz => {
                    let axis = dof.translation_axis().unwrap_or(Axis::X);
                    t[axis as usize] = v * scale;
                }
                Dof::L => stretch = v * scale,
            }
        }
        // The AMC angles turn the bone in its `axis` frame C: relative to the parent that is
        // C · R · C⁻¹.
        let ci = skeleton.bone_axis_rotation(i);
        pose.rotations[i + 1] = ci * q * ci.conjugate();
        if translated {
            let d = bone.direction;
            let len = bone.length * scale + stretch;
            let along = Vec3::new(
                (d[0] * len) as f32,
                (d[1] * len) as f32,
                (d[2] * len) as f32,
            );
            let local = Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32);
            pose.offsets[i] = along + skeleton.bone_axis_rotation(i) * local;
        }
    }
}
