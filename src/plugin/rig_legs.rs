//! A rig's own legs on the database's placed feet (issue 28). Foot locking places the database
//! skeleton's feet ([`crate::synthesis::FootLock`]); carrying that pose onto a rig of other
//! proportions by world rotations alone would move the rig's toes wherever its own bone
//! lengths put them: a planted toe would slide as the body passes over it. So after the
//! rotations are carried, each rig leg is solved by two-bone IK (Holden's `two_joint_ik`,
//! <https://theorangeduck.com/page/simple-two-joint>: the knee turned in the leg's plane to
//! the goal's distance, then the leg swung about the hip onto it) to put its toe end where the
//! database's toe end is, in the rig's metres; the foot keeps its world rotation. Only
//! rotations change, so the rig's bones keep their lengths.

use crate::skeleton::{Foot, Skeleton};
// How far (m) inside its full reach an ankle stays, as the database skeleton's legs do: a rig's
// leg never straightens fully (its bend axis would be lost) and never passes straight.
use crate::synthesis::REACH_MARGIN;
use glam::{Quat, Vec3};

/// Below this sine of the knee's bend the leg's plane is taken from the body's facing.
const STRAIGHT: f32 = 1e-3;

/// One of a rig's legs, as entity indices of its binding (see [`super::rig::RigBinding`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RigLeg {
    /// The database foot (index into the pose table's feet) this leg follows.
    pub(crate) source: usize,
    pub(crate) thigh: usize,
    pub(crate) knee: usize,
    pub(crate) ankle: usize,
    /// The toes' entity, and the toes' bone vector (rig skeleton, rest, character frame) to
    /// its end, and the rig joint whose world rotation turns it.
    pub(crate) toes: usize,
    pub(crate) toe_end: Vec3,
    pub(crate) toes_joint: usize,
    /// The entities that turn with the thigh (it, and what hangs from it above the knee:
    /// twist bones), and with the shin (above the foot).
    pub(crate) thigh_part: Vec<usize>,
    pub(crate) shin_part: Vec<usize>,
}

/// The rig's legs (`target` the rig's skeleton, `joint` each entity's joint, `parent` each
/// entity's parent, parents first; `source_of` the joint map's database joint for each rig
/// joint), each paired with the database foot of `source_feet` whose thigh drives its thigh.
/// A leg with no such foot is left as carried. Also the entities whose world positions the
/// solve reads (the legs' joints and everything above them), in order.
pub(crate) fn rig_legs(
    target: &Skeleton,
    joint: &[usize],
    parent: &[Option<usize>],
    source_of: &[Option<usize>],
    source_feet: &[Foot],
) -> (Vec<RigLeg>, Vec<usize>) {
    let entity = |bone: usize| joint.iter().position(|&j| j == bone + 1);
    // Whether entity `e` is `x` or hangs from it.
    let under = |mut e: usize, x: usize| loop {
        if e == x {
            return true;
        }
        match parent[e] {
            Some(p) => e = p,
            None => return false,
        }
    };
    let n = parent.len();
    let legs: Vec<RigLeg> = Foot::find(target)
        .iter()
        .filter_map(|f| {
            let s = source_of.get(f.femur + 1).copied().flatten()?;
            let source = source_feet.iter().position(|d| d.femur + 1 == s)?;
            let (thigh, knee, ankle) = (entity(f.femur)?, entity(f.tibia)?, entity(f.foot)?);
            let part = |top: usize, below: usize| {
                (0..n)
                    .filter(|&e| under(e, top) && !under(e, below))
                    .collect()
            };
            Some(RigLeg {
                source,
                thigh,
                knee,
                ankle,
                toes: entity(f.toes)?,
                toe_end: target.bone_offset(f.toes),
                toes_joint: f.toes + 1,
                thigh_part: part(thigh, knee),
                shin_part: part(knee, ankle),
            })
        })
        .collect();
    let path = (0..n)
        .filter(|&e| {
            legs.iter().any(|l| {
                [l.thigh, l.knee, l.ankle, l.toes]
                    .iter()
                    .any(|&j| under(j, e))
            })
        })
        .collect();
    (legs, path)
}

/// Where the leg's ankle must go for its toe end to reach `goal` (the foot keeping its world
/// rotation: `at` the entities' world positions, `toe_turn` the toes joint's world rotation),
/// and how far the hips must come down for the leg to reach it
/// ([`crate::synthesis::drop_needed`], as the database skeleton's pelvis is lowered).
pub(crate) fn ankle_goal(leg: &RigLeg, at: &[Vec3], toe_turn: Quat, goal: Vec3) -> (Vec3, f32) {
    let (h, k, a) = (at[leg.thigh], at[leg.knee], at[leg.ankle]);
    let toe = at[leg.toes] + toe_turn * leg.toe_end;
    let t = goal - (toe - a);
    let reach = (k - h).length() + (a - k).length() - REACH_MARGIN;
    (t, crate::synthesis::drop_needed(t - h, reach))
}

