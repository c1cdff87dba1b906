//! A game character's own `.glb` as the runtime's database: `MotionDatabase::gltf` builds the
//! graph of the file's clips off the main thread (the same graph `mograph build` gives), a
//! character wears the same file's scene through `CharacterRig`, and `DesiredSpeed` paces it
//! through its own clips. A file without animations fails the database with the reader's line.

mod common;

use bevy::gltf::GltfAssetLabel;
use bevy::prelude::*;
use bevy::world_serialization::WorldAssetRoot;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::prelude::*;
use bevy_motion_graph::stats::quantile;
use bevy_motion_graph::synthesis::matching::MatchConfig;
use common::app::{headless_gltf_app, wait_ready};
use std::path::Path;

fn app() -> App {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    headless_gltf_app(&assets, MotionGraphPlugin::default())
}

/// Median ground speed (m/s) over one-second steps of `track` (60 updates a second).
fn median_speed(track: &[Vec3]) -> f32 {
    let mut v: Vec<f32> = track
        .windows(31)
        .step_by(30)
        .map(|w| (w[30] - w[0]).with_y(0.0).length() * 2.0)
        .collect();
    quantile(&mut v, 0.5).unwrap()
}

#[test]
fn a_characters_own_glb_is_its_database_and_its_body() {
    let mut app = app();
    let db = app
        .world_mut()
        .spawn(MotionDatabase::gltf(
            "hero",
            "fixtures://cmu16_character.glb",
        ))
        .id();
    let status = wait_ready(&mut app, db);
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cmu16_character.glb");
    let offline = build_graph(
        &Database::load_gltf(&[file], &Default::default()).unwrap(),
        &GraphParams::default(),
    )
    .unwrap();
    let GraphStatus::Ready { nodes, edges, .. } = status else {
        panic!("not built: {status:?}");
    };
    assert_eq!(
        (nodes, edges),
        (offline.nodes.len(), offline.edges.len()),
        "the runtime's graph is mograph's"
    );
    let scene = app
        .world()
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset("fixtures://cmu16_character.glb"));
    let hero = app
        .world_mut()
        .spawn((
            MotionCharacter::new("hero").with_seed(4),
            CharacterRig::default(),
            WorldAssetRoot(scene),
            DesiredSpeed(0.0),
        ))
        .id();
    for _ in 0..5_000 {
        if app.world().get::<CharacterMotion>(hero).is_some() {
            break;
        }
        app.update();
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let unbound = app.world().get::<RigUnbound>(hero).map(|r| r.0.clone());
    assert!(
        app.world().get::<CharacterMotion>(hero).is_some(),
        "the character's own scene never bound: {unbound:?}"
    );
    // 0, 1.4 and 3 m/s in turn, 20 s each; the median over the last 12 s of each.
    for target in [0.0f32, 1.4, 3.0] {
        app.world_mut()
            .entity_mut(hero)
            .insert(DesiredSpeed(target));
        let mut track = Vec::new();
        for _ in 0..60 * 20 {
            app.update();
            track.push(app.world().get::<Transform>(hero).unwrap().translation);
        }
        let v = median_speed(&track[60 * 8..]);
        eprintln!("runtime DesiredSpeed({target}): median {v:.2} m/s");
        if target == 0.0 {
            assert!(v < 0.3, "DesiredSpeed(0): {v} m/s");
        } else {
            assert!(
                (v - target).abs() <= 0.25 * target,
                "DesiredSpeed({target}): {v} m/s"
            );
        }
    }
}

#[test]
fn a_glb_without_animations_fails_the_database_with_the_readers_line() {
    let mut app = app();
    let db = app
        .world_mut()
        .spawn(MotionDatabase::gltf("rig", "fixtures://blender_rig.glb"))
        .id();
    match wait_ready(&mut app, db) {
        GraphStatus::Failed(e) => {
            let e = e.to_string();
            assert!(
                e.contains("blender_rig.glb") && e.contains("no animations"),
                "{e}"
            );
            assert!(!e.contains('\n'), "{e}");
        }
        s => panic!("built from a file without animations: {s:?}"),
    }
}

