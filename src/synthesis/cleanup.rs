//! Foot-skate cleanup: feet the source says are planted stay planted through blends and
//! alignment changes, by two-bone IK on the legs.
//!
//! For each run of frames where a foot is planted, the toe is locked at the run's mean ground
//! position (its height is left as it is); the correction eases in and out over a few frames
//! around the run. Each frame's leg is then solved so the toe lands on its target: the knee
//! turns about its own dof axis (so a one-dof knee stays one-dof and the AMC export keeps it)
//! until the hip–ankle distance is right, then the thigh swings about the hip, and the foot
//! keeps its world rotation, so the toe lands exactly on its target. A target out of the leg's
//! reach is brought back within it (the toe then slides a little rather than the knee snapping
//! straight). The root is not moved. The foot's compensating rotation is exact in memory; an
//! AMC export keeps what the foot's dofs can express (CMU feet have `rx rz`).

use super::toe_floor::{ease_weight, lift_ramp, lift_to_floor};
use crate::motion::contact_runs;
use crate::skeleton::Foot;
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use glam::{Quat, Vec3};

/// Frames over which a lock eases in before a plant and out after it.
pub(crate) const CLEANUP_RAMP: usize = 8;

/// How far (m) inside the leg's full reach a corrected ankle stays.
pub(crate) const REACH_MARGIN: f32 = 0.004;

/// Locks planted feet. `contacts[frame * feet.len() + foot]` says whether `foot` is planted at
/// `frame` (e.g. from [`super::Player::contacts`]). Returns the number of frames corrected.
pub fn clean_foot_skate(
    skeleton: &Skeleton,
    feet: &[Foot],
    poses: &mut [Pose],
    contacts: &[bool],
) -> usize {
    clean_foot_skate_raised(
        skeleton,
        feet,
        poses,
        contacts,
        &vec![0.0; feet.len()],
        None,
    )
}

/// [`clean_foot_skate`], each planted toe also raised by `raise[foot]` metres (lowered where
/// negative), easing in and out with the lock: how a retargeted foot whose rig stands it a
/// little high or low is put back on the floor ([`crate::retarget`]). With `floors` (heights
/// by foot, and the motion's frame rate), a toe lower than its floor is raised to it (after
/// `raise`), planted or not: a jump's decaying offsets can carry a landing leg's old reach
/// into the new stance, through the floor.
pub(crate) fn clean_foot_skate_raised(
    skeleton: &Skeleton,
    feet: &[Foot],
    poses: &mut [Pose],
    contacts: &[bool],
    raise: &[f32],
    floors: Option<(&[f32], f64)>,
) -> usize {
    let nf = feet.len();
    let n = poses.len();
    if nf == 0
        || n == 0
        || contacts.len() != n * nf
        || raise.len() != nf
        || floors.is_some_and(|(f, _)| f.len() != nf)
    {
        return 0;
    }
    // One FK per frame: toe positions, and each hip's world position and rotation (the legs'
    // IK never changes them).
    let mut fk = JointTransforms::default();
    let mut toes = vec![Vec3::ZERO; n * nf];
    let mut hips = vec![(Vec3::ZERO, Quat::IDENTITY); n * nf];
    for (t, pose) in poses.iter().enumerate() {
        forward_kinematics(skeleton, pose, &mut fk);
        for (k, f) in feet.iter().enumerate() {
            toes[t * nf + k] = fk.positions[f.toes + 1];
            let hip = skeleton.bones()[f.femur].parent.map_or(0, |p| p + 1);
            hips[t * nf + k] = (fk.positions[hip], fk.rotations[hip]);
        }
    }
    let mut corrected = 0;
    for (k, foot) in feet.iter().enumerate() {
        let mut delta = lock_offsets(&toes, contacts, n, nf, k, raise[k]);
        if let Some((floors, fps)) = floors {
            let ramp = lift_ramp(CLEANUP_RAMP, fps);
            lift_to_floor(&toes, nf, k, floors[k], ramp, &mut delta);
        }
        for t in 0..n {
            let d = delta[t];
            if d == Vec3::ZERO {
                continue;
            }
            corrected += 1;
            let target = toes[t * nf + k] + d;
            solve_leg(
                skeleton,
                foot,
                &mut poses[t],
                hips[t * nf + k],
                target,
                None,
            );
        }
    }
    corrected
}

