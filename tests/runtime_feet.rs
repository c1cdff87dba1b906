//! Feet on the ground in the runtime (issue 28): planted toes held, legs solved by two-bone IK,
//! feet on a game's uneven ground, measured on the joint entities' `GlobalTransform`s.

mod common;

use bevy_motion_graph::skeleton::Foot;
use bevy_motion_graph::stats::quantile;
use std::path::Path;

use bevy::prelude::*;
use bevy_motion_graph::prelude::*;
use common::feet::{
    FeetRun, run, run_stick, slope, source_ankle_speed, source_planted_speed, source_step_p999,
    step_height, steps,
};

fn cmu_assets(test: &str) -> std::path::PathBuf {
    common::cmu_16(test).parent().unwrap().to_path_buf()
}

fn unlocked() -> FootLock {
    FootLock {
        enabled: false,
        ..Default::default()
    }
}

/// The lowest of foot `f`'s ankle, ball and toe end in `joints` above the surface under it (m).
fn foot_low(joints: &[Vec3], f: &Foot, ground: &dyn Fn(f32, f32) -> f32) -> f32 {
    [f.tibia, f.foot, f.toes]
        .iter()
        .map(|&b| joints[b + 1].y - ground(joints[b + 1].x, joints[b + 1].z))
        .fold(f32::INFINITY, f32::min)
}

/// Stance on `ground`: for every planted foot, the lowest of its ankle, ball and toe end above
/// the surface under it (m).
fn stance_heights(r: &FeetRun, ground: &dyn Fn(f32, f32) -> f32) -> Vec<f32> {
    let mut out = Vec::new();
    for (c, updates) in r.joints.iter().enumerate() {
        for (u, j) in updates.iter().enumerate().skip(30) {
            for (k, f) in r.feet.iter().enumerate() {
                if !r.planted[c][u][k] {
                    continue;
                }
                out.push(foot_low(j, f, ground));
            }
        }
    }
    out.sort_by(f32::total_cmp);
    out
}

/// The quantile of a toe's height above the surface that is the bottom of its planted band
/// on uneven ground: a toe clipping a step's edge for two frames (3.3 cm under it) would move
/// the lowest height, and no frame of that foot's 570 would count as planted.
const TOE_BAND_BOTTOM: f64 = 0.01;

/// Stance by the toe-sliding measure's rule, on `ground`: for every foot, the frames its toe
/// end is within 1.5 cm of its low height above the surface under it for at least 0.15 s
/// (`planted_runs_above`, on heights above the ground, the band's bottom at the track's
/// [`TOE_BAND_BOTTOM`] quantile); at those frames the lowest of the foot's ankle, ball and
/// toe end above the surface under it (m).
fn toe_planted_heights(r: &FeetRun, ground: &dyn Fn(f32, f32) -> f32) -> Vec<f32> {
    let mut out = Vec::new();
    for updates in &r.joints {
        let updates = &updates[30.min(updates.len())..];
        for f in &r.feet {
            let toe: Vec<Vec3> = updates
                .iter()
                .map(|j| {
                    let t = j[f.toes + 1];
                    t.with_y(t.y - ground(t.x, t.z))
                })
                .collect();
            let mut ys: Vec<f32> = toe.iter().map(|t| t.y).collect();
            let low = quantile(&mut ys, TOE_BAND_BOTTOM).unwrap_or(0.0);
            for (s, e) in common::feet::planted_runs_above(&toe, 60.0, low) {
                out.extend(updates[s..e].iter().map(|j| foot_low(j, f, ground)));
            }
        }
    }
    out.sort_by(f32::total_cmp);
    out
}

/// The deepest any foot joint (ankle, ball, toe end), swinging or planted, goes below the
/// surface under it (m; negative below).
fn lowest_foot(r: &FeetRun, ground: &dyn Fn(f32, f32) -> f32) -> f32 {
    let mut lowest = f32::INFINITY;
    for updates in &r.joints {
        for j in updates.iter().skip(30) {
            for f in &r.feet {
                lowest = lowest.min(foot_low(j, f, ground));
            }
        }
    }
    lowest
}

