//! A player's stick (issue 25): the exact motion-matching search, how fast synthesis answers a
//! random stick on the bundled sample, CMU 16 and Bandai, and `MovementInput` in the runtime.

mod common;

use bevy::prelude::*;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{GraphParams, MotionGraph, build_graph};
use bevy_motion_graph::ground::facing_angle;
use bevy_motion_graph::prelude::*;
use bevy_motion_graph::synthesis::matching::{
    DesiredMotion, MatchFeatures, MatchIndex, MatchWeights, RootState, TRAJECTORY_DIMS,
    predicted_trajectory,
};
use bevy_motion_graph::synthesis::{
    PoseTable, Stick, StickMix, StickResponse, SynthesisOptions, ground_track, motion_stats,
    percentile, stick_response, synthesize, turn_rates,
};
use rand::{Rng, SeedableRng};

// Bounds near what is measured (see docs/measurements.md, "A player's stick").
// Measured 2026-12-20 (trajectory half-life 0.2 s, adjustment 3 rad/s, the past trajectory,
// 60 candidates a second, settled searches every 0.3 s): heading p50 0.88 s, pace p50 0.53 s,
// 0 of 30 turns missed, p99 joint acceleration 2.79x the sample's (very smooth, procedural)
// source (2.46x before the past trajectory); the runtime's p50 0.80 s. 2026-12-24, a new pace
// asked with a 0.08 s half-life: heading p50 0.86 s, pace p50 0.45 s, acceleration 3.08x.
// 2026-12-25, toes kept above the floor by the cleanup: acceleration 3.59x (3.13x without:
// lifting a sunk toe bends the knee fast where the leg is nearly straight); with the straight
// leg's IK mended too, 3.31x.
const SAMPLE_HEADING_P50: f64 = 0.95;
const SAMPLE_PACE_P50: f64 = 0.6;
const SAMPLE_HEADING_MISSED: usize = 2;
// Measured 2026-12-25: 0 of 48 once the sample holds a stop and go (before, its one stop clip
// ended standing, a dead end the graph drops, and stops were missed: 188 of 591 over 10 seeds).
const SAMPLE_PACE_MISSED: usize = 2;
const SAMPLE_ACCEL: f32 = 3.45;
// How far below the source's lowest toe end the lowest under a stick may go (m). Measured
// 2026-12-25 with toes kept above the floor by the cleanup: the sample 2.3 cm (legs that
// cannot reach), CMU 16 under 0.5 cm; before, 10-12 cm on the sample and 6-7 cm on CMU 16
// (inertialized jumps carried a landing leg through the floor).
const SAMPLE_SINK: f32 = 0.03;
const CMU_SINK: f32 = 0.015;
const RUNTIME_P50: f64 = 1.0;
// Measured 2026-12-20: root step 1.02x the source's p99.9, p99 joint acceleration 0.83x (blends:
// 1.01x, 0.83x). 2026-12-25, the sample holding a stop and go: the walk now stops and sets off,
// and the source's p99 has its stand in it: 1.00x and 1.33x (blends 1.00x, 1.26x).
const INERTIAL_STEP: f32 = 1.1;
const INERTIAL_ACCEL: f32 = 1.4;

fn sample() -> (Database, MotionGraph, PoseTable) {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    let t = PoseTable::new(&db);
    (db, g, t)
}

/// A frame's last four features are where the root was and faced a third of a second before,
/// in the frame's own ground frame (root on the ground, turned to its facing): what lets a
/// jump land at the same point of a turn as the motion playing.
#[test]
fn a_frames_features_end_with_where_the_root_was_a_third_of_a_second_before() {
    let (db, _g, t) = sample();
    let f = MatchFeatures::new(&db.skeleton, &t, MatchWeights::default());
    assert_eq!(f.dims, TRAJECTORY_DIMS + 6 * t.feet.len() + 3 + 4);
    // A weight of 0 leaves them out (a faster search); the rest is as it was.
    let without = MatchWeights {
        past_trajectory: 0.0,
        ..Default::default()
    };
    let g = MatchFeatures::new(&db.skeleton, &t, without);
    assert_eq!(g.dims, f.dims - 4);
    let raw = |m: &MatchFeatures, row: usize, d: usize| m.row(row)[d] * m.scale[d] + m.mean[d];
    for d in 0..g.dims {
        assert!((raw(&f, 99, d) - raw(&g, 99, d)).abs() < 1e-4, "{d}");
    }
    let back = (t.fps / 3.0).round() as usize;
    let facing = |row: usize| facing_angle(t.rotations(row)[0]) as f32;
    let mut checked = 0;
    for (&start, &len) in t.clip_start.iter().zip(&t.clip_len) {
        for i in (back..len).step_by(37) {
            let (row, was) = (start + i, start + i - back);
            let raw = |d: usize| f.row(row)[d] * f.scale[d] + f.mean[d];
            let to_local = Quat::from_rotation_y(-facing(row));
            let (p, o) = (t.roots[was], t.roots[row]);
            let d = to_local * Vec3::new(p.x - o.x, 0.0, p.z - o.z);
            let dir = to_local * (Quat::from_rotation_y(facing(was)) * Vec3::Z);
            let got = [f.dims - 4, f.dims - 3, f.dims - 2, f.dims - 1].map(raw);
            for (g, w) in got.iter().zip([d.x, d.z, dir.x, dir.z]) {
                assert!((g - w).abs() < 1e-4, "row {row}: {got:?} against {w}");
            }
            checked += 1;
        }
    }
    assert!(checked > 50, "{checked}");
}

