//! The runtime foot placement's tests: a foot left behind steps, a flickering contact keeps its
//! hold, the held foot's turn limit, a toe below its floor, a foot released away from the
//! motion's.

use super::*;
use crate::skeleton::{JointTransforms, forward_kinematics};
use crate::synthesis::foot_way::MAX_STEP_RISE;

/// One character of the bundled sample standing on flat ground, its feet placed frame by frame
/// at 60 Hz with the default settings.
struct Standing {
    db: crate::database::Database,
    feet: Vec<Foot>,
    /// The feet's floors ([`Legs::toe_floors`]; none by default).
    floors: Vec<f32>,
    state: FeetState,
    fk: JointTransforms,
}

impl Standing {
    fn new() -> Self {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = crate::database::Database::load_dir(&dir, None, 120.0).unwrap();
        let feet = Foot::find(&db.skeleton);
        Standing {
            db,
            feet,
            floors: Vec::new(),
            state: FeetState::default(),
            fk: JointTransforms::default(),
        }
    }

    /// The first frame's pose with the body `dx` m along +X.
    fn motion(&self, dx: f32) -> Pose {
        let mut p = self.db.clips[0].pose(0);
        p.root_translation.x += dx;
        p
    }

    /// The left toe end of `motion` as the motion has it and as placed, the feet planted by
    /// `contacts`.
    fn place(&mut self, motion: &Pose, contacts: [bool; 2]) -> (Vec3, Vec3) {
        let sk = &self.db.skeleton;
        let toe = self.feet[0].toes + 1;
        forward_kinematics(sk, motion, &mut self.fk);
        let wanted = self.fk.positions[toe];
        let config = FootLock::default();
        let flat = crate::surface::FlatGround(0.0);
        let ground = GroundInput {
            surface: &flat,
            fallback: 0.0,
            smooth_body: false,
        };
        let mut pose = motion.clone();
        place_feet(
            sk,
            Legs {
                feet: &self.feet,
                knee_sides: &[],
                toe_floors: &self.floors,
            },
            &mut pose,
            &contacts,
            &mut self.state,
            &config,
            &ground,
            PoseFrame::WORLD,
            &config.step(1.0 / 60.0),
        );
        forward_kinematics(sk, &pose, &mut self.fk);
        (self.fk.positions[toe], wanted)
    }

    /// 60 frames: 10 standing, then the body 30 cm on over 20 frames (0.9 m/s), then standing
    /// again, the feet planted by `contacts(frame)`; [`Standing::place`] of each.
    fn walk_away(&mut self, contacts: impl Fn(usize) -> [bool; 2]) -> Vec<(Vec3, Vec3)> {
        (0..60)
            .map(|i| {
                let motion = self.motion(0.015 * (i as f32 - 10.0).clamp(0.0, 20.0));
                self.place(&motion, contacts(i))
            })
            .collect()
    }
}

