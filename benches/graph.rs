//! Motion graph construction over CMU subject 16 (17,691 frames) and over subjects 16, 09 and
//! 02 as one database of three skeletons (33,966 frames; coarse-to-fine by default, and at full
//! rate), default parameters (point cloud, transition points):
//! parse, FK, distances, minima, graph and SCC; and over Bandai's BVH locomotion (21,791 frames
//! at 30 fps, `$MOCAP_ROOT/bandai/locomotion-normal`, default `../shared/mocap`), whose window is
//! the same 1/3 s (10 frames). Falls back to the bundled sample when the CMU folder
//! (`$MOCAP_DIR`, default `../shared/mocap/cmu`) is absent.

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{BuildOptions, GraphParams, build_graph, build_graph_with};
use criterion::{Criterion, criterion_group, criterion_main};
use std::path::PathBuf;

fn cmu_root() -> PathBuf {
    std::env::var_os("MOCAP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"))
}

/// The graph of `db` built on one thread (the single-threaded reference): its node count.
fn one_thread(db: &Database, params: &GraphParams) -> usize {
    let options = BuildOptions {
        threads: 1,
        ..Default::default()
    };
    build_graph_with(db, params, options).unwrap().nodes.len()
}

fn benches(c: &mut Criterion) {
    let root = cmu_root();
    let params = GraphParams::default();
    let mut g = c.benchmark_group("graph build");
    g.sample_size(10);
    if root.join("16").is_dir() {
        let dir = root.join("16");
        g.bench_function("CMU 16: parse + full build", |b| {
            b.iter(|| {
                let db = Database::load_dir(&dir, None, 120.0).unwrap();
                build_graph(&db, &params).unwrap().nodes.len()
            })
        });
        // The single-threaded reference (the default uses every core).
        g.bench_function("CMU 16: parse + full build, one thread", |b| {
            b.iter(|| {
                let db = Database::load_dir(&dir, None, 120.0).unwrap();
                one_thread(&db, &params)
            })
        });
        // Three subjects, each on its own skeleton, played on 16's (`Database::load_subjects`):
        // parse, carry and build, coarse-to-fine by default at this size; and the same database
        // searched at full rate.
        let dirs: Vec<PathBuf> = ["16", "09", "02"].iter().map(|s| root.join(s)).collect();
        if dirs.iter().all(|d| d.is_dir()) {
            let all = Database::load_subjects(&dirs, None, 120.0).unwrap();
            let frames = all.frame_count();
            g.bench_function(
                format!("CMU 16+09+02 subjects ({frames} frames): parse + carry + build"),
                |b| {
                    b.iter(|| {
                        let db = Database::load_subjects(&dirs, None, 120.0).unwrap();
                        build_graph(&db, &params).unwrap().nodes.len()
                    })
                },
            );
            let full = GraphParams {
                coarse_rate: None,
                ..params.clone()
            };
            g.bench_function(
                format!("CMU 16+09+02 subjects ({frames} frames): build, full rate"),
                |b| b.iter(|| build_graph(&all, &full).unwrap().nodes.len()),
            );
        }
        let bandai = std::env::var_os("MOCAP_ROOT")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join(".."))
            .join("bandai/locomotion-normal");
        if bandai.is_dir() {
            g.bench_function("Bandai locomotion BVH: parse + full build", |b| {
                b.iter(|| {
                    let db = Database::load_dir(&bandai, None, 120.0).unwrap();
                    build_graph(&db, &params).unwrap().nodes.len()
                })
            });
            g.bench_function(
                "Bandai locomotion BVH: parse + full build, one thread",
                |b| {
                    b.iter(|| {
                        let db = Database::load_dir(&bandai, None, 120.0).unwrap();
                        one_thread(&db, &params)
                    })
                },
            );
        }
    } else {
        eprintln!(
            "benches: {} not found; using the bundled sample",
            root.join("16").display()
        );
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        g.bench_function("sample: parse + full build", |b| {
            b.iter(|| {
                let db = Database::load_dir(&dir, None, 120.0).unwrap();
                build_graph(&db, &params).unwrap().nodes.len()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = graph;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(2))
        .measurement_time(std::time::Duration::from_secs(15));
    targets = benches
}
criterion_main!(graph);
