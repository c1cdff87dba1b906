//! Motion graph construction: invariants on the sample and on CMU subject 16, both graph
//! shapes and both metrics, metric properties, errors, and the cache.

mod common;

use bevy_motion_graph::Clip;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{
    BuildOptions, CacheError, DistanceField, EdgeKind, GraphError, GraphMode, GraphParams, Metric,
    MotionGraph, Threshold, build_graph, build_graph_with,
};

fn sample() -> Database {
    Database::load_dir(&common::sample_dir(), None, 120.0).unwrap()
}

/// Checks every invariant the graph promises.
fn check_invariants(db: &Database, g: &MotionGraph) {
    let n = g.nodes.len();
    assert!(n >= 2);
    assert_eq!(g.edge_start.len(), n + 1);
    assert_eq!(*g.edge_start.last().unwrap() as usize, g.edges.len());
    let field = DistanceField::new(db, &g.params);
    let k = g.params.window;
    for (i, node) in g.nodes.iter().enumerate() {
        assert!(node.start <= node.end);
        assert!((node.end as usize) < db.clips[node.clip as usize].frame_count());
        let out = g.out_edges(i);
        assert!(!out.is_empty(), "node {i} has no way out");
        let total: f64 = out.iter().map(|e| e.probability).sum();
        assert!(
            (total - 1.0).abs() <= 1e-9,
            "node {i}: probabilities sum to {total}"
        );
        for e in out {
            assert_eq!(e.from as usize, i);
            assert!((e.to as usize) < n, "edge to a removed node");
            assert!(e.probability > 0.0 && e.probability <= 1.0);
            let (from, to) = (g.nodes[e.from as usize], g.nodes[e.to as usize]);
            match e.kind {
                EdgeKind::Continuation => {
                    assert_eq!(from.clip, to.clip);
                    assert_eq!(to.start, from.end + 1, "continuations follow clip order");
                    assert_eq!((e.source.frame, e.target.frame), (from.end, to.start));
                    assert_eq!(e.cost, 0.0);
                }
                EdgeKind::Transition => {
                    assert_eq!((e.source.clip, e.target.clip), (from.clip, to.clip));
                    match g.params.mode {
                        GraphMode::Transitions => {
                            assert_eq!(from.end + 1, e.source.frame);
                            assert_eq!(to.start, e.target.frame + 1);
                        }
                        GraphMode::Segments => {
                            assert_eq!(from.end as usize + 1 - k, e.source.frame as usize);
                            assert_eq!(to.start as usize + k - 1, e.target.frame as usize);
                        }
                    }
                    // Under the threshold, scaled by the pair's pace (at most 16×) when the
                    // threshold is pace-relative; bridges up to their cap of that.
                    let pace = if g.params.pace_threshold { 16.0 } else { 1.0 };
                    let limit = match (e.bridge, g.params.bridge_cap) {
                        (true, Some(cap)) => g.report.threshold * pace * cap,
                        (true, None) => panic!("a bridge in a graph built without bridges"),
                        (false, _) => g.report.threshold * pace,
                    };
                    assert!(e.cost <= limit * (1.0 + 1e-9), "{} > {limit}", e.cost);
                    let a = field.global(e.source);
                    let b = field.global(e.target) + 1 - k;
                    let (d, _) = field.distance(a, b);
                    assert!((d - e.cost).abs() <= 1e-9 * (1.0 + d), "{d} vs {}", e.cost);
                    // Bridges sit at minima of the streamed f32 matrix, taken as they are.
                    if g.params.mode == GraphMode::Transitions && e.shift == 0 && !e.bridge {
                        for (da, db_) in [
                            (-1, -1),
                            (-1, 0),
                            (-1, 1),
                            (0, -1),
                            (0, 1),
                            (1, -1),
                            (1, 0),
                            (1, 1),
                        ] {
                            let (na, nb) = ((a as i64 + da) as usize, (b as i64 + db_) as usize);
                            assert!(field.comparable(na, nb));
                            assert!(
                                field.distance(na, nb).0 >= d - 1e-12,
                                "transition at ({a}, {b}) is not a local minimum"
                            );
                        }
                    }
                }
            }
        }
    }
    // Strongly connected: every node reaches every other, forwards and backwards.
    for reverse in [false, true] {
        let mut seen = vec![false; n];
        let mut stack = vec![0usize];
        seen[0] = true;
        while let Some(i) = stack.pop() {
            for e in g.edges.iter() {
                let (u, v) = if reverse {
                    (e.to, e.from)
                } else {
                    (e.from, e.to)
                };
                if u as usize == i && !seen[v as usize] {
                    seen[v as usize] = true;
                    stack.push(v as usize);
                }
            }
        }
        assert!(
            seen.iter().all(|&s| s),
            "not strongly connected (reverse: {reverse})"
        );
    }
    assert_eq!(g.report.nodes_in_scc, n);
    assert_eq!(g.report.nodes_before_scc, n + g.report.nodes_removed);
}

