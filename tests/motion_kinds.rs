//! Every kind of motion in one graph, and control by kind (the "whole database" issue): on CMU
//! subject 16 the default graph keeps the jogs, runs, jumps and standing as well as the walks;
//! a plain random walk spends time running, standing and jumping; a requested ground speed is
//! reached through the graph; on Bandai's BVH locomotion, walks and runs both. The runtime's
//! `DesiredSpeed` and `RequestAction` components drive the same controller.

mod common;

use bevy::prelude::*;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, MotionGraph, build_graph};
use bevy_motion_graph::prelude::{
    ActionStarted, CharacterMotion, DesiredSpeed, MotionCharacter, MotionDatabase, RequestAction,
};
use bevy_motion_graph::skeleton::Pose;
use bevy_motion_graph::stats::quantile;
use bevy_motion_graph::synthesis::{
    PoseTable, SynthesisOptions, Synthesized, ground_speeds, motion_stats, synthesize,
};
use common::app::wait_ready;

fn cmu_16() -> (Database, MotionGraph) {
    let db = Database::load_dir(&common::cmu_16("motion kinds"), None, 120.0).unwrap();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    (db, g)
}

/// Root ground speed (m/s) over consecutive half-second windows.
fn half_second_speeds(poses: &[Pose], fps: f64) -> Vec<f32> {
    ground_speeds(poses, fps, 0.5)
}

fn walk(
    db: &Database,
    g: &MotionGraph,
    t: &PoseTable,
    seconds: f64,
    speed: Option<f64>,
) -> Synthesized {
    synthesize(
        db,
        g,
        t,
        &SynthesisOptions {
            frames: (seconds * t.fps) as usize,
            seed: Some(7),
            speed,
            ..Default::default()
        },
    )
}

