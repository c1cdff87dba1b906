//! The parameter study: how the blend window and the segment length change synthesized motion.
//! Five minutes (seed 11) per setting on CMU subject 16 (`$MOCAP_DIR/16`, default
//! `../shared/mocap/cmu/16`; the bundled sample without it); prints a Markdown table.
//!
//! `cargo run --release --example study`

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphMode, GraphParams, build_graph};
use bevy_motion_graph::synthesis::{PoseTable, SynthesisOptions, motion_stats, synthesize};
use std::collections::HashSet;
use std::path::PathBuf;

fn main() {
    let root = std::env::var_os("MOCAP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"));
    let (dir, label) = if root.join("16").is_dir() {
        (root.join("16"), "CMU 16")
    } else {
        (
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample"),
            "sample",
        )
    };
    let db = Database::load_dir(&dir, None, 120.0).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let table = PoseTable::new(&db);
    let source: Vec<_> = db.clips.iter().map(|c| c.poses()).collect();
    let src = motion_stats(&db.skeleton, &source, table.fps);
    println!(
        "{label}: source accel p99 {:.4} m/frame², root step p99.9 {:.4} m/frame, toe slide {:.2} mm/frame\n",
        src.accel_p99,
        src.root_step_p999,
        src.toe_slide * 1000.0
    );
    println!(
        "| graph | blend (frames) | nodes | transitions / min | accel p99 / source | root step max / source p99.9 | toe slide raw → cleaned (mm/frame) | nodes visited in 10 min |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let transitions = |window: usize| GraphParams {
        window,
        ..Default::default()
    };
    let segments = |window: usize, segment: usize| GraphParams {
        mode: GraphMode::Segments,
        window,
        segment,
        ..Default::default()
    };
    let settings: Vec<(String, GraphParams, Option<usize>)> = vec![
        ("transition points, window 20".into(), transitions(20), None),
        (
            "transition points, window 40 (default)".into(),
            transitions(40),
            None,
        ),
        ("transition points, window 80".into(), transitions(80), None),
        (
            "transition points, window 40".into(),
            transitions(40),
            Some(10),
        ),
        (
            "transition points, window 40".into(),
            transitions(40),
            Some(80),
        ),
        ("segments of 60, window 20".into(), segments(20, 60), None),
        ("segments of 120, window 20".into(), segments(20, 120), None),
        ("segments of 240, window 20".into(), segments(20, 240), None),
        ("segments of 120, window 40".into(), segments(40, 120), None),
    ];
    for (name, params, blend) in settings {
        let Ok(g) = build_graph(&db, &params) else {
            println!("| {name} | {blend:?} | no graph | | | | | |");
            continue;
        };
        let run = |cleanup: bool, frames: usize, seed: u64| {
            synthesize(
                &db,
                &g,
                &table,
                &SynthesisOptions {
                    frames,
                    seed: Some(seed),
                    blend,
                    cleanup,
                    ..Default::default()
                },
            )
        };
        let raw = run(false, 36_000, 11);
        let clean = run(true, 36_000, 11);
        let r = motion_stats(&db.skeleton, std::slice::from_ref(&raw.poses), table.fps);
        let c = motion_stats(&db.skeleton, std::slice::from_ref(&clean.poses), table.fps);
        let long = run(false, 72_000, 5);
        let seen: HashSet<u32> = long.nodes.iter().copied().collect();
        println!(
            "| {name} | {} | {} | {:.0} | {:.2} | {:.2} | {:.2} → {:.2} | {:.0} % |",
            blend.unwrap_or(params.window),
            g.nodes.len(),
            clean.transitions.len() as f64 / 5.0,
            c.accel_p99 / src.accel_p99,
            c.root_step_max / src.root_step_p999,
            r.toe_slide * 1000.0,
            c.toe_slide * 1000.0,
            100.0 * seen.len() as f64 / g.nodes.len() as f64
        );
    }
}