#[test]
fn transition_graph_of_the_sample_keeps_its_invariants() {
    let db = sample();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    check_invariants(&db, &g);
    assert!(
        g.transition_count() >= 50,
        "{} transitions",
        g.transition_count()
    );
    assert!(
        g.report.frames_kept * 2 >= db.frame_count(),
        "{:?}",
        g.report
    );
    assert!(
        g.edges.iter().any(|e| e.shift != 0),
        "no transition was snapped"
    );
    assert!(
        g.edges
            .iter()
            .filter(|e| e.kind == EdgeKind::Transition)
            .any(|e| e.shift == 0)
    );
}

/// `db`'s graph built on `threads` threads.
fn on_threads(db: &Database, params: &GraphParams, threads: usize) -> MotionGraph {
    let options = BuildOptions {
        threads,
        ..Default::default()
    };
    build_graph_with(db, params, options).unwrap()
}

/// The distance matrix is streamed in row chunks on several threads: the graph must not
/// depend on how many (the sample has several chunks' worth of rows).
#[test]
fn the_graph_is_the_same_on_one_thread_or_several() {
    let db = sample();
    assert!(db.frame_count() > 3 * 2048, "{} frames", db.frame_count());
    let params = GraphParams::default();
    let one = on_threads(&db, &params, 1);
    for threads in [2, 3] {
        let many = on_threads(&db, &params, threads);
        assert_eq!(many.nodes, one.nodes, "{threads} threads");
        assert_eq!(many.edges, one.edges, "{threads} threads");
        assert_eq!(many.report.local_minima, one.report.local_minima);
        assert_eq!(many.report.pairs_compared, one.report.pairs_compared);
    }
}

/// A database is its skeleton and clips, whatever file they came from: the sample's clips on
/// its bare `Skeleton` (no `.asf` kept) build the graph the files build, and the two hash
/// apart only by what each can say of its skeleton.
#[test]
fn a_database_without_its_file_builds_the_same_graph() {
    let db = sample();
    let bare = Database::new(db.skeleton.clone(), db.clips.clone()).unwrap();
    assert!(db.asf.is_some() && bare.asf.is_none());
    let params = GraphParams::default();
    let (a, b) = (on_threads(&db, &params, 1), on_threads(&bare, &params, 1));
    assert!(!a.edges.is_empty());
    assert_eq!(a.nodes, b.nodes);
    assert_eq!(a.edges, b.edges);
    assert_ne!(db.content_hash(), bare.content_hash());
    let mut other = bare.clone();
    other.clips.pop();
    assert_ne!(other.content_hash(), bare.content_hash());
}

/// The stream's memory budget changes how the matrix is tiled, never the graph: at 1 byte the
/// stream runs one thread with the narrowest tiles (4,096 diagonals, so every chunk of the
/// sample's rows is streamed in two or more tiles).
#[test]
fn the_graph_is_the_same_whatever_the_stream_memory() {
    let db = sample();
    assert!(db.frame_count() > 2 * 4096, "{} frames", db.frame_count());
    let params = GraphParams::default();
    let whole = on_threads(&db, &params, 2);
    for (threads, stream_memory) in [(1, 1), (2, 1), (2, 12 << 20)] {
        let options = BuildOptions {
            threads,
            stream_memory,
            ..Default::default()
        };
        let what = format!("{options:?}");
        let tiled = build_graph_with(&db, &params, options).unwrap();
        assert_eq!(tiled.nodes, whole.nodes, "{what}");
        assert_eq!(tiled.edges, whole.edges, "{what}");
        assert_eq!(tiled.report.local_minima, whole.report.local_minima);
        assert_eq!(tiled.report.pairs_compared, whole.report.pairs_compared);
        assert_eq!(tiled.report.threshold, whole.report.threshold);
    }
}

