//! The Bevy runtime, headless: database folder → graph built off the main thread → characters
//! driven every frame through their joint entities.

mod common;

use bevy::ecs::schedule::{LogLevel, ScheduleBuildSettings};
use bevy::prelude::*;
use bevy_motion_graph::prelude::*;
use common::app::wait_ready;
use std::path::Path;

fn app(assets: &Path) -> App {
    app_with(assets, MotionGraphPlugin::default())
}

fn app_with(assets: &Path, plugin: MotionGraphPlugin) -> App {
    common::app::headless_app(assets, plugin)
}

fn sample_app() -> App {
    app(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"))
}

fn joints_of(app: &App, c: Entity) -> Vec<Entity> {
    app.world()
        .get::<CharacterMotion>(c)
        .unwrap()
        .joints()
        .to_vec()
}

fn world_positions(app: &App, c: Entity) -> Vec<Vec3> {
    joints_of(app, c)
        .iter()
        .map(|&j| app.world().get::<GlobalTransform>(j).unwrap().translation())
        .collect()
}

/// A copy of the bundled sample in `root/name`.
fn copy_sample(root: &Path, name: &str) -> std::path::PathBuf {
    let dir = root.join(name);
    std::fs::create_dir(&dir).unwrap();
    for e in std::fs::read_dir(common::sample_dir()).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    dir
}

fn spawn_sample_database(app: &mut App) -> Entity {
    app.world_mut()
        .spawn(MotionDatabase::new("sample", "mocap/sample"))
        .id()
}

/// Transitions and arrivals seen so far.
#[derive(Resource, Default)]
struct Counted(usize, usize);

fn count(
    mut t: MessageReader<TransitionTaken>,
    mut a: MessageReader<CharacterArrived>,
    mut n: ResMut<Counted>,
) {
    n.0 += t.read().count();
    n.1 += a.read().count();
}

#[test]
fn sample_folder_to_graph_to_characters_for_100000_frames() {
    let mut app = sample_app();
    app.init_resource::<Counted>().add_systems(Last, count);
    let db = spawn_sample_database(&mut app);
    let status = wait_ready(&mut app, db);
    let GraphStatus::Ready { nodes, .. } = status else {
        panic!("{status:?}");
    };
    assert!(nodes > 100);
    let seeds = [1u64, 1, 2];
    // All start at the origin, so the two seeded alike must match exactly.
    let chars: Vec<Entity> = seeds
        .iter()
        .map(|&s| {
            app.world_mut()
                .spawn(MotionCharacter::new("sample").with_seed(s))
                .id()
        })
        .collect();
    app.update();
    // One entity per joint, named after the bones, parented as in the hierarchy.
    let graphs = app.world().resource::<MotionGraphs>();
    let sk = graphs.get("sample").unwrap().database.skeleton.clone();
    let joints = joints_of(&app, chars[0]);
    assert_eq!(joints.len(), sk.joint_count());
    for (j, &e) in joints.iter().enumerate() {
        assert_eq!(
            app.world().get::<Name>(e).unwrap().as_str(),
            sk.joint_name(j)
        );
        let parent = app.world().get::<ChildOf>(e).unwrap().parent();
        let want = sk.joint_parent(j).map_or(chars[0], |p| joints[p]);
        assert_eq!(parent, want, "joint {}", sk.joint_name(j));
    }
    let start = world_positions(&app, chars[0]);
    let mut diverged = false;
    for frame in 0..100_000 {
        app.update();
        if frame % 5_000 == 0 || frame == 99_999 {
            let a = world_positions(&app, chars[0]);
            let b = world_positions(&app, chars[1]);
            let c = world_positions(&app, chars[2]);
            assert!(a.iter().chain(&c).all(|p| p.is_finite()), "frame {frame}");
            assert_eq!(a, b, "the same seed reproduces the motion (frame {frame})");
            diverged |= a != c;
        }
    }
    assert!(diverged, "different seeds diverge");
    let end = world_positions(&app, chars[0]);
    assert!((end[0] - start[0]).length() > 5.0, "the character moved");
    let counted = app.world().resource::<Counted>();
    // 100,000 frames at 60 Hz are ~28 minutes: hundreds of transitions for three characters.
    assert!(counted.0 > 300, "{} transitions", counted.0);
    let m = app.world().get::<CharacterMotion>(chars[2]).unwrap();
    assert!(m.recent_transitions().count() > 0);
    assert!(
        (m.clock() - 100_001.0 * 2.0).abs() < 10.0,
        "clock {}",
        m.clock()
    );
}

#[test]
fn steering_reaches_a_target_and_paths_are_followed() {
    let mut app = sample_app();
    app.init_resource::<Counted>().add_systems(Last, count);
    let db = spawn_sample_database(&mut app);
    wait_ready(&mut app, db);
    let c = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(4),
            SteerTarget(Vec3::new(6.0, 0.0, 6.0)),
        ))
        .id();
    let mut arrived_at = None;
    for frame in 0..60 * 60 {
        app.update();
        if app.world().resource::<Counted>().1 > 0 {
            arrived_at = Some(frame);
            break;
        }
    }
    let frame = arrived_at.expect("never arrived");
    let p = app.world().get::<Transform>(c).unwrap().translation;
    assert!(
        (p - Vec3::new(6.0, 0.0, 6.0)).length() < 1.0,
        "arrived at {p}"
    );
    assert!(
        app.world().get::<SteerTarget>(c).is_none(),
        "target removed on arrival"
    );
    eprintln!("steering: arrived after {:.1} s", frame as f64 / 60.0);
    // A path: the character ends near its end.
    app.world_mut().entity_mut(c).insert(FollowPath(vec![
        p,
        p + Vec3::new(0.0, 0.0, 5.0),
        p + Vec3::new(-5.0, 0.0, 5.0),
    ]));
    for _ in 0..60 * 60 {
        app.update();
        if app.world().get::<FollowPath>(c).is_none() {
            break;
        }
    }
    assert!(
        app.world().get::<FollowPath>(c).is_none(),
        "path never finished: at {} for {}",
        app.world().get::<Transform>(c).unwrap().translation,
        p
    );
    let q = app.world().get::<Transform>(c).unwrap().translation;
    assert!(
        (q - (p + Vec3::new(-5.0, 0.0, 5.0))).length() < 1.0,
        "ended at {q}"
    );
    // Paused characters hold still.
    app.world_mut().entity_mut(c).insert(Paused);
    app.update();
    let held = world_positions(&app, c);
    for _ in 0..30 {
        app.update();
    }
    assert_eq!(held, world_positions(&app, c));
}

