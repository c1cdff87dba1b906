//! Bones a rig adds that are not the body: a Blender control rig's controls (`Ctrl_Hand_L`),
//! IK chains and their targets and poles (`Leg_IK_L`, `Knee_Pole_L`), roll cursors under the
//! feet, Rigify's `MCH-`/`ORG-`/`WGT-` bones, Unreal's `ik_foot_l`. They move, but they are not
//! the motion, and a thigh among them (`Thigh_IK_L`) is no leg.

/// Words that make a bone a rig's helper, as Blender control rigs, Rigify and Auto-Rig Pro
/// name them (a name's words: split at `_ . - :`, spaces and lower-to-upper case changes).
const HELPER_WORDS: [&str; 16] = [
    "ctrl", "ctl", "control", "ik", "fk", "pole", "target", "tgt", "roll", "cursor", "mch", "org",
    "wgt", "helper", "ikpole", "iktarget",
];

/// Whether a bone name says it is a rig's helper rather than a part of the body
/// (`Ctrl_Foot_L`, `leg_IK.R`, `KneePole_L`, `MCH-spine`, `foot_roll_cursor.l`).
pub(crate) fn is_helper_name(name: &str) -> bool {
    let plain = name.rsplit(':').next().unwrap_or(name);
    let mut words: Vec<String> = Vec::new();
    let mut word = String::new();
    let mut last_lower = false;
    for c in plain.chars() {
        let split = !c.is_alphanumeric() || (c.is_uppercase() && last_lower);
        if split && !word.is_empty() {
            words.push(std::mem::take(&mut word));
        }
        if c.is_alphanumeric() {
            word.push(c.to_ascii_lowercase());
        }
        last_lower = c.is_lowercase() || c.is_ascii_digit();
    }
    words.push(word);
    words.iter().any(|w| HELPER_WORDS.contains(&w.as_str()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helper_names_are_told_from_body_names() {
        for helper in [
            "Ctrl_Foot_L",
            "leg_IK.R",
            "KneePole_L",
            "MCH-spine",
            "foot_roll_cursor.l",
            "rig:Hand_IK_Target_R",
            "ORG-thigh.L",
            "IKTarget",
        ] {
            assert!(is_helper_name(helper), "{helper}");
        }
        for body in [
            "mixamorig:LeftUpLeg",
            "Hips",
            "LeftToe_End",
            "spine_01",
            "lfemur",
            "thigh_l",
            "HeadTop_End",
            "Pinky1_L",
            "DEF-upper_arm.L",
            "Spike",
            "Tikki",
        ] {
            assert!(!is_helper_name(body), "{body}");
        }
    }

    #[test]
    fn a_helpers_thigh_is_no_leg() {
        assert!(!crate::skeleton::is_thigh("Thigh_IK_L"));
        assert!(crate::skeleton::is_thigh("thigh_l") && crate::skeleton::is_thigh("LeftUpLeg"));
    }
}
