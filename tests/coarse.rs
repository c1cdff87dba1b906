//! Coarse-to-fine search against the full-rate search on CMU subject 16 (the large-database
//! issue): searching the distance matrix at 30 fps and refining at 120 (the default above
//! 30,000 frames), the transitions found, their costs and what the graph keeps must stay close
//! to the exhaustive full-rate build's.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{EdgeKind, GraphParams, MotionGraph, build_graph};

/// A transition: source `(clip, frame)`, target `(clip, frame)`, cost.
type Transition = ((u32, u32), (u32, u32), f64);

/// The threshold transitions of `g` (bridges left out).
fn transitions(g: &MotionGraph) -> Vec<Transition> {
    g.edges
        .iter()
        .filter(|e| e.kind == EdgeKind::Transition && !e.bridge)
        .map(|e| {
            (
                (e.source.clip, e.source.frame),
                (e.target.clip, e.target.frame),
                e.cost,
            )
        })
        .collect()
}

/// For each transition of `reference`, the cost of the closest transition of `other` leaving
/// the same clip within `tolerance` frames of it and entering the same clip within
/// `tolerance` frames of its target (`None`: not found).
fn matches(reference: &[Transition], other: &[Transition], tolerance: u32) -> Vec<Option<f64>> {
    reference
        .iter()
        .map(|(s, t, _)| {
            other
                .iter()
                .filter(|(s2, t2, _)| {
                    s2.0 == s.0
                        && t2.0 == t.0
                        && s2.1.abs_diff(s.1) <= tolerance
                        && t2.1.abs_diff(t.1) <= tolerance
                })
                .min_by_key(|(s2, t2, _)| s2.1.abs_diff(s.1) + t2.1.abs_diff(t.1))
                .map(|m| m.2)
        })
        .collect()
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn coarse_search_finds_what_the_full_rate_search_finds_on_cmu_16() {
    let db = Database::load_dir(&common::cmu_16("coarse"), None, 120.0).unwrap();
    // Searched at 30 fps whatever the size (by default only databases over 30,000 frames are).
    let coarse = build_graph(
        &db,
        &GraphParams {
            coarse_above: 0,
            ..GraphParams::default()
        },
    )
    .unwrap();
    let full = build_graph(
        &db,
        &GraphParams {
            coarse_rate: None,
            ..GraphParams::default()
        },
    )
    .unwrap();
    // The coarse stream compares a sixteenth of the cells.
    let ratio = full.report.pairs_compared as f64 / coarse.report.pairs_compared as f64;
    assert!(ratio > 12.0, "coarse compared only {ratio:.1}× fewer cells");

    let (tc, tf) = (transitions(&coarse), transitions(&full));
    // Within a quarter window (the cut spacing: transitions closer than that are the same
    // transition placed on another cut).
    let tolerance = (full.params.window / 4) as u32;
    let found = matches(&tf, &tc, tolerance);
    let share = found.iter().filter(|m| m.is_some()).count() as f64 / tf.len() as f64;
    let mut rel: Vec<f64> = found
        .iter()
        .zip(&tf)
        .filter_map(|(m, t)| m.map(|c| (c - t.2) / t.2.max(1e-12)))
        .collect();
    rel.sort_by(f64::total_cmp);
    let median = rel[rel.len() / 2];
    // And the other way: what the coarse graph has that the full-rate one lacks.
    let extra = matches(&tc, &tf, tolerance)
        .iter()
        .filter(|m| m.is_none())
        .count();
    let kept = |g: &MotionGraph| g.report.frames_kept as f64 / g.report.frames as f64;
    eprintln!(
        "coarse-to-fine on CMU 16: {} of {} full-rate transitions found ({:.1} %), median cost \
         difference {:+.2} %, {} transitions the full-rate search lacks; thresholds {:.5} / \
         {:.5}; frames kept {:.1} % / {:.1} %; bridges {} / {}; cells {} / {}",
        found.iter().filter(|m| m.is_some()).count(),
        tf.len(),
        100.0 * share,
        100.0 * median,
        extra,
        coarse.report.threshold,
        full.report.threshold,
        100.0 * kept(&coarse),
        100.0 * kept(&full),
        coarse.report.bridges,
        full.report.bridges,
        coarse.report.pairs_compared,
        full.report.pairs_compared,
    );
    // Measured: 50 % within a quarter window, 59 % within a window; the rest are other
    // transitions between the same motions (the greedy placement takes other cuts once a few
    // differ), at the same costs.
    assert!(share >= 0.4, "coarse found {:.1} %", 100.0 * share);
    let within_window = matches(&tf, &tc, full.params.window as u32)
        .iter()
        .filter(|m| m.is_some())
        .count() as f64
        / tf.len() as f64;
    assert!(
        within_window >= 0.5,
        "{:.1} % within a window",
        100.0 * within_window
    );
    assert!(median.abs() <= 0.01, "median cost difference {median}");
    let mean_cost = |t: &[Transition], g: &MotionGraph| {
        t.iter().map(|x| x.2).sum::<f64>() / t.len() as f64 / g.report.threshold
    };
    let (mc, mf) = (mean_cost(&tc, &coarse), mean_cost(&tf, &full));
    eprintln!("mean transition cost / threshold: coarse {mc:.3}, full rate {mf:.3}");
    assert!(
        mc <= mf * 1.1,
        "coarse transitions cost {mc} of the threshold, full rate {mf}"
    );
    assert!(
        (coarse.report.threshold / full.report.threshold - 1.0).abs() <= 0.02,
        "thresholds {} and {}",
        coarse.report.threshold,
        full.report.threshold
    );
    // Frames kept: 73.4 % against 75.8 %.
    assert!(kept(&coarse) >= kept(&full) - 0.04);
}

/// The search bound (`GraphParams::search_frames`, 200,000 by default) raises the coarse step
/// only where more frames would be searched: CMU-sized databases keep their rates, a
/// LaFAN1-sized 30 fps one is searched at 10 fps, two million frames at 120 fps on every 11th.
#[test]
fn the_search_bound_raises_the_step_only_on_large_databases() {
    let d = GraphParams::default();
    // (fps, frames, step)
    let cases = [
        (120.0, 17_691, 1),     // CMU 16: full rate (under coarse_above)
        (120.0, 33_966, 4),     // CMU 16 + 09 + 02: 30 fps
        (30.0, 21_791, 1),      // Bandai: full rate
        (30.0, 199_920, 1),     // 30 fps, under the bound
        (30.0, 500_490, 3),     // LaFAN1-sized: 10 fps
        (120.0, 799_999, 4),    // 120 fps, 200,000 searched at 30 fps
        (120.0, 2_001_960, 11), // 182,000 searched
    ];
    for (fps, frames, step) in cases {
        assert_eq!(
            d.coarse_step(fps, frames),
            step,
            "{frames} frames at {fps} fps"
        );
        assert!(
            frames.div_ceil(step) <= 200_000,
            "{frames} frames at {fps} fps"
        );
    }
    let unbounded = GraphParams {
        search_frames: None,
        ..GraphParams::default()
    };
    assert_eq!(unbounded.coarse_step(30.0, 500_490), 1);
    assert_eq!(unbounded.coarse_step(120.0, 2_001_960), 4);
    let full_rate = GraphParams {
        coarse_rate: None,
        ..GraphParams::default()
    };
    assert_eq!(
        full_rate.coarse_step(30.0, 500_490),
        1,
        "--full-rate searches every frame"
    );
}
