//! One pose of the source skeleton as a pose of the target skeleton.
//!
//! What transfers is each bone's world rotation *relative to a common reference pose* (the
//! usual world-space retargeting, e.g. Monzani et al. 2000, "Using an intermediate skeleton and
//! inverse kinematics for motion retargeting", §3): the reference is the source's rest pose, and
//! the target is first brought into it — its root turned to face as the source's faces, then
//! each mapped bone swung (shortest arc) so it points where its source bone points at rest. So an
//! A-pose target driven by a T-pose source comes out right: at the source's rest the target
//! stands in a T. A frame then gives each mapped target bone `M_t = M_s · M_s,rest⁻¹ · M_t,ref`
//! (world rotations), which points it exactly where its source bone points, whatever the two
//! rigs' bone axes, rest rotations and twist; unmapped bones keep their rest rotation relative
//! to their parent. The root's translation is scaled by the ratio of leg lengths
//! ([`crate::database::leg_length`]), so strides and speeds fit the target's legs.

use super::map::JointMap;
use super::parts::BodyParts;
use crate::database::leg_length;
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use glam::{Quat, Vec3};

/// A prepared transfer from one skeleton to another (see the module documentation).
#[derive(Debug, Clone)]
pub struct Retarget {
    /// The source skeleton.
    pub source: Skeleton,
    /// The target skeleton.
    pub target: Skeleton,
    /// Which source joint drives each target joint.
    pub map: JointMap,
    /// `M_s,rest⁻¹ · M_t,ref` for each mapped target joint (identity where unmapped).
    offsets: Vec<Quat>,
    /// Each target bone's world rotation relative to its parent's in the target's reference
    /// pose: what an unmapped bone keeps.
    held: Vec<Quat>,
    /// Target leg length over source leg length.
    pub scale: f32,
}

/// The frame a rig faces with at rest: its left (pelvis to the left hip) and up (pelvis to the
/// chest), as a rotation from the world axes. `None` when the rig has neither legs nor spine.
fn body_frame(skeleton: &Skeleton, rest: &JointTransforms) -> Option<Quat> {
    let parts = BodyParts::find(skeleton);
    let p = &rest.positions;
    let (l, r) = (parts.legs[0]?, parts.legs[1]?);
    // From hip joint to hip joint (a thigh starts where its parent ends), or knee to knee
    // where both thighs start at the pelvis.
    let start = |thigh: usize| skeleton.bones()[thigh].parent.map_or(p[0], |b| p[b + 1]);
    let hips = start(l.thigh) - start(r.thigh);
    let left = if hips.length_squared() > 1e-8 {
        hips
    } else {
        p[l.thigh + 1] - p[r.thigh + 1]
    };
    let up = parts
        .spine
        .last()
        .map(|&c| p[c + 1] - p[0])
        .filter(|u| u.length_squared() > 1e-8)
        .unwrap_or(Vec3::Y);
    let y = up.normalize();
    let x = (left - y * left.dot(y)).try_normalize()?;
    let z = x.cross(y);
    Some(Quat::from_mat3(&glam::Mat3::from_cols(x, y, z)).normalize())
}

impl Retarget {
    /// Prepares the transfer of `source` poses onto `target` through `map`, each rig's
    /// reference being its rest pose (see [`Retarget::with_references`]).
    pub fn new(source: &Skeleton, target: &Skeleton, map: JointMap) -> Retarget {
        Retarget::with_references(
            source,
            &Pose::rest(source),
            target,
            &Pose::rest(target),
            map,
        )
    }

