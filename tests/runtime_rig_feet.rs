//! Feet on a character's own rig (issue 28): the Mixamo-style test rig (shorter legs, a longer
//! spine, turned joint frames, an armature in centimetres) driven through `CharacterRig`, its
//! planted toes measured on the rig's own toe-end entities' `GlobalTransform`s by the measure
//! `tests/runtime_feet.rs` uses on plain characters.

mod common;

use std::path::Path;

use bevy::prelude::*;
use bevy_motion_graph::database::leg_length;
use bevy_motion_graph::prelude::*;
use common::feet::{planted_travel, source_planted_speed};

/// The rig's toe ends, as `common::mixamo::spawn_rig` names them.
const TOE_ENDS: [&str; 2] = ["mixamorig:LeftToeBase_End", "mixamorig:RightToeBase_End"];

/// The rig's left hip, knee and ankle joints.
const LEFT_LEG: [&str; 3] = [
    "mixamorig:LeftUpLeg",
    "mixamorig:LeftLeg",
    "mixamorig:LeftFoot",
];

/// What a run of rig characters saw: each character's two toe-end tracks (world, per update),
/// and the rig's scale against the database (its travel per database metre).
struct RigRun {
    toes: Vec<[Vec<Vec3>; 2]>,
    scale: f32,
    /// How far (m) the first character's left thigh and shin strayed from their lengths.
    bone_error: f32,
}

impl RigRun {
    /// Planted toe speed (m/s) over every character's toe ends.
    fn planted_speed(&self) -> f64 {
        let (mut dist, mut time) = (0.0, 0.0);
        for c in &self.toes {
            for track in c {
                let (d, t) = planted_travel(track, 60.0);
                dist += d;
                time += t;
            }
        }
        dist / time
    }

    /// The lowest any toe end got (m, world y), after the first updates, and where: character,
    /// foot, update.
    fn lowest(&self) -> (f32, usize, usize, usize) {
        let mut low = (f32::INFINITY, 0, 0, 0);
        for (c, feet) in self.toes.iter().enumerate() {
            for (f, track) in feet.iter().enumerate() {
                for (u, p) in track.iter().enumerate().skip(30) {
                    if p.y < low.0 {
                        low = (p.y, c, f, u);
                    }
                }
            }
        }
        low
    }
}

/// `characters` rig characters (the first sent to a point 12 m away, the second at
/// `DesiredSpeed(3.0)`, the rest at random) on the graph of `folder` under `assets`, `updates`
/// updates at 60 Hz, feet set by `feet`.
fn rig_run(
    assets: &Path,
    folder: &str,
    characters: usize,
    updates: usize,
    feet: FootLock,
) -> RigRun {
    let (mut app, db) = common::feet::measuring_app(assets, folder, None, feet);
    let chars = common::feet::spawn_characters(&mut app, characters);
    for &c in &chars {
        app.world_mut()
            .entity_mut(c)
            .insert(CharacterRig::default());
    }
    let ends: Vec<[Entity; 2]> = chars
        .iter()
        .map(|&c| {
            common::mixamo::spawn_rig(&mut app, c);
            TOE_ENDS.map(|n| common::app::named(&mut app, c, n))
        })
        .collect();
    common::app::wait_ready(&mut app, db);
    let mut run = RigRun {
        toes: vec![[Vec::new(), Vec::new()]; characters],
        scale: 0.0,
        bone_error: 0.0,
    };
    let leg = LEFT_LEG.map(|n| common::app::named(&mut app, chars[0], n));
    let mut lengths: Option<[f32; 2]> = None;
    for _ in 0..updates {
        app.update();
        let p = leg.map(|e| app.world().get::<GlobalTransform>(e).unwrap().translation());
        let now = [(p[1] - p[0]).length(), (p[2] - p[1]).length()];
        let first = *lengths.get_or_insert(now);
        for (a, b) in first.iter().zip(now) {
            run.bone_error = run.bone_error.max((a - b).abs());
        }
        for (k, e) in ends.iter().enumerate() {
            for (t, &toe) in run.toes[k].iter_mut().zip(e) {
                let p = app
                    .world()
                    .get::<GlobalTransform>(toe)
                    .unwrap()
                    .translation();
                assert!(p.is_finite(), "a rig toe is not finite");
                t.push(p);
            }
        }
    }
    // The rig's travel per database metre: the ratio of leg lengths, as the retarget has it.
    let m = app.world().get::<CharacterMotion>(chars[0]).expect("bound");
    let rig = common::mixamo::mixamo_rig();
    run.scale = (leg_length(&rig) / leg_length(&m.graph().database.skeleton)) as f32;
    run
}