fn pct(v: &[f32], p: f64) -> f32 {
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn min_of(v: &[f32]) -> f32 {
    v.iter().copied().fold(f32::INFINITY, f32::min)
}

fn max_of(v: &[f32]) -> f32 {
    v.iter().copied().fold(f32::NEG_INFINITY, f32::max)
}

fn sample_assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// The height of the 15° slope of [`slope`] under `x`.
fn slope_height(x: f32) -> f32 {
    x * 15f32.to_radians().tan()
}

/// The 15 cm steps' height at `x` (35 cm deep, rising along +x).
fn steps_height(x: f32) -> f32 {
    step_height(x, 0.15, 0.35)
}

/// An uneven ground the feet are measured on: its name, the resource, its height along x.
type UnevenGround = (&'static str, Ground, fn(f32) -> f32);

/// The uneven grounds the feet are measured on.
fn uneven_grounds() -> [UnevenGround; 2] {
    [
        ("slope 15°", slope(15.0), slope_height),
        ("steps 15 cm", steps(0.15, 0.35), steps_height),
    ]
}

/// The largest change (m) of a leg bone's length, joint entity to joint entity.
fn leg_length_error(r: &FeetRun) -> f32 {
    let sk = r.skeleton.as_ref().unwrap();
    let mut worst = 0.0f32;
    for updates in &r.joints {
        for j in updates {
            for f in &r.feet {
                for b in [f.femur, f.tibia, f.foot, f.toes] {
                    let parent = sk.bones()[b].parent.map_or(0, |p| p + 1);
                    let len = (j[b + 1] - j[parent]).length();
                    worst = worst.max((len - sk.bone_offset(b).length()).abs());
                }
            }
        }
    }
    worst
}

/// The knee's signed bend about its hinge, per character, update and foot (radians; the
/// source bends one way only).
fn knee_bends(r: &FeetRun) -> Vec<f32> {
    let sk = r.skeleton.as_ref().unwrap();
    let mut out = Vec::new();
    for poses in &r.poses {
        for p in poses {
            for f in &r.feet {
                let q = p.rotations[f.tibia + 1];
                // One of the two quaternions of the rotation: the one turning less than π.
                let q = if q.w < 0.0 { -q } else { q };
                let axis = sk.bones()[f.tibia].hinge.normalize();
                // The twist about the hinge: the knee's one dof.
                let v = Vec3::new(q.x, q.y, q.z);
                let twist = Quat::from_xyzw(0.0, 0.0, 0.0, q.w)
                    + Quat::from_vec4((axis * v.dot(axis)).extend(0.0));
                let t = twist.normalize();
                let angle = 2.0 * t.w.clamp(-1.0, 1.0).acos();
                let sign = Vec3::new(t.x, t.y, t.z).dot(axis).signum();
                out.push(angle * sign);
            }
        }
    }
    out
}

/// Issue 28's measure on CMU 16 with the plugin's defaults: planted toes slide at most 0.3× the
/// source's own (measured 2026-12-25: source 88.9 mm/s, unlocked 149.1 mm/s = 1.68×, locked
/// 0.0 to the tenth; 13.4 before feet landed where they are shown with the target kept where
/// it was shown), and the ankle over the same frames moves less than the source's (91.1 mm/s);
/// legs keep their length, knees never pass straight, no joint jumps beyond the source's
/// largest steps. The measure's band starts at each track's lowest toe height, which keeping
/// toes above their floors raised (the left toe's floor is 1.26 cm): the ankle by it read 45.0
/// mm/s before, 68.7 with the floors, 91.6 with released feet stepping back, taking in more of
/// each toe-off. Banded from each toe's 1st percentile, which a few frames do not move: ankle
/// 80.9 → 74.5 → 71.9 mm/s, toe 6.0 → 4.7 → 1.5.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn planted_toes_hold_on_cmu_16() {
    let assets = cmu_assets("feet");
    let db = Database::load_dir(&assets.join("16"), None, 120.0).unwrap();
    let source = source_planted_speed(&db);
    let off = run(&assets, "16", 8, 600, None, unlocked());
    let on = run(&assets, "16", 8, 600, None, FootLock::default());
    let (s_off, s_on) = (off.planted_speed(), on.planted_speed());
    let (p999, fps) = source_step_p999(&db);
    // The source's p99.9 step, over a 60 Hz update.
    let step_bound = p999 * (fps / 60.0) as f32;
    let bends = knee_bends(&on);
    eprintln!(
        "planted toe speed: source {:.1} mm/s, unlocked {:.1} ({:.2}×), locked {:.1} ({:.2}×); \
         largest step locked {:.4} m, unlocked {:.4} m, source p99.9 per 1/60 s {step_bound:.4} m; \
         leg bones {:.1e} m; knee bend {:.3}..{:.3} rad",
        source * 1e3,
        s_off * 1e3,
        s_off / source,
        s_on * 1e3,
        s_on / source,
        on.largest_step(1),
        off.largest_step(1),
        leg_length_error(&on),
        min_of(&bends),
        max_of(&bends),
    );
    // The heel is held with the toe: the ankle's ground speed over the same frames.
    let (ankle_banded, toe_banded) = (
        on.ankle_speed_above_quantile(0.01),
        on.planted_speed_above_quantile(0.01),
    );
    let ankle = (
        source_ankle_speed(&db),
        off.ankle_speed_while_planted(),
        on.ankle_speed_while_planted(),
    );
    eprintln!(
        "ankle while the toe is planted: source {:.1} mm/s, unlocked {:.1}, locked {:.1}; banded \
         from the 1st percentile: locked ankle {:.1}, toe {:.1}",
        ankle.0 * 1e3,
        ankle.1 * 1e3,
        ankle.2 * 1e3,
        ankle_banded * 1e3,
        toe_banded * 1e3,
    );
    assert!(
        ankle_banded <= 0.85 * ankle.0,
        "the heel swings about the held toe"
    );
    assert!(
        toe_banded <= 0.03 * source,
        "toes slide in the band from the 1st percentile"
    );
    assert!(
        ankle.2 <= 1.05 * ankle.0,
        "the heel swings about the held toe"
    );
    assert!(
        s_off >= 1.4 * source,
        "the measure sees the blends' sliding"
    );
    assert!(s_on <= 0.05 * source, "locked {s_on} vs source {source}");
    assert!(leg_length_error(&on) <= 1e-5);
    assert!(min_of(&bends) >= -1e-3, "a knee bent past straight");
    assert!(on.largest_step(1) <= 1.02 * step_bound);
}

/// On a 15° slope and on 15 cm steps (CMU 16, eight characters as above): during stance the
/// planted foot's lowest point (ankle, ball, toe end) stands over the surface under it as it
/// stands over the floor on flat ground (measured 2026-12-25: flat p5/p50/p95
/// 1.5/3.3/5.4 cm; slope 1.6/3.7/7.2 cm, steps 1.5/3.6/9.8 cm: over a step's edge a foot
/// stands on the higher step, its toes or heel in the air); where the toe is planted by the
/// toe-sliding measure's rule (on heights above the ground, the band's bottom at each toe's
/// 1st percentile), the same within a few millimetres (2026-12-25, the planned walk's facing
/// adjusted: p5/p50/p95 flat 1.0/2.1/3.9 cm over 1,515 foot-frames, slope 1.1/2.4/4.2 over
/// 1,308, steps 1.2/2.2/4.0 over 1,143; with the track's lowest as the band's bottom one
/// clipped toe dropped its foot's every frame, and the steps counted 36); never 3 cm below
/// it (slope −0.6 cm, steps −0.3 cm); no foot, swinging or planted, into the ground by more
/// than a centimetre on the slope (deepest 0.7 cm) or 8.5 cm on the steps (8.1 cm: a foot's
/// toe clipping a step's edge as it leaves, two frames; 6.2 cm before feet landed where they
/// are shown, 12.2 cm before the swinging feet's look-ahead was capped); knees never past
/// straight,
/// legs their length, joint steps no larger than the larger of the source's p99.9 step and
/// the motion's own on the same ground without locks (slope 0.1796 m against 0.179 and 0.1741;
/// steps 0.1810 against 0.179 and 0.1756: a runner's toe, 0.177 m across the ground in that
/// frame, climbing; 0.192 m before the cap).
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn feet_stand_on_a_slope_and_on_steps_cmu_16() {
    let assets = cmu_assets("feet");
    let db = Database::load_dir(&assets.join("16"), None, 120.0).unwrap();
    let (p999, fps) = source_step_p999(&db);
    let step_bound = p999 * (fps / 60.0) as f32;
    let flat_run = run(&assets, "16", 8, 600, None, FootLock::default());
    let flat = stance_heights(&flat_run, &|_, _| 0.0);
    let flat_toe = toe_planted_heights(&flat_run, &|_, _| 0.0);
    // How much higher the stance's p95 may be (a foot over a step's edge stands on the higher
    // step, its toes or heel in the air over the lower one), and how far below the ground any
    // foot joint may be at any frame (a running foot's toe may clip a step's edge).
    // (A toe-off at a step's edge clips the riser for a frame: 4.8 cm, a released foot
    // swinging across it faster than it rises; 8.1 before a foot its leg could not reach was
    // brought back up a riser rather than into it, 6.2 before feet landed where they are
    // shown.)
    for ((name, ground, height), (p95_above, deepest)) in uneven_grounds()
        .into_iter()
        .zip([(0.03, 0.01), (0.06, 0.055)])
    {
        let r = run(
            &assets,
            "16",
            8,
            600,
            Some(ground.clone()),
            FootLock::default(),
        );
        let bare = run(&assets, "16", 8, 600, Some(ground), unlocked());
        let st = stance_heights(&r, &|x, _| height(x));
        let lowest = lowest_foot(&r, &|x, _| height(x));
        let toe = toe_planted_heights(&r, &|x, _| height(x));
        eprintln!(
            "{name}: toe planted ({} foot-frames, flat {}): lowest point p5 {:.4} p50 {:.4} p95 \
             {:.4} (flat {:.4} {:.4} {:.4})",
            toe.len(),
            flat_toe.len(),
            pct(&toe, 0.05),
            pct(&toe, 0.5),
            pct(&toe, 0.95),
            pct(&flat_toe, 0.05),
            pct(&flat_toe, 0.5),
            pct(&flat_toe, 0.95),
        );
        assert!(
            (pct(&toe, 0.5) - pct(&flat_toe, 0.5)).abs() < 0.004,
            "{name}: toe-planted p50"
        );
        assert!(
            pct(&toe, 0.95) - pct(&flat_toe, 0.95) < 0.006,
            "{name}: toe-planted p95"
        );
        eprintln!(
            "{name}: stance lowest point p0.1 {:.4} p5 {:.4} p50 {:.4} p95 {:.4} min {:.4} (flat \
             p5 {:.4} p50 {:.4} p95 {:.4}); any foot joint at least {lowest:.4}; largest step \
             {:.4} m (without locks {:.4}); bones {:.1e}; knee min {:.3}",
            pct(&st, 0.001),
            pct(&st, 0.05),
            pct(&st, 0.5),
            pct(&st, 0.95),
            st[0],
            pct(&flat, 0.05),
            pct(&flat, 0.5),
            pct(&flat, 0.95),
            r.largest_step(1),
            bare.largest_step(1),
            leg_length_error(&r),
            min_of(&knee_bends(&r)),
        );
        assert!(
            (pct(&st, 0.05) - pct(&flat, 0.05)).abs() < 0.005,
            "{name}: p5"
        );
        assert!(
            (pct(&st, 0.5) - pct(&flat, 0.5)).abs() < 0.008,
            "{name}: p50"
        );
        assert!(pct(&st, 0.95) - pct(&flat, 0.95) < p95_above, "{name}: p95");
        assert!(
            st[0] > -0.03,
            "{name}: a planted foot {} m below the ground",
            -st[0]
        );
        assert!(
            lowest > -deepest,
            "{name}: a foot {} m into the ground",
            -lowest
        );
        assert!(leg_length_error(&r) <= 1e-5);
        assert!(
            min_of(&knee_bends(&r)) >= -1e-3,
            "{name}: a knee bent past straight"
        );
        let bound = bare.largest_step(1).max(step_bound);
        assert!(r.largest_step(1) <= 1.02 * bound, "{name}: a joint jumped");
    }
}

/// The bundled sample, every run: the lock holds planted toes (measured: source 64.3 mm/s,
/// unlocked 99.0, locked 0.0 to the tenth; 17.3 before feet landed where they are shown. Since
/// the sample holds a stop and go: source 62.2, unlocked 78.4, locked 7.1, the last short
/// steps into and out of the stand swinging within the measure's 1.5 cm of the floor, where
/// no contact holds them), legs keep their length, knees never pass straight.
#[test]
fn planted_toes_hold_on_the_sample() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let source = source_planted_speed(&db);
    let off = run(&sample_assets(), "mocap/sample", 4, 300, None, unlocked());
    let on = run(
        &sample_assets(),
        "mocap/sample",
        4,
        300,
        None,
        FootLock::default(),
    );
    let (s_off, s_on) = (off.planted_speed(), on.planted_speed());
    eprintln!(
        "sample: source {:.1} mm/s, unlocked {:.1}, locked {:.1}; bones {:.1e}",
        source * 1e3,
        s_off * 1e3,
        s_on * 1e3,
        leg_length_error(&on),
    );
    assert!(s_off > 1.15 * source);
    assert!(s_on < 0.15 * source, "locked {s_on} vs source {source}");
    assert!(leg_length_error(&on) <= 1e-5);
    assert!(min_of(&knee_bends(&on)) >= -1e-3);
    // The same walk: the lock changes the legs, not where the characters go.
    for (a, b) in on.joints.iter().zip(&off.joints) {
        let (ra, rb) = (a.last().unwrap()[0], b.last().unwrap()[0]);
        assert!((ra - rb).with_y(0.0).length() < 1e-4, "{ra} vs {rb}");
    }
}

