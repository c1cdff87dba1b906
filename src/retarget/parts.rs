//! The body parts of a skeleton, found from its bone names and its hierarchy: what a joint map
//! pairs between two rigs whose bones are called differently (CMU's `lfemur`, CMU BVH's
//! `LeftUpLeg`, Bandai's `UpperLeg_L`, Mixamo's `mixamorig:LeftUpLeg`).
//!
//! Names decide what a limb is and which side it is on; the hierarchy decides the rest: a leg is
//! a thigh with a chain of shin, foot and toes below it ([`Foot::find`]); an arm is an upper arm
//! with forearm and hand below it and, above it, a clavicle when the bone there says so; the
//! chest is where the two arms meet; the spine is the path from the pelvis up to the chest and
//! the neck the path from the chest to the head. Link bones without rotation channels (the
//! `P>K` links of a BVH hierarchy, CMU's `lhipjoint`) are never a part of a chain: nothing
//! rotates them.

use crate::skeleton::{Foot, JointTransforms, Pose, Skeleton, forward_kinematics};

/// Left or right, as the character sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Side {
    /// The character's left.
    Left,
    /// The character's right.
    Right,
}

/// A leg, as bone indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Leg {
    /// The bone from the pelvis to the hip joint, when the rig has one (CMU's `lhipjoint`, a
    /// BVH link `Hips>UpperLeg_L`).
    pub hip: Option<usize>,
    /// Hip to knee.
    pub thigh: usize,
    /// Knee to ankle.
    pub shin: usize,
    /// Ankle to the ball of the foot.
    pub foot: usize,
    /// The toes.
    pub toes: usize,
}

/// An arm, as bone indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Arm {
    /// The collar bone above the upper arm (`lclavicle`, `Shoulder_L`, `LeftShoulder`).
    pub clavicle: Option<usize>,
    /// Shoulder to elbow.
    pub upper: usize,
    /// Elbow to wrist.
    pub forearm: usize,
    /// The bone after the wrist (`lwrist`, `Hand_L`, `LeftHand`), when there is one.
    pub hand: Option<usize>,
}

/// The parts of one skeleton that a joint map pairs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct BodyParts {
    /// Bones with rotation channels from the pelvis up to the chest, lowest first.
    pub spine: Vec<usize>,
    /// Bones with rotation channels from the chest up to the head, the head last.
    pub neck: Vec<usize>,
    /// Left and right leg.
    pub legs: [Option<Leg>; 2],
    /// Left and right arm.
    pub arms: [Option<Arm>; 2],
}

/// A bone name without a namespace (`mixamorig:LeftArm` → `leftarm`), in lower case.
fn plain(name: &str) -> String {
    name.rsplit(':').next().unwrap_or(name).to_ascii_lowercase()
}

/// Words after a one-letter side prefix in the rigs we know (`lfemur`, `LHipJoint`, `rthumb`).
const PREFIXED_PARTS: [&str; 12] = [
    "hipjoint", "femur", "tibia", "foot", "toes", "clavicle", "humerus", "radius", "wrist", "hand",
    "fingers", "thumb",
];

/// The side a bone name says: `left`/`right` anywhere, a `_l`/`.l`/`-l` suffix or `l_`
/// prefix, or CMU's one-letter prefix before a part name. `None` when the name does not say.
pub(crate) fn side_of(name: &str) -> Option<Side> {
    let n = plain(name);
    let says = |c: char| {
        let word = if c == 'l' { "left" } else { "right" };
        n.contains(word)
            || ["_", ".", "-"]
                .iter()
                .any(|s| n.ends_with(&format!("{s}{c}")) || n.starts_with(&format!("{c}{s}")))
            || n.strip_prefix(c)
                .is_some_and(|rest| PREFIXED_PARTS.contains(&rest))
    };
    match (says('l'), says('r')) {
        (true, false) => Some(Side::Left),
        (false, true) => Some(Side::Right),
        _ => None,
    }
}

/// Whether a bone name names an upper arm (`humerus`, `upperarm`, `LeftArm`, `Arm_L`), not a
/// forearm.
fn is_upper_arm(name: &str) -> bool {
    let n = plain(name);
    if n.contains('>') || n.contains("fore") || n.contains("lower") {
        return false;
    }
    if n.contains("humerus") || n.contains("upperarm") || n.contains("uparm") {
        return true;
    }
    // What is left of `LeftArm`, `Arm_L`, `arm.r` once the side is taken away.
    let bare = n
        .replace("left", "")
        .replace("right", "")
        .trim_matches(|c: char| c == '_' || c == '.' || c == '-')
        .to_string();
    bare == "arm" || bare == "arm_l" || bare == "arm_r" || bare == "l_arm" || bare == "r_arm"
}

fn has_rotation(skeleton: &Skeleton, bone: usize) -> bool {
    skeleton.bones()[bone].rotates
}

/// The nearest bone above `bone` (itself first) that has rotation channels.
fn moving_self_or_above(skeleton: &Skeleton, mut bone: Option<usize>) -> Option<usize> {
    while let Some(b) = bone {
        if has_rotation(skeleton, b) {
            return Some(b);
        }
        bone = skeleton.bones()[b].parent;
    }
    None
}