#[test]
fn a_malformed_clip_is_reported_and_the_graph_built_from_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = copy_sample(tmp.path(), "db");
    let good = std::fs::read_to_string(dir.join("sample_walk_01.amc")).unwrap();
    let broken: String = good
        .lines()
        .take(40)
        .collect::<Vec<_>>()
        .join("\n")
        .replace("root ", "root x ");
    std::fs::write(dir.join("sample_broken.amc"), broken).unwrap();
    let mut app = app(tmp.path());
    let db = app.world_mut().spawn(MotionDatabase::new("db", "db")).id();
    let status = wait_ready(&mut app, db);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let g = app
        .world()
        .resource::<MotionGraphs>()
        .get("db")
        .unwrap()
        .clone();
    assert_eq!(g.database.clips.len(), 10);
    assert_eq!(g.skipped.len(), 1, "{:?}", g.skipped);
    assert!(
        g.skipped[0].contains("sample_broken.amc"),
        "{}",
        g.skipped[0]
    );
    // A rebuild (as on a file change) publishes a new generation; characters carry on.
    let c = app
        .world_mut()
        .spawn(MotionCharacter::new("db").with_seed(3))
        .id();
    for _ in 0..30 {
        app.update();
    }
    app.world_mut()
        .get_mut::<MotionDatabase>(db)
        .unwrap()
        .params
        .window = 30;
    wait_ready(&mut app, db);
    app.update();
    app.update();
    let m = app.world().get::<CharacterMotion>(c).unwrap();
    assert_eq!(m.graph().generation, 2);
    assert_eq!(m.graph().graph.params.window, 30);
    assert!(world_positions(&app, c).iter().all(|p| p.is_finite()));
}

#[test]
fn a_folder_without_clips_fails_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("empty")).unwrap();
    let mut app = app(tmp.path());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("e", "empty"))
        .id();
    let status = wait_ready(&mut app, db);
    let GraphStatus::Failed(error) = status else {
        panic!("{status:?}");
    };
    assert_eq!(
        error,
        BuildError::NoClips {
            folder: "empty".into()
        }
    );
    assert!(
        error
            .to_string()
            .contains("no .amc, .bvh, .glb or .gltf clips"),
        "{error}"
    );
}

#[test]
fn the_plugins_systems_have_no_schedule_ambiguities() {
    let mut app = sample_app();
    let strict = |s: &mut Schedule| {
        s.set_build_settings(ScheduleBuildSettings {
            ambiguity_detection: LogLevel::Error,
            ..Default::default()
        });
    };
    app.edit_schedule(Update, strict);
    app.edit_schedule(PostUpdate, strict);
    let db = spawn_sample_database(&mut app);
    app.world_mut().spawn(MotionCharacter::new("sample"));
    // Building the schedules with ambiguity detection at `Error` panics on any ambiguity.
    wait_ready(&mut app, db);
    for _ in 0..10 {
        app.update();
    }
}

