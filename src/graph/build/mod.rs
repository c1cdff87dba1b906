//! Building a [`MotionGraph`] from a database, stage by stage (Kovar et al. 2002 §3):
//! features of every frame ([`super::features`]); candidate transitions, either at local minima
//! of the windowed distance matrix ([`transitions`], refined in f64 by [`refine`], spaced by
//! [`cuts`]) or between fixed segments ([`segments`]); then nodes, edges, the largest strongly
//! connected component and transition probabilities ([`edges`]).

mod bridges;
mod candidate;
mod coarse;
mod control;
mod cuts;
mod edges;
mod pace;
mod refine;
mod scc;
mod segments;
mod transitions;

use super::features::Features;
use super::{
    BuildReport, ClipInfo, EdgeKind, GraphError, GraphMode, GraphParams, MotionGraph, Node,
    Threshold, Timings,
};
use crate::database::Database;
use crate::motion::NodeMotion;
use control::Control;
use std::sync::atomic::AtomicBool;
// Bevy's `Instant`: `std::time::Instant::now` panics on the web (wasm32-unknown-unknown).
use bevy::platform::time::Instant;

/// Builds the graph of `db` (see the module docs for how edges are drawn and weighted), on
/// every core, reporting nothing: [`build_graph_with`] and the default [`BuildOptions`].
pub fn build_graph(db: &Database, params: &GraphParams) -> Result<MotionGraph, GraphError> {
    build_graph_with(db, params, BuildOptions::default())
}

/// The threads a build uses by default: every core the machine offers.
pub(crate) fn available_threads() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// How a build runs: on how many threads, in how much memory, reporting its progress to
/// whom, stopped by what. None of it changes the graph (tested: the graph is the same for
/// every thread count and memory bound), only how fast it is built and what the build needs
/// besides the per-frame data.
///
/// ```
/// # use bevy_motion_graph::graph::{BuildOptions, GraphParams, build_graph_with};
/// # let (skeleton, clips) = bevy_motion_graph::sample::generate_frames(2_000, 120.0, 2002);
/// # let db = bevy_motion_graph::database::Database::new(skeleton, clips).unwrap();
/// let mut shown = 0.0;
/// let graph = build_graph_with(
///     &db,
///     &GraphParams::default(),
///     BuildOptions {
///         threads: 1, // the single-threaded reference
///         progress: Some(&mut |p| shown = p),
///         ..Default::default()
///     },
/// );
/// assert!(graph.is_ok());
/// assert_eq!(shown, 1.0);
/// ```
pub struct BuildOptions<'a> {
    /// Threads for the distance stream and the descents (default: every core; 1 is the
    /// single-threaded reference; always 1 on the web, which has no threads).
    pub threads: usize,
    /// The most bytes the distance stream's buffers take over all threads together: each
    /// thread streams the matrix in tiles of diagonals as wide as fit, and fewer threads run
    /// when even 4,096-diagonal tiles would not fit (default 128 MiB; whatever is asked, one
    /// thread with 4,096-diagonal tiles, ~6 MB at CMU's window). On CMU 16 (17,691 frames) one
    /// thread's buffers take 28 MB, so whole rows fit on 4 threads; at 500,000 searched frames
    /// a thread's whole row would take 790 MB. Narrower tiles cost little (2,000,000 frames at
    /// 120 fps: 160 s at 64 MiB against 155 s at 256 MiB, the same graph), and at 128 MiB the
    /// two-million-frame build stays under 2 × 10⁹ bytes (`docs/measurements.md`).
    pub stream_memory: usize,
    /// Told the build's progress in `[0, 1]` as it goes, never going back, ending at 1.
    pub progress: Option<&'a mut dyn FnMut(f32)>,
    /// Once set (by another thread), the build returns [`GraphError::Cancelled`] at its next
    /// check: between stages, between the stream's chunks of 2,048 rows and between batches
    /// of descents, well under a second on CMU-sized databases. The runtime sets it when a
    /// database's build is no longer wanted.
    pub cancel: Option<&'a AtomicBool>,
}