/// Every search over the tree returns what comparing every frame returns, on 1,000 queries
/// made as the runtime makes them (a frame's pose, a random stick's trajectory), and so does
/// the search bounded by playing on's cost.
#[test]
fn the_search_over_boxes_is_the_brute_force_search() {
    let (db, g, t) = sample();
    let index = MatchIndex::new(
        MatchFeatures::new(&db.skeleton, &t, MatchWeights::default()),
        &g,
        &t,
    );
    assert!(index.candidates() > 1000, "{}", index.candidates());
    assert!(index.features.values.iter().all(|v| v.is_finite()));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let rows = t.roots.len();
    let mut jumps_elsewhere = 0;
    let mut bounded_found = 0;
    for _ in 0..1000 {
        let row = rng.random_range(0..rows);
        let mut q = index.features.row(row).to_vec();
        let mut v = || {
            let a: f64 = rng.random_range(-3.2..3.2);
            let s: f64 = rng.random_range(0.0..3.0);
            [s * a.sin(), s * a.cos()]
        };
        let (now, want) = (v(), v());
        let traj: [f32; TRAJECTORY_DIMS] = predicted_trajectory(
            RootState {
                position: [0.0, 0.0],
                velocity: now,
                facing: 0.0,
                turning: 0.0,
            },
            DesiredMotion {
                velocity: want,
                facing: None,
            },
            0.25,
            index.features.facing_offset,
        );
        index.features.normalise_trajectory(&traj, &mut q);
        let fast = index.search(&q).unwrap();
        assert_eq!(Some(fast), index.search_brute_force(&q));
        // Bounded as a character searches (below 0.9× playing on): the same frame if it is
        // below the bound, else none; a bound at its cost exactly excludes it.
        let bound = index.cost(&q, row) * 0.9;
        let below = index.search_below(&q, bound);
        assert_eq!(below, Some(fast).filter(|m| m.cost < bound));
        bounded_found += usize::from(below.is_some());
        // The same in one call, the query projected once.
        assert_eq!(index.search_beating(&q, row, 0.9), below);
        assert_eq!(index.search_below(&q, fast.cost), None);
        assert_eq!(
            index.search_below(&q, fast.cost.next_up()),
            Some(fast),
            "{}",
            fast.cost
        );
        assert!(index.is_candidate(fast.row));
        // Candidates at most 60 a second of capture.
        let stride = (t.fps / 60.0).round().max(1.0) as usize;
        let node = index.node_of(fast.row);
        assert!(
            (1..stride)
                .all(|k| !index.is_candidate(fast.row + k) || index.node_of(fast.row + k) != node)
        );
        // The jump lands in the node that holds the frame.
        let n = g.nodes[index.node_of(fast.row).unwrap()];
        let c = t.clip_start.partition_point(|&s| s <= fast.row) - 1;
        let frame = (fast.row - t.clip_start[c]) as u32;
        assert!(n.clip as usize == c && n.start <= frame && frame <= n.end);
        jumps_elsewhere += usize::from(fast.row != row);
    }
    // The queries differ from their frames' futures: most find another frame.
    assert!(jumps_elsewhere > 500, "{jumps_elsewhere}");
    eprintln!("bounded searches that found a frame: {bounded_found} of 1000");
    // Both answers occur (939 of 1,000 find one on these queries, whose velocities are drawn
    // apart from the frames').
    assert!((880..=980).contains(&bounded_found), "{bounded_found}");
    // A query with a NaN finds nothing (never a NaN-driven jump).
    let mut q = index.features.row(0).to_vec();
    q[0] = f32::NAN;
    assert_eq!(index.search(&q), None);
}