#[test]
fn two_databases_at_once_one_from_a_prebuilt_graph() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = copy_sample(tmp.path(), "walks");
    // A prebuilt graph with a marker, to see that it is the one used.
    let db = bevy_motion_graph::database::Database::load_dir(&dir, None, 120.0).unwrap();
    let params = bevy_motion_graph::graph::GraphParams::default();
    let mut g = bevy_motion_graph::graph::build_graph(&db, &params).unwrap();
    g.report.pairs_compared = 424242;
    g.save(tmp.path().join("walks.mgraph")).unwrap();
    // The same clips under another name, built in the app.
    copy_sample(tmp.path(), "other");
    let mut app = app(tmp.path());
    let mut pre = MotionDatabase::new("pre", "walks");
    pre.prebuilt = Some("walks.mgraph".into());
    let a = app.world_mut().spawn(pre).id();
    let b = app
        .world_mut()
        .spawn(MotionDatabase::new("built", "other"))
        .id();
    wait_ready(&mut app, a);
    wait_ready(&mut app, b);
    let graphs = app.world().resource::<MotionGraphs>();
    assert_eq!(
        graphs.get("pre").unwrap().graph.report.pairs_compared,
        424242
    );
    assert_ne!(
        graphs.get("built").unwrap().graph.report.pairs_compared,
        424242
    );
    let c1 = app
        .world_mut()
        .spawn(MotionCharacter::new("pre").with_seed(1))
        .id();
    let c2 = app
        .world_mut()
        .spawn(MotionCharacter::new("built").with_seed(1))
        .id();
    for _ in 0..200 {
        app.update();
    }
    for c in [c1, c2] {
        assert!(world_positions(&app, c).iter().all(|p| p.is_finite()));
    }
    assert_eq!(
        app.world().get::<CharacterMotion>(c1).unwrap().graph().name,
        "pre"
    );
    assert_eq!(
        app.world().get::<CharacterMotion>(c2).unwrap().graph().name,
        "built"
    );
}

/// A graph `mograph build --db walks --db jogs --out both.mgraph` writes (the same call:
/// `Database::load_subjects`) is the runtime's for a `MotionDatabase` of the same two folders:
/// the same skeleton, the same clip order (folder by folder, then by name: here not the
/// clips' name order, the jogs sorting first), so the same content hash and no rebuild.
#[test]
fn a_graph_built_by_the_cli_for_two_folders_is_the_runtimes() {
    let tmp = tempfile::tempdir().unwrap();
    let sample = common::sample_dir();
    for (folder, starts) in [
        (
            "walks",
            ["sample_walk", "sample_turn", "sample_veer"].as_slice(),
        ),
        ("jogs", ["sample_jog"].as_slice()),
    ] {
        let dir = tmp.path().join(folder);
        std::fs::create_dir(&dir).unwrap();
        for e in std::fs::read_dir(&sample).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.ends_with(".asf") || starts.iter().any(|s| name.starts_with(s)) {
                std::fs::copy(&p, dir.join(&name)).unwrap();
            }
        }
    }
    let dirs = [tmp.path().join("walks"), tmp.path().join("jogs")];
    let db = bevy_motion_graph::database::Database::load_subjects(&dirs, None, 120.0).unwrap();
    let names: Vec<&str> = db.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.first(), Some(&"sample_turn_left_01"), "{names:?}");
    assert_eq!(names.last(), Some(&"sample_jog_to_walk_01"), "{names:?}");
    let mut g = bevy_motion_graph::graph::build_graph(
        &db,
        &bevy_motion_graph::graph::GraphParams::default(),
    )
    .unwrap();
    g.report.pairs_compared = 424242;
    g.save(tmp.path().join("both.mgraph")).unwrap();
    let mut app = app(tmp.path());
    let mut both = MotionDatabase::new("both", "walks").and_folder("jogs");
    both.prebuilt = Some("both.mgraph".into());
    let e = app.world_mut().spawn(both).id();
    wait_ready(&mut app, e);
    let graphs = app.world().resource::<MotionGraphs>();
    let ready = graphs.get("both").unwrap();
    assert_eq!(ready.database.content_hash(), db.content_hash());
    assert_eq!(ready.graph.report.pairs_compared, 424242);
}