/// `--speed` for 30 s: the median half-second speed after the first 3 s.
fn median_speed(db: &Database, g: &MotionGraph, t: &PoseTable, target: f64) -> f32 {
    let m = walk(db, g, t, 30.0, Some(target));
    let mut v = half_second_speeds(&m.poses, t.fps).split_off(6);
    quantile(&mut v, 0.5).unwrap()
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_graph_keeps_every_kind_of_motion() {
    let (db, g) = cmu_16();
    let kept = g.frames_kept_per_clip();
    let clips_25 = g
        .clips
        .iter()
        .zip(&kept)
        .filter(|(c, k)| **k * 4 >= c.frames as usize)
        .count();
    let total: usize = kept.iter().sum();
    eprintln!(
        "cmu 16: {clips_25} of 58 clips keep 25 %, {total} frames ({:.1} %), {} bridges",
        total as f64 / db.frame_count() as f64 * 100.0,
        g.bridge_count()
    );
    assert!(
        clips_25 >= 52,
        "{clips_25} clips keep a quarter of their frames"
    );
    assert!(total * 4 >= db.frame_count() * 3, "{total} frames kept");
    assert!(g.bridge_count() > 0);
    for e in g.edges.iter().filter(|e| e.bridge) {
        assert!(e.cost > g.report.threshold, "a bridge under the threshold");
    }
    // Descriptors: one per frame and node; the runs are fast, the jumps airborne, the starts
    // of 16_31 (stand → walk) still.
    assert_eq!(g.frame_motion.len(), db.frame_count());
    assert_eq!(g.motion.len(), g.nodes.len());
    let clip = |name: &str| g.clips.iter().position(|c| c.name == name).unwrap() as u32;
    let mean_speed = |name: &str| {
        let c = clip(name);
        let frames: Vec<_> = (0..g.clips[c as usize].frames)
            .filter_map(|f| {
                g.frame_motion_at(bevy_motion_graph::graph::FrameRef { clip: c, frame: f })
            })
            .collect();
        frames.iter().map(|m| m.speed).sum::<f32>() / frames.len() as f32
    };
    assert!(
        mean_speed("16_45") > 2.5,
        "16_45 runs at {}",
        mean_speed("16_45")
    );
    assert!(mean_speed("16_15") < 1.7 && mean_speed("16_15") > 0.7);
    let start = g
        .frame_motion_at(bevy_motion_graph::graph::FrameRef {
            clip: clip("16_31"),
            frame: 5,
        })
        .unwrap();
    assert!(start.still, "16_31 starts standing: {start:?}");
    let jumps: Vec<_> = g
        .nodes
        .iter()
        .zip(&g.motion)
        .filter(|(_, m)| m.is_jump())
        .map(|(n, _)| g.clips[n.clip as usize].name.as_str())
        .collect();
    assert!(jumps.len() >= 5, "jump nodes: {jumps:?}");
    assert!(
        jumps.iter().all(|c| *c <= "16_10"),
        "a jump outside the jump clips: {jumps:?}"
    );
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_random_walk_runs_stands_and_jumps_within_the_quality_bars() {
    let (db, g) = cmu_16();
    let t = PoseTable::new(&db);
    let m = walk(&db, &g, &t, 600.0, None);
    let v = half_second_speeds(&m.poses, t.fps);
    let share =
        |f: &dyn Fn(f32) -> bool| v.iter().filter(|&&s| f(s)).count() as f64 / v.len() as f64;
    let (fast, still) = (share(&|s| s > 2.2), share(&|s| s < 0.3));
    let jumps = m
        .nodes
        .iter()
        .filter(|&&n| g.motion[n as usize].is_jump())
        .count();
    eprintln!(
        "cmu 16, 10 min: {:.1} % above 2.2 m/s, {:.1} % below 0.3 m/s, {jumps} jumps",
        fast * 100.0,
        still * 100.0
    );
    assert!(fast >= 0.05 && still >= 0.05, "fast {fast}, still {still}");
    assert!(jumps >= 3, "{jumps} jumps in ten minutes");
    let source: Vec<_> = db.clips.iter().map(|c| c.poses()).collect();
    let src = motion_stats(&db.skeleton, &source, t.fps);
    let syn = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), t.fps);
    assert!(syn.accel_p99 <= 1.1 * src.accel_p99, "{syn:?} vs {src:?}");
    assert!(
        syn.root_step_max <= 1.5 * src.root_step_p999,
        "{syn:?} vs {src:?}"
    );
    assert!(syn.toe_slide <= src.toe_slide, "{syn:?} vs {src:?}");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_reaches_a_requested_speed_through_the_graph() {
    let (db, g) = cmu_16();
    let t = PoseTable::new(&db);
    for target in [3.0, 1.0] {
        let v = median_speed(&db, &g, &t, target) as f64;
        eprintln!("cmu 16, --speed {target}: median {v:.2} m/s");
        assert!(
            (v - target).abs() <= 0.25 * target,
            "--speed {target}: median {v}"
        );
    }
    let v = median_speed(&db, &g, &t, 0.0);
    eprintln!("cmu 16, --speed 0: median {v:.2} m/s");
    assert!(v < 0.3, "--speed 0: median {v}");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn bandai_walks_and_runs_in_one_graph_and_reaches_both_speeds() {
    let dir = common::mocap_root("motion kinds bandai").join("bandai/locomotion-normal");
    let db = Database::load_dir(&dir, None, 120.0).unwrap();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    let t = PoseTable::new(&db);
    let m = walk(&db, &g, &t, 600.0, None);
    let v = half_second_speeds(&m.poses, t.fps);
    let share =
        |lo: f32, hi: f32| v.iter().filter(|&&s| s >= lo && s < hi).count() as f64 / v.len() as f64;
    let (walking, running) = (share(0.8, 1.5), share(2.2, 4.0));
    eprintln!(
        "bandai, 10 min: {:.1} % walking, {:.1} % running",
        walking * 100.0,
        running * 100.0
    );
    assert!(
        walking >= 0.3 && running >= 0.03,
        "walking {walking}, running {running}"
    );
    for target in [1.1, 2.8] {
        let v = median_speed(&db, &g, &t, target) as f64;
        eprintln!("bandai, --speed {target}: median {v:.2} m/s");
        assert!(
            (v - target).abs() <= 0.25 * target,
            "--speed {target}: median {v}"
        );
    }
}

/// A headless app with CMU subject 16's graph ready, under the name "cmu".
fn cmu_runtime(test: &str) -> App {
    let dir = common::cmu_16(test);
    let mut app = common::app::headless_app(dir.parent().unwrap(), Default::default());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new(
            "cmu",
            dir.file_name().unwrap().to_string_lossy(),
        ))
        .id();
    wait_ready(&mut app, db);
    app
}

/// What `ActionStarted` said.
#[derive(Resource, Default)]
struct Answers(Vec<bool>);

fn answers(mut read: MessageReader<ActionStarted>, mut seen: ResMut<Answers>) {
    seen.0.extend(read.read().map(|a| a.available));
}

/// The runtime: `DesiredSpeed` paces a character through the graph (its root speed, never the
/// playback rate), and a `RequestAction::Jump` plays one of the graph's jumps, is answered
/// (`ActionStarted`) and removed.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn runtime_desired_speed_and_actions() {
    let mut app = cmu_runtime("runtime pace");
    app.init_resource::<Answers>().add_systems(Last, answers);
    let c = app
        .world_mut()
        .spawn((
            MotionCharacter::new("cmu").with_seed(5),
            DesiredSpeed(3.0),
            RequestAction::Jump,
        ))
        .id();
    let mut track = Vec::new();
    let mut in_jump = false;
    for _ in 0..60 * 30 {
        app.update();
        track.push(app.world().get::<Transform>(c).unwrap().translation);
        let m = app.world().get::<CharacterMotion>(c).unwrap();
        in_jump |= m.graph().graph.motion[m.node()].is_jump();
    }
    assert_eq!(
        app.world().resource::<Answers>().0,
        vec![true],
        "one answer: started"
    );
    assert!(
        app.world().get::<RequestAction>(c).is_none(),
        "the request was removed"
    );
    assert!(in_jump, "the character never played a jump node");
    // After the jump, 3 m/s: the speed over the last 10 s (one-second steps).
    let v: Vec<f32> = track[60 * 20..]
        .windows(61)
        .step_by(60)
        .map(|w| {
            let d = w[60] - w[0];
            (d.x * d.x + d.z * d.z).sqrt()
        })
        .collect();
    let mut sorted = v.clone();
    let median = quantile(&mut sorted, 0.5).unwrap();
    eprintln!("runtime DesiredSpeed(3.0): {v:?}");
    assert!((median - 3.0).abs() <= 0.75, "median {median} m/s");
    assert_eq!(
        app.world().get::<MotionCharacter>(c).unwrap().playback_rate,
        1.0
    );
}