/// The sample on the 15° slope: each character's height follows the ground under its root
/// and its planted feet stand on the slope as on flat ground.
#[test]
fn the_sample_walks_on_a_slope() {
    let flat = stance_heights(
        &run(
            &sample_assets(),
            "mocap/sample",
            4,
            300,
            None,
            FootLock::default(),
        ),
        &|_, _| 0.0,
    );
    let r = run(
        &sample_assets(),
        "mocap/sample",
        4,
        300,
        Some(slope(15.0)),
        FootLock::default(),
    );
    let st = stance_heights(&r, &|x, _| slope_height(x));
    eprintln!(
        "sample on the slope: stance p5 {:.4} p50 {:.4} p95 {:.4} min {:.4}; flat p5 {:.4} p50 \
         {:.4} p95 {:.4}",
        pct(&st, 0.05),
        pct(&st, 0.5),
        pct(&st, 0.95),
        st[0],
        pct(&flat, 0.05),
        pct(&flat, 0.5),
        pct(&flat, 0.95)
    );
    assert!(st[0] > -0.03);
    assert!((pct(&st, 0.5) - pct(&flat, 0.5)).abs() < 0.005);
    assert!(pct(&st, 0.95) - pct(&flat, 0.95) < 0.02);
    assert!(leg_length_error(&r) <= 1e-5);
    // The root's height above the slope stays what it is above the flat floor, give or take
    // the pelvis let down for the downhill leg.
    for c in &r.joints {
        for j in &c[30..] {
            let above = j[0].y - slope_height(j[0].x);
            assert!(
                (0.6..1.2).contains(&above),
                "root {above} m above the ground"
            );
        }
    }
}