/// Synthesis under a random stick on `db`, every seed in `seeds`, with or without matching:
/// the answers of all seeds together, and the worst seed's p99 joint acceleration over the
/// source's.
fn play_stick(
    db: &Database,
    g: &MotionGraph,
    t: &PoseTable,
    mix: &StickMix,
    minutes: f64,
    seeds: std::ops::RangeInclusive<u64>,
    matching: bool,
) -> (StickResponse, f32, f32) {
    let fps = db.fps();
    let pieces: Vec<Vec<Pose>> = db.clips.iter().map(|c| c.poses()).collect();
    let source = motion_stats(&db.skeleton, &pieces, fps);
    let source_lowest = pieces
        .iter()
        .map(|p| common::feet::lowest_toe(&db.skeleton, p))
        .fold(f32::INFINITY, f32::min);
    let mut all = StickResponse::default();
    let mut accel: f32 = 0.0;
    let mut sink: f32 = 0.0;
    for seed in seeds {
        let stick = Stick::random(seed, minutes * 60.0, mix);
        let options = SynthesisOptions {
            frames: (minutes * 60.0 * fps) as usize,
            seed: Some(seed),
            stick: Some(stick.clone()),
            matching: matching.then(Default::default),
            ..Default::default()
        };
        let m = synthesize(db, g, t, &options);
        eprintln!(
            "seed {seed}: {} matching jumps, {} graph transitions",
            m.jumps,
            m.transitions.len() - m.jumps
        );
        assert!(
            m.poses.iter().all(
                |p| p.root_translation.is_finite() && p.rotations.iter().all(|q| q.is_finite())
            )
        );
        all.add(&stick_response(&ground_track(&m.poses), fps, &stick));
        sink = sink.max(source_lowest - common::feet::lowest_toe(&db.skeleton, &m.poses));
        accel = accel.max(motion_stats(&db.skeleton, &[m.poses], fps).accel_p99 / source.accel_p99);
    }
    eprintln!("lowest toe end {sink:.3} m below the source's lowest");
    (all, accel, sink)
}

fn report(name: &str, r: &StickResponse, accel: f32) {
    eprintln!(
        "{name}: heading p50 {:?} p95 {:?} missed {}/{}; pace p50 {:?} p95 {:?} missed {}/{}; accel {accel:.2}x",
        percentile(&r.heading_times, 0.5),
        percentile(&r.heading_times, 0.95),
        r.heading_missed(),
        r.heading_asked,
        percentile(&r.pace_times, 0.5),
        percentile(&r.pace_times, 0.95),
        r.pace_missed(),
        r.pace_asked,
    );
}

/// The bundled sample under a random stick: turns, pace changes and stops (the sample walks,
/// jogs, turns and stops), answered by matching far sooner than by the graph alone.
#[test]
fn the_sample_answers_a_stick_within_a_fraction_of_a_second() {
    let (db, g, t) = sample();
    let mix = StickMix::standing_and_running();
    let (alone, _, _) = play_stick(&db, &g, &t, &mix, 2.0, 1..=2, false);
    let (matched, accel, sink) = play_stick(&db, &g, &t, &mix, 2.0, 1..=2, true);
    report("sample, graph alone", &alone, 0.0);
    report("sample, matching", &matched, accel);
    let p = |v: &[f64], q| percentile(v, q).unwrap_or(f64::INFINITY);
    assert!(
        p(&matched.heading_times, 0.5) <= SAMPLE_HEADING_P50,
        "{matched:?}"
    );
    assert!(
        p(&matched.pace_times, 0.5) <= SAMPLE_PACE_P50,
        "{matched:?}"
    );
    assert!(
        matched.heading_missed() <= SAMPLE_HEADING_MISSED,
        "{matched:?}"
    );
    assert!(
        matched.pace_missed() <= SAMPLE_PACE_MISSED,
        "{:?}",
        matched.paces_missed
    );
    assert!(
        matched.heading_missed() + matched.pace_missed()
            < alone.heading_missed() + alone.pace_missed(),
        "matching missed no fewer commands than the graph alone"
    );
    assert!(
        accel <= SAMPLE_ACCEL,
        "p99 joint acceleration {accel:.2}x the source's"
    );
    assert!(
        sink <= SAMPLE_SINK,
        "a toe end {sink:.3} m below the source's lowest"
    );
}