impl Default for BuildOptions<'_> {
    fn default() -> Self {
        Self {
            threads: available_threads(),
            stream_memory: STREAM_MEMORY,
            progress: None,
            cancel: None,
        }
    }
}

impl std::fmt::Debug for BuildOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuildOptions")
            .field("threads", &self.threads)
            .field("stream_memory", &self.stream_memory)
            .field("progress", &self.progress.is_some())
            .field("cancel", &self.cancel)
            .finish()
    }
}

/// The default [`BuildOptions::stream_memory`]: 128 MiB.
pub(crate) const STREAM_MEMORY: usize = 128 << 20;

/// [`build_graph`] as `options` say.
pub fn build_graph_with(
    db: &Database,
    params: &GraphParams,
    options: BuildOptions,
) -> Result<MotionGraph, GraphError> {
    let mut quiet = |_: f32| {};
    let progress = options.progress.unwrap_or(&mut quiet);
    let never = AtomicBool::new(false);
    let cancel = options.cancel.unwrap_or(&never);
    let mut control = Control::new(options.threads, progress, cancel);
    control.stream_memory = options.stream_memory;
    let params = &params.for_database(db);
    validate(db, params)?;
    let t0 = Instant::now();
    let mut seconds = Timings::default();
    let k = params.window;
    // One pass of forward kinematics, clip by clip, gives the features and the descriptors.
    let (features, layout, frame_motion) = Features::collect(db, params);
    seconds.fk = t0.elapsed().as_secs_f64();
    control.stage(0.05, 0.95);
    control.check()?;

    let starts = db.clip_starts();
    let mut report = BuildReport {
        clips: db.clips.len(),
        frames: db.frame_count(),
        ..Default::default()
    };
    let t1 = Instant::now();
    let (cuts, transitions) = match params.mode {
        GraphMode::Transitions => {
            let r = transitions::transition_points(
                &features,
                &layout,
                params,
                &starts,
                params.coarse_step(db.fps(), db.frame_count()),
                &mut report,
                &mut control,
            )?;
            seconds.distance = t1.elapsed().as_secs_f64();
            r
        }
        GraphMode::Segments => {
            let (cuts, candidates, threshold, pruned) =
                segments::segment_candidates(&features, params, &starts, &mut |p| {
                    control.report(p)
                })?;
            report.threshold = threshold;
            report.candidates = candidates.len() + pruned;
            report.pruned_close = pruned;
            report.pairs_compared = segments::segment_pairs(&cuts);
            seconds.distance = t1.elapsed().as_secs_f64();
            (cuts, candidates)
        }
    };
    control.check()?;
    control.report(0.96);

    let t3 = Instant::now();
    let (nodes, edges) = edges::nodes_and_edges(
        &starts,
        &cuts,
        &transitions,
        k,
        params.mode == GraphMode::Segments,
    );
    report.nodes_before_scc = nodes.len();
    // The placed transitions are edges now: freed before the component search (on large
    // databases they and the cuts are hundreds of megabytes).
    let placed = transitions.len();
    drop((cuts, transitions));
    seconds.graph += t3.elapsed().as_secs_f64();
    let t4 = Instant::now();
    let (nodes, mut edges, removed_edges) = edges::largest_scc(nodes, edges);
    if nodes.len() < 2 {
        return Err(GraphError::NoCycle {
            transitions: placed,
        });
    }
    report.nodes_in_scc = nodes.len();
    report.nodes_removed = report.nodes_before_scc - nodes.len();
    report.edges_removed = removed_edges;
    report.frames_kept = nodes.iter().map(Node::len).sum();
    edges.sort_by_key(|e| (e.from, e.kind == EdgeKind::Transition, e.to));
    let mut edge_start = vec![0u32; nodes.len() + 1];
    for e in &edges {
        edge_start[e.from as usize + 1] += 1;
    }
    for i in 0..nodes.len() {
        edge_start[i + 1] += edge_start[i];
    }
    edges::assign_probabilities(&mut edges, &edge_start, params, report.threshold);
    let motion = nodes
        .iter()
        .map(|n| {
            let s = starts[n.clip as usize];
            NodeMotion::of(
                &frame_motion[s + n.start as usize..=s + n.end as usize],
                db.fps(),
            )
        })
        .collect();
    seconds.prune = t4.elapsed().as_secs_f64();
    seconds.total = t0.elapsed().as_secs_f64();
    report.seconds = seconds;
    control.report(1.0);
    Ok(MotionGraph {
        params: params.clone(),
        database_hash: db.content_hash(),
        clips: db
            .clips
            .iter()
            .map(|c| ClipInfo {
                name: c.name.clone(),
                frames: c.frame_count() as u32,
            })
            .collect(),
        nodes,
        edges,
        edge_start,
        report,
        motion,
        frame_motion,
        source: None,
    })
}

