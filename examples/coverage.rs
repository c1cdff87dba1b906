//! What a graph keeps of each kind of motion, and what a random walk over it plays: clips and
//! frames kept, bridges and their cost, the speed histogram of the source, of the kept frames
//! and of ten minutes of random walk, jumps, and the quality bars overall and inside bridge
//! blends. The figures of `docs/measurements.md` ("Every kind of motion").
//!
//! `cargo run --release --example coverage -- [--db DIR] [--minutes M] [--seed S]
//! [--window FRAMES] [--bridge-cap X] [--plain-threshold] [--continuation-share P] [--exhaustive]
//! [--speeds [--targets A,B]]` (default
//! `$MOCAP_DIR/16`, else `../shared/mocap/cmu/16`). `--speeds` measures speed requests instead of
//! the random walk.

use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, MotionGraph, build_graph};
use bevy_motion_graph::motion::speed_histogram;
use bevy_motion_graph::skeleton::{JointTransforms, Pose, forward_kinematics};
use bevy_motion_graph::stats::quantile;
use bevy_motion_graph::synthesis::{
    PoseTable, SynthesisOptions, ground_speeds, motion_stats, synthesize,
};
use std::path::PathBuf;
use std::time::Instant;

/// Speed histogram bin edges (m/s).
const EDGES: [f32; 6] = [0.3, 0.9, 1.5, 2.2, 3.0, 4.0];

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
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
    let minutes: f64 = arg("--minutes")
        .and_then(|m| m.parse().ok())
        .unwrap_or(10.0);
    let seed: u64 = arg("--seed").and_then(|m| m.parse().ok()).unwrap_or(7);
    let db = Database::load_dir(&dir, None, 120.0).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let mut params = GraphParams::default();
    if let Some(w) = arg("--window").and_then(|w| w.parse().ok()) {
        params.window = w;
        params.frame_rate = None;
    }
    if let Some(c) = arg("--bridge-cap").and_then(|c| c.parse::<f64>().ok()) {
        params.bridge_cap = (c > 1.0).then_some(c);
    }
    if std::env::args().any(|a| a == "--plain-threshold") {
        params.pace_threshold = false;
    }
    if let Some(p) = arg("--continuation-share").and_then(|p| p.parse().ok()) {
        params.continuation_share = p;
    }
    if std::env::args().any(|a| a == "--exhaustive") {
        params.exhaustive = true;
    }
    let t = Instant::now();
    let g = build_graph(&db, &params).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let build_s = t.elapsed().as_secs_f64();
    report_graph(&db, &g, build_s);
    let table = PoseTable::new(&db);
    let fps = table.fps;
    let frames = (minutes * 60.0 * fps) as usize;
    let m = synthesize(
        &db,
        &g,
        &table,
        &SynthesisOptions {
            frames,
            seed: Some(seed),
            ..Default::default()
        },
    );
    if std::env::args().any(|a| a == "--speeds") {
        speed_control(&db, &g, &table);
        return;
    }
    let speeds = window_speeds(&m.poses, fps);
    let share = |f: &dyn Fn(f32) -> bool| {
        speeds.iter().filter(|&&s| f(s)).count() as f64 / speeds.len().max(1) as f64 * 100.0
    };
    let jumps = m
        .nodes
        .iter()
        .filter(|&&n| g.motion[n as usize].is_jump())
        .count();
    println!(
        "random walk, {minutes} min (seed {seed}): {:.1} % of 0.5 s windows above 2.2 m/s, {:.1} % below 0.3 m/s; {jumps} jump nodes entered; {} transitions ({} bridges)",
        share(&|s| s > 2.2),
        share(&|s| s < 0.3),
        m.transitions.len(),
        m.transitions.iter().filter(|t| t.bridge).count(),
    );
    println!("walk speed histogram: {}", histogram(&speeds));
    let mut visited = vec![false; g.nodes.len()];
    for &n in &m.nodes {
        visited[n as usize] = true;
    }
    println!(
        "nodes visited: {:.1} % of {} (continuation share {})",
        visited.iter().filter(|&&v| v).count() as f64 / g.nodes.len().max(1) as f64 * 100.0,
        g.nodes.len(),
        g.params.continuation_share
    );
    let source: Vec<_> = db.clips.iter().map(|c| c.poses()).collect();
    let src = motion_stats(&db.skeleton, &source, fps);
    let syn = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), fps);
    let accel = frame_accelerations(&db, &m.poses);
    let blend = g.params.window;
    let mut in_bridges: Vec<f32> = Vec::new();
    for tr in m.transitions.iter().filter(|t| t.bridge) {
        let s = (tr.time_s * fps) as usize;
        in_bridges.extend(accel.iter().skip(s).take(blend));
    }
    println!(
        "quality: accel p99 {:.4} (source {:.4}, x{:.2}); inside bridge blends p99 {:.4} (x{:.2}, {} frames); root step max {:.4} (source p99.9 {:.4}, x{:.2}); toe slide {:.2} mm/frame (source {:.2})",
        syn.accel_p99,
        src.accel_p99,
        syn.accel_p99 / src.accel_p99,
        quantile(&mut in_bridges.clone(), 0.99).unwrap_or(0.0),
        quantile(&mut in_bridges.clone(), 0.99).unwrap_or(0.0) / src.accel_p99,
        in_bridges.len(),
        syn.root_step_max,
        src.root_step_p999,
        syn.root_step_max / src.root_step_p999,
        syn.toe_slide * 1000.0,
        src.toe_slide * 1000.0
    );
}

