//! A whole motion retargeted: every frame carried across ([`Retarget`]), the target stood on the
//! ground, and its feet planted again by the foot-skate cleanup solved on the target's legs.
//!
//! Bone rotations carry the source's pose, but a target whose legs, feet and pelvis have other
//! proportions does not put its toes where the source's were: scaled strides fit the legs,
//! yet a planted toe drifts as the leg swings over it, and a shorter foot stands a little high
//! or low. So the contacts are the source's (found on its toes, [`crate::motion::detect_contacts`]); the target
//! is shifted up or down once so its planted toes stand as high as the source's (scaled); and
//! the cleanup (Kovar, Schreiner & Gleicher 2002, as in synthesis) locks each planted toe.

use super::transfer::{Retarget, TransferScratch};
use crate::motion::detect_contacts_of;
use crate::skeleton::{Foot, JointTransforms, Pose, forward_kinematics};
use crate::stats::quantile;
use glam::Vec3;

/// What [`retarget_motion`] gives.
#[derive(Debug, Clone, PartialEq)]
pub struct RetargetedMotion {
    /// One pose of the target skeleton per source frame.
    pub poses: Vec<Pose>,
    /// The target's legs the cleanup worked on (the source's feet, in the same order).
    pub feet: Vec<Foot>,
    /// `contacts[frame * feet.len() + foot]`: whether the source had that foot planted.
    pub contacts: Vec<bool>,
    /// How far (m) the whole motion was raised (negative: lowered) to stand on the ground.
    pub lift: f32,
    /// Frames the cleanup corrected.
    pub cleaned: usize,
}

/// The world positions of `joints` in every frame of `poses` on `skeleton`, frame-major.
fn tracks(skeleton: &crate::skeleton::Skeleton, poses: &[Pose], joints: &[usize]) -> Vec<Vec3> {
    let mut fk = JointTransforms::default();
    let mut out = Vec::with_capacity(poses.len() * joints.len());
    for pose in poses {
        forward_kinematics(skeleton, pose, &mut fk);
        out.extend(joints.iter().map(|&j| fk.positions[j]));
    }
    out
}

/// The median over frames with a foot planted of the lowest planted toe's height (`toes` and
/// `contacts` laid out frame-major, `feet` per frame); `None` when nothing is planted.
fn planted_height(toes: &[Vec3], contacts: &[bool], feet: usize) -> Option<f32> {
    let mut h: Vec<f32> = toes
        .chunks_exact(feet.max(1))
        .zip(contacts.chunks_exact(feet.max(1)))
        .filter_map(|(t, c)| {
            t.iter()
                .zip(c)
                .filter(|(_, c)| **c)
                .map(|(p, _)| p.y)
                .reduce(f32::min)
        })
        .collect();
    quantile(&mut h, 0.5)
}

/// How [`retarget_motion`] stands the target on the ground.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundOptions {
    /// How high (m) the target's toe joints stand when planted, as its own capture has them
    /// ([`planted_toe_height`]: a toe joint at the ball of a thick foot stands higher than one
    /// at the tip); `None`: the source's planted height times the leg ratio.
    pub toe_height: Option<f32>,
    /// Skip the foot locking (the ground shift is kept).
    pub no_cleanup: bool,
}

/// The median height (m) of a motion's lowest toe joint over the frames a foot is planted
/// ([`crate::motion::detect_contacts`]): where a rig's toes stand on its capture's floor. `None` without feet
/// or plants.
pub fn planted_toe_height(
    skeleton: &crate::skeleton::Skeleton,
    poses: &[Pose],
    fps: f64,
) -> Option<f32> {
    let toes: Vec<usize> = Foot::find(skeleton).iter().map(|f| f.toes + 1).collect();
    let track = tracks(skeleton, poses, &toes);
    let contacts = detect_contacts_of(skeleton, &track, toes.len(), fps as f32);
    planted_height(&track, &contacts, toes.len())
}

/// Retargets `poses` (of `retarget.source`, at `fps`) onto `retarget.target` (see the module
/// documentation).
pub fn retarget_motion(
    retarget: &Retarget,
    poses: &[Pose],
    fps: f64,
    ground: GroundOptions,
) -> RetargetedMotion {
    let (source, target) = (&retarget.source, &retarget.target);
    // Source feet, and the target legs whose toes their toes drive.
    let pairs: Vec<(Foot, Foot)> = Foot::find(source)
        .into_iter()
        .filter_map(|fs| {
            let ft = Foot::find(target)
                .into_iter()
                .find(|ft| retarget.map.source_of[ft.toes + 1] == Some(fs.toes + 1))?;
            Some((fs, ft))
        })
        .collect();
    let source_toes: Vec<usize> = pairs.iter().map(|(s, _)| s.toes + 1).collect();
    let target_toes: Vec<usize> = pairs.iter().map(|(_, t)| t.toes + 1).collect();
    let from = tracks(source, poses, &source_toes);
    let contacts = detect_contacts_of(source, &from, pairs.len(), fps as f32);

    let mut scratch = TransferScratch::default();
    let mut out: Vec<Pose> = poses
        .iter()
        .map(|p| {
            let mut o = Pose::rest(target);
            retarget.pose(p, &mut scratch, &mut o);
            o
        })
        .collect();
    let to = tracks(target, &out, &target_toes);
    let want = ground
        .toe_height
        .or_else(|| planted_height(&from, &contacts, pairs.len()).map(|h| h * retarget.scale));
    let lift = match (want, planted_height(&to, &contacts, pairs.len())) {
        (Some(w), Some(t)) if (w - t).is_finite() => w - t,
        _ => 0.0,
    };
    for p in &mut out {
        p.root_translation.y += lift;
    }
    // Each foot's own correction: its planted toe as high as the source's same toe, scaled
    // and shifted as the whole body was (a rig whose one foot is longer stands it lower).
    let nf = pairs.len();
    let shift = want.unwrap_or(0.0)
        - planted_height(&from, &contacts, nf).map_or(0.0, |h| h * retarget.scale);
    let raise: Vec<f32> = (0..nf)
        .map(|k| {
            let mut d: Vec<f32> = (0..poses.len())
                .filter(|&f| contacts[f * nf + k])
                .map(|f| from[f * nf + k].y * retarget.scale + shift - (to[f * nf + k].y + lift))
                .collect();
            quantile(&mut d, 0.5)
                .filter(|d| d.is_finite())
                .unwrap_or(0.0)
        })
        .collect();
    let feet: Vec<Foot> = pairs.iter().map(|(_, t)| *t).collect();
    let cleaned = if !ground.no_cleanup {
        crate::synthesis::clean_foot_skate_raised(target, &feet, &mut out, &contacts, &raise, None)
    } else {
        0
    };
    RetargetedMotion {
        poses: out,
        feet,
        contacts,
        lift,
        cleaned,
    }
}