/// The graph's own transitions played by inertialization (`TransitionStyle::Inertialize`):
/// a random walk on the sample as continuous as with blends, the same number of transitions
/// taken, and not the same motion (the jump is at the window's middle, not a crossfade).
#[test]
fn inertialized_graph_transitions_keep_the_motion_continuous() {
    use bevy_motion_graph::synthesis::TransitionStyle;
    let (db, g, t) = sample();
    let fps = db.fps();
    let pieces: Vec<Vec<Pose>> = db.clips.iter().map(|c| c.poses()).collect();
    let source = motion_stats(&db.skeleton, &pieces, fps);
    let walk = |transitions| {
        synthesize(
            &db,
            &g,
            &t,
            &SynthesisOptions {
                frames: 7200,
                seed: Some(3),
                transitions,
                ..Default::default()
            },
        )
    };
    let (blended, inertial) = (
        walk(TransitionStyle::Blend),
        walk(TransitionStyle::Inertialize),
    );
    let stats = |m: &bevy_motion_graph::synthesis::Synthesized| {
        motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), fps)
    };
    let (b, i) = (stats(&blended), stats(&inertial));
    eprintln!(
        "blend: accel {:.2}x, step {:.2}x, {} transitions; inertialize: accel {:.2}x, step {:.2}x, {} transitions",
        b.accel_p99 / source.accel_p99,
        b.root_step_max / source.root_step_p999,
        blended.transitions.len(),
        i.accel_p99 / source.accel_p99,
        i.root_step_max / source.root_step_p999,
        inertial.transitions.len()
    );
    assert!(inertial.transitions.len() >= 10);
    assert!(inertial.poses != blended.poses);
    assert!(
        i.root_step_max <= INERTIAL_STEP * source.root_step_p999,
        "{i:?}"
    );
    assert!(i.accel_p99 <= INERTIAL_ACCEL * source.accel_p99, "{i:?}");
}

/// Time (s) from the heading change at `at` until the 0.25 s velocity is within 20° of `h`
/// (and faster than 0.3 m/s) for 0.5 s.
fn answer_time(track: &[Vec3], fps: f64, at: usize, h: f32) -> Option<f64> {
    let k = (0.25 * fps) as usize;
    let hold = (0.5 * fps) as usize;
    let wrap = |a: f32| {
        (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
    };
    let ok = |i: usize| {
        let d = track[i] - track[i - k];
        let v = Vec2::new(d.x, d.z) * fps as f32 / k as f32;
        v.length() > 0.3 && wrap(d.x.atan2(d.z) - h).abs() <= 20f32.to_radians()
    };
    let mut run = 0;
    for i in at..track.len() {
        run = if ok(i) { run + 1 } else { 0 };
        if run > hold {
            return Some((i - hold - at) as f64 / fps);
        }
    }
    None
}

/// The runtime: a `MovementInput` character on the sample turns to each new stick direction
/// within a fraction of a second (the plugin's own schedule at 60 Hz), where `SteerHeading`
/// (the graph alone) takes seconds.
#[test]
fn a_movement_input_character_follows_the_stick_at_once() {
    let dir = common::sample_dir();
    let mut app = common::app::headless_app(dir.parent().unwrap(), Default::default());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("sample", "sample"))
        .id();
    common::app::wait_ready(&mut app, db);
    let stick = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(4),
            MovementInput::new(Vec3::Z, 1.3),
        ))
        .id();
    let steered = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(4),
            SteerHeading(0.0),
        ))
        .id();
    let headings = [0.0f32, 1.9, -1.2, 3.0, 0.4, -2.6, 1.2, -0.3];
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut changes = Vec::new();
    for (i, &h) in headings.iter().enumerate() {
        changes.push(a.len());
        let dir = Vec3::new(h.sin(), 0.0, h.cos());
        app.world_mut()
            .entity_mut(stick)
            .insert(MovementInput::new(dir, 1.3));
        app.world_mut().entity_mut(steered).insert(SteerHeading(h));
        for _ in 0..60 * if i == 0 { 3 } else { 4 } {
            app.update();
            a.push(app.world().get::<Transform>(stick).unwrap().translation);
            b.push(app.world().get::<Transform>(steered).unwrap().translation);
        }
    }
    let times = |track: &[Vec3]| -> Vec<Option<f64>> {
        changes[1..]
            .iter()
            .zip(&headings[1..])
            .map(|(&at, &h)| answer_time(&track[..(at + 240).min(track.len())], 60.0, at, h))
            .collect()
    };
    let (ta, tb) = (times(&a), times(&b));
    eprintln!("MovementInput: {ta:?}\nSteerHeading: {tb:?}");
    let answered: Vec<f64> = ta.iter().flatten().copied().collect();
    assert_eq!(
        answered.len(),
        ta.len(),
        "a stick direction was never followed: {ta:?}"
    );
    let p50 = percentile(&answered, 0.5).unwrap();
    assert!(p50 <= RUNTIME_P50, "MovementInput p50 {p50:.2} s: {ta:?}");
    assert!(a.iter().all(|p| p.is_finite()));
}