/// `--speed` for 3.0, 1.0 and 0 m/s, 30 s each: the median speed after the first 3 s; then 50
/// requests at random moments of a random walk (speeds 0, 1 and 3 m/s in turn, or those of
/// `--targets A,B,…`; seeded): the time until the half-second ground speed first enters the
/// band (±25 %, or below 0.3 m/s for 0).
fn speed_control(db: &Database, g: &MotionGraph, table: &PoseTable) {
    use bevy_motion_graph::synthesis::{Controller, Player, PlayerConfig};
    let fps = table.fps;
    let in_band = |target: f64, v: f32| {
        if target == 0.0 {
            v < 0.3
        } else {
            (v as f64 - target).abs() <= 0.25 * target
        }
    };
    for target in [3.0, 1.0, 0.0] {
        let m = synthesize(
            db,
            g,
            table,
            &SynthesisOptions {
                frames: (30.0 * fps) as usize,
                seed: Some(3),
                speed: Some(target),
                ..Default::default()
            },
        );
        let mut v = window_speeds(&m.poses, fps);
        let after: Vec<f32> = v.split_off(6);
        let inside = after.iter().filter(|&&s| in_band(target, s)).count();
        println!(
            "--speed {target}: median {:.2} m/s after 3 s; {:.0} % of half-seconds in the band",
            quantile(&mut after.clone(), 0.5).unwrap_or(0.0),
            inside as f64 / after.len().max(1) as f64 * 100.0
        );
    }
    let mut times = Vec::new();
    let mut missed = 0;
    let (mut pose, mut scratch) = (Pose::rest(&db.skeleton), Pose::rest(&db.skeleton));
    let targets: Vec<f64> = arg("--targets")
        .map(|t| t.split(',').filter_map(|v| v.parse().ok()).collect())
        .unwrap_or_else(|| vec![0.0, 1.0, 3.0]);
    for r in 0..50u64 {
        let target = targets[r as usize % targets.len().max(1)];
        let mut c = Controller::new(Some(100 + r));
        let mut p = Player::new(
            g,
            table,
            &mut c,
            None,
            Default::default(),
            PlayerConfig::default(),
        );
        // A random walk of 5 to 25 s, then the request.
        let warm = ((5.0 + (r * 7 % 21) as f64) * fps) as usize;
        for _ in 0..warm {
            p.advance(g, table, &mut c, 1.0, |_| {});
        }
        c.speed = Some(target);
        let half = (fps / 2.0) as usize;
        let mut roots = Vec::new();
        let mut found = None;
        for i in 0..(20.0 * fps) as usize {
            p.sample(table, &mut pose, &mut scratch);
            roots.push(pose.root_translation);
            if i >= half {
                let d = roots[i] - roots[i - half];
                let v = (d.x * d.x + d.z * d.z).sqrt() * 2.0;
                if in_band(target, v) {
                    found = Some(i as f64 / fps);
                    break;
                }
            }
            p.advance(g, table, &mut c, 1.0, |_| {});
        }
        match found {
            Some(t) => times.push(t as f32),
            None => missed += 1,
        }
    }
    println!(
        "50 requests: time to the band p50 {:.2} s, p95 {:.2} s ({missed} never within 20 s)",
        quantile(&mut times.clone(), 0.5).unwrap_or(f32::NAN),
        quantile(&mut times.clone(), 0.95).unwrap_or(f32::NAN),
    );
}