/// A folder with the 4-joint test skeleton (`tests/fixtures/tiny.asf`) and two clips of
/// periodic motion, enough for a graph.
fn tiny_database(root: &Path, name: &str) -> std::path::PathBuf {
    let dir = root.join(name);
    std::fs::create_dir(&dir).unwrap();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    // The loader finds a clip's skeleton by its name before the last `_`.
    std::fs::copy(fixtures.join("tiny.asf"), dir.join("wave.asf")).unwrap();
    let tau = std::f64::consts::TAU;
    for c in 0..2 {
        let phase = c as f64;
        let mut text = String::from("#!OML:ASF tiny.asf\n:FULLY-SPECIFIED\n:DEGREES\n");
        for f in 1..=1800 {
            let t = f as f64 / 120.0;
            // Root order RY TX TY TZ RX RZ; arm rx; hand rz rx ry.
            text += &format!(
                "{f}\nroot {} {} {} {} 0 0\narm {}\nhand {} {} {}\n",
                20.0 * (tau * t / 7.0 + phase).sin(),
                30.0 * t,
                30.0 + 2.0 * (tau * t * 2.0).sin(),
                5.0 * (tau * t / 3.0 + phase).sin(),
                40.0 * (tau * t * (1.0 + 0.1 * phase)).sin(),
                20.0 * (tau * t * 0.7).sin(),
                10.0 * (tau * t * 1.3 + phase).cos(),
                5.0 * (tau * t * 0.5).sin(),
            );
        }
        std::fs::write(dir.join(format!("wave_{c}.amc")), text).unwrap();
    }
    dir
}

/// A character switched between databases of different skeletons (31 joints and 4) is bound
/// afresh each time: its joints are the new skeleton's, its pose finite. Both databases are at
/// generation 1, which the binding once took for "nothing changed"; with other generations it
/// kept the old joints and buffers and indexed them by the new skeleton.
#[test]
fn a_character_switches_between_databases_of_different_skeletons() {
    let tmp = tempfile::tempdir().unwrap();
    copy_sample(tmp.path(), "walks");
    tiny_database(tmp.path(), "tiny");
    let mut app = app(tmp.path());
    let a = app
        .world_mut()
        .spawn(MotionDatabase::new("walks", "walks"))
        .id();
    let b = app
        .world_mut()
        .spawn(MotionDatabase::new("tiny", "tiny"))
        .id();
    for db in [a, b] {
        let status = wait_ready(&mut app, db);
        assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    }
    let c = app
        .world_mut()
        .spawn(MotionCharacter::new("walks").with_seed(3))
        .id();
    let names = |app: &App, c: Entity| -> Vec<String> {
        joints_of(app, c)
            .iter()
            .map(|&j| app.world().get::<Name>(j).unwrap().as_str().to_string())
            .collect()
    };
    let mut seen_joints = Vec::new();
    for (database, joints) in [("walks", 31), ("tiny", 4), ("walks", 31)] {
        app.world_mut()
            .get_mut::<MotionCharacter>(c)
            .unwrap()
            .database = database.into();
        for _ in 0..120 {
            app.update();
        }
        let m = app.world().get::<CharacterMotion>(c).unwrap();
        assert_eq!(m.graph().name, database);
        let skeleton = &m.graph().database.skeleton;
        let want: Vec<String> = (0..skeleton.joint_count())
            .map(|j| skeleton.joint_name(j).to_string())
            .collect();
        assert_eq!(want.len(), joints);
        assert_eq!(names(&app, c), want, "joints after switching to {database}");
        let positions = world_positions(&app, c);
        assert!(positions.iter().all(|p| p.is_finite()), "{positions:?}");
        // Every joint entity carries its index in the new skeleton.
        for (i, &j) in joints_of(&app, c).iter().enumerate() {
            let joint = app.world().get::<Joint>(j).unwrap();
            assert_eq!((joint.character, joint.index as usize), (c, i));
        }
        seen_joints.push(joints_of(&app, c));
    }
    // What the tiny skeleton did not name again was despawned, not left behind.
    let live_joints = app
        .world_mut()
        .query::<&Joint>()
        .iter(app.world())
        .filter(|j| j.character == c)
        .count();
    assert_eq!(live_joints, 31);
    let stale = seen_joints[0]
        .iter()
        .filter(|e| !seen_joints[2].contains(e) && app.world().get_entity(**e).is_ok())
        .count();
    assert_eq!(stale, 0, "joints of the first binding left in the world");
}