/// A search bound so low that no two coarse windows can be compared is a clear error naming the
/// setting (it was "no transition at or below the threshold NaN"), and 0 is refused up front.
#[test]
fn a_search_with_nothing_to_compare_names_the_setting() {
    let db = sample();
    for most in [1, 2] {
        let params = GraphParams {
            coarse_above: 0,
            search_frames: Some(most),
            ..GraphParams::default()
        };
        let err = build_graph(&db, &params).unwrap_err();
        let text = err.to_string();
        assert!(
            matches!(
                err,
                GraphError::InvalidParams {
                    param: "search_frames",
                    ..
                }
            ),
            "{text}"
        );
        assert!(
            !text.contains("NaN") && text.contains("search more frames"),
            "{text}"
        );
    }
    let zero = GraphParams {
        search_frames: Some(0),
        ..GraphParams::default()
    };
    assert!(matches!(
        build_graph(&db, &zero),
        Err(GraphError::InvalidParams {
            param: "search_frames",
            ..
        })
    ));
}

/// A `.mgraph` whose hashes match its content but whose parts do not fit together is refused
/// on loading, with what is wrong, and such a graph is never written (each case indexed out of
/// bounds, divided by zero or produced NaN before the check).
#[test]
fn inconsistent_graphs_are_refused_on_load_and_save() {
    let db = sample();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    let nodes = g.nodes.len() as u32;
    type Damage = fn(&mut MotionGraph, u32);
    let cases: [(&str, Damage); 9] = [
        ("an edge into a missing clip", |g, _| {
            g.edges[0].target.clip = 1000
        }),
        ("no nodes", |g, _| {
            g.nodes.clear();
        }),
        ("no edges", |g, _| {
            g.edges.clear();
            g.edge_start.iter_mut().for_each(|s| *s = 0);
        }),
        ("a node on clip 99", |g, _| g.nodes[1].clip = 99),
        ("an edge index of 1e9", |g, _| {
            g.edge_start[1] = 1_000_000_000
        }),
        ("an edge to a missing node", |g, n| g.edges[0].to = n),
        ("an alignment of 1e308 radians", |g, _| {
            g.edges[0].alignment.angle = 1e308;
        }),
        ("a node past its clip's end", |g, _| {
            g.nodes[0].end = 1_000_000
        }),
        ("a NaN probability", |g, _| {
            g.edges[0].probability = f64::NAN
        }),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (what, damage) in cases {
        let mut bad = g.clone();
        damage(&mut bad, nodes);
        assert!(bad.check_structure().is_err(), "{what}: accepted");
        // Written by hand with matching hashes, as a damaged file would be.
        let path = dir.path().join("bad.mgraph");
        assert!(
            matches!(bad.save(&path), Err(CacheError::Inconsistent(_))),
            "{what}: written"
        );
        assert!(!path.exists(), "{what}: a file was left");
        let mut forged = g.clone();
        forged.nodes = bad.nodes.clone();
        forged.edges = bad.edges.clone();
        forged.edge_start = bad.edge_start.clone();
        let text = serde_json::to_string(&serde_json::json!({
            "magic": "bevy_motion_graph/mgraph",
            "version": bevy_motion_graph::graph::FORMAT_VERSION,
            "database_hash": forged.database_hash,
            "params_hash": params_hash_of(&g),
            "graph": forged,
        }))
        .unwrap_or_default();
        // (JSON has no NaN: serde writes it as null, which reads back as a format error.)
        match MotionGraph::from_bytes(text.as_bytes()) {
            Err(e @ (CacheError::Inconsistent(_) | CacheError::Format(_))) => {
                eprintln!("{what}: {e}")
            }
            other => panic!("{what}: loaded as {other:?}"),
        }
    }
}

/// `save` writes what `to_bytes` gives, replaces an older file whole, and a write that fails
/// says which file and leaves nothing behind.
#[test]
fn saving_writes_the_bytes_whole_or_not_at_all() {
    let db = sample();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("walk.mgraph");
    std::fs::write(&path, "an older, longer file ".repeat(1 << 16)).unwrap();
    g.save(&path).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), g.to_bytes().unwrap());
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1, "a partial file was left: {names:?}");
    let under_a_file = path.join("nested.mgraph");
    match g.save(&under_a_file) {
        Err(CacheError::Io { path: p, .. }) => assert_eq!(p, under_a_file.display().to_string()),
        other => panic!("saved under a file: {other:?}"),
    }
    assert_eq!(std::fs::read(&path).unwrap(), g.to_bytes().unwrap());
}

