//! Dear transitions against cheap ones (issue 25): on a database of several subjects, random
//! walks of `--minutes` per seed, with the graph's transitions played by a blend (the default)
//! and by inertialization (`TransitionStyle::Inertialize`, half-lives from `--halflives`), and
//! the p99 joint acceleration of each seed over the source's. A graph of many subjects needs
//! bridges (costly transitions joining otherwise separate parts); a blend as long as the
//! cheapest transitions' shows their cost as acceleration, which an average over seeds hides.
//!
//! `cargo run --release --example transitions -- [--db DIR …] [--seeds N] [--minutes M]
//! [--halflives 0.1,0.2]` (default: CMU 16, 09 and 02 under `$MOCAP_DIR`, else
//! `../shared/mocap/cmu`).

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::synthesis::{
    PoseTable, SynthesisOptions, TransitionStyle, motion_stats, synthesize,
};
use std::path::PathBuf;

fn args_of(name: &str) -> Vec<String> {
    let args: Vec<String> = std::env::args().collect();
    args.windows(2)
        .filter(|w| w[0] == name)
        .map(|w| w[1].clone())
        .collect()
}

fn main() {
    let root = std::env::var_os("MOCAP_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"),
        PathBuf::from,
    );
    let mut dirs: Vec<PathBuf> = args_of("--db").into_iter().map(PathBuf::from).collect();
    if dirs.is_empty() {
        dirs = ["16", "09", "02"].iter().map(|s| root.join(s)).collect();
    }
    let seeds: u64 = args_of("--seeds")
        .first()
        .map_or(6, |s| s.parse().expect("--seeds"));
    let minutes: f64 = args_of("--minutes")
        .first()
        .map_or(3.0, |s| s.parse().expect("--minutes"));
    let halflives: Vec<f64> = args_of("--halflives").first().map_or(vec![0.1, 0.2], |s| {
        s.split(',')
            .map(|h| h.parse().expect("--halflives"))
            .collect()
    });
    let db = Database::load_subjects(&dirs, None, 120.0).expect("database");
    let graph = build_graph(&db, &GraphParams::default()).expect("graph");
    let table = PoseTable::new(&db);
    let fps = db.fps();
    let bridges = graph.edges.iter().filter(|e| e.bridge).count();
    println!(
        "{} folders: {} clips, {} frames, {} nodes, {} transitions ({} bridges)",
        dirs.len(),
        db.clips.len(),
        db.frame_count(),
        graph.nodes.len(),
        graph
            .edges
            .iter()
            .filter(|e| e.kind == bevy_motion_graph::graph::EdgeKind::Transition)
            .count(),
        bridges
    );
    let pieces: Vec<Vec<_>> = db.clips.iter().map(|c| c.poses()).collect();
    let source = motion_stats(&db.skeleton, &pieces, fps);
    println!("source: accel p99 {:.4} m/frame²", source.accel_p99);
    let mut styles = vec![("blend".to_string(), TransitionStyle::Blend, 0.1)];
    styles.extend(halflives.iter().map(|&h| {
        (
            format!("inertialize {h} s"),
            TransitionStyle::Inertialize,
            h,
        )
    }));
    for (label, transitions, halflife) in styles {
        let ratios: Vec<f32> = (1..=seeds)
            .map(|seed| {
                let options = SynthesisOptions {
                    frames: (minutes * 60.0 * fps) as usize,
                    seed: Some(seed),
                    transitions,
                    inertia_halflife: halflife,
                    ..Default::default()
                };
                let m = synthesize(&db, &graph, &table, &options);
                assert!(
                    m.poses.iter().all(|p| p.root_translation.is_finite()
                        && p.rotations.iter().all(|q| q.is_finite())),
                    "non-finite pose"
                );
                let s = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), fps);
                s.accel_p99 / source.accel_p99
            })
            .collect();
        let worst = ratios.iter().copied().fold(0.0f32, f32::max);
        let shown: Vec<String> = ratios.iter().map(|r| format!("{r:.2}")).collect();
        println!(
            "{label}: p99 joint acceleration / source's by seed {} (worst {worst:.2}×)",
            shown.join(" ")
        );
    }
}
