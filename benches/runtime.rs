//! One frame (`App::update`) of 2,000 characters, headless on one thread, on CMU subject 16 (or
//! the sample): `MotionGraphPlugin` (feet locked, as by default; with locking off; locked on a
//! hilly `Ground`; each character on its own rig) against bevy_animation's `AnimationPlayer` on the same 31-joint hierarchies.
//! Throughput is in character-frames.
//!
//! `cargo bench --bench runtime --features animation-compare`

#[path = "../examples/common/stress.rs"]
mod stress;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn benches(c: &mut Criterion) {
    let (folder, label) = stress::default_mocap();
    let n = 2000;
    let mut g = c.benchmark_group("runtime");
    g.sample_size(20);
    g.throughput(Throughput::Elements(n as u64));
    let mut app = stress::motion_graph_app(&folder, n);
    g.bench_function(
        format!("{label}: {n} motion-graph characters, one frame"),
        |b| b.iter(|| app.update()),
    );
    drop(app);
    let mut app = stress::motion_graph_app_with(
        &folder,
        n,
        bevy_motion_graph::plugin::MotionGraphPlugin {
            feet: stress::feet_off(),
            ..Default::default()
        },
    );
    g.bench_function(
        format!("{label}: {n} motion-graph characters, foot locking off, one frame"),
        |b| b.iter(|| app.update()),
    );
    drop(app);
    let mut app = stress::motion_graph_app(&folder, n);
    app.insert_resource(stress::hills());
    g.bench_function(
        format!("{label}: {n} motion-graph characters, feet locked on hills, one frame"),
        |b| b.iter(|| app.update()),
    );
    drop(app);
    let mut app = stress::motion_graph_app_with(
        &folder,
        n,
        bevy_motion_graph::plugin::MotionGraphPlugin {
            transform_writes: bevy_motion_graph::plugin::TransformWrites::Propagate,
            ..Default::default()
        },
    );
    g.bench_function(
        format!("{label}: {n} motion-graph characters, change_ticks (Bevy propagates), one frame"),
        |b| b.iter(|| app.update()),
    );
    drop(app);
    // Each character on its own rig (the database's skeleton spawned as a hierarchy), its
    // rig's legs solved onto the placed feet (issue 28).
    let mut app = stress::retargeted_app(&folder, n, Default::default());
    g.bench_function(
        format!("{label}: {n} characters on their own rigs, feet locked, one frame"),
        |b| b.iter(|| app.update()),
    );
    drop(app);
    let mut app = stress::animation_player_app(&folder, n);
    g.bench_function(
        format!("{label}: {n} AnimationPlayer characters, one frame"),
        |b| b.iter(|| app.update()),
    );
    g.finish();
}

criterion_group!(runtime, benches);
criterion_main!(runtime);