/// A pack with one file per clip, as `MotionDatabase::new` names a folder: the first file's
/// skin plays every file's clips (a `.gltf` with its buffer beside it among them, read
/// through the asset source), in file-name order; a file of another skin is skipped, said.
#[test]
fn a_folder_of_gltf_files_is_one_database() {
    use bevy_motion_graph::formats::gltf::{parse_gltf, write_glb_clips};
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cmu16_character.glb");
    let m = parse_gltf(&std::fs::read(&fixture).unwrap(), None, &Default::default()).unwrap();
    let mesh = bevy_motion_graph::mannequin::mannequin(&m.skeleton);
    let dir = tempfile::tempdir().unwrap();
    let pack = dir.path().join("pack");
    std::fs::create_dir(&pack).unwrap();
    for (i, clip) in m.clips.iter().enumerate() {
        let poses = clip.poses();
        let glb = write_glb_clips(&m.skeleton, &mesh, &[(&clip.name, &poses)], m.fps);
        if i == 1 {
            // As `.gltf` JSON with its buffer in a file beside it.
            let gltf = gltf::Gltf::from_slice(&glb).unwrap();
            let mut json = gltf.document.into_json();
            json.buffers[0].uri = Some(format!("{}.bin", clip.name));
            std::fs::write(pack.join(format!("{}.bin", clip.name)), gltf.blob.unwrap()).unwrap();
            let text = gltf::json::serialize::to_string(&json).unwrap();
            std::fs::write(pack.join(format!("{i}_{}.gltf", clip.name)), text).unwrap();
        } else {
            std::fs::write(pack.join(format!("{i}_{}.glb", clip.name)), glb).unwrap();
        }
    }
    // Another skin: the Blender rig without animations fails its own load, and is said.
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender_rig.glb"),
        pack.join("9_rig.glb"),
    )
    .unwrap();
    let mut app = common::app::headless_app(dir.path(), MotionGraphPlugin::default());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("pack", "pack"))
        .id();
    let status = wait_ready(&mut app, db);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let ready = app
        .world()
        .resource::<MotionGraphs>()
        .get("pack")
        .unwrap()
        .clone();
    let names: Vec<&str> = ready
        .database
        .clips
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(names, ["idle", "jog", "jump", "run", "turn_left", "walk"]);
    assert!(
        ready
            .skipped
            .iter()
            .any(|s| s.contains("9_rig.glb") && s.contains("no animations")),
        "{:?}",
        ready.skipped
    );
}

/// The reader's options reach the runtime's loader: `keep_all_joints` keeps the control rig's
/// helpers below the hips in the database's skeleton.
#[test]
fn the_readers_options_reach_the_runtime() {
    let mut app = app();
    let db = app
        .world_mut()
        .spawn(
            MotionDatabase::gltf("all", "fixtures://cmu16_character.glb").with_gltf_options(
                bevy_motion_graph::formats::gltf::GltfOptions {
                    keep_all_joints: true,
                    ..Default::default()
                },
            ),
        )
        .id();
    assert!(matches!(
        wait_ready(&mut app, db),
        GraphStatus::Ready { .. }
    ));
    let ready = app
        .world()
        .resource::<MotionGraphs>()
        .get("all")
        .unwrap()
        .clone();
    for helper in ["Foot_Roll_Cursor.L", "MCH-Spine_Twist"] {
        assert!(
            ready.database.skeleton.bone_index(helper).is_some(),
            "{helper}"
        );
    }
}