/// The turns (world, about the hip for the thigh and what hangs from it, and for the shin and
/// what hangs from it) that bring one leg's ankle to `t` ([`ankle_goal`]), the knee turned in
/// the leg's plane; `at` are the entities' world positions, `forward` the body's facing (which
/// way a straight knee bends). Out of reach, the leg stops short of straight.
pub(crate) fn solve_rig_leg(
    leg: &RigLeg,
    at: &[Vec3],
    forward: Vec3,
    t: Vec3,
) -> Option<(Quat, Quat)> {
    let (h, k, a) = (at[leg.thigh], at[leg.knee], at[leg.ankle]);
    let (lab, lcb) = ((k - h).length(), (a - k).length());
    if lab < 1e-6 || lcb < 1e-6 || !t.is_finite() {
        return None;
    }
    let lat = (t - h)
        .length()
        .clamp((lab - lcb).abs() + REACH_MARGIN, lab + lcb - REACH_MARGIN);
    let angle = |u: Vec3, v: Vec3| {
        u.normalize_or_zero()
            .dot(v.normalize_or_zero())
            .clamp(-1.0, 1.0)
            .acos()
    };
    let ac_ab_0 = angle(a - h, k - h);
    let ba_bc_0 = angle(h - k, a - k);
    let ac_at_0 = angle(a - h, t - h);
    let law = |x: f32| x.clamp(-1.0, 1.0).acos();
    let ac_ab_1 = law((lcb * lcb - lab * lab - lat * lat) / (-2.0 * lab * lat));
    let ba_bc_1 = law((lat * lat - lab * lab - lcb * lcb) / (-2.0 * lab * lcb));
    // The leg's plane; a straight leg bends its knee forward.
    let mut axis0 = (a - h).cross(k - h);
    if axis0.length() < STRAIGHT * lab * (a - h).length() {
        axis0 = (a - h).cross(forward);
    }
    let axis0 = axis0.normalize_or_zero();
    let axis1 = (a - h).cross(t - h).normalize_or_zero();
    if axis0 == Vec3::ZERO {
        return None;
    }
    let hip = Quat::from_axis_angle(axis0, ac_ab_1 - ac_ab_0);
    let knee = Quat::from_axis_angle(axis0, ba_bc_1 - ba_bc_0);
    let hip = if axis1 == Vec3::ZERO {
        hip
    } else {
        Quat::from_axis_angle(axis1, ac_at_0) * hip
    };
    let (hip, knee) = (hip.normalize(), knee.normalize());
    (hip.is_finite() && knee.is_finite()).then_some((hip, hip * knee))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> (RigLeg, Vec<Vec3>) {
        let leg = RigLeg {
            source: 0,
            thigh: 0,
            knee: 1,
            ankle: 2,
            toes: 3,
            toe_end: Vec3::new(0.0, 0.0, 0.05),
            toes_joint: 0,
            thigh_part: vec![0],
            shin_part: vec![1],
        };
        // Hip, knee a little forward, ankle, toes.
        let at = vec![
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.55, 0.05),
            Vec3::new(0.0, 0.1, 0.0),
            Vec3::new(0.0, 0.02, 0.12),
        ];
        (leg, at)
    }

    /// Turns the leg's points as the solve says (the foot rigid under the shin's turn's
    /// position, keeping its own rotation).
    fn apply(at: &[Vec3], (hip, knee): (Quat, Quat)) -> Vec<Vec3> {
        let h = at[0];
        let k = h + hip * (at[1] - h);
        let a = k + knee * (at[2] - at[1]);
        vec![h, k, a, a + (at[3] - at[2])]
    }

    #[test]
    fn a_toe_reaches_its_goal_and_the_bones_keep_their_lengths() {
        let (leg, at) = leg();
        let toe = at[3] + leg.toe_end;
        for goal in [
            toe + Vec3::new(0.1, 0.05, -0.08),
            toe + Vec3::new(-0.05, 0.2, 0.1),
            toe,
        ] {
            let (t, drop) = ankle_goal(&leg, &at, Quat::IDENTITY, goal);
            assert_eq!(drop, 0.0);
            let r = solve_rig_leg(&leg, &at, Vec3::Z, t).unwrap();
            let p = apply(&at, r);
            assert!((p[3] + leg.toe_end - goal).length() < 1e-4, "{goal}");
            assert!(((p[1] - p[0]).length() - (at[1] - at[0]).length()).abs() < 1e-5);
            assert!(((p[2] - p[1]).length() - (at[2] - at[1]).length()).abs() < 1e-5);
            // The knee stays in front of the leg (bent the way it was).
            let bend = (p[2] - p[0]).cross(p[1] - p[0]);
            assert!(bend.x < 0.0, "knee flipped for {goal}");
        }
    }

    #[test]
    fn out_of_reach_the_leg_stops_short_of_straight() {
        let (leg, at) = leg();
        let goal = Vec3::new(0.0, -0.5, 0.2);
        let (t, drop) = ankle_goal(&leg, &at, Quat::IDENTITY, goal);
        let r = solve_rig_leg(&leg, &at, Vec3::Z, t).unwrap();
        let p = apply(&at, r);
        let full = (at[1] - at[0]).length() + (at[2] - at[1]).length();
        let reach = (p[2] - p[0]).length();
        assert!(reach <= full - REACH_MARGIN + 1e-4 && reach > full - 0.01);
        // Lowered by `drop`, the hip reaches the ankle's goal.
        let lowered = (t - (at[0] - Vec3::Y * drop)).length();
        assert!(drop > 0.5 && (lowered - (full - REACH_MARGIN)).abs() < 1e-4);
        // A goal far out to the side asks for no drop.
        let (_, side) = ankle_goal(&leg, &at, Quat::IDENTITY, Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(side, 0.0);
    }
}
