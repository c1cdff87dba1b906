//! The runtime on the web (wasm32-unknown-unknown): the bundled sample loaded through Bevy's
//! `AssetServer`, its graph built by the plugin's task, characters advanced, as a game's
//! browser build runs them. Run under Node by `wasm-bindgen-test` (`.ci/run`):
//!
//! `cargo test --target wasm32-unknown-unknown --test web` (the runner,
//! `wasm-bindgen-test-runner`, comes with `cargo install wasm-bindgen-cli`; .cargo/config.toml
//! names it). A compile alone would not catch what only fails at run time there:
//! `std::thread::scope` and `std::time::Instant::now` panic on this target.
//!
//! The files come from an in-memory asset source (Node has no asset server to fetch from), so
//! the plugin lists a folder and loads each file as it does anywhere (a prebuilt `.mgraph`
//! too). Bevy's tasks run on the
//! JavaScript event loop here (`spawn_local`), so the test yields to it between updates, as a
//! browser frame does.
#![cfg(all(target_arch = "wasm32", target_os = "unknown"))]

use bevy::asset::io::memory::{Dir, MemoryAssetReader};
use bevy::asset::io::{AssetSourceBuilder, AssetSourceId};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_motion_graph::prelude::*;
use std::path::Path;
use std::time::Duration;
use wasm_bindgen_test::wasm_bindgen_test;

/// The bundled sample's files, as the asset folder `mocap/sample` holds them.
const SAMPLE: [(&str, &[u8]); 11] = [
    (
        "sample.asf",
        include_bytes!("../assets/mocap/sample/sample.asf"),
    ),
    (
        "sample_jog_01.amc",
        include_bytes!("../assets/mocap/sample/sample_jog_01.amc"),
    ),
    (
        "sample_jog_02.amc",
        include_bytes!("../assets/mocap/sample/sample_jog_02.amc"),
    ),
    (
        "sample_jog_to_walk_01.amc",
        include_bytes!("../assets/mocap/sample/sample_jog_to_walk_01.amc"),
    ),
    (
        "sample_stop_and_go_01.amc",
        include_bytes!("../assets/mocap/sample/sample_stop_and_go_01.amc"),
    ),
    (
        "sample_turn_left_01.amc",
        include_bytes!("../assets/mocap/sample/sample_turn_left_01.amc"),
    ),
    (
        "sample_turn_right_01.amc",
        include_bytes!("../assets/mocap/sample/sample_turn_right_01.amc"),
    ),
    (
        "sample_veer_left_01.amc",
        include_bytes!("../assets/mocap/sample/sample_veer_left_01.amc"),
    ),
    (
        "sample_walk_01.amc",
        include_bytes!("../assets/mocap/sample/sample_walk_01.amc"),
    ),
    (
        "sample_walk_02.amc",
        include_bytes!("../assets/mocap/sample/sample_walk_02.amc"),
    ),
    (
        "sample_walk_stop_01.amc",
        include_bytes!("../assets/mocap/sample/sample_walk_stop_01.amc"),
    ),
];

/// A headless app whose default asset source is `dir`, stepping 1/60 s per update.
fn app(dir: Dir) -> App {
    let mut app = App::new();
    app.register_asset_source(
        AssetSourceId::Default,
        AssetSourceBuilder::new(move || Box::new(MemoryAssetReader { root: dir.clone() })),
    );
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin::default(),
        TransformPlugin,
        MotionGraphPlugin::default(),
    ));
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    app.finish();
    app.cleanup();
    app
}

/// Lets the JavaScript event loop run the tasks spawned so far (asset loads, the build).
async fn yield_to_event_loop() {
    let promise = js_sys::Promise::resolve(&wasm_bindgen::JsValue::NULL);
    wasm_bindgen_futures::JsFuture::from(promise).await.unwrap();
}

/// One update, then the event loop's turn.
async fn update(app: &mut App) {
    app.update();
    yield_to_event_loop().await;
}

/// Updates until the database's graph is ready or failed (10,000 updates at most).
async fn wait_ready(app: &mut App, db: Entity) -> GraphStatus {
    for _ in 0..10_000 {
        update(app).await;
        let status = app.world().get::<GraphStatus>(db).unwrap();
        if matches!(status, GraphStatus::Ready { .. } | GraphStatus::Failed(_)) {
            return status.clone();
        }
    }
    panic!("the graph was never built");
}