/// `NoFootLock` on one character is the lock turned off for it: its joints are those of the
/// same character with locking off for all.
#[test]
fn no_foot_lock_leaves_one_character_as_the_motion_has_it() {
    let off = run(&sample_assets(), "mocap/sample", 1, 120, None, unlocked());
    let mut app = common::app::headless_app(&sample_assets(), MotionGraphPlugin::default());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("db", "mocap/sample"))
        .id();
    common::app::wait_ready(&mut app, db);
    let c = app
        .world_mut()
        .spawn((
            MotionCharacter::new("db").with_seed(1),
            Transform::default(),
            SteerTarget(Vec3::new(0.0, 0.0, 12.0)),
            NoFootLock,
        ))
        .id();
    for u in 0..120 {
        app.update();
        let m = app.world().get::<CharacterMotion>(c).unwrap();
        for (k, &j) in m.joints().iter().enumerate() {
            let p = app.world().get::<GlobalTransform>(j).unwrap().translation();
            assert_eq!(p, off.joints[0][u][k], "update {u}, joint {k}");
        }
    }
}

/// A game's ground that answers badly (NaN and infinite heights, zero, sideways, downward and
/// NaN normals, no answer) a third of the time: the bad answers are ignored, nothing
/// non-finite reaches a transform, and the characters stay on the good ground.
#[test]
fn a_bad_ground_is_ignored() {
    use std::sync::atomic::{AtomicU64, Ordering};
    let calls = std::sync::Arc::new(AtomicU64::new(0x9e37_79b9));
    let n = calls.clone();
    let ground = Ground::new(move |_x: f32, _z: f32| {
        // A small LCG: each query draws the next answer.
        let r = n
            .fetch_add(0x6a09_e667, Ordering::Relaxed)
            .wrapping_mul(6364136223846793005)
            >> 33;
        let good = GroundPoint::flat(0.5);
        match r % 12 {
            0 => Some(GroundPoint {
                height: f32::NAN,
                ..good
            }),
            1 => Some(GroundPoint {
                height: f32::INFINITY,
                ..good
            }),
            2 => Some(GroundPoint {
                normal: Vec3::NEG_Y,
                ..good
            }),
            3 => Some(GroundPoint {
                normal: Vec3::ZERO,
                ..good
            }),
            4 => Some(GroundPoint {
                normal: Vec3::new(f32::NAN, 1.0, 0.0),
                ..good
            }),
            5 => None,
            6 => Some(GroundPoint {
                normal: Vec3::X,
                ..good
            }),
            _ => Some(good),
        }
    });
    let r = run(
        &sample_assets(),
        "mocap/sample",
        4,
        300,
        Some(ground),
        FootLock::default(),
    );
    assert!(calls.load(Ordering::Relaxed) > 1000, "the ground was asked");
    for c in &r.joints {
        for j in c {
            assert!(j.iter().all(|p| p.is_finite()));
        }
        for j in &c[30..] {
            // The root stands on the good ground's 0.5 m as on the floor.
            assert!((1.2..1.9).contains(&j[0].y), "root at {}", j[0].y);
        }
    }
    for p in r.poses.iter().flatten() {
        assert!(p.rotations.iter().all(|q| q.is_finite()) && p.root_translation.is_finite());
    }
}

