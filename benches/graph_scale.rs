//! Graph builds on generated motion (`sample::write_minutes`, no download): 28 minutes at
//! 30 fps (50,460 frames), searched at 10 fps (`coarse_rate`, as `--coarse-fps 10`), on one
//! thread (the reference) with the default stream memory (whole rows: the buffers take 26 MB
//! here) and with 4 MiB asked, where each 2,048-row chunk is streamed in up to five tiles of the
//! 4,096-diagonal floor (6.5 MB) — what the tiling costs — and on every core with the default. The larger runs (100k to 2M frames) take minutes and are `mograph build --json`
//! commands in `docs/measurements.md` ("Generated motion at scale").

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{BuildOptions, GraphParams, build_graph_with};
use criterion::{Criterion, criterion_group, criterion_main};

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let (_, frames) = bevy_motion_graph::sample::write_minutes(dir.path(), 28.0, 30.0, 7).unwrap();
    let db = Database::load_dir(dir.path(), None, 30.0).unwrap();
    let params = GraphParams {
        coarse_rate: Some(10.0),
        coarse_above: 0,
        ..GraphParams::default()
    };
    let mut g = c.benchmark_group("graph build, generated");
    g.sample_size(10);
    let default = BuildOptions::default();
    let runs = [
        ("one thread, whole rows", 1, default.stream_memory),
        ("one thread, 4 MiB: tiles", 1, 4 << 20),
        (
            "every core, whole rows",
            default.threads,
            default.stream_memory,
        ),
    ];
    for (name, threads, stream_memory) in runs {
        let label = format!("{frames} frames at 30 fps, coarse 10 fps, {name}");
        g.bench_function(label, |b| {
            b.iter(|| {
                let options = BuildOptions {
                    threads,
                    stream_memory,
                    ..Default::default()
                };
                build_graph_with(&db, &params, options).unwrap().nodes.len()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = graph_scale;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(5))
        .measurement_time(std::time::Duration::from_secs(45));
    targets = benches
}
criterion_main!(graph_scale);