/// A graph rebuilt under a character (new parameters) does not make it jump: it goes on from
/// the clip frame it was playing, where it was. The largest joint step at the switch is held to
/// the source's 99.9th-percentile step over the same time (two capture frames per 60 Hz
/// update); before, the character restarted at a random node.
#[test]
fn a_rebuilt_graph_carries_characters_on_without_a_jump() {
    let mut app = sample_app();
    let db = spawn_sample_database(&mut app);
    wait_ready(&mut app, db);
    let characters: Vec<Entity> = (0..6)
        .map(|i| {
            app.world_mut()
                .spawn(MotionCharacter::new("sample").with_seed(40 + i))
                .id()
        })
        .collect();
    for _ in 0..90 {
        app.update();
    }
    let generation = |app: &App, c: Entity| {
        app.world()
            .get::<CharacterMotion>(c)
            .unwrap()
            .graph()
            .generation
    };
    let before = generation(&app, characters[0]);
    app.world_mut()
        .get_mut::<MotionDatabase>(db)
        .unwrap()
        .params
        .threshold = bevy_motion_graph::graph::Threshold::Quantile(0.03);
    let mut last: Vec<Vec<Vec3>> = characters
        .iter()
        .map(|&c| world_positions(&app, c))
        .collect();
    let mut switch_steps = Vec::new();
    // Each character's largest step over the last 30 updates before the switch.
    let mut recent: Vec<std::collections::VecDeque<f32>> = vec![Default::default(); 6];
    let mut recent_max = Vec::new();
    let mut steps = 0;
    while switch_steps.len() < characters.len() {
        app.update();
        steps += 1;
        assert!(steps < 20_000, "the graph was never rebuilt");
        for (i, &c) in characters.iter().enumerate() {
            let now = world_positions(&app, c);
            let step = now
                .iter()
                .zip(&last[i])
                .map(|(a, b)| a.distance(*b))
                .fold(0.0f32, f32::max);
            if generation(&app, c) != before && switch_steps.len() == i {
                switch_steps.push(step);
                recent_max.push(recent[i].iter().copied().fold(0.0f32, f32::max));
            }
            recent[i].push_back(step);
            if recent[i].len() > 30 {
                recent[i].pop_front();
            }
            last[i] = now;
        }
    }
    // The source: the largest joint move over two capture frames, p99.9 over every clip.
    let graphs = app.world().resource::<MotionGraphs>();
    let ready = graphs.get("sample").unwrap();
    let sk = &ready.database.skeleton;
    let mut source = Vec::new();
    let mut fk = [
        bevy_motion_graph::skeleton::JointTransforms::default(),
        bevy_motion_graph::skeleton::JointTransforms::default(),
    ];
    for clip in &ready.database.clips {
        for f in 0..clip.frame_count().saturating_sub(2) {
            bevy_motion_graph::skeleton::forward_kinematics(sk, &clip.pose(f), &mut fk[0]);
            bevy_motion_graph::skeleton::forward_kinematics(sk, &clip.pose(f + 2), &mut fk[1]);
            let step = fk[0]
                .positions
                .iter()
                .zip(&fk[1].positions)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0f32, f32::max);
            source.push(step);
        }
    }
    source.sort_by(f32::total_cmp);
    let p999 = source[source.len() * 999 / 1000];
    eprintln!(
        "steps at the switch {switch_steps:?}; source p99.9 {p999}; largest of each character's 30 steps before {recent_max:?}"
    );
    // A step at a random moment exceeds the source's p99.9 one time in a thousand; one that
    // does is still no jump when the character was moving as fast just before.
    for (i, s) in switch_steps.iter().enumerate() {
        assert!(
            *s <= p999 || *s <= recent_max[i],
            "character {i} jumped {s} m at the rebuild (source p99.9 {p999}, its own recent steps up to {})",
            recent_max[i]
        );
    }
}

