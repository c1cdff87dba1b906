//! The legs of a skeleton, found from its bone names and structure: what foot contacts, the
//! leg IK of the foot-skate cleanup and the motion descriptors read.

use super::Skeleton;

/// A foot: the joints a two-bone leg IK needs, as joint indices (0 = root, `1 + i` = the end of
/// bone `i`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Foot {
    /// Bone index of the thigh (`lfemur`).
    pub femur: usize,
    /// Bone index of the shin (`ltibia`).
    pub tibia: usize,
    /// Bone index of the foot (`lfoot`).
    pub foot: usize,
    /// Bone index of the toes (`ltoes`), whose end is the contact point.
    pub toes: usize,
}

impl Foot {
    /// The legs of a skeleton: every thigh bone (by name: CMU's
    /// `lfemur`, BVH's `LeftUpLeg`, `UpperLeg_L`, `Thigh`…) with a chain of three bones below
    /// it, each the first child of the one before (shin, foot, toes), in bone order (left
    /// first in CMU, Bandai and Mixamo files). Names below the thigh do not matter.
    pub fn find(skeleton: &Skeleton) -> Vec<Foot> {
        (0..skeleton.bones.len())
            .filter(|&b| is_thigh(&skeleton.bones[b].name))
            .filter_map(|femur| {
                let tibia = skeleton.first_child(femur)?;
                let foot = skeleton.first_child(tibia)?;
                let toes = skeleton.first_child(foot)?;
                Some(Foot {
                    femur,
                    tibia,
                    foot,
                    toes,
                })
            })
            .collect()
    }
}

/// An adult's thigh and shin together (m) are longer than this (CMU, Bandai and the sample:
/// 0.80–0.86 m).
const ADULT_LEG: f32 = 0.7;

/// How the foot-contact rules' heights and speeds scale for this skeleton: its legs (thigh and
/// shin, the mean over its feet) over [`ADULT_LEG`], at most 1. A person's capture keeps the
/// rules as they are; a game's small figure (a 0.6 m character's legs are 0.25–0.3 m) lifts its
/// feet and steps a third as high and as fast, which a person's 6 cm and 1.2 m/s would take
/// for standing. 1 without feet.
pub(crate) fn body_size(skeleton: &Skeleton) -> f32 {
    match legs_length(skeleton) {
        Some(leg) if leg.is_finite() && leg > 0.0 => (leg / ADULT_LEG).min(1.0),
        _ => 1.0,
    }
}

/// The mean over a skeleton's legs ([`Foot::find`]) of thigh plus shin (m, hip to ankle along
/// the bones, whatever the rest pose); `None` without legs.
pub(crate) fn legs_length(skeleton: &Skeleton) -> Option<f32> {
    let feet = Foot::find(skeleton);
    if feet.is_empty() {
        return None;
    }
    let sum: f32 = feet
        .iter()
        .map(|f| skeleton.bone_offset(f.femur).length() + skeleton.bone_offset(f.tibia).length())
        .sum();
    Some(sum / feet.len() as f32)
}

/// Whether a bone name names a thigh (the bone from hip to knee): `femur`, `upleg`,
/// `upperleg` or `thigh` in it, ignoring case, and neither a BVH link bone (`P>K`) nor a rig's
/// helper (`Thigh_IK_L`, [`super::is_helper_name`]).
pub(crate) fn is_thigh(name: &str) -> bool {
    let n = name.to_ascii_lowercase();
    !n.contains('>')
        && !super::is_helper_name(name)
        && ["femur", "upleg", "upperleg", "thigh"]
            .iter()
            .any(|k| n.contains(k))
}