/// Toe corrections of foot `k` per frame: horizontal locks, and `raise` up while planted.
fn lock_offsets(
    toes: &[Vec3],
    contacts: &[bool],
    n: usize,
    nf: usize,
    k: usize,
    raise: f32,
) -> Vec<Vec3> {
    let mut delta = vec![Vec3::ZERO; n];
    let mut planted = vec![false; n];
    let horizontal = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    let runs = contact_runs(contacts, n, nf, k);
    for &(s, e) in &runs {
        let mean = (s..=e).map(|i| horizontal(toes[i * nf + k])).sum::<Vec3>() / (e - s + 1) as f32;
        for i in s..=e {
            delta[i] = mean - horizontal(toes[i * nf + k]) + Vec3::Y * raise;
            planted[i] = true;
        }
    }
    let mut ramps = vec![Vec3::ZERO; n];
    let r = CLEANUP_RAMP;
    for &(s, e) in &runs {
        for j in 1..=r {
            let w = ease_weight(j, r);
            if s >= j && !planted[s - j] {
                ramps[s - j] += delta[s] * w;
            }
            if e + j < n && !planted[e + j] {
                ramps[e + j] += delta[e] * w;
            }
        }
    }
    for i in 0..n {
        if !planted[i] {
            delta[i] = ramps[i];
        }
    }
    delta
}

#[derive(Clone, Copy)]
pub(crate) struct Chain {
    pub(crate) knee: Vec3,
    pub(crate) ankle: Vec3,
    /// The foot bone's end (the ball of the foot).
    pub(crate) ball: Vec3,
    pub(crate) toe: Vec3,
    pub(crate) m_femur: Quat,
    pub(crate) m_tibia: Quat,
    pub(crate) m_foot: Quat,
}

/// A leg's joints (world) and bones' world rotations, from the hip's world transform.
pub(crate) fn chain(sk: &Skeleton, f: &Foot, pose: &Pose, hip: Vec3, m_hip: Quat) -> Chain {
    let off = |i: usize| {
        if pose.offsets.is_empty() {
            sk.bone_offset(i)
        } else {
            pose.offsets[i]
        }
    };
    let local = |i: usize| pose.rotations[i + 1];
    let m_femur = m_hip * local(f.femur);
    let knee = hip + m_femur * off(f.femur);
    let m_tibia = m_femur * local(f.tibia);
    let ankle = knee + m_tibia * off(f.tibia);
    let m_foot = m_tibia * local(f.foot);
    let ball = ankle + m_foot * off(f.foot);
    let m_toes = m_foot * local(f.toes);
    let toe = ball + m_toes * off(f.toes);
    Chain {
        knee,
        ankle,
        ball,
        toe,
        m_femur,
        m_tibia,
        m_foot,
    }
}

/// A leg's reach, and what finding it took that the solve uses again: with `u` the thigh's
/// vector, `v` the shin's and `w` the knee's hinge in the world, the hip-to-ankle distance
/// squared as the knee turns by β is `base + 2(p cos β + q sin β)` (see [`solve_chain`]), and
/// `r = √(p² + q²)`. A translation of the leg changes none of it.
#[derive(Clone, Copy)]
pub(crate) struct Reach {
    /// How far from the hip (m) the leg's ankle can be: with the knee turned about its hinge
    /// to where hip and ankle are farthest apart (straight, for a knee whose hinge is square to
    /// the leg), less [`REACH_MARGIN`].
    pub(crate) reach: f32,
    /// `|u|² + |v|² + 2 u·v∥`, `v∥` the shin's part along the hinge.
    base: f32,
    /// The knee's hinge (unit, in the thigh's frame).
    hinge: Vec3,
    p: f32,
    q: f32,
    r: f32,
}