/// A character on its own rig (`CharacterRig::skeleton`: the sample's skeleton spawned as its
/// rig) on the slope: its legs are placed before the pose is carried onto the rig, so the rig's
/// toes stand on the slope as the plain character's do and its body follows the ground.
#[test]
fn a_character_on_its_own_rig_stands_on_a_slope() {
    let plugin = MotionGraphPlugin::default();
    let mut app = common::app::headless_app(&sample_assets(), plugin);
    app.insert_resource(slope(15.0));
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("db", "mocap/sample"))
        .id();
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load("mocap/sample/sample.asf");
    let c = app
        .world_mut()
        .spawn((
            MotionCharacter::new("db").with_seed(3),
            CharacterRig::skeleton(handle),
            Transform::default(),
        ))
        .id();
    common::app::wait_ready(&mut app, db);
    let mut lowest = f32::INFINITY;
    let mut root_above = Vec::new();
    for u in 0..300 {
        app.update();
        let m = app.world().get::<CharacterMotion>(c);
        let Some(m) = m else { continue };
        let joints = m.joints().to_vec();
        let at = |e: Entity| app.world().get::<GlobalTransform>(e).unwrap().translation();
        for &j in &joints {
            assert!(at(j).is_finite(), "update {u}: a rig joint is not finite");
        }
        if u < 30 {
            continue;
        }
        root_above.push(at(joints[0]).y - slope_height(at(joints[0]).x));
        // The toes' ends: the rig nodes named `ltoes_End` and `rtoes_End`.
        let mut q = app.world_mut().query::<(&Name, &GlobalTransform)>();
        for (name, g) in q.iter(app.world()) {
            if name.as_str().ends_with("toes_End") {
                let p = g.translation();
                lowest = lowest.min(p.y - slope_height(p.x));
            }
        }
    }
    root_above.sort_by(f32::total_cmp);
    eprintln!(
        "rig on the slope: hips {:.3}..{:.3} m above the ground, toe ends at least {lowest:.4} m",
        root_above[0],
        root_above[root_above.len() - 1]
    );
    assert!(root_above.len() > 200, "the rig was bound");
    assert!((0.6..1.2).contains(&root_above[0]));
    assert!(root_above[root_above.len() - 1] < 1.2);
    assert!(lowest > -0.03, "a toe {lowest} m into the slope");
}

