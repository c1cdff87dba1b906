//! Synthesis: ten minutes (72,000 frames) of random walk over a prebuilt graph, with blending
//! and foot-skate cleanup, written as AMC text (the "≤ 1 s" case); and a 14 m path
//! followed by branch and bound; 30 s at a requested ground speed (3 m/s: the cost-to-go
//! computed once, then the pace policy) and the cost-to-go alone. On CMU subject 16 (`$MOCAP_DIR`, default
//! `../shared/mocap/cmu`) and on the bundled sample.

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::write_amc_with;
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::synthesis::{
    GroundPath, PaceValues, PoseTable, SynthesisOptions, synthesize,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::path::PathBuf;

fn benches(c: &mut Criterion) {
    let root = std::env::var_os("MOCAP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"));
    let mut sets = vec![(
        "sample",
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample"),
    )];
    if root.join("16").is_dir() {
        sets.push(("CMU 16", root.join("16")));
    }
    let mut g = c.benchmark_group("synthesis");
    g.sample_size(10);
    for (name, dir) in sets {
        let db = Database::load_dir(&dir, None, 120.0).unwrap();
        let graph = build_graph(&db, &GraphParams::default()).unwrap();
        g.bench_function(
            format!("{name}: 10 min random walk, cleanup, AMC text"),
            |b| {
                b.iter(|| {
                    let table = PoseTable::new(&db);
                    let o = SynthesisOptions {
                        frames: 72_000,
                        seed: Some(1),
                        ..Default::default()
                    };
                    let m = synthesize(&db, &graph, &table, &o);
                    let asf = db.asf.as_ref().expect("CMU 16 is Acclaim");
                    let clip =
                        bevy_motion_graph::formats::Amc::from_poses(asf, &m.poses, 120.0, "bench");
                    write_amc_with(&clip, asf, Some(6)).unwrap().len()
                })
            },
        );
        let table = PoseTable::new(&db);
        let path = GroundPath::new(&[[0.0, 0.0], [0.0, 8.0], [6.0, 8.0]]).unwrap();
        g.bench_function(format!("{name}: follow a 14 m path"), |b| {
            b.iter(|| {
                let o = SynthesisOptions {
                    frames: 120 * 60,
                    seed: Some(1),
                    path: Some(path.clone()),
                    ..Default::default()
                };
                synthesize(&db, &graph, &table, &o).poses.len()
            })
        });
        g.bench_function(format!("{name}: 30 s at --speed 3"), |b| {
            b.iter(|| {
                let o = SynthesisOptions {
                    frames: 120 * 30,
                    seed: Some(1),
                    speed: Some(3.0),
                    ..Default::default()
                };
                synthesize(&db, &graph, &table, &o).poses.len()
            })
        });
        g.bench_function(format!("{name}: cost-to-go for one speed"), |b| {
            b.iter(|| PaceValues::new(&graph, 3.0, table.fps).cost_to_go.len())
        });
    }
    g.finish();
}

criterion_group!(synthesis, benches);
criterion_main!(synthesis);