/// The clip that global frame `f` belongs to (`starts`: each clip's first global frame).
pub(super) fn clip_of(starts: &[usize], f: usize) -> usize {
    starts.partition_point(|&s| s <= f) - 1
}

/// Parameters that cannot give a graph of this database, as an error before any work.
fn validate(db: &Database, p: &GraphParams) -> Result<(), GraphError> {
    let bad =
        |param: &'static str, reason: String| Err(GraphError::InvalidParams { param, reason });
    if p.window < 2 {
        return bad(
            "window",
            format!("window must be at least 2 frames, got {}", p.window),
        );
    }
    if p.mode == GraphMode::Segments && p.segment < 2 * p.window {
        return bad(
            "segment",
            format!(
                "segment ({}) must be at least twice the window ({}), so a segment can be blended into and out of",
                p.segment, p.window
            ),
        );
    }
    // At 1 every transition would get probability 0 while the pruning counted on them.
    if !(0.0..1.0).contains(&p.continuation_share) {
        return bad(
            "continuation_share",
            format!(
                "continuation share must be in [0, 1) (at 1 a walk never takes a transition), got {}",
                p.continuation_share
            ),
        );
    }
    match p.threshold {
        Threshold::Absolute(t) if !(t.is_finite() && t >= 0.0) => {
            return bad(
                "threshold",
                format!("threshold must be a finite number ≥ 0, got {t}"),
            );
        }
        Threshold::Quantile(q) if !(q > 0.0 && q <= 1.0) => {
            return bad(
                "threshold",
                format!("threshold quantile must be in (0, 1], got {q}"),
            );
        }
        _ => {}
    }
    if let Some(r) = p.coarse_rate
        && !(r.is_finite() && r > 0.0)
    {
        return bad(
            "coarse_rate",
            format!("the coarse search rate must be a positive number of fps, got {r}"),
        );
    }
    if p.minima_per_row == Some(0) {
        return bad(
            "minima_per_row",
            "a row must keep at least one minimum (None keeps all)".into(),
        );
    }
    if p.search_frames == Some(0) {
        return bad(
            "search_frames",
            "the search must stream at least one frame (None for no bound)".into(),
        );
    }
    if let Some(s) = p.sigma
        && !(s.is_finite() && s > 0.0)
    {
        return bad("sigma", format!("sigma must be positive, got {s}"));
    }
    if let Some(w) = &p.joint_weights {
        if w.len() != db.skeleton.joint_count() {
            return bad(
                "joint_weights",
                format!(
                    "{} joint weights for {} joints",
                    w.len(),
                    db.skeleton.joint_count()
                ),
            );
        }
        if w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || w.iter().all(|v| *v == 0.0) {
            return bad(
                "joint_weights",
                "joint weights must be finite, ≥ 0 and not all zero".into(),
            );
        }
    }
    if db.clips.iter().all(|c| c.frame_count() < 2 * p.window) {
        return bad(
            "window",
            format!(
                "every clip is shorter than twice the window ({} frames)",
                2 * p.window
            ),
        );
    }
    Ok(())
}