    /// Prepares the transfer with each rig's own reference pose: the pose its bone rotations
    /// are taken relative to ([`super::reference_pose`] picks one where the rest pose is not a
    /// standing pose). The target is brought into the source's reference (see the module
    /// documentation); its unmapped bones keep their rotation in `target_reference`.
    pub fn with_references(
        source: &Skeleton,
        source_reference: &Pose,
        target: &Skeleton,
        target_reference: &Pose,
        map: JointMap,
    ) -> Retarget {
        let mut ref_s = JointTransforms::with_joints(source.joint_count());
        forward_kinematics(source, source_reference, &mut ref_s);
        let mut ref_t = JointTransforms::with_joints(target.joint_count());
        forward_kinematics(target, target_reference, &mut ref_t);
        // The target's root, turned to face as the source's.
        let turn = match (body_frame(source, &ref_s), body_frame(target, &ref_t)) {
            (Some(fs), Some(ft)) => fs * ft.inverse(),
            _ => Quat::IDENTITY,
        };
        let n = target.joint_count();
        let mut reference = vec![Quat::IDENTITY; n];
        let mut held = vec![Quat::IDENTITY; n];
        reference[0] = (turn * ref_t.rotations[0]).normalize();
        for &i in target.topological_order() {
            let parent = target.bones()[i].parent.map_or(0, |p| p + 1);
            // The bone's rotation relative to its parent in the target's reference.
            held[i + 1] = (ref_t.rotations[parent].inverse() * ref_t.rotations[i + 1]).normalize();
            let mut m = reference[parent] * held[i + 1];
            if let Some(s) = map.source_of[i + 1].filter(|&s| s > 0) {
                let want = ref_s.rotations[s] * source.bone_offset(s - 1);
                let have = m * target.bone_offset(i);
                if let (Some(want), Some(have)) = (want.try_normalize(), have.try_normalize()) {
                    m = (Quat::from_rotation_arc(have, want) * m).normalize();
                }
            }
            reference[i + 1] = m;
        }
        let offsets = (0..n)
            .map(|t| match map.source_of[t] {
                Some(s) => (ref_s.rotations[s].inverse() * reference[t]).normalize(),
                None => Quat::IDENTITY,
            })
            .collect();
        let ratio = leg_length(target) / leg_length(source);
        let scale = if ratio.is_finite() && ratio > 0.0 {
            ratio as f32
        } else {
            1.0
        };
        Retarget {
            source: source.clone(),
            target: target.clone(),
            map,
            offsets,
            held,
            scale,
        }
    }

    /// The target's world rotations (`world[j]` for target joint `j`) for the source's world
    /// rotations `source` (as [`forward_kinematics`] gives them).
    pub(crate) fn world_rotations(&self, source: &[Quat], world: &mut Vec<Quat>) {
        let t = &self.target;
        world.resize(t.joint_count(), Quat::IDENTITY);
        // Products of unit quaternions, one deep each: no drift to normalize away.
        world[0] = match self.map.source_of[0] {
            Some(s) => source[s] * self.offsets[0],
            None => t.rest_orientation(),
        };
        for &i in t.topological_order() {
            let parent = t.bones()[i].parent.map_or(0, |p| p + 1);
            world[i + 1] = match self.map.source_of[i + 1] {
                Some(s) => source[s] * self.offsets[i + 1],
                None => world[parent] * self.held[i + 1],
            };
        }
    }

    /// The target's pose for a source pose whose joint transforms are `fk` (the source's
    /// forward kinematics of `pose`), written into `out`; `world` is scratch storage (the
    /// target's world rotations, which it holds afterwards).
    pub(crate) fn transfer(
        &self,
        pose: &Pose,
        fk: &JointTransforms,
        world: &mut Vec<Quat>,
        out: &mut Pose,
    ) {
        let t = &self.target;
        self.world_rotations(&fk.rotations, world);
        out.rotations.resize(t.joint_count(), Quat::IDENTITY);
        out.offsets.clear();
        out.root_translation = pose.root_translation * self.scale;
        out.rotations[0] = world[0];
        for &i in t.topological_order() {
            let parent = t.bones()[i].parent.map_or(0, |p| p + 1);
            out.rotations[i + 1] = (world[parent].inverse() * world[i + 1]).normalize();
        }
    }

    /// The pose on the target of a source `pose`, the source's forward kinematics computed here.
    pub fn pose(&self, pose: &Pose, scratch: &mut TransferScratch, out: &mut Pose) {
        forward_kinematics(&self.source, pose, &mut scratch.source);
        self.transfer(pose, &scratch.source, &mut scratch.world, out);
    }
}

/// Storage [`Retarget::pose`] reuses from frame to frame.
#[derive(Debug, Clone, Default)]
pub struct TransferScratch {
    /// The source's joint transforms.
    pub source: JointTransforms,
    /// The target's world rotations.
    pub world: Vec<Quat>,
}