/// The parameter hash a cache file records, read back from one the library wrote.
fn params_hash_of(g: &MotionGraph) -> u64 {
    let bytes = g.to_bytes().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    v["params_hash"].as_u64().unwrap()
}

/// A pose held for thousands of frames (a stand, a T-pose) must not make every pair of its
/// frames a candidate: its plateau gives one minimum per row, so the minima grow with the
/// frames, not their square (10,000 held frames gave 6.2 million edges and 4.6 GB; 20,000
/// aborted).
#[test]
fn a_long_held_pose_keeps_the_candidates_linear() {
    let db = sample();
    let held_frames = 4000;
    let c = &db.clips[0];
    let held = Clip::from_poses("held", c.fps, &vec![c.pose(0); held_frames]);
    let clips = vec![head(&db.clips[0], 600), head(&db.clips[1], 600), held];
    let db = Database::new(db.skeleton.clone(), clips).unwrap();
    let params = GraphParams {
        window: 10,
        frame_rate: None,
        threshold: Threshold::Quantile(0.1),
        ..GraphParams::default()
    };
    let g = build_graph(&db, &params).unwrap();
    let frames = db.frame_count();
    eprintln!(
        "{frames} frames ({held_frames} held): {} local minima, threshold {:.3e}, {} nodes",
        g.report.local_minima,
        g.report.threshold,
        g.nodes.len()
    );
    // The held block alone has 8 million pairs, nearly all equal.
    assert!(
        g.report.local_minima <= 100 * frames,
        "{} minima for {frames} frames",
        g.report.local_minima
    );
    // The quantile is taken over distances that are not rounding noise, so the moving clips
    // keep transitions among themselves.
    assert!(
        g.report.threshold > 1e-4,
        "threshold {}",
        g.report.threshold
    );
    check_invariants(&db, &g);
    assert!(
        g.nodes.iter().any(|n| n.clip < 2),
        "only the held pose is left"
    );
}

/// A tiny σ used to underflow every transition weight to 0 (0/0 = NaN probabilities).
#[test]
fn a_tiny_sigma_gives_finite_probabilities() {
    let db = sample();
    let params = GraphParams {
        sigma: Some(1e-300),
        ..GraphParams::default()
    };
    let g = build_graph(&db, &params).unwrap();
    for n in 0..g.nodes.len() {
        let out = g.out_edges(n);
        assert!(
            out.iter().all(|e| e.probability.is_finite()),
            "node {n}: {out:?}"
        );
        let total: f64 = out.iter().map(|e| e.probability).sum();
        assert!((total - 1.0).abs() < 1e-9, "node {n}: {total}");
    }
    assert!(g.check_structure().is_ok());
    let all_continuation = GraphParams {
        continuation_share: 1.0,
        ..GraphParams::default()
    };
    assert!(matches!(
        build_graph(&db, &all_continuation),
        Err(GraphError::InvalidParams {
            param: "continuation_share",
            ..
        })
    ));
}

