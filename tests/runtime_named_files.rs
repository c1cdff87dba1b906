//! A database whose files are named rather than listed (`MotionDatabase::with_files`, what a
//! web build needs: Bevy's HTTP asset reader cannot list a folder): just those files load, the
//! folder's others do not, and a named file that is missing is skipped with its name, as a clip
//! that fails to load in a listed folder is.

mod common;

use bevy::prelude::*;
use bevy_motion_graph::prelude::*;
use common::app::{headless_app, wait_ready};
use std::path::Path;

fn app() -> App {
    headless_app(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"),
        MotionGraphPlugin::default(),
    )
}

#[test]
fn only_the_named_files_make_the_database() {
    let mut app = app();
    let named = [
        "sample.asf",
        "sample_walk_01.amc",
        "sample_walk_02.amc",
        "sample_jog_01.amc",
        "sample_jog_to_walk_01.amc",
    ];
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("named", "mocap/sample").with_files(named))
        .id();
    let status = wait_ready(&mut app, db);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let graphs = app.world().resource::<MotionGraphs>();
    let mut clips: Vec<String> = graphs
        .get("named")
        .unwrap()
        .database
        .clips
        .iter()
        .map(|c| c.name.clone())
        .collect();
    clips.sort();
    // The folder holds ten clips; four were named.
    assert_eq!(
        clips,
        [
            "sample_jog_01",
            "sample_jog_to_walk_01",
            "sample_walk_01",
            "sample_walk_02"
        ]
    );
    // Characters play it.
    let c = app.world_mut().spawn(MotionCharacter::new("named")).id();
    for _ in 0..120 {
        app.update();
    }
    let moved = app.world().get::<GlobalTransform>(c).unwrap().translation();
    assert!(moved.with_y(0.0).length() > 1.0, "moved {moved}");
}

#[test]
fn a_named_file_that_is_missing_is_skipped_by_name() {
    let mut app = app();
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("named", "mocap/sample").with_files([
            "sample.asf",
            "sample_walk_01.amc",
            "sample_jog_01.amc",
            "sample_no_such_clip.amc",
        ]))
        .id();
    // As a clip that fails to load in a listed folder: the others make the graph.
    let status = wait_ready(&mut app, db);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let graphs = app.world().resource::<MotionGraphs>();
    let ready = graphs.get("named").unwrap();
    assert_eq!(ready.database.clips.len(), 2);
    assert_eq!(ready.skipped.len(), 1, "{:?}", ready.skipped);
    assert!(
        ready.skipped[0].contains("sample_no_such_clip"),
        "{:?}",
        ready.skipped
    );
}
