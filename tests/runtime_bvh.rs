//! The Bevy runtime on BVH folders: a `MotionDatabase` whose folder holds `.bvh` files builds
//! its graph from them and drives characters with the BVH skeleton's joints; a folder whose
//! files do not share one hierarchy fails with a message naming the file. On the bundled
//! sample written as BVH (data this test makes itself) and on Bandai's capture.

mod common;

use bevy::prelude::*;
use bevy_motion_graph::formats::bvh::acclaim_to_bvh;
use bevy_motion_graph::formats::{files_with_extension, read_amc, read_asf, write_bvh};
use bevy_motion_graph::prelude::*;
use common::app::wait_ready;
use std::path::Path;

fn app(assets: &Path) -> App {
    common::app::headless_app(assets, MotionGraphPlugin::default())
}

/// The sample's clips written as BVH (centimetres) into `dir`.
fn sample_as_bvh(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let sample = common::sample_dir();
    let skeleton = read_asf(sample.join("sample.asf")).unwrap();
    for path in files_with_extension(&sample, "amc").unwrap() {
        let clip = read_amc(&path, &skeleton, 120.0)
            .unwrap()
            .to_clip(&skeleton);
        let bvh = acclaim_to_bvh(&skeleton, &clip).unwrap();
        let name = path.with_extension("bvh");
        std::fs::write(dir.join(name.file_name().unwrap()), write_bvh(&bvh)).unwrap();
    }
}

/// Runs one character for `frames` updates; returns its root's travel (m).
fn drive(app: &mut App, database: &str, frames: usize) -> f32 {
    let c = app
        .world_mut()
        .spawn(MotionCharacter::new(database).with_seed(3))
        .id();
    app.update();
    let joints = app
        .world()
        .get::<CharacterMotion>(c)
        .unwrap()
        .joints()
        .to_vec();
    let graphs = app.world().resource::<MotionGraphs>();
    let skeleton = graphs.get(database).unwrap().database.skeleton.clone();
    assert_eq!(joints.len(), skeleton.joint_count());
    for (j, &e) in joints.iter().enumerate() {
        assert_eq!(
            app.world().get::<Name>(e).unwrap().as_str(),
            skeleton.joint_name(j)
        );
    }
    let at = |app: &App| {
        app.world()
            .get::<GlobalTransform>(joints[0])
            .unwrap()
            .translation()
    };
    let start = at(app);
    for _ in 0..frames {
        app.update();
        for &e in &joints {
            let p = app.world().get::<GlobalTransform>(e).unwrap().translation();
            assert!(p.is_finite());
        }
    }
    (at(app) - start).length()
}

#[test]
fn a_folder_of_bvh_files_builds_a_graph_and_drives_characters() {
    let tmp = tempfile::tempdir().unwrap();
    sample_as_bvh(&tmp.path().join("walks"));
    let mut app = app(tmp.path());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("walks", "walks"))
        .id();
    let status = wait_ready(&mut app, db);
    let GraphStatus::Ready { nodes, .. } = status else {
        panic!("{status:?}");
    };
    assert!(nodes > 100, "{nodes} nodes");
    let graphs = app.world().resource::<MotionGraphs>();
    let ready = graphs.get("walks").unwrap();
    assert!(ready.database.bvh.is_some());
    assert_eq!(ready.database.skeleton.name, "root");
    let travel = drive(&mut app, "walks", 1_200);
    assert!(travel > 5.0, "the character moved {travel} m in 20 s");
}

#[test]
fn bvh_files_of_two_hierarchies_fail_naming_the_one_that_differs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("mixed");
    sample_as_bvh(&dir);
    // A file whose arm is renamed: another hierarchy, sorted last.
    let first = files_with_extension(&dir, "bvh").unwrap().remove(0);
    let text = std::fs::read_to_string(&first).unwrap();
    std::fs::write(
        dir.join("zz_other.bvh"),
        text.replace("lhumerus", "LeftArm"),
    )
    .unwrap();
    let mut app = app(tmp.path());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("mixed", "mixed"))
        .id();
    let status = wait_ready(&mut app, db);
    let GraphStatus::Failed(error) = status else {
        panic!("{status:?}");
    };
    let message = error.to_string();
    assert!(matches!(error, BuildError::Bvh { .. }), "{message}");
    assert!(message.contains("zz_other"), "{message}");
    assert!(message.contains("LeftArm"), "{message}");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn bandai_capture_drives_characters_through_the_plugin() {
    let root = common::mocap_root("runtime bandai");
    let mut app = app(&root);
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("bandai", "bandai/locomotion-normal"))
        .id();
    let status = wait_ready(&mut app, db);
    let GraphStatus::Ready { nodes, .. } = status else {
        panic!("{status:?}");
    };
    assert!(nodes > 1_000, "{nodes} nodes");
    let graphs = app.world().resource::<MotionGraphs>();
    let db = &graphs.get("bandai").unwrap().database;
    assert_eq!(db.skeleton.name, "Hips");
    assert!((db.fps() - 30.0).abs() < 1e-3);
    let travel = drive(&mut app, "bandai", 1_200);
    assert!(travel > 5.0, "the character moved {travel} m in 20 s");
}
