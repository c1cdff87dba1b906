//! Pose distances between windows of frames: Kovar's point-cloud metric with its optimal 2D
//! alignment, and a weighted joint-angle metric in the form of the frame distance of Lee et al.
//! 2002 ("Interactive control of avatars animated with human motion data"), which needs no
//! forward kinematics.

use crate::skeleton::Skeleton;
use glam::Quat;
use serde::{Deserialize, Serialize};

/// Which pose distance the graph is built with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
pub enum Metric {
    /// Kovar et al. 2002 §3.1: weighted squared distances between the joint positions of two
    /// windows after the rigid 2D alignment (rotation about Y, translation in X/Z) that
    /// minimises them. Units: m² (weights sum to 1 over a window).
    #[default]
    PointCloud,
    /// Joint angles (after Lee et al. 2002): `Σ_f W_frame[f] Σ_j W_joint[j] · angle(q_j[f], q'_j[f])`, the
    /// geodesic angle between local joint rotations (radians); the root enters only through
    /// its height and its tilt relative to its facing.
    JointAngle,
}

/// Default weight of a joint, by what its name says it is, for the point-cloud metric.
///
/// A joint here is a bone's *end* (Acclaim's convention, which BVH databases keep: the bone
/// named after a BVH joint carries its rotation and ends at its first child, see
/// [`crate::formats::bvh::BvhMapping`]). So a thigh (`lfemur`, `LeftUpLeg`, `UpperLeg_L`,
/// `mixamorig:LeftUpLeg`) is the knee, a shin (`ltibia`, `LeftLeg`, `LowerLeg_L`) the ankle.
/// Knees, ankles, the pelvis and the spine count most, the feet, elbows, wrists and head less;
/// toe tips, hands, fingers and thumbs count nothing (they are noisy and matter little for
/// transitions), nor do the hip joints, necks, clavicles and BVH link bones (`P>K`), which end
/// at points that move almost rigidly with the root, thorax and head already counted. Every
/// joint dropped makes the distance matrix cheaper. Patterns are tried in order on the
/// lower-cased name; names that match none weigh 0.3.
pub(crate) fn default_joint_weight(name: &str) -> f64 {
    let n = name.to_ascii_lowercase();
    if n.contains('>') {
        return 0.0;
    }
    let table: &[(&str, f64)] = &[
        ("finger", 0.0),
        ("thumb", 0.0),
        ("index", 0.0),
        ("toe", 0.0),
        ("hand", 0.0),
        ("wrist", 0.0),
        ("hipjoint", 0.0),
        ("femur", 1.0),
        ("upleg", 1.0),
        ("upperleg", 1.0),
        ("thigh", 1.0),
        ("tibia", 1.0),
        ("foot", 0.7),
        ("ankle", 0.7),
        ("lowerleg", 1.0),
        ("leg", 1.0),
        ("shin", 1.0),
        ("back", 0.8),
        ("thorax", 0.8),
        ("spine", 0.8),
        ("chest", 0.8),
        ("neck", 0.0),
        ("head", 0.4),
        ("clavicle", 0.0),
        ("shoulder", 0.0),
        ("collar", 0.0),
        ("humerus", 0.5),
        ("forearm", 0.3),
        ("lowerarm", 0.3),
        ("radius", 0.3),
        ("arm", 0.5),
        ("root", 1.0),
        ("hips", 1.0),
        ("pelvis", 1.0),
    ];
    table
        .iter()
        .find(|(k, _)| n.contains(k))
        .map_or(0.3, |(_, w)| *w)
}

/// One weight per joint (index 0 = root), by what its name says it is: knees, ankles, the
/// pelvis and the spine most, the feet, elbows, wrists and head less, toe tips, hands, hip
/// joints, necks, clavicles and BVH link bones (`P>K`) nothing, other names 0.3.
pub fn default_joint_weights(skeleton: &Skeleton) -> Vec<f64> {
    (0..skeleton.joint_count())
        .map(|j| default_joint_weight(skeleton.joint_name(j)))
        .collect()
}