fn report_graph(db: &Database, g: &MotionGraph, build_s: f64) {
    let kept = g.frames_kept_per_clip();
    let clips_25 = g
        .clips
        .iter()
        .zip(&kept)
        .filter(|(c, k)| **k as f64 >= 0.25 * c.frames as f64)
        .count();
    let total: usize = kept.iter().sum();
    let bridges: Vec<f64> = g
        .edges
        .iter()
        .filter(|e| e.bridge)
        .map(|e| e.cost)
        .collect();
    let t = g.report.threshold;
    let mut rel: Vec<f64> = bridges.iter().map(|c| c / t).collect();
    println!(
        "{} clips, {} frames at {} fps; build {build_s:.3} s; {} nodes, {} transitions, {} bridges (cost / threshold: median {:.2}, max {:.2})",
        db.clips.len(),
        db.frame_count(),
        db.fps(),
        g.nodes.len(),
        g.transition_count(),
        bridges.len(),
        quantile(&mut rel.clone(), 0.5).unwrap_or(0.0),
        rel.iter_mut().fold(0.0f64, |a, b| a.max(*b)),
    );
    println!(
        "clips keeping >= 25 % of their frames: {clips_25} of {}; frames kept {total} ({:.1} %)",
        g.clips.len(),
        total as f64 / db.frame_count() as f64 * 100.0
    );
    let source: Vec<f32> = g.frame_motion.iter().map(|m| m.speed).collect();
    let starts = g.clip_starts();
    let inside: Vec<f32> = (0..g.nodes.len())
        .flat_map(|n| g.node_frame_motion(&starts, n).iter().map(|m| m.speed))
        .collect();
    println!("source speed histogram: {}", histogram(&source));
    println!("kept speed histogram:   {}", histogram(&inside));
    let jumps = g.motion.iter().filter(|m| m.is_jump()).count();
    println!("jump nodes: {jumps}");
    // Sustained pace: the frames of the largest cycle among nodes at least this fast.
    for pace in [2.2f32, 2.6, 3.0] {
        let mut h = petgraph::graph::DiGraph::<(), ()>::new();
        let ids: Vec<_> = g.nodes.iter().map(|_| h.add_node(())).collect();
        for e in &g.edges {
            let (a, b) = (e.from as usize, e.to as usize);
            if g.motion[a].speed >= pace && g.motion[b].speed >= pace {
                h.add_edge(ids[a], ids[b], ());
            }
        }
        let best = petgraph::algo::tarjan_scc(&h)
            .into_iter()
            .filter(|c| {
                c.len() > 1
                    || g.edges.iter().any(|e| {
                        e.from == e.to
                            && e.from as usize == c[0].index()
                            && g.motion[e.from as usize].speed >= pace
                    })
            })
            .map(|c| c.iter().map(|n| g.nodes[n.index()].len()).sum::<usize>())
            .max()
            .unwrap_or(0);
        println!("largest cycle of nodes >= {pace} m/s: {best} frames");
    }
}

fn histogram(speeds: &[f32]) -> String {
    let h = speed_histogram(speeds, &EDGES);
    let mut labels = vec![format!("<{}", EDGES[0])];
    labels.extend(EDGES.windows(2).map(|w| format!("{}-{}", w[0], w[1])));
    labels.push(format!(">{}", EDGES[EDGES.len() - 1]));
    labels
        .iter()
        .zip(h)
        .map(|(l, v)| format!("{l}: {:.1} %", v * 100.0))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Ground speed (m/s) of the root over consecutive half-second windows.
fn window_speeds(poses: &[Pose], fps: f64) -> Vec<f32> {
    ground_speeds(poses, fps, 0.5)
}

/// The largest joint acceleration (m/frame²) at each frame (0 at the ends).
fn frame_accelerations(db: &Database, poses: &[Pose]) -> Vec<f32> {
    let mut fk = JointTransforms::default();
    let pos: Vec<Vec<glam::Vec3>> = poses
        .iter()
        .map(|p| {
            forward_kinematics(&db.skeleton, p, &mut fk);
            fk.positions.clone()
        })
        .collect();
    (0..pos.len())
        .map(|t| {
            if t == 0 || t + 1 >= pos.len() {
                return 0.0;
            }
            (0..pos[t].len())
                .map(|j| (pos[t + 1][j] - 2.0 * pos[t][j] + pos[t - 1][j]).length())
                .fold(0.0, f32::max)
        })
        .collect()
}
