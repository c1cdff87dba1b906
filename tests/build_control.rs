//! A build's progress and its cancellation (the large-database issue): progress runs from 0 to
//! 1 without going back through every stage, and a build whose flag
//! is set stops with `GraphError::Cancelled`, in the runtime too (a database changed while its
//! graph is built publishes only the new graph).

mod common;

use bevy::prelude::*;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{
    BuildOptions, GraphError, GraphParams, Threshold, build_graph, build_graph_with,
};
use bevy_motion_graph::prelude::*;
use common::app::{headless_app, wait_ready};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

fn sample() -> Database {
    Database::load_dir(&common::sample_dir(), None, 120.0).unwrap()
}

#[test]
fn progress_rises_through_every_stage_to_one() {
    let db = sample();
    for threads in [1, 2] {
        let mut seen = Vec::new();
        build_graph_with(
            &db,
            &GraphParams::default(),
            BuildOptions {
                threads,
                progress: Some(&mut |p| seen.push(p)),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{seen:?}");
        assert_eq!(seen.last(), Some(&1.0));
        assert!(seen.iter().all(|p| (0.0..=1.0).contains(p)));
    }
}

#[test]
fn a_cancelled_build_stops_with_an_error() {
    let db = sample();
    for threads in [1, 2] {
        let cancel = AtomicBool::new(false);
        let mut last = 0.0f32;
        let result = build_graph_with(
            &db,
            &GraphParams::default(),
            BuildOptions {
                threads,
                progress: Some(&mut |p| {
                    last = p;
                    if p > 0.1 {
                        cancel.store(true, Ordering::Relaxed);
                    }
                }),
                cancel: Some(&cancel),
                ..Default::default()
            },
        );
        assert!(matches!(result, Err(GraphError::Cancelled)), "{result:?}");
        assert!(last < 1.0, "it ran to the end: {last}");
        // Set before the start: nothing is streamed.
        let result = build_graph_with(
            &db,
            &GraphParams::default(),
            BuildOptions {
                threads,
                cancel: Some(&cancel),
                ..Default::default()
            },
        );
        assert!(matches!(result, Err(GraphError::Cancelled)));
    }
}

/// The per-row bound on minima (`GraphParams::minima_per_row`) leaves the sample's graph as it
/// is at the default, but for the stand of its stop and go (near-equal poses, so many minima to
/// a row: measured 1 node of 808 and 2 transitions of 1,482 fewer, the same frames), and
/// bounds the minima by rows × bound when tight.
#[test]
fn the_row_bound_keeps_the_graph_and_bounds_the_minima() {
    let db = sample();
    let all = GraphParams {
        minima_per_row: None,
        ..Default::default()
    };
    let free = build_graph(&db, &all).unwrap();
    let bounded = build_graph(&db, &GraphParams::default()).unwrap();
    let frames = |g: &bevy_motion_graph::graph::MotionGraph| -> usize {
        g.nodes.iter().map(|n| (n.end - n.start + 1) as usize).sum()
    };
    assert_eq!(frames(&free), frames(&bounded));
    assert!(free.nodes.len().abs_diff(bounded.nodes.len()) <= 1);
    assert!(free.edges.len().abs_diff(bounded.edges.len()) <= 4);
    let tight = GraphParams {
        minima_per_row: Some(2),
        ..Default::default()
    };
    let g = build_graph(&db, &tight).unwrap();
    let rows = db.frame_count();
    assert!(
        g.report.local_minima <= 2 * rows,
        "{}",
        g.report.local_minima
    );
    assert!(
        g.report.local_minima < free.report.local_minima,
        "{} of {}",
        g.report.local_minima,
        free.report.local_minima
    );
    assert!(matches!(
        build_graph(
            &db,
            &GraphParams {
                minima_per_row: Some(0),
                ..Default::default()
            }
        ),
        Err(GraphError::InvalidParams {
            param: "minima_per_row",
            ..
        })
    ));
}

#[derive(Resource, Default)]
struct Readies(Vec<u64>);

fn count_ready(mut r: MessageReader<GraphReady>, mut n: ResMut<Readies>) {
    n.0.extend(r.read().map(|m| m.generation));
}

#[test]
fn a_database_changed_during_its_build_publishes_only_the_new_graph() {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut app = headless_app(&assets, MotionGraphPlugin::default());
    app.init_resource::<Readies>()
        .add_systems(Last, count_ready);
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("sample", "mocap/sample"))
        .id();
    let mut building = false;
    for _ in 0..10_000 {
        app.update();
        if matches!(
            app.world().get::<GraphStatus>(db),
            Some(GraphStatus::Building { .. })
        ) {
            building = true;
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    assert!(building, "never saw the build start");
    let new = Threshold::Quantile(0.03);
    app.world_mut()
        .get_mut::<MotionDatabase>(db)
        .unwrap()
        .params
        .threshold = new;
    let status = wait_ready(&mut app, db);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    for _ in 0..5 {
        app.update();
    }
    assert_eq!(app.world().resource::<Readies>().0, vec![1]);
    let graphs = app.world().resource::<MotionGraphs>();
    assert_eq!(graphs.get("sample").unwrap().graph.params.threshold, new);
}

/// The sample's clips in `dir`, and in `tall` (the same folder or another) a skeleton a quarter
/// taller (every bone length × 1.25) with one clip, the sample's `sample_walk_01` channels.
fn two_subjects(dir: &Path, tall: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::create_dir_all(tall).unwrap();
    let sample = common::sample_dir();
    for e in std::fs::read_dir(&sample).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    let asf = std::fs::read_to_string(sample.join("sample.asf")).unwrap();
    let mut in_bones = false;
    let lines: Vec<String> = asf
        .lines()
        .map(|l| {
            in_bones |= l.starts_with(":bonedata");
            match l.trim_start().strip_prefix("length ") {
                Some(v) if in_bones => {
                    format!("length {}", v.trim().parse::<f64>().unwrap() * 1.25)
                }
                _ if l.starts_with(":name") => ":name tall".to_string(),
                _ => l.to_string(),
            }
        })
        .collect();
    std::fs::write(tall.join("tall.asf"), lines.join("\n") + "\n").unwrap();
    std::fs::copy(
        sample.join("sample_walk_01.amc"),
        tall.join("tall_walk_01.amc"),
    )
    .unwrap();
}

/// Builds `db` under `root` and checks that the tall subject's clip plays on the sample
/// skeleton, its travel scaled by the leg ratio, instead of being left out.
fn check_two_subjects(root: &Path, db: MotionDatabase) {
    let name = db.name.clone();
    let mut app = headless_app(root, MotionGraphPlugin::default());
    let db = app.world_mut().spawn(db).id();
    let status = wait_ready(&mut app, db);
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let graphs = app.world().resource::<MotionGraphs>();
    let g = graphs.get(&name).unwrap();
    assert!(g.skipped.is_empty(), "{:?}", g.skipped);
    assert_ne!(g.database.skeleton.name, "tall");
    assert_eq!(g.database.clips.len(), 11);
    let clip = |name: &str| {
        g.database
            .clips
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("no clip {name}"))
    };
    let (own, carried) = (clip("sample_walk_01"), clip("tall_walk_01"));
    let travel = |c: &bevy_motion_graph::clip::Clip| {
        let last = c.frame_count() - 1;
        let (a, b) = (c.pose(0).root_translation, c.pose(last).root_translation);
        Vec2::new(b.x - a.x, b.z - a.z).length()
    };
    // The tall subject's steps are the same clip's, so its carried travel is the sample's
    // divided by the leg ratio (1.25: the sample skeleton's legs are the shorter).
    let ratio = travel(own) / travel(carried);
    assert!((ratio - 1.25).abs() < 0.01, "travel ratio {ratio}");
}

/// One folder holding two skeletons of the same rig: one graph of both subjects.
#[test]
fn a_folder_of_two_subjects_builds_one_graph_of_both() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("mocap/two");
    two_subjects(&dir, &dir);
    check_two_subjects(root.path(), MotionDatabase::new("two", "mocap/two"));
}

/// Two folders, one subject each: one graph of both.
#[test]
fn two_folders_of_one_subject_each_build_one_graph() {
    let root = tempfile::tempdir().unwrap();
    let mocap = root.path().join("mocap");
    two_subjects(&mocap.join("sample"), &mocap.join("tall"));
    check_two_subjects(
        root.path(),
        MotionDatabase::new("both", "mocap/sample").and_folder("mocap/tall"),
    );
}