/// CMU 16 under random sticks (two seeds, two minutes each): every turn answered, and sooner
/// than the graph alone answers, turning no faster than the capture by much (measured
/// 2026-12-20 with matching, trajectory half-life 0.2 s, a 3 rad/s adjustment, the past
/// trajectory in the features, 60 candidates a second and settled searches every 0.3 s:
/// turns p50 0.73 s, p95 0.98 s, 0 of 30 missed; paces 5 of 48 missed; p99 joint acceleration
/// 1.13x the source's (1.38x without the past trajectory); turning p99.9 of seeds 4-6 over
/// 3 minutes 1.32, 1.16 and 1.24x the source's (median 1.24x; in the example, seeds 1-3: 1.20x
/// median, 1.36x without the past); the graph alone: turns p50 2.17 s, 20 of 30 missed).
/// 2026-12-24, a new pace asked with a 0.08 s half-life: turns p50 0.72 s, p95 0.93 s; paces
/// p50 0.79 s (0.93 s with 0.2 s), 4 of 48 missed; acceleration 1.12x; turning 1.24x (median).
/// 2026-12-25, a pace not reached asked harder (`MatchConfig::pace_overshoot` 0.25): paces p50
/// 0.89 s, p95 1.30 s, none of 48 missed (the four were turns asked at 2.5 m/s from a walk,
/// which stayed a 1.7 m/s walk; now answered, in about a second); acceleration 1.15x; turning
/// 1.22x (median).
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_answers_a_stick_within_a_second() {
    let dir = common::cmu_16("cmu 16 stick");
    let db = Database::load_dir(&dir, None, 120.0).unwrap();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    let t = PoseTable::new(&db);
    let mix = StickMix::standing_and_running();
    let (r, accel, sink) = play_stick(&db, &g, &t, &mix, 2.0, 1..=2, true);
    report("cmu 16, matching", &r, accel);
    assert!(
        sink <= CMU_SINK,
        "a toe end {sink:.3} m below the source's lowest"
    );
    // Spin: the median of three 3-minute seeds (one seed's p99.9 is a few events).
    let mut rates: Vec<f64> = db
        .clips
        .iter()
        .flat_map(|c| turn_rates(&ground_track(&c.poses()), db.fps()))
        .collect();
    let source_turn = bevy_motion_graph::stats::quantile(&mut rates, 0.999).unwrap();
    let spins: Vec<f64> = (4..=6)
        .map(|seed| {
            play_stick(&db, &g, &t, &mix, 3.0, seed..=seed, true)
                .0
                .turn_rate_p999
        })
        .map(|rate| rate / source_turn)
        .collect();
    let spin = percentile(&spins, 0.5).unwrap();
    eprintln!("cmu 16, matching: turning p99.9 {spins:.2?}x the source's");
    assert!(
        spin <= 1.3,
        "turning p99.9 {spin:.2}x the source's (median seed)"
    );
    let p = |v: &[f64], q| percentile(v, q).unwrap_or(f64::INFINITY);
    assert_eq!(r.heading_missed(), 0, "{r:?}");
    assert!(p(&r.heading_times, 0.5) <= 0.8, "{r:?}");
    assert!(p(&r.heading_times, 0.95) <= 1.0, "{r:?}");
    assert!(r.pace_missed() <= 1, "{r:?}");
    assert!(p(&r.pace_times, 0.5) <= 0.95, "{r:?}");
    assert!(p(&r.pace_times, 0.95) <= 1.4, "{r:?}");
    assert!(
        accel <= 1.25,
        "p99 joint acceleration {accel:.2}x the source's"
    );
    // Looking around: a new heading every 1.5-3 s, the direction of travel within 30 degrees
    // of the stick most of the time (measured 76 %, 19 % for the graph alone).
    let (r, _, _) = play_stick(&db, &g, &t, &StickMix::looking_around(), 2.0, 1..=2, true);
    let share = r.on_heading / 2.0;
    eprintln!("cmu 16, looking around: on heading {share:.3}");
    assert!(share >= 0.72, "on heading {share:.2}");
}
