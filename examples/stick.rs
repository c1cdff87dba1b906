//! How fast motion answers a player's stick (issue 25's measures, `synthesis::stick_response`),
//! with the quality bars beside: random sticks of `--minutes` (a command every 2.5–4.5 s:
//! turns, pace changes and stops; `--walk-run` for data that never stands, as Bandai's; a new
//! heading every 1.5–3 s for the on-heading share), played through the graph alone and with
//! motion matching (`--transitions inertialize` plays the graph's own transitions by
//! inertialization). The figures of `docs/measurements.md` ("A player's stick").
//!
//! `cargo run --release --example stick -- [--db DIR] [--bvh] [--minutes M] [--seeds N]
//! [--walk-run] [--transitions blend|inertialize] [--write-stick FILE]`, and the settings
//! studied: `--weights TP,TD,FP,FV,HV[,PAST] --margin M --min-between S --adjust RAD_S
//! --adjust-halflife S --interval S --trajectory-halflife S --pace-halflife S
//! --pace-overshoot F --inertia-halflife S --root-halflife S` (default `$MOCAP_DIR/16`, else `../shared/mocap/cmu/16`).

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::synthesis::matching::MatchConfig;
use bevy_motion_graph::synthesis::{
    PoseTable, Stick, StickMix, StickResponse, SynthesisOptions, TransitionStyle, ground_track,
    motion_stats, percentile, stick_response, synthesize, turn_rates,
};
use std::path::PathBuf;
use std::time::Instant;

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn flag(name: &str) -> bool {
    std::env::args().any(|a| a == name)
}