/// A graph `mograph build --db hero.glb --out hero.mgraph` writes is the runtime's for
/// `MotionDatabase::gltf` of the same file: used as it is, not rebuilt (the small clip set's
/// fitted window is the same on both sides).
#[test]
fn a_graph_the_cli_built_for_a_glb_is_the_runtimes() {
    let tmp = tempfile::tempdir().unwrap();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cmu16_character.glb");
    let hero = tmp.path().join("hero.glb");
    std::fs::copy(&fixture, &hero).unwrap();
    let graph = tmp.path().join("hero.mgraph");
    let (code, _, err) = common::cli::mograph(&[
        "build",
        "--db",
        hero.to_str().unwrap(),
        "--out",
        graph.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // Marked, to tell the file's graph from a rebuilt one.
    let mut saved = bevy_motion_graph::graph::MotionGraph::load(&graph).unwrap();
    saved.report.pairs_compared = 424242;
    saved.save(&graph).unwrap();
    let mut app = common::app::headless_app(tmp.path(), MotionGraphPlugin::default());
    let mut db = MotionDatabase::gltf("hero", "hero.glb");
    db.prebuilt = Some("hero.mgraph".into());
    let e = app.world_mut().spawn(db).id();
    let status = wait_ready(&mut app, e);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let ready = app
        .world()
        .resource::<MotionGraphs>()
        .get("hero")
        .unwrap()
        .clone();
    assert_eq!(
        ready.graph.report.pairs_compared, 424242,
        "the prebuilt graph was rebuilt"
    );
    assert_eq!(ready.graph.params, saved.params);
}

/// A third party's kind of file, its mesh Draco-compressed: the database reads its skin and
/// clips, but Bevy's glTF loader, without a Draco decoder, cannot load its scene: after ten
/// seconds with nothing under it, `RigUnbound` says so. A game then takes the `CharacterRig`
/// off (as the crowd example does, `examples/crowd_character/`), and the character moves on the
/// database's own skeleton, its joints spawned by the plugin.
#[test]
fn a_glb_whose_scene_cannot_load_still_moves_on_its_skeleton() {
    let mut app = app();
    let file = "fixtures://cmu16_draco_character.glb";
    let db = app
        .world_mut()
        .spawn(MotionDatabase::gltf("hero", file))
        .id();
    let status = wait_ready(&mut app, db);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let scene = app
        .world()
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset(file));
    let hero = app
        .world_mut()
        .spawn((
            MotionCharacter::new("hero").with_seed(4),
            CharacterRig::default(),
            WorldAssetRoot(scene.clone()),
            DesiredSpeed(1.3),
        ))
        .id();
    let mut failed = None;
    for _ in 0..5_000 {
        app.update();
        if let bevy::asset::LoadState::Failed(e) =
            app.world().resource::<AssetServer>().load_state(&scene)
        {
            failed = Some(e.to_string());
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let failed = failed.expect("Bevy's loader loaded a Draco scene");
    eprintln!("the scene: {failed}");
    // Ten seconds with nothing under its rig, and the character says so.
    for _ in 0..620 {
        app.update();
    }
    assert!(app.world().get::<CharacterMotion>(hero).is_none());
    let why = app.world().get::<RigUnbound>(hero).map(|r| r.0.clone());
    eprintln!("RigUnbound: {why:?}");
    assert!(
        why.as_ref().is_some_and(|w| w.contains("has not spawned")),
        "{why:?}"
    );
    app.world_mut()
        .entity_mut(hero)
        .remove::<(CharacterRig, WorldAssetRoot)>();
    let mut track = Vec::new();
    for _ in 0..60 * 10 {
        app.update();
        track.push(app.world().get::<Transform>(hero).unwrap().translation);
    }
    let motion = app.world().get::<CharacterMotion>(hero).expect("bound");
    assert_eq!(motion.joints().len(), 31, "the database skeleton's joints");
    assert!(
        app.world().get::<RigUnbound>(hero).is_none(),
        "bound: no reason left"
    );
    let v = median_speed(&track[60 * 4..]);
    eprintln!("DesiredSpeed(1.3) on its own skeleton: median {v:.2} m/s");
    assert!((v - 1.3).abs() <= 0.25 * 1.3, "{v} m/s");
}

/// Where `plugin`'s character on the idle, walk and run pack (`cmu16_draco_character.glb`, no
/// turning clip) is, frame by frame, sent first to the point (−6, 0, 6), 8.5 m from its start,
/// with `SteerTarget`, then along an L with `FollowPath`; the frames each took, `None` for one
/// not finished within a minute.
fn pack_steered(plugin: MotionGraphPlugin) -> (Vec<Vec3>, Option<usize>, Option<usize>, Vec3) {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut app = headless_gltf_app(&assets, plugin);
    let db = app
        .world_mut()
        .spawn(MotionDatabase::gltf(
            "pack",
            "fixtures://cmu16_draco_character.glb",
        ))
        .id();
    wait_ready(&mut app, db);
    let target = Vec3::new(-6.0, 0.0, 6.0);
    let c = app
        .world_mut()
        .spawn((
            MotionCharacter::new("pack").with_seed(4),
            SteerTarget(target),
        ))
        .id();
    let mut track = Vec::new();
    let mut run = |app: &mut App, done: &dyn Fn(&App) -> bool| {
        for frame in 0..60 * 60 {
            app.update();
            track.push(app.world().get::<Transform>(c).unwrap().translation);
            if done(app) {
                return Some(frame + 1);
            }
        }
        None
    };
    let to_target = run(&mut app, &|a| a.world().get::<SteerTarget>(c).is_none());
    let p = app.world().get::<Transform>(c).unwrap().translation;
    let corner = p + Vec3::new(0.0, 0.0, 6.0);
    let end = corner + Vec3::new(6.0, 0.0, 0.0);
    app.world_mut()
        .entity_mut(c)
        .insert(FollowPath(vec![p, corner, end]));
    let along = run(&mut app, &|a| a.world().get::<FollowPath>(c).is_none());
    (track, to_target, along, end)
}

/// A game's pack of idle, walk and run holds no turn: its character reaches a target off its
/// first line and follows an L-shaped path because the planned walk's facing is turned toward the
/// goal (the orientation adjustment, at most 3 rad/s). Without it (`adjust_rate: 0`) the walk
/// goes straight on and the target is never reached.
#[test]
fn a_pack_without_turns_reaches_a_target_and_follows_a_path() {
    let (track, to_target, along, end) = pack_steered(MotionGraphPlugin::default());
    let reached = to_target.expect("SteerTarget never reached within a minute");
    let followed = along.expect("FollowPath never finished within a minute");
    let last = *track.last().unwrap();
    eprintln!(
        "pack: target reached in {:.1} s, the 12 m path in {:.1} s, ending {:.2} m from its end",
        reached as f64 / 60.0,
        followed as f64 / 60.0,
        last.with_y(0.0).distance(end.with_y(0.0))
    );
    assert!(
        last.with_y(0.0).distance(end.with_y(0.0)) < 1.0,
        "ended at {last}, the path's end {end}"
    );
    let still = MotionGraphPlugin {
        matching: MatchConfig {
            adjust_rate: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let (_, to_target, _, _) = pack_steered(still);
    assert_eq!(to_target, None, "the pack turned without the adjustment");
}
