//! Synthesized motion against its source, on the sample and on CMU subject 16: smoothness, root
//! continuity and toe sliding (the synthesis issue's quality measures).

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::synthesis::{BlendCurve, motion_stats, synthesize_random};

type Stats = bevy_motion_graph::synthesis::MotionStats;

/// Source and synthesized measures for five minutes (seeded) of a random walk.
fn measure(db: &Database, seconds: usize, label: &str) -> (Stats, Stats) {
    let g = build_graph(db, &GraphParams::default()).unwrap();
    let source: Vec<_> = db.clips.iter().map(|c| c.poses(&db.skeleton)).collect();
    let src = motion_stats(&db.skeleton, &source);
    let m = synthesize_random(db, &g, seconds * 120, Some(11), BlendCurve::Sine);
    let syn = motion_stats(&db.skeleton, &[m.poses]);
    eprintln!(
        "{label}: source {src:?}\n{label}: synthesized {syn:?} ({} transitions)",
        m.transitions.len()
    );
    (src, syn)
}

#[test]
fn sample_synthesis_is_as_smooth_as_its_source() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let (src, syn) = measure(&db, 300, "sample");
    assert!(
        syn.root_step_max <= 1.5 * src.root_step_p999,
        "{syn:?} vs {src:?}"
    );
    assert!(
        syn.accel_p99 <= 1.1 * src.accel_p99 + 1e-4,
        "{syn:?} vs {src:?}"
    );
}

#[test]
fn cmu_16_synthesis_measures() {
    let Some(dir) = common::mocap_dir("synthesis cmu") else {
        return;
    };
    if !dir.join("16").is_dir() {
        eprintln!("synthesis cmu: skipped: no subject 16 in {}", dir.display());
        return;
    }
    let db = Database::load_dir(&dir.join("16"), None, 120.0).unwrap();
    let (src, syn) = measure(&db, 300, "cmu 16");
    assert!(
        syn.root_step_max <= 1.5 * src.root_step_p999,
        "{syn:?} vs {src:?}"
    );
    assert!(syn.accel_p99 <= 1.1 * src.accel_p99, "{syn:?} vs {src:?}");
    // Toe sliding is measured, not yet bounded: without foot-skate cleanup it is within about
    // 10 % of the source's (see the README); the cleanup is still to come.
    assert!(syn.toe_slide <= 1.5 * src.toe_slide, "{syn:?} vs {src:?}");
}