/// When the clip a character plays changed in the rebuilt database (here: the folder swapped
/// for a copy whose clips are moved 3 m along x, the same database name and skeleton), it goes
/// on from the frame nearest the pose it shows and fades into it: no joint steps further at the
/// switch than the source's p99.9 step (or its own steps just before) plus the fade's share.
#[test]
fn a_rebuild_over_changed_clips_fades_into_the_nearest_frame() {
    let tmp = tempfile::tempdir().unwrap();
    copy_sample(tmp.path(), "walks");
    let moved = copy_sample(tmp.path(), "moved");
    for e in std::fs::read_dir(&moved).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "amc") {
            let text = std::fs::read_to_string(&p).unwrap();
            let shifted: String = text
                .lines()
                .map(|l| match l.strip_prefix("root ") {
                    Some(rest) => {
                        let mut v: Vec<f64> = rest
                            .split_whitespace()
                            .map(|t| t.parse().unwrap())
                            .collect();
                        v[0] += 3.0 / 0.056444;
                        let v: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                        format!("root {}\n", v.join(" "))
                    }
                    None => format!("{l}\n"),
                })
                .collect();
            std::fs::write(&p, shifted).unwrap();
        }
    }
    let mut app = app(tmp.path());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("walks", "walks"))
        .id();
    wait_ready(&mut app, db);
    let characters: Vec<Entity> = (0..6)
        .map(|i| {
            app.world_mut()
                .spawn(MotionCharacter::new("walks").with_seed(70 + i))
                .id()
        })
        .collect();
    for _ in 0..90 {
        app.update();
    }
    let generation = |app: &App, c: Entity| {
        app.world()
            .get::<CharacterMotion>(c)
            .unwrap()
            .graph()
            .generation
    };
    let before = generation(&app, characters[0]);
    app.world_mut()
        .get_mut::<MotionDatabase>(db)
        .unwrap()
        .folder = "moved".into();
    let mut last: Vec<Vec<Vec3>> = characters
        .iter()
        .map(|&c| world_positions(&app, c))
        .collect();
    let mut recent: Vec<std::collections::VecDeque<f32>> = vec![Default::default(); 6];
    let mut at_switch = Vec::new();
    let mut steps = 0;
    while at_switch.len() < characters.len() {
        app.update();
        steps += 1;
        assert!(steps < 20_000, "the graph was never rebuilt");
        for (i, &c) in characters.iter().enumerate() {
            let now = world_positions(&app, c);
            let step = now
                .iter()
                .zip(&last[i])
                .map(|(a, b)| a.distance(*b))
                .fold(0.0f32, f32::max);
            if generation(&app, c) != before && at_switch.len() == i {
                let own = recent[i].iter().copied().fold(0.0f32, f32::max);
                at_switch.push((step, own));
            }
            recent[i].push_back(step);
            if recent[i].len() > 30 {
                recent[i].pop_front();
            }
            last[i] = now;
        }
    }
    eprintln!("steps at the switch (and the largest of the 30 before): {at_switch:?}");
    for (i, (step, own)) in at_switch.iter().enumerate() {
        // Fading over the blend window, the first frame moves the pose a small share of
        // the way; the 0.43-0.96 m jumps of a restart are far beyond this.
        assert!(
            *step <= 0.25f32.max(*own * 1.5),
            "character {i} jumped {step} m (its own steps before: up to {own})"
        );
    }
}

#[test]
fn bad_control_input_is_dropped_and_the_character_walks_on() {
    let mut app = sample_app();
    let db = spawn_sample_database(&mut app);
    wait_ready(&mut app, db);
    let c = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(9),
            SteerTarget(Vec3::new(f32::NAN, 0.0, 1.0)),
        ))
        .id();
    let lost = app
        .world_mut()
        .spawn(MotionCharacter::new("no such graph"))
        .id();
    for _ in 0..10 {
        app.update();
    }
    assert!(
        app.world().get::<SteerTarget>(c).is_none(),
        "a NaN target is removed"
    );
    app.world_mut()
        .entity_mut(c)
        .insert(FollowPath(vec![Vec3::ONE]));
    for _ in 0..10 {
        app.update();
    }
    assert!(
        app.world().get::<FollowPath>(c).is_none(),
        "a one-point path is removed"
    );
    let before = world_positions(&app, c);
    for _ in 0..60 {
        app.update();
    }
    let after = world_positions(&app, c);
    assert!(after.iter().all(|p| p.is_finite()));
    assert_ne!(before, after, "it walks on at random");
    // A character naming no database is left unbound (and warned about), not a panic.
    assert!(app.world().get::<CharacterMotion>(lost).is_none());
}