#[test]
fn segment_graph_of_the_sample_keeps_its_invariants() {
    let db = sample();
    let params = GraphParams {
        mode: GraphMode::Segments,
        window: 20,
        segment: 60,
        threshold: Threshold::Quantile(0.1),
        ..GraphParams::default()
    };
    let g = build_graph(&db, &params).unwrap();
    check_invariants(&db, &g);
    for node in &g.nodes {
        assert!(
            node.len() >= 60 && node.len() < 120,
            "segment of {} frames",
            node.len()
        );
    }
    assert!(
        g.report.nodes_in_scc * 10 >= g.report.nodes_before_scc * 6,
        "{:?}",
        g.report
    );
}

#[test]
fn joint_angle_metric_builds_both_graph_shapes() {
    let db = sample();
    let seg = GraphParams {
        mode: GraphMode::Segments,
        metric: Metric::JointAngle,
        window: 20,
        threshold: Threshold::Quantile(0.1),
        ..GraphParams::default()
    };
    check_invariants(&db, &build_graph(&db, &seg).unwrap());
    // The transition shape evaluates joint angles cell by cell: use a smaller database.
    let small = Database::new(
        db.skeleton.clone(),
        db.clips.iter().take(3).map(|c| head(c, 700)).collect(),
    )
    .unwrap();
    let trans = GraphParams {
        metric: Metric::JointAngle,
        window: 20,
        threshold: Threshold::Quantile(0.05),
        ..GraphParams::default()
    };
    check_invariants(&small, &build_graph(&small, &trans).unwrap());
}

fn head(c: &Clip, frames: usize) -> Clip {
    let frames = frames.min(c.frame_count());
    Clip::from_poses(c.name.clone(), c.fps, &c.poses()[..frames])
}

/// The first clip and a copy turned by `angle` about Y and moved by `(dx, dz)`.
fn turned_copy(db: &Database, angle_deg: f64, dx: f64, dz: f64) -> Database {
    let c = head(&db.clips[0], 400);
    let turn = glam::Quat::from_rotation_y(angle_deg.to_radians() as f32);
    let poses: Vec<_> = c
        .poses()
        .into_iter()
        .map(|mut p| {
            p.root_translation =
                turn * p.root_translation + glam::Vec3::new(dx as f32, 0.0, dz as f32);
            p.rotations[0] = turn * p.rotations[0];
            p
        })
        .collect();
    let copy = Clip::from_poses("turned", c.fps, &poses);
    Database::new(db.skeleton.clone(), vec![c, copy]).unwrap()
}

#[test]
fn a_clip_and_its_turned_moved_copy_are_at_distance_zero() {
    let db = turned_copy(&sample(), 73.0, 2.5, -4.0);
    let n = db.clips[0].frame_count();
    for metric in [Metric::PointCloud, Metric::JointAngle] {
        let params = GraphParams {
            metric,
            window: 20,
            ..GraphParams::default()
        };
        let field = DistanceField::new(&db, &params);
        for a in [0, 57, 200, n - 21] {
            let (d, al) = field.distance(a, n + a);
            // f32 poses: the noise floor is ~1e-7 rad, ~1e-7 m.
            assert!(d < 1e-6, "{metric:?}: distance {d} at frame {a}");
            // The alignment carries the copy back: 73° the other way.
            assert!(
                (al.angle.to_degrees() + 73.0).abs() < 0.05,
                "{metric:?}: {}",
                al.angle.to_degrees()
            );
        }
        let (d, _) = field.distance(0, n + 100);
        assert!(d > 1e-4, "{metric:?}: different frames look the same ({d})");
    }
}

#[test]
fn the_point_cloud_alignment_reproduces_the_minimum() {
    let db = sample();
    let params = GraphParams {
        window: 10,
        ..GraphParams::default()
    };
    let field = DistanceField::new(&db, &params);
    let s = &db.skeleton;
    let positions = db.joint_positions();
    let jc = s.joint_count();
    let weights = bevy_motion_graph::graph::default_joint_weights(s);
    let total: f64 = weights.iter().sum();
    let (a, b) = (100, 3000);
    let (d, al) = field.distance(a, b);
    let cost = |al: &bevy_motion_graph::ground::Alignment| {
        let mut sum = 0.0;
        for f in 0..10 {
            for j in 0..jc {
                let p = positions[(a + f) * jc + j];
                let q = al.apply(positions[(b + f) * jc + j]);
                sum += weights[j] / total / 10.0 * (p - q).length_squared() as f64;
            }
        }
        sum
    };
    let direct = cost(&al);
    assert!((direct - d).abs() <= 1e-5 * d.max(1e-3), "{direct} vs {d}");
    // Any other alignment is worse.
    for (da, dx, dz) in [
        (0.05, 0.0, 0.0),
        (-0.05, 0.0, 0.0),
        (0.0, 0.05, 0.0),
        (0.0, 0.0, -0.05),
    ] {
        let mut other = al;
        other.angle += da;
        other.translation[0] += dx;
        other.translation[1] += dz;
        assert!(cost(&other) > direct);
    }
}