impl Reach {
    /// The same leg, reaching at least `reach`.
    pub(crate) fn at_least(self, reach: f32) -> Reach {
        Reach {
            reach: self.reach.max(reach),
            ..self
        }
    }
}

/// The leg's [`Reach`].
pub(crate) fn leg_reach(sk: &Skeleton, f: &Foot, ch: &Chain, hip: Vec3) -> Reach {
    // The knee's hinge, in the world (a rotation keeps it unit).
    let hinge = sk.bones()[f.tibia].hinge.normalize();
    let w = ch.m_femur * hinge;
    let (u, v) = (ch.knee - hip, ch.ankle - ch.knee);
    let v_par = w * v.dot(w);
    let (p, q) = (u.dot(v - v_par), u.dot(w.cross(v - v_par)));
    // √(p² + q²): the two are lengths of a leg's bones multiplied, far from overflowing, so
    // no `hypot` (a library call) is needed.
    let r = (p * p + q * q).sqrt();
    let base = u.length_squared() + v.length_squared() + 2.0 * u.dot(v_par);
    let reach = (base + 2.0 * r).max(0.0).sqrt() - REACH_MARGIN;
    Reach {
        reach,
        base,
        hinge,
        p,
        q,
        r,
    }
}

/// The leg's joints `ch` with its foot bone turned to local rotation `pose`'s (the hip, knee
/// and ankle as they are): the ball and toe moved, nothing above them recomputed.
pub(crate) fn refoot(sk: &Skeleton, f: &Foot, pose: &Pose, ch: &Chain) -> Chain {
    let off = |i: usize| {
        if pose.offsets.is_empty() {
            sk.bone_offset(i)
        } else {
            pose.offsets[i]
        }
    };
    let m_foot = ch.m_tibia * pose.rotations[f.foot + 1];
    let ball = ch.ankle + m_foot * off(f.foot);
    let toe = ball + (m_foot * pose.rotations[f.toes + 1]) * off(f.toes);
    Chain {
        ball,
        toe,
        m_foot,
        ..*ch
    }
}

/// Turns the knee about its hinge ([`crate::skeleton::Bone::hinge`]), then the whole leg
/// about the hip, so the toe reaches `target`. With `bend` (the sign of the way this knee bends
/// about its hinge, [`super::knee_side::knee_sides`]) the knee bends that way from straight,
/// whatever side of straight the pose had it (a straight or slightly overstretched source knee
/// asked to bend); without, it stays on the side it is on.
pub(crate) fn solve_leg(
    sk: &Skeleton,
    f: &Foot,
    pose: &mut Pose,
    (hip, m_hip): (Vec3, Quat),
    target: Vec3,
    bend: Option<f32>,
) {
    let ch = chain(sk, f, pose, hip, m_hip);
    let reach = leg_reach(sk, f, &ch, hip);
    solve_chain(sk, f, pose, (hip, m_hip), &ch, &reach, target, bend);
}