#[wasm_bindgen_test]
async fn the_sample_graph_builds_and_characters_move_on_the_web() {
    let dir = Dir::default();
    for (name, bytes) in SAMPLE {
        dir.insert_asset(&Path::new("mocap/sample").join(name), bytes);
    }
    let mut app = app(dir.clone());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("sample", "mocap/sample"))
        .id();
    let status = wait_ready(&mut app, db).await;
    let GraphStatus::Ready {
        nodes, transitions, ..
    } = status
    else {
        panic!("the sample's graph is not ready: {status:?}");
    };
    assert!(
        nodes > 100 && transitions > 50,
        "{nodes} nodes, {transitions} transitions"
    );

    // Eight characters, as the web demo runs: random walks, one steered by a stick (motion
    // matching), one at a pace, one sent to a point.
    let mut chars = Vec::new();
    for i in 0..8u64 {
        let start = Transform::from_xyz(i as f32 * 2.0, 0.0, 0.0);
        let mut e = app
            .world_mut()
            .spawn((MotionCharacter::new("sample").with_seed(i), start));
        match i {
            0 => {
                e.insert(MovementInput::new(Vec3::NEG_X, 1.5));
            }
            1 => {
                e.insert(DesiredSpeed(2.0));
            }
            2 => {
                e.insert(SteerTarget(Vec3::new(10.0, 0.0, 10.0)));
            }
            _ => {}
        }
        chars.push(e.id());
    }
    let starts: Vec<Vec3> = chars.iter().map(|&c| root(&app, c)).collect();
    for _ in 0..300 {
        update(&mut app).await;
    }
    for (i, (&c, start)) in chars.iter().zip(&starts).enumerate() {
        let travelled = (root(&app, c) - *start).with_y(0.0).length();
        // Five seconds of the sample's walks and jogs: metres, not millimetres.
        assert!(travelled > 2.0, "character {i} moved {travelled} m");
        let joints = app
            .world()
            .get::<CharacterMotion>(c)
            .unwrap()
            .joints()
            .to_vec();
        assert!(!joints.is_empty());
        for j in joints {
            let t = app.world().get::<GlobalTransform>(j).unwrap().translation();
            assert!(t.is_finite(), "character {i}: a joint at {t}");
        }
    }
    // The stick's character goes where the stick points (-x).
    let stick = root(&app, chars[0]) - starts[0];
    assert!(
        stick.x < -2.0 && stick.x.abs() > stick.z.abs(),
        "stick character moved {stick}"
    );

    // A prebuilt graph (`.mgraph`) loads as an asset: this graph, marked, saved beside the
    // clips, is the one a second database over the same files uses.
    let mut graph = app
        .world()
        .resource::<MotionGraphs>()
        .get("sample")
        .unwrap()
        .graph
        .clone();
    graph.report.pairs_compared = 424_242;
    dir.insert_asset(Path::new("sample.mgraph"), graph.to_bytes().unwrap());
    let mut prebuilt = MotionDatabase::new("prebuilt", "mocap/sample");
    prebuilt.prebuilt = Some("sample.mgraph".into());
    let db = app.world_mut().spawn(prebuilt).id();
    let status = wait_ready(&mut app, db).await;
    assert!(matches!(status, GraphStatus::Ready { .. }), "{status:?}");
    let graphs = app.world().resource::<MotionGraphs>();
    assert_eq!(
        graphs.get("prebuilt").unwrap().graph.report.pairs_compared,
        424_242
    );
}

/// A character's root (its entity's world position).
fn root(app: &App, c: Entity) -> Vec3 {
    app.world().get::<GlobalTransform>(c).unwrap().translation()
}

/// A build asked for threads runs on one (`std::thread::scope` would panic here), and makes
/// the graph one thread makes anywhere.
#[wasm_bindgen_test]
fn a_build_asked_for_four_threads_runs_on_one() {
    use bevy_motion_graph::graph::{BuildOptions, build_graph_with};
    let (skeleton, clips) = bevy_motion_graph::sample::generate_frames(2_000, 120.0, 2002);
    let db = Database::new(skeleton, clips).unwrap();
    let params = GraphParams::default();
    let build = |threads| {
        let options = BuildOptions {
            threads,
            ..Default::default()
        };
        build_graph_with(&db, &params, options).unwrap()
    };
    let (four, one) = (build(4), build(1));
    assert!(four.edges.len() > 10, "{} edges", four.edges.len());
    assert_eq!((four.nodes, four.edges), (one.nodes, one.edges));
}