/// The controls' precedence, as the components' docs and the README state it: `MovementInput`,
/// then `FollowPath`, `SteerTarget`, `SteerHeading`, else a random walk; `DesiredSpeed` sets the
/// pace beside any of them. Removing the winner hands the decision to the next.
#[test]
fn the_controls_decide_in_their_documented_order() {
    use bevy_motion_graph::synthesis::Control;
    let mut app = sample_app();
    let db = spawn_sample_database(&mut app);
    wait_ready(&mut app, db);
    let path = FollowPath(vec![Vec3::ZERO, Vec3::new(0.0, 0.0, 5.0)]);
    let target = SteerTarget(Vec3::new(3.0, 0.0, 4.0));
    let heading = SteerHeading(1.0);
    let stick = MovementInput::new(Vec3::X, 1.3);
    let character = MotionCharacter::new("sample").with_seed(3);
    let all = app
        .world_mut()
        .spawn((
            character.clone(),
            stick,
            path.clone(),
            target,
            heading,
            DesiredSpeed(2.0),
        ))
        .id();
    let three = app
        .world_mut()
        .spawn((character.clone(), path, target, heading, DesiredSpeed(0.5)))
        .id();
    let two = app
        .world_mut()
        .spawn((character.clone(), target, heading))
        .id();
    let one = app.world_mut().spawn((character.clone(), heading)).id();
    let none = app.world_mut().spawn(character).id();
    for _ in 0..5 {
        app.update();
    }
    let controller = |app: &App, e: Entity| {
        let m = app.world().get::<CharacterMotion>(e).unwrap();
        (m.controller().control.clone(), m.controller().speed)
    };
    // The stick decides its own pace (1.3 m/s) over DesiredSpeed's, along +X.
    let (c, v) = controller(&app, all);
    assert!(
        matches!(c, Control::Stick(h) if (h - std::f64::consts::FRAC_PI_2).abs() < 1e-6),
        "{c:?}"
    );
    assert!((v.unwrap() - 1.3).abs() < 1e-6, "{v:?}");
    let (c, v) = controller(&app, three);
    assert!(matches!(c, Control::Path(_)), "{c:?}");
    assert_eq!(v, Some(0.5));
    let (c, v) = controller(&app, two);
    assert_eq!(c, Control::Toward([3.0, 4.0]));
    assert_eq!(v, None);
    assert_eq!(controller(&app, one).0, Control::Heading(1.0));
    assert_eq!(controller(&app, none).0, Control::Random);
    // Taking the winner away hands the decision to the next one down.
    app.world_mut().entity_mut(all).remove::<MovementInput>();
    app.world_mut().entity_mut(three).remove::<FollowPath>();
    app.world_mut().entity_mut(two).remove::<SteerTarget>();
    for _ in 0..3 {
        app.update();
    }
    let (c, v) = controller(&app, all);
    assert!(matches!(c, Control::Path(_)), "{c:?}");
    assert_eq!(v, Some(2.0));
    assert_eq!(controller(&app, three).0, Control::Toward([3.0, 4.0]));
    assert_eq!(controller(&app, two).0, Control::Heading(1.0));
}

#[derive(Component)]
struct Platform;

/// Marks a joint that a game system turns after the pose is applied (as IK or a look-at would).
#[derive(Component)]
struct LookAt;

fn turn_joint(mut q: Query<&mut Transform, With<LookAt>>) {
    for mut t in &mut q {
        t.rotation = Quat::from_rotation_x(0.4);
    }
}

fn move_platform(mut q: Query<&mut Transform, With<Platform>>) {
    for mut t in &mut q {
        t.translation.x += 0.01;
        t.rotate_y(0.003);
    }
}

/// Characters at the top level (one with props under a joint, spawned after it was bound; one
/// with a prop beside its joints), under a moving and under a still parent (its head turned by
/// a game system after the pose is written), and (with `rider`) one inside another's
/// hierarchy: every `GlobalTransform` after `frames` frames, by entity.
fn scene(
    change_ticks: bool,
    rider: bool,
    frames: usize,
) -> (App, Vec<(Entity, GlobalTransform)>, Entity) {
    let mut app = app_with(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"),
        MotionGraphPlugin {
            transform_writes: if change_ticks {
                TransformWrites::Propagate
            } else {
                TransformWrites::Direct
            },
            ..Default::default()
        },
    );
    app.add_systems(Update, move_platform).add_systems(
        PostUpdate,
        turn_joint
            .after(MotionGraphSystems::Write)
            .before(bevy::transform::TransformSystems::Propagate),
    );
    let db = spawn_sample_database(&mut app);
    wait_ready(&mut app, db);
    let w = app.world_mut();
    let a = w
        .spawn((
            MotionCharacter::new("sample").with_seed(5),
            Transform::from_xyz(1.0, 0.0, 2.0),
        ))
        .id();
    let platform = w.spawn((Platform, Transform::from_xyz(4.0, 0.5, 0.0))).id();
    w.spawn((
        MotionCharacter::new("sample").with_seed(6),
        Transform::from_xyz(0.5, 0.0, 0.0),
        ChildOf(platform),
    ));
    let holder = w
        .spawn(Transform::from_xyz(0.0, 0.0, -3.0).with_scale(Vec3::splat(1.5)))
        .id();
    let c = w
        .spawn((
            MotionCharacter::new("sample").with_seed(7),
            Transform::default(),
            ChildOf(holder),
        ))
        .id();
    app.update();
    let joints = joints_of(&app, a);
    let sk = app
        .world()
        .resource::<MotionGraphs>()
        .get("sample")
        .unwrap()
        .database
        .skeleton
        .clone();
    let hand = joints[sk.bone_index("rhand").unwrap() + 1];
    let back = joints[sk.bone_index("lowerback").unwrap() + 1];
    // The third character's head is turned by a game system after the pose is written.
    let head = joints_of(&app, c)[sk.bone_index("head").unwrap() + 1];
    let w = app.world_mut();
    w.entity_mut(head).insert(LookAt);
    let prop = w
        .spawn((Transform::from_xyz(0.0, 0.1, 0.0), ChildOf(hand)))
        .id();
    w.spawn((Transform::from_xyz(0.05, 0.0, 0.0), ChildOf(prop)));
    // A fourth character with something beside its joints (the first has one under a joint).
    let d = w
        .spawn((
            MotionCharacter::new("sample").with_seed(9),
            Transform::from_xyz(-2.0, 0.0, 1.0),
        ))
        .id();
    w.spawn((Transform::from_xyz(0.0, 2.0, 0.0), ChildOf(d)));
    if rider {
        // A rider on the first character's lower back.
        w.spawn((
            MotionCharacter::new("sample").with_seed(8),
            Transform::from_xyz(0.0, 0.3, 0.0),
            ChildOf(back),
        ));
    }
    for _ in 0..frames {
        app.update();
    }
    let mut all: Vec<(Entity, GlobalTransform)> = app
        .world_mut()
        .query::<(Entity, &GlobalTransform)>()
        .iter(app.world())
        .map(|(e, g)| (e, *g))
        .collect();
    all.sort_by_key(|(e, _)| *e);
    (app, all, a)
}