/// The geodesic angle between two unit quaternions' rotations, radians in [0, π].
pub(crate) fn geodesic(p: Quat, q: Quat) -> f64 {
    // 2·atan2(|v|, |w|) of the relative rotation, in f64: well conditioned for small angles,
    // where 2·acos(|p·q|) loses half its digits.
    let (p, q) = (p.as_dquat(), q.as_dquat());
    let r = p.conjugate() * q;
    let v = (r.x * r.x + r.y * r.y + r.z * r.z).sqrt();
    2.0 * v.atan2(r.w.abs())
}

#[cfg(test)]
mod tests {
    use super::default_joint_weight;

    #[test]
    fn the_same_body_point_weighs_the_same_under_cmu_bandai_cmu_bvh_and_mixamo_names() {
        // (what the joint is, CMU ASF bone, Bandai BVH, CMU BVH, Mixamo BVH, weight)
        let rows: &[(&str, [&str; 4], f64)] = &[
            (
                "knee",
                ["lfemur", "UpperLeg_L", "LeftUpLeg", "mixamorig:LeftUpLeg"],
                1.0,
            ),
            (
                "ankle",
                ["rtibia", "LowerLeg_R", "RightLeg", "mixamorig:RightLeg"],
                1.0,
            ),
            (
                "ball",
                ["lfoot", "Foot_L", "LeftFoot", "mixamorig:LeftFoot"],
                0.7,
            ),
            (
                "toe tip",
                ["ltoes", "Toes_L", "LeftToeBase", "mixamorig:LeftToeBase"],
                0.0,
            ),
            (
                "spine",
                ["lowerback", "Spine", "Spine1", "mixamorig:Spine2"],
                0.8,
            ),
            (
                "chest",
                ["thorax", "Chest", "Spine", "mixamorig:Spine1"],
                0.8,
            ),
            ("head top", ["head", "Head", "Head", "mixamorig:Head"], 0.4),
            (
                "neck",
                ["upperneck", "Neck", "Neck1", "mixamorig:Neck"],
                0.0,
            ),
            (
                "shoulder",
                [
                    "lclavicle",
                    "Shoulder_L",
                    "LeftShoulder",
                    "mixamorig:LeftShoulder",
                ],
                0.0,
            ),
            (
                "elbow",
                ["lhumerus", "UpperArm_L", "LeftArm", "mixamorig:LeftArm"],
                0.5,
            ),
            (
                "wrist",
                [
                    "lradius",
                    "LowerArm_L",
                    "LeftForeArm",
                    "mixamorig:LeftForeArm",
                ],
                0.3,
            ),
            (
                "fingers",
                ["lhand", "Hand_L", "LeftHand", "mixamorig:LeftHand"],
                0.0,
            ),
            (
                "hip joint",
                [
                    "lhipjoint",
                    "Hips>UpperLeg_L",
                    "LHipJoint",
                    "Hips>LeftUpLeg",
                ],
                0.0,
            ),
            (
                "fingers",
                [
                    "lfingers",
                    "LeftHandIndex1",
                    "LeftFingerBase",
                    "mixamorig:LeftHandIndex1",
                ],
                0.0,
            ),
            (
                "thumb",
                ["lthumb", "LThumb", "LThumb", "mixamorig:LeftHandThumb1"],
                0.0,
            ),
            ("pelvis", ["root", "root", "Hips", "mixamorig:Hips"], 1.0),
        ];
        for (what, names, weight) in rows {
            for name in names {
                assert_eq!(default_joint_weight(name), *weight, "{what}: {name}");
            }
        }
        // CMU's other bones, as before the table learnt BVH names.
        for (name, w) in [
            ("lwrist", 0.0),
            ("upperback", 0.8),
            ("lowerneck", 0.0),
            ("rradius", 0.3),
        ] {
            assert_eq!(default_joint_weight(name), w, "{name}");
        }
    }
}