/// Fifty speed requests in the runtime (one character, the plugin's own schedule at 60 Hz):
/// each at a moment of a random walk, 0, 1 or 3 m/s in turn; the time until the root's
/// half-second ground speed first enters the band (±25 %, below 0.3 m/s for 0). Every request
/// must be met within 20 s; the times are printed for docs/motion-kinds.md.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn runtime_speed_requests_are_met() {
    let mut app = cmu_runtime("runtime speed requests");
    let c = app
        .world_mut()
        .spawn(MotionCharacter::new("cmu").with_seed(9))
        .id();
    let at = |app: &App| app.world().get::<Transform>(c).unwrap().translation;
    let mut times = Vec::new();
    for r in 0..50usize {
        let target = [0.0f32, 1.0, 3.0][r % 3];
        // A random walk of 2 to 8 s between requests.
        app.world_mut().entity_mut(c).remove::<DesiredSpeed>();
        for _ in 0..60 * (2 + (r * 5) % 7) {
            app.update();
        }
        app.world_mut().entity_mut(c).insert(DesiredSpeed(target));
        let mut track = vec![at(&app)];
        let mut met = None;
        for i in 1..=60 * 20 {
            app.update();
            track.push(at(&app));
            if i >= 30 {
                let d = track[i] - track[i - 30];
                let v = (d.x * d.x + d.z * d.z).sqrt() * 2.0;
                let inside = if target == 0.0 {
                    v < 0.3
                } else {
                    (v - target).abs() <= 0.25 * target
                };
                if inside {
                    met = Some(i as f32 / 60.0);
                    break;
                }
            }
        }
        let t = met.unwrap_or_else(|| panic!("request {r} ({target} m/s) not met within 20 s"));
        times.push(t);
    }
    let p50 = quantile(&mut times.clone(), 0.5).unwrap();
    let p95 = quantile(&mut times.clone(), 0.95).unwrap();
    eprintln!("runtime: 50 speed requests met after p50 {p50:.2} s, p95 {p95:.2} s");
}
