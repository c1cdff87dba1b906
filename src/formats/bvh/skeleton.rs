//! A BVH hierarchy as the core's [`Skeleton`]: the bones of the [`Layout`] in metres (each
//! frame's rotations come from the joints' Euler channels: [`super::BvhMapping::clip`]).
//!
//! A BVH database and its `.asf`/`.amc` conversion ([`super::acclaim`]) play the same motion:
//! the Acclaim route passes the bone vectors through a direction and a length and the rest
//! orientation through Euler degrees in f64, which changes nothing once rounded to f32
//! (tests/bvh_acclaim.rs holds the two equal bit for bit on every shared BVH file).

use super::bones::Layout;
use crate::skeleton::{Bone, InvalidSkeleton, Skeleton};
use glam::Vec3;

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