/// Characters on a player's stick (CMU 16, eight, a new turn, pace or stop every 2 s, 20 s;
/// flat ground): toe ends stay above their floors, and planted toes hold. Measured 2026-12-25,
/// the lowest toe end: unlocked (no placement on the default flat ground) −5.6 cm, the
/// motion's own sink after matching jumps; the source's own lowest −1.9 cm; locked −5.5 cm
/// before the runtime kept toes above their floors, −0.1 cm after (any foot joint −5.5 →
/// −1.2 cm). Planted toes by the measure, before → after: with stops 22.0 → 45.6
/// mm/s, never stopping 0.0 → 33.6. The befores were measured in bands at the sunk toes'
/// depth, 5 cm down, which held few frames. Banded from each toe's 1st percentile, which sunk
/// frames do not move: with stops 95.9 → 32.8 mm/s, never stopping 47.3 → 40.6. Toes lifted
/// to the floor and left swinging skimmed the ground (207.1 by the measure); planted
/// while sunk and slid back after the motion's on release, never stopping read 79 banded.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn under_a_stick_toes_stay_above_the_floor_and_planted_toes_hold_cmu_16() {
    let assets = cmu_assets("feet stick");
    let db = Database::load_dir(&assets.join("16"), None, 120.0).unwrap();
    let flat = |_: f32, _: f32| 0.0;
    let source_lowest = db
        .clips
        .iter()
        .map(|c| common::feet::lowest_toe(&db.skeleton, &c.poses()))
        .fold(f32::INFINITY, f32::min);
    let on = run_stick(&assets, "16", 8, 1200, FootLock::default(), true, None);
    let off = run_stick(&assets, "16", 8, 1200, unlocked(), true, None);
    let moving = run_stick(&assets, "16", 8, 1200, FootLock::default(), false, None);
    let toe_lowest = |r: &FeetRun| {
        r.joints
            .iter()
            .flat_map(|c| c.iter().skip(30))
            .flat_map(|j| r.feet.iter().map(move |f| j[f.toes + 1].y))
            .fold(f32::INFINITY, f32::min)
    };
    let (lo_on, lo_off) = (toe_lowest(&on), toe_lowest(&off));
    // The measure bands from each toe's lowest height, which a sunk frame moves: from
    // the 1st percentile too.
    let banded = on.planted_speed_above_quantile(0.01);
    eprintln!(
        "stick characters, planted toe speed banded from the 1st percentile: locked {:.1} mm/s, \
         unlocked {:.1}",
        banded * 1e3,
        off.planted_speed_above_quantile(0.01) * 1e3
    );
    eprintln!(
        "stick characters: lowest toe end locked {lo_on:.3} m, unlocked {lo_off:.3} m, source \
         {source_lowest:.3} m; deepest foot joint locked {:.3} m, unlocked {:.3} m; planted toe \
         speed locked {:.1} mm/s, unlocked {:.1}",
        lowest_foot(&on, &flat),
        lowest_foot(&off, &flat),
        on.planted_speed() * 1e3,
        off.planted_speed() * 1e3,
    );
    let (p999, fps) = source_step_p999(&db);
    let step_bound = p999 * (fps / 60.0) as f32;
    eprintln!(
        "stick characters: largest joint step locked {:.4} m, unlocked {:.4}, never stopping {:.4} \
         (source p99.9 per 1/60 s {step_bound:.4})",
        on.largest_step(30),
        off.largest_step(30),
        moving.largest_step(30)
    );
    assert!(
        lo_off < source_lowest - 0.02,
        "the stick no longer sinks the motion's feet: the test sees nothing"
    );
    // Above the floors (the right toe's is −0.15 cm): the capture's lowest is 1.8 cm lower.
    assert!(lo_on >= source_lowest + 0.015, "a toe end at {lo_on} m");
    assert!(
        lowest_foot(&on, &flat) > -0.015,
        "a foot joint through the floor"
    );
    // Planted toes (source 88.9 mm/s): a jump between two stances leaves a held foot behind,
    // and it steps after the motion's (measured with stops 45.6 mm/s by the measure,
    // 32.8 banded from the 1st percentile; never stopping 33.6 and 40.6).
    let source = source_planted_speed(&db);
    let stopping = on.planted_speed();
    assert!(
        stopping <= 0.55 * source,
        "planted toes of stick characters that stop slide {:.1} mm/s",
        stopping * 1e3
    );
    assert!(
        banded <= 0.5 * source,
        "planted toes of stick characters that stop slide {:.1} mm/s from the 1st percentile",
        banded * 1e3
    );
    let held = moving.planted_speed();
    let held_banded = moving.planted_speed_above_quantile(0.01);
    eprintln!(
        "stick characters that never stop: planted toe speed {:.1} mm/s ({:.2}x the source's), \
         banded from the 1st percentile {:.1}; lowest toe end {:.3} m",
        held * 1e3,
        held / source,
        held_banded * 1e3,
        toe_lowest(&moving),
    );
    assert!(held <= 0.45 * source, "planted toes slide under a stick");
    assert!(
        held_banded <= 0.5 * source,
        "planted toes slide under a stick, banded from the 1st percentile"
    );
    assert!(toe_lowest(&moving) >= source_lowest + 0.015);
}

