//! Synthesized motion against its source, on the sample and on CMU subject 16: the synthesis
//! issue's quality bars (smoothness, root continuity, toe sliding, variety, coverage) and path
//! following.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, MotionGraph, build_graph};
use bevy_motion_graph::skeleton::{JointTransforms, forward_kinematics};
use bevy_motion_graph::synthesis::{
    GroundPath, PoseTable, SynthesisOptions, Synthesized, motion_stats, synthesize,
};
use std::collections::HashSet;

fn run(
    db: &Database,
    g: &MotionGraph,
    t: &PoseTable,
    seconds: usize,
    seed: Option<u64>,
) -> Synthesized {
    let o = SynthesisOptions {
        frames: frames(t, seconds),
        seed,
        ..Default::default()
    };
    synthesize(db, g, t, &o)
}

/// `seconds` of motion at the database's rate.
fn frames(t: &PoseTable, seconds: usize) -> usize {
    (seconds as f64 * t.fps).round() as usize
}

/// Every quality bar of the issue, for five minutes (seeded) with default parameters.
fn quality_bars(db: &Database, label: &str) {
    let g = build_graph(db, &GraphParams::default()).unwrap();
    let table = PoseTable::new(db);
    let source: Vec<_> = db.clips.iter().map(|c| c.poses()).collect();
    let src = motion_stats(&db.skeleton, &source, table.fps);
    let m = run(db, &g, &table, 300, Some(11));
    let syn = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), table.fps);
    eprintln!(
        "{label}: source {src:?}\n{label}: synthesized {syn:?} ({} transitions)",
        m.transitions.len()
    );
    assert_eq!(m.poses.len(), frames(&table, 300));
    assert!(
        m.poses
            .iter()
            .all(|p| p.root_translation.is_finite() && p.rotations.iter().all(|q| q.is_finite()))
    );
    assert!(
        syn.accel_p99 <= 1.1 * src.accel_p99,
        "{label}: {syn:?} vs {src:?}"
    );
    assert!(
        syn.root_step_max <= 1.5 * src.root_step_p999,
        "{label}: {syn:?} vs {src:?}"
    );
    assert!(
        syn.toe_slide <= src.toe_slide,
        "{label}: {syn:?} vs {src:?}"
    );
    // Two unseeded runs take different transitions.
    let a = run(db, &g, &table, 60, None);
    let b = run(db, &g, &table, 60, None);
    let seq = |m: &Synthesized| {
        m.transitions
            .iter()
            .map(|t| {
                (
                    t.from.clip.clone(),
                    t.from.frame,
                    t.to.clip.clone(),
                    t.to.frame,
                )
            })
            .collect::<Vec<_>>()
    };
    assert_ne!(
        seq(&a),
        seq(&b),
        "{label}: two unseeded runs took the same transitions"
    );
    // The same seed reproduces the run.
    let again = run(db, &g, &table, 60, Some(11));
    assert_eq!(seq(&again), seq(&run(db, &g, &table, 60, Some(11))));
    // Ten minutes, or four times the database's length if that is longer, visit at least
    // 80 % of the nodes.
    let length = db.frame_count() as f64 / table.fps;
    let long = run(db, &g, &table, (4.0 * length).max(600.0) as usize, Some(5));
    let seen: HashSet<u32> = long.nodes.iter().copied().collect();
    let share = seen.len() as f64 / g.nodes.len() as f64;
    eprintln!(
        "{label}: {:.0} s visited {:.1} % of {} nodes",
        long.poses.len() as f64 / table.fps,
        share * 100.0,
        g.nodes.len()
    );
    assert!(
        share >= 0.8,
        "{label}: the long run visited {:.1} % of the nodes",
        share * 100.0
    );
}