fn unlocked() -> FootLock {
    FootLock {
        enabled: false,
        ..Default::default()
    }
}

/// Runs eight rig characters on `folder` unlocked and locked and checks the locked rig's
/// planted toes slide at most `bound` times the source's (in the rig's metres), at most half
/// the unlocked rig's, its toes never 3 cm below the floor, its legs their length.
fn planted_on_the_rig(assets: &Path, folder: &str, bound: f64) {
    let db = Database::load_dir(&assets.join(folder), None, 120.0).unwrap();
    let off = rig_run(assets, folder, 8, 600, unlocked());
    let on = rig_run(assets, folder, 8, 600, FootLock::default());
    // The source's planted toes, in the rig's metres.
    let source = source_planted_speed(&db) * on.scale as f64;
    let (s_off, s_on) = (off.planted_speed(), on.planted_speed());
    let (low_off, low_on) = (off.lowest(), on.lowest());
    eprintln!(
        "{folder} on the rig (scale {:.3}): planted toe speed source {:.1} mm/s, unlocked {:.1} \
         ({:.2}×), locked {:.1} ({:.2}×); lowest toe end unlocked {:.4} m, locked {:.4} m \
         (character, foot, update {:?}); leg bones {:.1e} m",
        on.scale,
        source * 1e3,
        s_off * 1e3,
        s_off / source,
        s_on * 1e3,
        s_on / source,
        low_off.0,
        low_on.0,
        (low_on.1, low_on.2, low_on.3),
        on.bone_error,
    );
    assert!(s_on <= bound * source, "locked {s_on} vs source {source}");
    assert!(s_on <= 0.5 * s_off, "locking changed little on the rig");
    assert!(low_on.0 > -0.03, "a rig toe {} m below the floor", low_on.0);
    assert!(
        on.bone_error < 1e-4,
        "a rig leg bone changed by {} m",
        on.bone_error
    );
}

/// On the bundled sample (measured 2026-12-24, the rig's scale 0.929: source 59.7 mm/s,
/// unlocked 152.9 (2.56×), locked 17.8 (0.30×; 0.4 on 2026-12-25, feet landing where they are
/// shown; the rig's legs carried by rotations alone, not
/// solved: 36.5, 0.61×, with their hips not lowered; the plain character 0.29×)).
#[test]
fn planted_toes_hold_on_a_rig_of_other_proportions() {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    planted_on_the_rig(&assets, "mocap/sample", 0.05);
}

/// On CMU 16, as issue 28 measures plain characters (measured 2026-12-24, the rig's scale
/// 0.945: source 84.0 mm/s, unlocked 1,133.7 (13.5×: the rig's toes, shorter legs on
/// rotations carried, hover and scrape, so the measure's lowest band catches moving feet),
/// the rig's legs unsolved 515.9 (6.1×), solved 17.2 (0.20×); **0.4 (0.005×)** on 2026-12-25,
/// feet landing where they are shown).
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn planted_toes_hold_on_a_rig_of_other_proportions_cmu_16() {
    let assets = common::cmu_16("rig feet").parent().unwrap().to_path_buf();
    planted_on_the_rig(&assets, "16", 0.05);
}