/// Characters on a player's stick (as above, with stops) on the 15° slope and the 15 cm steps:
/// during stance (the table's contacts) the planted foot's lowest point (ankle, ball, toe end)
/// above the surface under it, no foot joint deep in the ground, knees never past straight,
/// legs their length. Measured 2026-12-25 (before toes were kept above their floors, e11fc2f):
/// slope lowest −0.37 cm (−4.1), p50 4.5 cm, p95 10.6 (10.5); any foot joint at least −0.37
/// cm (−4.1), over 11,409 foot-frames. On the steps, since a foot off its hold lifts before
/// it crosses higher ground (`synthesis::foot_way`): lowest −0.48 cm (−7.1 before, feet
/// stepping or released at a riser's foot going straight into it), p95 14.2; any foot joint
/// at least −4.2 cm (−7.6; what is left is a held foot its leg cannot reach, pulled across an
/// edge). Issue 28's "never 3 cm below" holds on both.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn under_a_stick_feet_stand_on_a_slope_and_on_steps_cmu_16() {
    let assets = cmu_assets("feet stick ground");
    // The lowest the stance and any foot joint may go (m below the surface).
    for ((name, ground, height), (stance_low, deepest)) in uneven_grounds()
        .into_iter()
        .zip([(0.01, 0.01), (0.01, 0.045)])
    {
        let r = run_stick(
            &assets,
            "16",
            8,
            1200,
            FootLock::default(),
            true,
            Some(ground),
        );
        let on = |x: f32, _: f32| height(x);
        let stance = stance_heights(&r, &on);
        let q = |p: f64| stance[((stance.len() - 1) as f64 * p) as usize];
        let lowest = lowest_foot(&r, &on);
        let bends = knee_bends(&r);
        eprintln!(
            "stick on {name}: stance lowest point min {:.4} p5 {:.4} p50 {:.4} p95 {:.4} over {} \
             foot-frames; any foot joint at least {lowest:.4}; largest step {:.4} m; bones \
             {:.1e}; knee min {:.3}",
            stance[0],
            q(0.05),
            q(0.5),
            q(0.95),
            stance.len(),
            r.largest_step(30),
            leg_length_error(&r),
            min_of(&bends),
        );
        assert!(
            stance[0] > -stance_low,
            "{name}: a planted foot {} m under",
            -stance[0]
        );
        assert!(
            lowest > -deepest,
            "{name}: a foot joint {} m under",
            -lowest
        );
        assert!(min_of(&bends) >= -1e-3, "{name}: a knee bent past straight");
        assert!(leg_length_error(&r) <= 1e-5);
    }
}