/// Follows an L-shaped path and checks the root stays near it and stops at its end
/// (2026-12-25, the planned walk's facing adjusted toward the path: the 14 m in 9.2 s on
/// CMU 16, 11.6 s on the sample, 12.1 s on Bandai; mean distance 0.043, 0.023, 0.035 m; the
/// graph's walk alone kept the sample 0.193 m off).
fn follows_a_path(db: &Database, label: &str) {
    let g = build_graph(db, &GraphParams::default()).unwrap();
    let table = PoseTable::new(db);
    let path = GroundPath::new(&[[0.0, 0.0], [0.0, 8.0], [6.0, 8.0]]).unwrap();
    let o = SynthesisOptions {
        frames: frames(&table, 60),
        seed: Some(2),
        path: Some(path.clone()),
        ..Default::default()
    };
    let m = synthesize(db, &g, &table, &o);
    let mut fk = JointTransforms::default();
    let roots: Vec<[f64; 2]> = m
        .poses
        .iter()
        .map(|p| {
            forward_kinematics(&db.skeleton, p, &mut fk);
            [fk.positions[0].x as f64, fk.positions[0].z as f64]
        })
        .collect();
    let to_path = |q: [f64; 2]| {
        path.points()
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let ab = [b[0] - a[0], b[1] - a[1]];
                let t = (((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1])
                    / (ab[0] * ab[0] + ab[1] * ab[1]))
                    .clamp(0.0, 1.0);
                ((q[0] - a[0] - t * ab[0]).powi(2) + (q[1] - a[1] - t * ab[1]).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mean = roots.iter().map(|&q| to_path(q)).sum::<f64>() / roots.len() as f64;
    let end = *roots.last().unwrap();
    let miss = ((end[0] - 6.0).powi(2) + (end[1] - 8.0).powi(2)).sqrt();
    eprintln!(
        "{label}: path of {:.0} m followed in {:.1} s, mean distance {mean:.3} m, ends {miss:.2} m from its end",
        path.length(),
        m.poses.len() as f64 / table.fps
    );
    assert!(
        m.poses.len() < frames(&table, 60),
        "{label}: never reached the path's end"
    );
    assert!(mean < 0.1, "{label}: mean distance to the path {mean} m");
    assert!(miss < 1.0, "{label}: ended {miss} m from the path's end");
}

#[test]
fn sample_meets_the_quality_bars() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    quality_bars(&db, "sample");
}

#[test]
fn sample_follows_a_path() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    follows_a_path(&db, "sample");
}

fn cmu_16() -> Database {
    Database::load_dir(&common::cmu_16("synthesis cmu"), None, 120.0).unwrap()
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_meets_the_quality_bars() {
    quality_bars(&cmu_16(), "cmu 16");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_follows_a_path() {
    follows_a_path(&cmu_16(), "cmu 16");
}

/// The same bars on CMU subjects 16, 09 and 02 as one database (09's and 02's clips carried
/// onto 16's skeleton, coarse-to-fine search at this size): carried motion blends as the
/// subject's own does.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_three_subjects_meet_the_quality_bars() {
    let root = common::mocap_dir("synthesis three subjects");
    let dirs: Vec<_> = ["16", "09", "02"].iter().map(|s| root.join(s)).collect();
    let db = Database::load_subjects(&dirs, None, 120.0).unwrap();
    assert_eq!(db.frame_count(), 33_966);
    quality_bars(&db, "cmu 16+09+02");
}

fn bandai() -> Database {
    let dir = common::mocap_root("synthesis bandai").join("bandai/locomotion-normal");
    Database::load_dir(&dir, None, 120.0).unwrap()
}

/// The same bars on BVH capture at 30 fps: the graph's defaults are durations, so its windows
/// and blends last as long as on CMU's 120 fps.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn bandai_bvh_meets_the_quality_bars() {
    let db = bandai();
    assert_eq!(db.frame_count(), 21_791);
    assert!((db.fps() - 30.0).abs() < 1e-3);
    quality_bars(&db, "bandai");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn bandai_bvh_follows_a_path() {
    follows_a_path(&bandai(), "bandai");
}

#[test]
fn shorter_and_longer_blends_stay_continuous() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    let table = PoseTable::new(&db);
    let source: Vec<_> = db.clips.iter().map(|c| c.poses()).collect();
    let src = motion_stats(&db.skeleton, &source, table.fps);
    for blend in [1, 10, 80, 200] {
        let o = SynthesisOptions {
            frames: 120 * 120,
            seed: Some(3),
            blend: Some(blend),
            ..Default::default()
        };
        let m = synthesize(&db, &g, &table, &o);
        let s = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), table.fps);
        assert_eq!(m.poses.len(), 120 * 120);
        assert!(
            s.root_step_max <= 1.5 * src.root_step_p999,
            "blend {blend}: {s:?} vs {src:?}"
        );
        assert!(!m.transitions.is_empty());
    }
}
