//! Acclaim motion as BVH: an ASF skeleton's clip written through the format-neutral
//! [`super::poses_to_bvh`], once its bones are known to hold nothing BVH cannot (a bone that
//! translates or stretches).

use super::{Bvh, ToBvhError, poses_to_bvh};
use crate::clip::Clip;
use crate::formats::asf::Asf;

/// `clip` (poses of `skeleton`) as BVH with the same world joint positions, in
/// centimetres at the clip's frame rate.
pub fn acclaim_to_bvh(skeleton: &Asf, clip: &Clip) -> Result<Bvh, ToBvhError> {
    if let Some(b) = skeleton
        .bones
        .iter()
        .find(|b| b.dof.iter().any(|d| d.rotation_axis().is_none()))
    {
        return Err(ToBvhError::BoneTranslation(b.name.clone()));
    }
    if !clip.fits(skeleton) {
        return Err(ToBvhError::Mismatch {
            clip: clip.joint_count(),
            skeleton: skeleton.joint_count(),
        });
    }
    poses_to_bvh(skeleton, &clip.poses(), clip.fps)
}
