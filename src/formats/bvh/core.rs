//! BVH motion as the core's [`Skeleton`] and [`Clip`]s, straight from the file's channels: the
//! bones of the [`Layout`], each frame's rotations from the joints' Euler channels.
//!
//! A BVH database and its `.asf`/`.amc` conversion ([`super::acclaim`]) play the same motion:
//! the Acclaim route passes the bone vectors through a direction and a length and the rest
//! orientation through Euler degrees in f64, which changes nothing once rounded to f32
//! (tests/bvh_acclaim.rs holds the two equal bit for bit on every shared BVH file).

use super::Bvh;
use super::bones::Layout;
use super::fk::local_transform;
use crate::Clip;
use crate::formats::asf::{AngleUnit, Dof, axis_quat};
use crate::skeleton::{Bone, InvalidSkeleton, Pose, Skeleton};
use glam::{DQuat, DVec3, Quat, Vec3};

/// The skeleton of `layout` in metres (`scale` metres per file unit).
pub(super) fn core_skeleton(layout: &Layout, scale: f64) -> Result<Skeleton, InvalidSkeleton> {
    let bones = layout
        .bones
        .iter()
        .map(|b| Bone {
            name: b.name.clone(),
            parent: b.parent,
            offset: (b.vector * scale).as_vec3(),
            rotates: !b.dofs.is_empty(),
            // A knee's hinge is its first rotation channel's axis.
            hinge: b
                .dofs
                .first()
                .and_then(|&(d, _)| d.rotation_axis())
                .map_or(Vec3::X, |a| a.unit()),
        })
        .collect();
    Ok(Skeleton::new(
        layout.joints[layout.motion_root].name.clone(),
        bones,
        Vec3::ZERO,
        layout.above.1.as_quat(),
    )?
    .with_bone_translation(false))
}

/// What decoding a clip reads of the mapping.
pub(super) struct Decode<'a> {
    pub(super) motion_root: usize,
    pub(super) above: (DVec3, DQuat),
    pub(super) scale: f64,
    pub(super) root_dofs: &'a [(Dof, usize)],
    pub(super) bone_dofs: &'a [Vec<(Dof, usize)>],
    /// The skeleton's rest orientation ([`Skeleton::rest_orientation`]).
    pub(super) rest: Quat,
}

impl Decode<'_> {
    /// Every frame of `bvh` as a pose of the mapping's skeleton, in a clip called `name` at the
    /// file's rate.
    pub(super) fn clip(&self, bvh: &Bvh, name: &str) -> Clip {
        let joints = 1 + self.bone_dofs.len();
        let mut clip = Clip::new(name, bvh.fps(), joints);
        let mut pose = Pose {
            rotations: vec![Quat::IDENTITY; joints],
            ..Pose::default()
        };
        // The product of a joint's rotation channels (degrees), innermost first.
        let turn = |dofs: &[(Dof, usize)], values: &[f64]| {
            dofs.iter()
                .fold(Quat::IDENTITY, |q, &(dof, c)| match dof.rotation_axis() {
                    Some(axis) => axis_quat(axis, AngleUnit::Degrees.to_radians(values[c])) * q,
                    None => q,
                })
        };
        for f in 0..bvh.frame_count() {
            let values = bvh.frame(f);
            let (t, _) = local_transform(bvh, self.motion_root, values);
            let p = (self.above.0 + self.above.1 * t).to_array();
            pose.root_translation = Vec3::new(
                (p[0] * self.scale) as f32,
                (p[1] * self.scale) as f32,
                (p[2] * self.scale) as f32,
            );
            pose.rotations[0] = self.rest * turn(self.root_dofs, values);
            for (i, dofs) in self.bone_dofs.iter().enumerate() {
                pose.rotations[i + 1] = turn(dofs, values);
            }
            clip.push(&pose);
        }
        clip
    }
}