#[test]
fn no_transition_under_the_threshold_is_a_clear_error() {
    let db = sample();
    let params = GraphParams {
        threshold: Threshold::Absolute(1e-12),
        ..GraphParams::default()
    };
    let err = build_graph(&db, &params).unwrap_err();
    assert!(matches!(err, GraphError::NoTransitions { .. }), "{err}");
    assert!(err.to_string().contains("raise the threshold"), "{err}");
    let seg = GraphParams {
        mode: GraphMode::Segments,
        window: 20,
        ..params
    };
    assert!(matches!(
        build_graph(&db, &seg),
        Err(GraphError::NoTransitions { .. })
    ));
    let bad = GraphParams {
        mode: GraphMode::Segments,
        window: 40,
        segment: 60,
        ..GraphParams::default()
    };
    assert!(matches!(
        build_graph(&db, &bad),
        Err(GraphError::InvalidParams {
            param: "segment",
            ..
        })
    ));
}

#[test]
fn the_cache_round_trips_and_detects_stale_graphs() {
    let db = sample();
    let params = GraphParams::default();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample.mgraph");
    let (g, built) = MotionGraph::load_or_build(&path, &db, &params).unwrap();
    assert!(built);
    let (again, built) = MotionGraph::load_or_build(&path, &db, &params).unwrap();
    assert!(!built, "a current cache is loaded, not rebuilt");
    assert!(g == again, "the loaded graph differs from the saved one");
    // Other parameters, or other data: stale.
    let other = GraphParams {
        threshold: Threshold::Quantile(0.03),
        ..params.clone()
    };
    assert!(!g.is_current(&db, &other));
    let mut changed = db.clone();
    changed.clips.pop();
    assert!(!g.is_current(&changed, &params));
    let (rebuilt, built) = MotionGraph::load_or_build(&path, &changed, &params).unwrap();
    assert!(built);
    assert_eq!(rebuilt.clips.len(), db.clips.len() - 1);
    // Another version, and garbage, are errors.
    let text = String::from_utf8(g.to_bytes().unwrap()).unwrap();
    let future = text.replacen(
        &format!("\"version\":{}", bevy_motion_graph::graph::FORMAT_VERSION),
        "\"version\":99",
        1,
    );
    assert!(matches!(
        MotionGraph::from_bytes(future.as_bytes()),
        Err(CacheError::Version { found: 99, .. })
    ));
    assert!(matches!(
        MotionGraph::from_bytes(b"{\"nope\":1}"),
        Err(CacheError::Format(_))
    ));
    assert!(matches!(
        MotionGraph::from_bytes(&g.to_bytes().unwrap()[..100]),
        Err(CacheError::Format(_))
    ));
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_subject_16_graph_keeps_its_invariants() {
    let subject = common::cmu_16("graph cmu");
    let db = Database::load_dir(&subject, None, 120.0).unwrap();
    assert_eq!(db.frame_count(), 17_691);
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    check_invariants(&db, &g);
    eprintln!(
        "graph cmu 16: {} nodes, {} transitions, {} of {} frames kept",
        g.nodes.len(),
        g.transition_count(),
        g.report.frames_kept,
        db.frame_count()
    );
    assert!(g.transition_count() >= 100);
    let seg = GraphParams {
        mode: GraphMode::Segments,
        window: 20,
        ..GraphParams::default()
    };
    check_invariants(&db, &build_graph(&db, &seg).unwrap());
}