/// The bones from the root down to `bone` (inclusive), root side first.
fn path_to(skeleton: &Skeleton, bone: usize) -> Vec<usize> {
    let mut path = vec![bone];
    let mut at = skeleton.bones()[bone].parent;
    while let Some(b) = at {
        path.push(b);
        at = skeleton.bones()[b].parent;
    }
    path.reverse();
    path
}

/// The first child bone of `bone`.
/// Rest world positions of every joint.
fn rest_positions(skeleton: &Skeleton) -> JointTransforms {
    let mut fk = JointTransforms::with_joints(skeleton.joint_count());
    forward_kinematics(skeleton, &Pose::rest(skeleton), &mut fk);
    fk
}

impl BodyParts {
    /// Finds the parts of `skeleton` (see the module documentation). Parts it cannot find are
    /// left out (`None`, empty chains); a side a name does not say is taken from where the limb
    /// sits at rest (a character faces +Z with its left on +X, as CMU's and Bandai's do).
    pub(crate) fn find(skeleton: &Skeleton) -> BodyParts {
        let rest = rest_positions(skeleton);
        let root = rest.positions[0];
        let facing = rest.rotations[0];
        let side = |bone: usize| {
            side_of(&skeleton.bones()[bone].name).unwrap_or_else(|| {
                let local = facing.inverse() * (rest.positions[bone + 1] - root);
                if local.x >= 0.0 {
                    Side::Left
                } else {
                    Side::Right
                }
            })
        };
        let mut parts = BodyParts::default();
        for f in Foot::find(skeleton) {
            let slot = side(f.foot) as usize;
            if parts.legs[slot].is_none() {
                let hip = skeleton.bones()[f.femur].parent;
                parts.legs[slot] = Some(Leg {
                    hip,
                    thigh: f.femur,
                    shin: f.tibia,
                    foot: f.foot,
                    toes: f.toes,
                });
            }
        }
        for upper in (0..skeleton.bone_count()).filter(|&b| is_upper_arm(&skeleton.bones()[b].name))
        {
            let Some(forearm) = skeleton.first_child(upper) else {
                continue;
            };
            let slot = side(forearm) as usize;
            if parts.arms[slot].is_some() {
                continue;
            }
            let clavicle =
                moving_self_or_above(skeleton, skeleton.bones()[upper].parent).filter(|&c| {
                    let n = plain(&skeleton.bones()[c].name);
                    ["clavicle", "shoulder", "collar"]
                        .iter()
                        .any(|k| n.contains(k))
                });
            parts.arms[slot] = Some(Arm {
                clavicle,
                upper,
                forearm,
                hand: skeleton.first_child(forearm),
            });
        }
        // The chest: where the arms meet (the deepest bone above both), else above the one arm.
        let tops: Vec<usize> = parts
            .arms
            .iter()
            .flatten()
            .map(|a| a.clavicle.unwrap_or(a.upper))
            .collect();
        let above = |b: usize| moving_self_or_above(skeleton, skeleton.bones()[b].parent);
        let chest = match tops.as_slice() {
            [a, b] => {
                let (pa, pb) = (path_to(skeleton, *a), path_to(skeleton, *b));
                let common = pa.iter().zip(&pb).take_while(|(x, y)| x == y).count();
                common
                    .checked_sub(1)
                    .and_then(|i| moving_self_or_above(skeleton, Some(pa[i])))
            }
            [a] => above(*a),
            _ => None,
        };
        let head = (0..skeleton.bone_count())
            .filter(|&b| {
                let n = plain(&skeleton.bones()[b].name);
                n.contains("head") && !n.contains('>') && !n.contains("end")
            })
            .find(|&b| chest.is_none_or(|c| path_to(skeleton, b).contains(&c)));
        let moving = |path: Vec<usize>| -> Vec<usize> {
            path.into_iter()
                .filter(|&b| has_rotation(skeleton, b))
                .collect()
        };
        if let Some(c) = chest.or(head) {
            parts.spine = moving(path_to(skeleton, c));
        }
        if let (Some(c), Some(h)) = (chest, head) {
            let path = path_to(skeleton, h);
            if let Some(i) = path.iter().position(|&b| b == c) {
                parts.neck = moving(path[i + 1..].to_vec());
            }
        }
        parts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sides_from_the_rigs_we_know() {
        for (name, side) in [
            ("lfemur", Some(Side::Left)),
            ("rhumerus", Some(Side::Right)),
            ("LHipJoint", Some(Side::Left)),
            ("LeftUpLeg", Some(Side::Left)),
            ("mixamorig:RightForeArm", Some(Side::Right)),
            ("UpperLeg_L", Some(Side::Left)),
            ("Shoulder_R", Some(Side::Right)),
            ("lowerback", None),
            ("root", None),
            ("Hips", None),
        ] {
            assert_eq!(side_of(name), side, "{name}");
        }
    }

    #[test]
    fn upper_arms_not_forearms() {
        for name in ["lhumerus", "LeftArm", "mixamorig:RightArm", "UpperArm_L"] {
            assert!(is_upper_arm(name), "{name}");
        }
        for name in [
            "lradius",
            "LeftForeArm",
            "LowerArm_L",
            "Chest>UpperArm_L",
            "Hips",
        ] {
            assert!(!is_upper_arm(name), "{name}");
        }
    }
}