/// [`solve_leg`] from the leg's joints `ch` as they are ([`chain`]) and its [`Reach`]
/// ([`leg_reach`], of these joints or of the same leg translated), already known; the
/// correction is kept within `reach.reach`.
#[allow(
    clippy::too_many_arguments,
    reason = "the leg, its pose and hip, its joints and reach already known, target, bend"
)]
pub(crate) fn solve_chain(
    sk: &Skeleton,
    f: &Foot,
    pose: &mut Pose,
    (hip, m_hip): (Vec3, Quat),
    ch: &Chain,
    reach: &Reach,
    target: Vec3,
    bend: Option<f32>,
) {
    // Out of reach (a nearly straight stance leg asked to reach further), the correction is
    // shortened until the ankle stays REACH_MARGIN inside the leg's reach: the toe then slides
    // a little instead of the knee snapping straight.
    let Reach {
        reach,
        base,
        hinge,
        p,
        q,
        r,
    } = *reach;
    let delta = target - ch.toe;
    let from_hip = ch.ankle - hip;
    let target = if reach < 0.0 || (from_hip + delta).length_squared() > reach * reach {
        // |from_hip + s·delta| = reach, for s in [0, 1].
        let (a, b, c) = (
            delta.length_squared(),
            2.0 * from_hip.dot(delta),
            from_hip.length_squared() - reach * reach,
        );
        // The larger root: where the way to the target leaves the reach. An ankle at the
        // reach itself (a source leg straighter than the margin, `c` = 0) still moves inward
        // (b < 0) that far; one moving outward (b >= 0) stays (s = 0). Taking no correction
        // whenever c >= 0 left a straight stance leg where a dropped pelvis put it: toe ends
        // 8 cm into the floor for a frame under a player's stick (tests/runtime_feet.rs).
        let disc = b * b - 4.0 * a * c;
        let s = if a > 0.0 && disc >= 0.0 {
            ((-b + disc.sqrt()) / (2.0 * a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ch.toe + delta * s
    } else {
        target
    };
    // The foot keeps its world rotation, so the toe moves exactly as the ankle does.
    let goal = ch.ankle + (target - ch.toe);
    let m_foot = ch.m_foot;
    // Knee: rotate the shin about the knee's dof axis (world w) so that
    // |ankle − hip| = |goal − hip|: p cos β + q sin β = d.
    let want = (goal - hip).length_squared();
    let d = (want - base) / 2.0;
    if r > 1e-9 {
        // The distance is largest (the knee straight) at β = φ (cos φ = p/r, sin φ = q/r); the
        // turn is β = φ ± a with cos a = d/r. Of the two, the smaller turn (the larger cos β)
        // keeps the knee on the side of straight it is on. All in cosines and sines: this runs
        // for every planted leg of every character every frame, and the angles themselves
        // (atan2, acos, a wrap, then sin and cos again) cost more than the rest of the solve.
        let inv_r = 1.0 / r;
        let (cos_phi, sin_phi) = (p * inv_r, q * inv_r);
        let cos_a = (d * inv_r).clamp(-1.0, 1.0);
        let sin_a = ((1.0 - cos_a) * (1.0 + cos_a)).max(0.0).sqrt();
        let sign = match bend {
            // From straight (β = φ) the way the knee bends: its hinge angle grows with `side`.
            Some(side) => side.signum(),
            // cos(φ + a) − cos(φ − a) = −2 sin φ sin a.
            None if sin_phi * sin_a <= 0.0 => 1.0,
            None => -1.0,
        };
        let sin_a = sign * sin_a;
        let turn = half_turn(
            cos_phi * cos_a - sin_phi * sin_a,
            sin_phi * cos_a + cos_phi * sin_a,
        );
        // Unit turns of unit rotations: no normalisation (the pose is sampled afresh every
        // frame, so nothing accumulates).
        let axis = hinge * turn.1;
        pose.rotations[f.tibia + 1] =
            Quat::from_xyzw(axis.x, axis.y, axis.z, turn.0) * pose.rotations[f.tibia + 1];
    }
    // Thigh: swing the leg about the hip so the ankle lands on the goal (the knee where it
    // was; the shin turned as just set).
    let m_tibia = ch.m_femur * pose.rotations[f.tibia + 1];
    let tibia = if pose.offsets.is_empty() {
        sk.bone_offset(f.tibia)
    } else {
        pose.offsets[f.tibia]
    };
    let ankle = ch.knee + m_tibia * tibia;
    let Some(swing) = swing_between(ankle - hip, goal - hip) else {
        return;
    };
    let m_femur = swing * ch.m_femur;
    let m_tibia = swing * m_tibia;
    // L = M_parent⁻¹ · M for the thigh and the foot (unit rotations: no normalisation).
    pose.rotations[f.femur + 1] = m_hip.conjugate() * m_femur;
    pose.rotations[f.foot + 1] = m_tibia.conjugate() * m_foot;
}

/// The shortest rotation taking the direction of `a` to that of `b`, from the vectors as they
/// are: `(a × b, |a||b| + a·b)` normalised is the half-way quaternion, one square root and one
/// normalisation where `Quat::from_rotation_arc` normalises both vectors first. `None` where
/// either is zero; for nearly opposite vectors (never a leg's swing), `from_rotation_arc`.
fn swing_between(a: Vec3, b: Vec3) -> Option<Quat> {
    let lengths = (a.length_squared() * b.length_squared()).sqrt();
    if !lengths.is_finite() || lengths == 0.0 {
        return None;
    }
    let w = lengths + a.dot(b);
    if w < 1e-4 * lengths {
        return Some(Quat::from_rotation_arc(a / a.length(), b / b.length()));
    }
    let c = a.cross(b);
    Some(Quat::from_xyzw(c.x, c.y, c.z, w).normalize())
}

/// cos(β/2) and sin(β/2) of the angle β in (−π, π] whose cosine and sine are `c` and `s`,
/// each from the formula that is accurate there: near β = 0, 1 − c has lost the digits of a
/// small angle, near ±π, 1 + c has.
pub(crate) fn half_turn(c: f32, s: f32) -> (f32, f32) {
    if c >= 0.0 {
        let cos_half = ((1.0 + c) * 0.5).sqrt();
        (cos_half, s / (2.0 * cos_half))
    } else {
        let sin_half = ((1.0 - c) * 0.5).sqrt().copysign(s);
        (s / (2.0 * sin_half), sin_half)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_swing_is_the_shortest_arc() {
        let mut x = 7u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x as f32 / u32::MAX as f32 * 2.0 - 1.0
        };
        for i in 0..2000 {
            let a = Vec3::new(next(), next(), next()) * 0.9;
            // Every tenth pair nearly opposite, where the fallback answers.
            let b = if i % 10 == 0 {
                -a * 0.7 + Vec3::new(next(), next(), next()) * 1e-6
            } else {
                Vec3::new(next(), next(), next()) * 0.5
            };
            let q = swing_between(a, b).unwrap();
            let want = Quat::from_rotation_arc(a.normalize(), b.normalize());
            assert!((q.length() - 1.0).abs() < 1e-6);
            assert!(
                (q * a.normalize() - b.normalize()).length() < 1e-4,
                "{a} {b}"
            );
            if i % 10 != 0 {
                assert!(q.dot(want).abs() > 1.0 - 1e-6, "{q} {want}");
            }
        }
        assert!(swing_between(Vec3::ZERO, Vec3::X).is_none());
        assert!(swing_between(Vec3::X, Vec3::splat(f32::NAN)).is_none());
    }

    #[test]
    fn half_turns_are_the_half_angles_everywhere() {
        for i in -1000..=1000 {
            let beta = std::f32::consts::PI * i as f32 / 1000.0;
            let (c, s) = half_turn(beta.cos(), beta.sin());
            let q = Quat::from_xyzw(0.0, s, 0.0, c);
            // The same rotation (at ±π the sine's rounding may pick the other sign of it).
            let want = Quat::from_rotation_y(beta);
            assert!(
                (q - want).length().min((q + want).length()) < 2e-6,
                "β = {beta}: {q:?} for {want:?}"
            );
            assert!((c * c + s * s - 1.0).abs() < 1e-6);
        }
        // The smallest turns keep their digits.
        let (c, s) = half_turn(1.0, 1e-6);
        assert!((s - 5e-7).abs() < 1e-12 && c == 1.0);
    }

    #[test]
    fn a_sliding_planted_foot_is_locked() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = crate::database::Database::load_dir(&dir, None, 120.0).unwrap();
        let feet = Foot::find(&db.skeleton);
        assert_eq!(feet.len(), 2);
        // A standing pose dragged 1 mm per frame sideways: the left foot is declared planted.
        let base = db.clips[0].pose(0);
        let mut poses: Vec<Pose> = (0..40)
            .map(|i| {
                let mut p = base.clone();
                p.root_translation.x += 0.001 * i as f32;
                p
            })
            .collect();
        let contacts: Vec<bool> = (0..40)
            .flat_map(|i| [(5..25).contains(&i), false])
            .collect();
        let toe = |p: &Pose| {
            let mut fk = JointTransforms::default();
            forward_kinematics(&db.skeleton, p, &mut fk);
            fk.positions[feet[0].toes + 1]
        };
        let before: Vec<Vec3> = poses.iter().map(toe).collect();
        assert!(clean_foot_skate(&db.skeleton, &feet, &mut poses, &contacts) > 20);
        let after: Vec<Vec3> = poses.iter().map(toe).collect();
        for i in 6..25 {
            let slide = (after[i] - after[i - 1]).with_y(0.0).length();
            assert!(slide < 2e-4, "frame {i}: toe moved {slide} m");
            // The standing leg is almost straight: locks 1 cm away are at the edge of its reach,
            // where the leg straightens and the toe may drop a millimetre.
            let drop = (after[i].y - before[i].y).abs();
            assert!(drop < 2e-3, "frame {i}: toe height changed {drop} m");
        }
        // Away from the plant and its ramps nothing changes.
        assert!((after[39] - before[39]).length() < 1e-6);
        // The one-dof knee stayed a rotation about its axis.
        let knee = poses[15].rotations[feet[0].tibia + 1];
        let (axis, _) = knee.to_axis_angle();
        assert!(axis.cross(Vec3::X).length() < 1e-3 || knee.angle_between(Quat::IDENTITY) < 1e-4);
    }

    #[test]
    fn a_toe_below_the_floor_is_lifted_to_it_and_nothing_else_moves() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = crate::database::Database::load_dir(&dir, None, 120.0).unwrap();
        let feet = Foot::find(&db.skeleton);
        // A walking clip lowered 3 cm for frames 30-49, neither foot planted anywhere: the
        // toes sink below a floor at their source height.
        let clip = &db.clips[0];
        let mut poses: Vec<Pose> = (0..80).map(|i| clip.pose(i)).collect();
        for p in &mut poses[30..50] {
            p.root_translation.y -= 0.03;
        }
        let toes = |poses: &[Pose]| -> Vec<[Vec3; 2]> {
            let mut fk = JointTransforms::default();
            poses
                .iter()
                .map(|p| {
                    forward_kinematics(&db.skeleton, p, &mut fk);
                    [0, 1].map(|k| fk.positions[feet[k].toes + 1])
                })
                .collect()
        };
        let before = toes(&poses);
        let floor = (0..80)
            .filter(|i| !(30..50).contains(i))
            .flat_map(|i| before[i].map(|t| t.y))
            .fold(f32::INFINITY, f32::min);
        assert!(
            before[35].iter().any(|t| t.y < floor - 0.01),
            "the toes did not sink"
        );
        let contacts = vec![false; 80 * 2];
        let mut cleaned = poses.clone();
        clean_foot_skate_raised(
            &db.skeleton,
            &feet,
            &mut cleaned,
            &contacts,
            &[0.0, 0.0],
            Some((&[floor, floor], 120.0)),
        );
        let after = toes(&cleaned);
        for (i, (a, b)) in after.iter().zip(&before).enumerate() {
            for k in 0..2 {
                assert!(
                    a[k].y >= floor - 1e-3,
                    "frame {i}: toe at {} under {floor}",
                    a[k].y
                );
                if b[k].y >= floor && !(22..58).contains(&i) {
                    // Away from the sunk frames and the ease around them, nothing moves.
                    assert!((a[k] - b[k]).length() < 1e-5, "frame {i}: toe moved");
                }
            }
            assert_eq!(cleaned[i].root_translation, poses[i].root_translation);
        }
        // Without a floor nothing is lifted.
        let mut unfloored = poses.clone();
        assert_eq!(
            clean_foot_skate_raised(
                &db.skeleton,
                &feet,
                &mut unfloored,
                &contacts,
                &[0.0; 2],
                None
            ),
            0
        );
        assert_eq!(unfloored, poses);
    }
}