fn main() {
    let dir = arg("--db").map(PathBuf::from).unwrap_or_else(|| {
        std::env::var_os("MOCAP_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| {
                PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu")
            })
            .join("16")
    });
    let minutes: f64 = arg("--minutes").map_or(5.0, |m| m.parse().expect("--minutes"));
    let seeds: u64 = arg("--seeds").map_or(3, |m| m.parse().expect("--seeds"));
    // `--weights TP,TD,FP,FV,HV[,PAST]` and `--margin M`: the matching settings studied.
    let mut config = MatchConfig::default();
    if let Some(w) = arg("--weights") {
        let w: Vec<f32> = w
            .split(',')
            .map(|x| x.parse().expect("--weights"))
            .collect();
        config.weights = bevy_motion_graph::synthesis::matching::MatchWeights {
            trajectory_positions: w[0],
            trajectory_directions: w[1],
            foot_positions: w[2],
            foot_velocities: w[3],
            hip_velocity: w[4],
            past_trajectory: w.get(5).copied().unwrap_or(1.0),
        };
    }
    if let Some(m) = arg("--margin") {
        config.margin = m.parse().expect("--margin");
    }
    let halflife: f64 =
        arg("--inertia-halflife").map_or(0.1, |h| h.parse().expect("--inertia-halflife"));
    if let Some(m) = arg("--min-between") {
        config.min_between_jumps = m.parse().expect("--min-between");
    }
    if let Some(m) = arg("--adjust") {
        config.adjust_rate = m.parse().expect("--adjust");
    }
    if let Some(m) = arg("--adjust-halflife") {
        config.adjust_halflife = m.parse().expect("--adjust-halflife");
    }
    if let Some(m) = arg("--interval") {
        config.interval = m.parse().expect("--interval");
    }
    if let Some(m) = arg("--pace-halflife") {
        config.pace_halflife = m.parse().expect("--pace-halflife");
    }
    if let Some(m) = arg("--pace-overshoot") {
        config.pace_overshoot = m.parse().expect("--pace-overshoot");
    }
    if let Some(m) = arg("--trajectory-halflife") {
        config.halflife = m.parse().expect("--trajectory-halflife");
    }
    let transitions = match arg("--transitions").as_deref() {
        Some("inertialize") => TransitionStyle::Inertialize,
        _ => TransitionStyle::Blend,
    };
    let t = Instant::now();
    let db = if flag("--bvh") {
        Database::load_bvh_dir(&dir, None).expect("database")
    } else {
        Database::load_dir(&dir, None, 120.0).expect("database")
    };
    let graph = build_graph(&db, &GraphParams::default()).expect("graph");
    let table = PoseTable::new(&db);
    let fps = db.fps();
    println!(
        "{}: {} clips, {} frames at {fps} fps, {} nodes; ready in {:.1} s",
        dir.display(),
        db.clips.len(),
        db.frame_count(),
        graph.nodes.len(),
        t.elapsed().as_secs_f64()
    );
    // The source's bars.
    let pieces: Vec<Vec<_>> = db.clips.iter().map(|c| c.poses()).collect();
    let source = motion_stats(&db.skeleton, &pieces, fps);
    let mut rates: Vec<f64> = pieces
        .iter()
        .flat_map(|p| turn_rates(&ground_track(p), fps))
        .collect();
    let source_turn = bevy_motion_graph::stats::quantile(&mut rates, 0.999).unwrap_or(0.0);
    println!(
        "source: accel p99 {:.4} m/frame, toe slide {:.4} m/frame, root step p99.9 {:.4} m, turning p99.9 {:.2} rad/s",
        source.accel_p99, source.toe_slide, source.root_step_p999, source_turn
    );
    let mix = if flag("--walk-run") {
        StickMix::walking_and_running()
    } else {
        StickMix::standing_and_running()
    };
    let seconds = minutes * 60.0;
    if let Some(file) = arg("--write-stick") {
        let stick = Stick::random(1, seconds, &mix);
        std::fs::write(&file, serde_json::to_string(stick.commands()).unwrap()).unwrap();
        println!("wrote {file}");
    }
    let runs = if flag("--matching-only") { 1 } else { 0 };
    for (label, matching) in [("graph alone", None), ("with matching", Some(config))]
        .into_iter()
        .skip(runs)
    {
        for (mix_name, mix) in [
            ("commands", mix.clone()),
            ("looking around", StickMix::looking_around()),
        ] {
            let mut all = StickResponse::default();
            let (mut jumps, mut graph_edges, mut frames) = (0, 0, 0);
            let mut worst_accel: f32 = 0.0;
            let mut worst_slide: f32 = 0.0;
            let mut worst_step: f32 = 0.0;
            let mut worst_turn: f64 = 0.0;
            // Each seed's p99.9 turning and p99 acceleration: a short seed's p99.9 is one or
            // two events, so the median seed is printed beside the worst.
            let (mut turns, mut accels) = (Vec::new(), Vec::new());
            let mut on = Vec::new();
            let t = Instant::now();
            for seed in 1..=seeds {
                let stick = Stick::random(seed, seconds, &mix);
                let options = SynthesisOptions {
                    frames: (seconds * fps) as usize,
                    seed: Some(seed),
                    stick: Some(stick.clone()),
                    matching,
                    transitions,
                    inertia_halflife: halflife,
                    root_inertia_halflife: arg("--root-halflife")
                        .map(|h| h.parse().expect("--root-halflife")),
                    ..Default::default()
                };
                let m = synthesize(&db, &graph, &table, &options);
                let r = stick_response(&ground_track(&m.poses), fps, &stick);
                all.add(&r);
                on.push(r.on_heading);
                worst_turn = worst_turn.max(r.turn_rate_p999);
                turns.push(r.turn_rate_p999 / source_turn);
                let s = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), fps);
                worst_accel = worst_accel.max(s.accel_p99);
                accels.push((s.accel_p99 / source.accel_p99) as f64);
                worst_slide = worst_slide.max(s.toe_slide);
                worst_step = worst_step.max(s.root_step_max);
                jumps += m.jumps;
                graph_edges += m.transitions.len() - m.jumps;
                frames += m.poses.len();
                assert!(
                    m.poses.iter().all(|p| p.root_translation.is_finite()
                        && p.rotations.iter().all(|q| q.is_finite()))
                );
            }
            let p = |v: &[f64], q| percentile(v, q).map_or("-".into(), |x| format!("{x:.2}"));
            println!(
                "{label}, {mix_name} ({seeds} × {minutes} min, {:.1} s): heading p50 {} p95 {} s, missed {}/{}; pace p50 {} p95 {} s, missed {}/{}; on heading {:.0} % (worst seed {:.0} %); turning p99.9 {:.2}× source (median seed {:.2}×); accel p99 {:.2}× source (median seed {:.2}×), toe slide {:.2}×, largest root step {:.2}× source p99.9; {:.1} jumps and {:.1} graph transitions a minute",
                t.elapsed().as_secs_f64(),
                p(&all.heading_times, 0.5),
                p(&all.heading_times, 0.95),
                all.heading_missed(),
                all.heading_asked,
                p(&all.pace_times, 0.5),
                p(&all.pace_times, 0.95),
                all.pace_missed(),
                all.pace_asked,
                100.0 * on.iter().sum::<f64>() / on.len() as f64,
                100.0 * on.iter().cloned().fold(1.0, f64::min),
                worst_turn / source_turn,
                percentile(&turns, 0.5).unwrap_or(0.0),
                worst_accel / source.accel_p99,
                percentile(&accels, 0.5).unwrap_or(0.0),
                worst_slide / source.toe_slide,
                worst_step / source.root_step_p999,
                jumps as f64 / (frames as f64 / fps / 60.0),
                graph_edges as f64 / (frames as f64 / fps / 60.0),
            );
            if !all.paces_missed.is_empty() {
                // Which changes were missed: from what pace to what, m/s, the commonest first.
                let mut by: Vec<(String, usize)> = Vec::new();
                for [a, b] in &all.paces_missed {
                    let key = format!("{a:.1} → {b:.1}");
                    match by.iter_mut().find(|(k, _)| *k == key) {
                        Some((_, n)) => *n += 1,
                        None => by.push((key, 1)),
                    }
                }
                by.sort_by_key(|b| std::cmp::Reverse(b.1));
                let by: Vec<String> = by.iter().map(|(k, n)| format!("{k} m/s: {n}")).collect();
                println!("  paces missed by change: {}", by.join(", "));
            }
        }
    }
}
