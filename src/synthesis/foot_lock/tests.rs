//! The runtime foot placement's tests: a foot left behind steps, the held foot's turn limit.

use super::*;

/// A held foot whose motion goes on without it under a lasting contact (a jump between two
/// stances) steps after it once it is 20 cm away: it never slides along the ground, rises
/// on its way, arrives, and is held again. The leash it replaces dragged it along the
/// ground after the body.
#[test]
fn a_foot_the_motion_leaves_beyond_the_leash_steps_after_it() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
    let db = crate::database::Database::load_dir(&dir, None, 120.0).unwrap();
    let sk = &db.skeleton;
    let feet = Foot::find(sk);
    let config = FootLock::default();
    let step = config.step(1.0 / 60.0);
    let flat = crate::surface::FlatGround(0.0);
    let ground = GroundInput {
        surface: &flat,
        fallback: 0.0,
        smooth_body: false,
    };
    let mut state = FeetState::default();
    let mut fk = crate::skeleton::JointTransforms::default();
    let toe = feet[0].toes + 1;
    let still = db.clips[0].pose(0);
    // (toe placed, the motion's toe) each frame: 10 frames standing, then the body 30 cm on
    // over 20 frames (0.9 m/s), then standing again.
    let mut track = Vec::new();
    for i in 0..60 {
        let mut motion = still.clone();
        motion.root_translation.x += 0.015 * (i as f32 - 10.0).clamp(0.0, 20.0);
        crate::skeleton::forward_kinematics(sk, &motion, &mut fk);
        let wanted = fk.positions[toe];
        let mut pose = motion.clone();
        place_feet(
            sk,
            &feet,
            &[],
            &mut pose,
            &[true; 2],
            &mut state,
            &config,
            &ground,
            PoseFrame::WORLD,
            &step,
        );
        crate::skeleton::forward_kinematics(sk, &pose, &mut fk);
        track.push((fk.positions[toe], wanted));
    }
    // Along the ground it goes little more than one frame's reach: the frame its leg first
    // falls short (2.2 cm), and the rest of its way easing in after it lands (3.1 cm in
    // all, measured; on the leash 25 cm).
    let on_ground = |(p, w): &(Vec3, Vec3)| p.y - w.y < 0.005;
    let slid: f32 = track
        .windows(2)
        .filter(|w| on_ground(&w[0]) && on_ground(&w[1]))
        .map(|w| (w[1].0 - w[0].0).with_y(0.0).length())
        .sum();
    assert!(slid < 0.035, "it slid {slid} m along the ground");
    let rise = track
        .iter()
        .map(|(p, w)| p.y - w.y)
        .fold(f32::MIN, f32::max);
    assert!(rise > 0.03, "the foot rose {rise} m on its way");
    let (end, want) = track[59];
    let short = (end - want).length();
    assert!(short < 0.01, "it arrived {short} m short");
    assert!(
        (track[59].0 - track[50].0).length() < 1e-3,
        "and is held there"
    );
}

#[test]
fn the_held_foots_largest_turn_is_half_a_radian() {
    assert!((MAX_FOOT_TURN.0 - 0.5f32.cos()).abs() < 1e-7);
    assert!((MAX_FOOT_TURN.1 - 0.5f32.sin()).abs() < 1e-7);
}
