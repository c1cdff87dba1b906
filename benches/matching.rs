//! Motion-matching search on generated motion (`sample::generate_frames`, 30 fps): 100,000 and
//! 500,000 frames, queries made as the runtime makes them (a playing frame's features with
//! the trajectory a random stick predicts from that frame's motion), on one thread; the exact
//! search over the tree of boxes against the brute-force scan. Besides criterion's mean, each
//! size prints the p50 and p99 of 1,000 single queries timed back to back, in one pass and
//! as each query's fastest of five (issue 25's bar is a p99: ≤ 50 µs at 100,000 frames,
//! ≤ 150 µs at 500,000) and how long the index takes to build,
//! with the default features and without the past trajectory (`MatchWeights::past_trajectory`
//! 0, the four numbers left out).

use bevy_motion_graph::database::Database;
use bevy_motion_graph::ground::facing_angle;
use bevy_motion_graph::synthesis::PoseTable;
use bevy_motion_graph::synthesis::matching::{
    DesiredMotion, MatchFeatures, MatchIndex, MatchWeights, RootState, TRAJECTORY_DIMS,
    predicted_trajectory,
};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use std::f64::consts::{PI, TAU};
use std::hint::black_box;
use std::time::Instant;

/// An index over every frame of `frames` generated frames with a whole second ahead in its
/// clip, and the table it was made from.
fn make_index(frames: usize, weights: MatchWeights) -> (MatchIndex, PoseTable) {
    let (skeleton, clips) = bevy_motion_graph::sample::generate_frames(frames, 30.0, 11);
    let clips = clips
        .into_iter()
        .map(|mut c| {
            c.fps = 30.0;
            c
        })
        .collect();
    let db = Database::new(skeleton, clips).unwrap();
    let table = PoseTable::new(&db);
    let t = Instant::now();
    let features = MatchFeatures::new(&db.skeleton, &table, weights);
    let computed = t.elapsed().as_secs_f64();
    let ahead = features.future_frames[2];
    let ranges = table
        .clip_start
        .iter()
        .zip(&table.clip_len)
        .filter(|(_, len)| **len > ahead)
        .map(|(&s, &len)| (s as u32, (s + len - ahead) as u32))
        .collect();
    let t = Instant::now();
    let index = MatchIndex::over_ranges(features, ranges);
    eprintln!(
        "{frames} frames, {} features: computed in {computed:.2} s, index (principal axes, tree) built in {:.2} s",
        index.features.dims,
        t.elapsed().as_secs_f64()
    );
    (index, table)
}

/// Queries as the runtime makes them: a random playing frame's pose features, and the
/// trajectory a random stick (any direction; 0, 1.3 or 3 m/s) predicts from that frame's own
/// root velocity, facing and turning.
fn queries(index: &MatchIndex, table: &PoseTable, n: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let paces = [0.0, 1.3, 3.0];
    (0..n)
        .map(|_| {
            let clip = loop {
                let c = rng.random_range(0..table.clip_len.len());
                if table.clip_len[c] > 1 {
                    break c;
                }
            };
            let frame = rng.random_range(0..table.clip_len[clip] - 1);
            let row = table.clip_start[clip] + frame;
            let mut q = index.features.row(row).to_vec();
            let (p0, p1) = (table.roots[row], table.roots[row + 1]);
            let (f0, f1) = (
                facing_angle(table.rotations(row)[0]),
                facing_angle(table.rotations(row + 1)[0]),
            );
            let now = RootState {
                position: [p0.x as f64, p0.z as f64],
                velocity: [
                    (p1.x - p0.x) as f64 * table.fps,
                    (p1.z - p0.z) as f64 * table.fps,
                ],
                facing: f0,
                turning: (f1 - f0 + PI).rem_euclid(TAU) - PI,
            };
            let a: f64 = rng.random_range(-PI..PI);
            let v = paces[rng.random_range(0..3)];
            let desired = DesiredMotion {
                velocity: [v * a.sin(), v * a.cos()],
                facing: None,
            };
            let t: [f32; TRAJECTORY_DIMS] =
                predicted_trajectory(now, desired, 0.25, index.features.facing_offset);
            index.features.normalise_trajectory(&t, &mut q);
            q
        })
        .collect()
}

/// Times `qs` one by one, back to back, five times over, and prints the p50 and p99 of the
/// first pass and of each query's fastest pass (on a shared machine a pass's tail holds the
/// interruptions of other work as well as the hard queries; the fastest of five keeps the
/// hard queries and drops most interruptions).
fn single_queries(index: &MatchIndex, qs: &[Vec<f32>], frames: usize, what: &str) {
    let mut first = Vec::new();
    let mut fastest = vec![f64::INFINITY; qs.len()];
    for pass in 0..5 {
        for (q, best) in qs.iter().zip(&mut fastest) {
            let t = Instant::now();
            black_box(index.search(q));
            let took = t.elapsed().as_secs_f64();
            *best = best.min(took);
            if pass == 0 {
                first.push(took);
            }
        }
    }
    let quantiles = |mut times: Vec<f64>| {
        times.sort_by(f64::total_cmp);
        (
            times[times.len() / 2] * 1e6,
            times[times.len() * 99 / 100] * 1e6,
        )
    };
    let ((p50, p99), (f50, f99)) = (quantiles(first), quantiles(fastest));
    eprintln!(
        "{} candidates ({frames} frames asked, {what}): p50 {p50:.1} µs, p99 {p99:.1} µs per \
         query (one pass); fastest of five passes: p50 {f50:.1} µs, p99 {f99:.1} µs",
        index.candidates(),
    );
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("motion matching search, generated 30 fps");
    g.sample_size(20);
    for frames in [100_000, 500_000] {
        // Without the past trajectory first (its four numbers left out): single queries only.
        let unweighted = MatchWeights {
            past_trajectory: 0.0,
            ..Default::default()
        };
        let (index, table) = make_index(frames, unweighted);
        let qs = queries(&index, &table, 1000, 5);
        for q in qs.iter().step_by(10) {
            assert_eq!(index.search(q), index.search_brute_force(q));
        }
        single_queries(&index, &qs, frames, "without the past trajectory");
        drop(index);
        let (index, table) = make_index(frames, MatchWeights::default());
        let qs = queries(&index, &table, 1000, 5);
        // Every answer is the brute-force one; then the single-query times, back to back (as
        // criterion's mean is measured; the brute-force scans would evict the tree from cache).
        for q in &qs {
            assert_eq!(index.search(q), index.search_brute_force(q));
        }
        single_queries(&index, &qs, frames, "the defaults");
        let mut i = 0;
        g.bench_function(format!("{frames} frames, boxes"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(index.search(&qs[i]))
            })
        });
        g.bench_function(format!("{frames} frames, brute force"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(index.search_brute_force(&qs[i]))
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = matching;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(2))
        .measurement_time(std::time::Duration::from_secs(8));
    targets = benches
}
criterion_main!(matching);