/// A held foot whose motion goes on without it under a lasting contact (a jump between two
/// stances) steps after it once it is 20 cm away: it never slides along the ground, rises
/// on its way, arrives, and is held again. The leash it replaces dragged it along the
/// ground after the body.
#[test]
fn a_foot_the_motion_leaves_beyond_the_leash_steps_after_it() {
    let track = Standing::new().walk_away(|_| [true; 2]);
    // Along the ground it goes little more than one frame's reach: the frame its leg first
    // falls short (2.2 cm), and what is left of its way as it lands (2.7 cm in all, measured;
    // 3.1 when a landing foot was held where the motion has it; on the leash 25 cm).
    let on_ground = |(p, w): &(Vec3, Vec3)| p.y - w.y < 0.005;
    let slid: f32 = track
        .windows(2)
        .filter(|w| on_ground(&w[0]) && on_ground(&w[1]))
        .map(|w| (w[1].0 - w[0].0).with_y(0.0).length())
        .sum();
    assert!(slid < 0.03, "it slid {slid} m along the ground");
    let rise = track
        .iter()
        .map(|(p, w)| p.y - w.y)
        .fold(f32::MIN, f32::max);
    assert!(rise > 0.03, "the foot rose {rise} m on its way");
    // One step's arc, at most MAX_STEP_RISE over the motion's toe (8.1 cm when a step's
    // release also stepped back, the two arcs added).
    assert!(
        rise <= MAX_STEP_RISE + 0.005,
        "the foot rose {rise} m on its way"
    );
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

/// A contact that drops for a frame and comes back (the blends' contacts flicker) leaves the
/// foot where it is held: it lands where it is shown. Landing where the motion has it, it slid
/// there along the ground.
#[test]
fn a_contact_back_after_a_frame_keeps_the_foot_where_it_was_held() {
    let mut bench = Standing::new();
    // The body drifts 8 cm over 20 frames (the hold keeps the toe), the left contact drops at
    // frame 20 for one frame, and the body stands again.
    let placed: Vec<Vec3> = (0..50)
        .map(|i| {
            let motion = bench.motion(0.004 * (i as f32).min(20.0));
            bench.place(&motion, [i != 20, true]).0
        })
        .collect();
    let moved = (placed[49] - placed[0]).with_y(0.0).length();
    assert!(moved < 0.005, "the held toe moved {moved} m");
}

/// A contact that ends while its foot is stepping (the motion lifts the foot mid-step) does not
/// drop the foot: its height so far fades as an offset does.
#[test]
fn a_contact_ending_mid_step_lets_the_foot_down_smoothly() {
    // The left contact ends at frame 24, mid-step.
    let track = Standing::new().walk_away(|i| [i < 24, true]);
    let raised = track[23].0.y - track[23].1.y;
    assert!(
        raised > 0.02,
        "not mid-step at the end of the contact ({raised} m up)"
    );
    let fall = track
        .windows(2)
        .map(|w| w[0].0.y - w[1].0.y)
        .fold(f32::MIN, f32::max);
    // Measured 0.7 cm a frame at most; 3.6 cm in one frame when the step was dropped.
    assert!(fall < 0.012, "the foot fell {fall} m in a frame");
}

/// A toe the motion has below its floor (an inertialized jump carries a swinging leg through
/// the floor) is shown on the floor and held there, though the source says the foot swings:
/// lifted alone, it skimmed along the ground with the motion.
#[test]
fn a_toe_below_its_floor_is_lifted_to_it_and_held() {
    let mut bench = Standing::new();
    let toe = bench.place(&bench.motion(0.0), [false, true]).1;
    // The left toe's floor 2 cm above where the motion has it; the right foot has none.
    bench.floors = vec![toe.y + 0.02, f32::NEG_INFINITY];
    bench.state = FeetState::default();
    // The body drifts 3 cm over 10 frames, the source's left contact off throughout.
    let placed: Vec<Vec3> = (0..20)
        .map(|i| {
            let motion = bench.motion(0.003 * (i as f32).min(10.0));
            bench.place(&motion, [false, true]).0
        })
        .collect();
    for (i, p) in placed.iter().enumerate() {
        assert!(
            p.y >= toe.y + 0.02 - 1e-4,
            "frame {i}: the toe {} m under its floor",
            toe.y + 0.02 - p.y
        );
    }
    let moved = (placed[19] - placed[0]).with_y(0.0).length();
    assert!(
        moved < 0.002,
        "the sunk toe moved {moved} m along the ground"
    );
}

/// A foot released away from where the motion has its toe (the hold kept it while the body
/// drifted) steps back over the ground, rising on its way and arriving; it slid back along the
/// ground before.
#[test]
fn a_foot_released_away_from_the_motion_steps_back() {
    let mut bench = Standing::new();
    // Held while the body drifts 8 cm over 20 frames, then released, the body standing.
    let track: Vec<(Vec3, Vec3)> = (0..70)
        .map(|i| {
            let motion = bench.motion(0.004 * (i as f32).min(20.0));
            bench.place(&motion, [i < 20, true])
        })
        .collect();
    let up = |(p, w): &(Vec3, Vec3)| p.y - w.y;
    let rise = track[20..].iter().map(up).fold(f32::MIN, f32::max);
    // The step's arc: 0.3 of the way, 2.4 cm at most.
    assert!(
        rise > 0.015,
        "the released foot rose {rise} m on its way back"
    );
    let slid: f32 = track[20..]
        .windows(2)
        .filter(|w| up(&w[0]) < 0.003 && up(&w[1]) < 0.003)
        .map(|w| (w[1].0 - w[0].0).with_y(0.0).length())
        .sum();
    assert!(slid < 0.01, "it slid {slid} m back along the ground");
    let (end, want) = track[69];
    assert!(
        (end - want).length() < 0.003,
        "it arrived {} m short",
        (end - want).length()
    );
}