#[test]
fn the_runtimes_own_transform_writes_match_bevys_propagation() {
    for rider in [false, true] {
        let (_, fast, _) = scene(false, rider, 150);
        let (_, plain, _) = scene(true, rider, 150);
        assert_eq!(fast.len(), plain.len());
        // Four or five characters' worth of joints, the props and the parents.
        assert!(fast.len() > 4 * 31, "{} entities", fast.len());
        for ((e, f), (e2, p)) in fast.iter().zip(&plain) {
            assert_eq!(e, e2);
            let (f, p) = (f.affine(), p.affine());
            assert!(
                f.abs_diff_eq(p, 1e-4),
                "rider {rider}, {e}: {f:?} written by the runtime, {p:?} by Bevy's propagation"
            );
        }
    }
    let (app, _, a) = scene(false, false, 150);
    // And both are the pose's forward kinematics.
    let m = app.world().get::<CharacterMotion>(a).unwrap();
    let sk = m.graph().database.skeleton.clone();
    let mut fk = JointTransforms::default();
    let pose = app.world().get::<CharacterPose>(a).unwrap().pose();
    forward_kinematics(&sk, &pose, &mut fk);
    for (j, &e) in m.joints().iter().enumerate() {
        let g = app.world().get::<GlobalTransform>(e).unwrap();
        assert!(
            g.translation().abs_diff_eq(fk.positions[j], 1e-4),
            "{}: {} vs {}",
            sk.joint_name(j),
            g.translation(),
            fk.positions[j]
        );
    }
}

/// What a follow camera or a network sync filtering `Changed<Transform>` saw of the
/// characters, frame by frame: (frames a character moved, frames its change was seen).
#[derive(Resource, Default)]
struct SeenMoving {
    last: std::collections::HashMap<Entity, Vec3>,
    moved: usize,
    seen: usize,
    missed: usize,
}

fn watch_changed(
    changed: Query<(), (Changed<Transform>, With<MotionCharacter>)>,
    all: Query<(Entity, &Transform), With<MotionCharacter>>,
    mut s: ResMut<SeenMoving>,
) {
    for (e, t) in &all {
        let before = s.last.insert(e, t.translation);
        if before.is_some_and(|b| b != t.translation) {
            s.moved += 1;
            if changed.contains(e) {
                s.seen += 1;
            } else {
                s.missed += 1;
            }
        }
    }
}

/// Root motion is visible to other plugins: with the default `TransformWrites::Direct`, a
/// system filtering `Changed<Transform>` on the character sees it every frame it moves (the
/// joints' writes still skip Bevy's propagation; the test above compares the results).
#[test]
fn a_system_filtering_changed_transform_sees_the_character_move_every_frame() {
    for writes in [TransformWrites::Direct, TransformWrites::Propagate] {
        let mut app = app_with(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"),
            MotionGraphPlugin {
                transform_writes: writes,
                ..Default::default()
            },
        );
        app.init_resource::<SeenMoving>()
            .add_systems(Last, watch_changed);
        let db = spawn_sample_database(&mut app);
        wait_ready(&mut app, db);
        for i in 0..3 {
            app.world_mut().spawn((
                MotionCharacter::new("sample").with_seed(i),
                Transform::from_xyz(i as f32, 0.0, 0.0),
            ));
        }
        for _ in 0..200 {
            app.update();
        }
        let s = app.world().resource::<SeenMoving>();
        assert!(
            s.moved >= 3 * 190,
            "{writes:?}: the characters moved on {} frames",
            s.moved
        );
        assert_eq!(
            s.missed, 0,
            "{writes:?}: {} of {} moves unseen",
            s.missed, s.moved
        );
        assert_eq!(s.seen, s.moved);
    }
}
