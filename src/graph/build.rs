//! Building a [`MotionGraph`] from a database.

use super::metric::{Alignment, Features, Metric};
use super::stream::{Layout, stream};
use super::{
    BuildReport, ClipInfo, Edge, EdgeKind, FrameRef, GraphError, GraphMode, GraphParams,
    MotionGraph, Node, Threshold, Timings,
};
use crate::database::Database;
use petgraph::graph::{DiGraph, NodeIndex};
use std::collections::{BTreeSet, HashMap, HashSet};
use std::time::Instant;

/// A transition between global frames: the blend starts at `source` and ends at `target`.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    source: usize,
    target: usize,
    cost: f64,
    alignment: Alignment,
    shift: i32,
}

/// Builds the graph of `db` (see the module docs for how edges are drawn and weighted).
pub fn build_graph(db: &Database, params: &GraphParams) -> Result<MotionGraph, GraphError> {
    build_graph_with_progress(db, params, &mut |_| {})
}

/// [`build_graph`], reporting progress in `[0, 1]` as it goes.
pub fn build_graph_with_progress(
    db: &Database,
    params: &GraphParams,
    progress: &mut dyn FnMut(f32),
) -> Result<MotionGraph, GraphError> {
    validate(db, params)?;
    let t0 = Instant::now();
    let mut seconds = Timings::default();
    let k = params.window;
    let (features, layout) = Features::for_params(db, params);
    seconds.fk = t0.elapsed().as_secs_f64();
    progress(0.05);

    let starts = db.clip_starts();
    let mut report = BuildReport {
        clips: db.clips.len(),
        frames: db.frame_count(),
        ..Default::default()
    };
    let t1 = Instant::now();
    let (cuts, transitions) = match params.mode {
        GraphMode::Transitions => {
            let mut inner = |p: f32| progress(0.05 + 0.9 * p);
            // The builder takes strict f32 minima (each refined to the true minimum of its
            // basin); the rounding-tolerant screen that also catches the few minima f32 noise
            // hides (`exhaustive`) costs more refinement than its extra transitions are worth.
            let cap = if params.exhaustive {
                screen_cap(&features, params.metric, &layout, params.threshold)
            } else {
                f32::NEG_INFINITY
            };
            let found = stream(&features, params.metric, &layout, cap, &mut inner, None);
            report.pairs_compared = found.cells;
            report.local_minima = found.minima.len();
            let threshold = threshold_value(params.threshold, found.samples)?;
            report.threshold = threshold;
            // Best first by the f32 value; a minimum is refined in f64 only when one of its
            // two transitions could still be placed (most are near-duplicates of better ones).
            let slack = threshold * 0.01;
            let mut minima: Vec<_> = found
                .minima
                .iter()
                .filter(|m| m.d as f64 <= threshold + slack)
                .copied()
                .collect();
            // Strict f32 minima first, best first; then the cells that only rounding keeps from
            // being minima, which matter only where the strict ones left room.
            minima.sort_by(|x, y| y.strict.cmp(&x.strict).then(x.d.total_cmp(&y.d)));
            let best = found
                .minima
                .iter()
                .map(|m| m.d as f64)
                .fold(f64::INFINITY, f64::min);
            report.candidates = 2 * minima.len();
            let spacing = params.min_node.unwrap_or(k / 4);
            let mut cuts = Cuts::new(&starts, spacing);
            let mut refiner = Refiner::new(&features, params.metric, &layout);
            let mut kept = Vec::new();
            for m in &minima {
                let (a, b) = (m.a as usize, m.b as usize);
                if !pair(a, b, k, 0.0, Alignment::IDENTITY)
                    .iter()
                    .any(|t| cuts.fits(t))
                {
                    continue;
                }
                let Some((a, b, d, al)) = refiner.refine(m, threshold, true) else {
                    continue;
                };
                for (side, t) in pair(a, b, k, d, al).into_iter().enumerate() {
                    if cuts.fits(&t) {
                        cuts.insert(&t);
                        kept.push(t);
                        continue;
                    }
                    // Snap: slide the window pair along its diagonal so a cut lands on an
                    // existing cut nearby, if the shifted pair is still under the threshold.
                    for delta in cuts.snaps(&t) {
                        let (sa, sb) = (a as isize + delta, b as isize + delta);
                        if sa < 0 || sb < 0 || !layout.comparable(sa as usize, sb as usize) {
                            continue;
                        }
                        let (sa, sb) = (sa as usize, sb as usize);
                        let (sd, sal) = refiner.exact(sa, sb);
                        let mut shifted = pair(sa, sb, k, sd, sal)[side];
                        shifted.shift = delta as i32;
                        if sd <= threshold && cuts.fits(&shifted) {
                            cuts.insert(&shifted);
                            kept.push(shifted);
                            report.snapped += 1;
                            break;
                        }
                    }
                }
            }
            if kept.is_empty() {
                return Err(GraphError::NoTransitions { threshold, best });
            }
            report.pruned_close = report.candidates - kept.len();
            seconds.distance = t1.elapsed().as_secs_f64();
            (cuts.into_sets(), kept)
        }
        GraphMode::Segments => {
            let (cuts, candidates, threshold, pruned) =
                segment_candidates(&features, params, &starts, progress)?;
            report.threshold = threshold;
            report.candidates = candidates.len() + pruned;
            report.pruned_close = pruned;
            report.pairs_compared = segment_pairs(&cuts);
            seconds.distance = t1.elapsed().as_secs_f64();
            (cuts, candidates)
        }
    };
    progress(0.96);

    let t3 = Instant::now();
    let (nodes, edges) = assemble(
        &starts,
        &cuts,
        &transitions,
        k,
        params.mode == GraphMode::Segments,
    );
    report.nodes_before_scc = nodes.len();
    seconds.graph += t3.elapsed().as_secs_f64();
    let t4 = Instant::now();
    let (nodes, mut edges, removed_edges) = largest_scc(nodes, edges);
    if nodes.len() < 2 {
        return Err(GraphError::NoCycle {
            transitions: transitions.len(),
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
    assign_probabilities(&mut edges, &edge_start, params);
    seconds.prune = t4.elapsed().as_secs_f64();
    seconds.total = t0.elapsed().as_secs_f64();
    report.seconds = seconds;
    progress(1.0);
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
        source: None,
    })
}

fn validate(db: &Database, p: &GraphParams) -> Result<(), GraphError> {
    let bad = |m: String| Err(GraphError::InvalidParams(m));
    if p.window < 2 {
        return bad(format!(
            "window must be at least 2 frames, got {}",
            p.window
        ));
    }
    if p.mode == GraphMode::Segments && p.segment < 2 * p.window {
        return bad(format!(
            "segment ({}) must be at least twice the window ({}), so a segment can be blended into and out of",
            p.segment, p.window
        ));
    }
    if !(0.0..=1.0).contains(&p.continuation_share) {
        return bad(format!(
            "continuation share must be in [0, 1], got {}",
            p.continuation_share
        ));
    }
    match p.threshold {
        Threshold::Absolute(t) if !(t.is_finite() && t >= 0.0) => {
            return bad(format!("threshold must be a finite number ≥ 0, got {t}"));
        }
        Threshold::Quantile(q) if !(q > 0.0 && q <= 1.0) => {
            return bad(format!("threshold quantile must be in (0, 1], got {q}"));
        }
        _ => {}
    }
    if let Some(s) = p.sigma
        && !(s.is_finite() && s > 0.0)
    {
        return bad(format!("sigma must be positive, got {s}"));
    }
    if let Some(w) = &p.joint_weights {
        if w.len() != db.skeleton.joint_count() {
            return bad(format!(
                "{} joint weights for {} joints",
                w.len(),
                db.skeleton.joint_count()
            ));
        }
        if w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || w.iter().all(|v| *v == 0.0) {
            return bad("joint weights must be finite, ≥ 0 and not all zero".into());
        }
    }
    if db.clips.iter().all(|c| c.frame_count() < 2 * p.window) {
        return bad(format!(
            "every clip is shorter than twice the window ({} frames)",
            2 * p.window
        ));
    }
    Ok(())
}

fn threshold_value(t: Threshold, mut samples: Vec<f32>) -> Result<f64, GraphError> {
    match t {
        Threshold::Absolute(v) => Ok(v),
        Threshold::Quantile(q) => {
            samples.retain(|v| v.is_finite());
            if samples.is_empty() {
                return Err(GraphError::NoTransitions {
                    threshold: f64::NAN,
                    best: f64::INFINITY,
                });
            }
            let i = ((samples.len() - 1) as f64 * q).round() as usize;
            let (_, v, _) = samples.select_nth_unstable_by(i, f32::total_cmp);
            Ok(*v as f64)
        }
    }
}

/// Below what f32 value streamed cells are screened with the rounding tolerance: about twice
/// the threshold, estimated for quantile thresholds from exact distances on a coarse grid.
fn screen_cap(f: &Features, metric: Metric, layout: &Layout, t: Threshold) -> f32 {
    let q = match t {
        Threshold::Absolute(v) => return (2.0 * v + 1e-5) as f32,
        Threshold::Quantile(q) => q,
    };
    let n = layout.n;
    let step = (n / 90).max(1);
    let mut values = Vec::new();
    for a in (0..n).step_by(step) {
        for b in ((a + step / 2)..n).step_by(step) {
            if layout.comparable(a, b) {
                values.push(f.exact(metric, a, b).0);
            }
        }
    }
    if values.is_empty() {
        return f32::INFINITY;
    }
    values.sort_by(f64::total_cmp);
    // A generous upper estimate: the quantile a few grid samples higher, doubled.
    let i = (((values.len() - 1) as f64 * q).ceil() as usize + 3).min(values.len() - 1);
    (2.0 * values[i] + 1e-5) as f32
}

/// The two transitions of a window pair `(a, b)`: `a → b+k−1` and `b → a+k−1`.
fn pair(a: usize, b: usize, k: usize, cost: f64, alignment: Alignment) -> [Candidate; 2] {
    [
        Candidate {
            source: a,
            target: b + k - 1,
            cost,
            alignment,
            shift: 0,
        },
        Candidate {
            source: b,
            target: a + k - 1,
            cost,
            alignment: alignment.inverse(),
            shift: 0,
        },
    ]
}

/// Exact f64 values for streamed minima. Where the f32 ordering is not trustworthy, a descent
/// in f64 finds the true local minimum nearby (the f32 form's rounding is larger than the
/// differences between neighbours at the bottom of a valley).
struct Refiner<'a> {
    f: &'a Features,
    metric: Metric,
    layout: &'a Layout,
    memo: HashMap<(usize, usize), (f64, Alignment)>,
    seen: HashSet<(usize, usize)>,
}

impl<'a> Refiner<'a> {
    fn new(f: &'a Features, metric: Metric, layout: &'a Layout) -> Self {
        Self {
            f,
            metric,
            layout,
            memo: HashMap::new(),
            seen: HashSet::new(),
        }
    }

    fn exact(&mut self, a: usize, b: usize) -> (f64, Alignment) {
        let (f, metric) = (self.f, self.metric);
        *self
            .memo
            .entry((a, b))
            .or_insert_with(|| f.exact(metric, a, b))
    }

    /// Slides from `(a, b)` along its diagonal while a neighbour there is lower, updating the
    /// window sums two frames at a time. `None` when the valley leaves the compared region.
    fn slide(
        &mut self,
        mut a: usize,
        mut b: usize,
        mut d: f64,
        mut al: Alignment,
    ) -> Option<(usize, usize, f64, Alignment)> {
        let (f, k) = (self.f, self.f.window);
        let mut sums = f.point_cloud_sums(a, b, 0..k);
        let add = |s: &mut [f64; 9], t: &[f64; 9], sign: f64| {
            for (x, y) in s.iter_mut().zip(t) {
                *x += sign * y;
            }
        };
        let mut dir = 0isize;
        for _ in 0..4 * k {
            let mut moved = false;
            for step in [1isize, -1] {
                if dir != 0 && step != dir {
                    continue;
                }
                let (na, nb) = (a as isize + step, b as isize + step);
                if na < 0 {
                    return None;
                }
                let (na, nb) = (na as usize, nb as usize);
                if !self.layout.comparable(na, nb) {
                    return None;
                }
                let mut next = sums;
                if step == 1 {
                    add(&mut next, &f.point_cloud_sums(a, b, 0..1), -1.0);
                    add(&mut next, &f.point_cloud_sums(a, b, k..k + 1), 1.0);
                } else {
                    add(&mut next, &f.point_cloud_sums(a, b, k - 1..k), -1.0);
                    add(&mut next, &f.point_cloud_sums(na, nb, 0..1), 1.0);
                }
                let (nd, nal) = f.point_cloud_finish(&next, na, nb);
                if nd < d {
                    (a, b, d, al, sums) = (na, nb, nd, nal, next);
                    dir = step;
                    moved = true;
                    break;
                }
            }
            if !moved {
                break;
            }
        }
        Some((a, b, d, al))
    }

    /// The true local minimum near `m`, if it is at most `threshold` and not found before.
    ///
    /// With `skip_visited`, a cell that an earlier descent already evaluated is skipped (its
    /// basin has been searched): the builder's shortcut, not used when every minimum is wanted.
    fn refine(
        &mut self,
        m: &super::stream::Candidate,
        threshold: f64,
        skip_visited: bool,
    ) -> Option<(usize, usize, f64, Alignment)> {
        let (mut a, mut b) = (m.a as usize, m.b as usize);
        if skip_visited {
            // Tolerant candidates cluster around each true minimum: skip cells an earlier
            // descent evaluated, or that lie within three cells of a minimum already found.
            let near_seen = (-3isize..=3).any(|da| {
                (-3isize..=3).any(|db| {
                    let (na, nb) = (a as isize + da, b as isize + db);
                    na >= 0 && nb >= 0 && self.seen.contains(&(na as usize, nb as usize))
                })
            });
            if near_seen || self.memo.contains_key(&(a, b)) {
                return None;
            }
        }
        let (mut d, mut al) = self.exact(a, b);
        if m.margin < 1.0 {
            for step in 0..=MAX_DESCENT {
                if step == MAX_DESCENT {
                    // Still sliding: not near a minimum (its own candidate will find it).
                    return None;
                }
                if self.metric == Metric::PointCloud {
                    // Valleys run along diagonals: slide along ours first, two frames a step.
                    (a, b, d, al) = self.slide(a, b, d, al)?;
                }
                let mut best = (d, a, b, al);
                for (da, db) in NEIGHBOURS {
                    let (na, nb) = (a as isize + da, b as isize + db);
                    if na < 0 || nb < 0 {
                        return None;
                    }
                    let (na, nb) = (na as usize, nb as usize);
                    let (na, nb) = (na.min(nb), na.max(nb));
                    if !self.layout.comparable(na, nb) {
                        // The valley runs into the edge of the compared region.
                        return None;
                    }
                    let (nd, nal) = self.exact(na, nb);
                    if nd < best.0 {
                        best = (nd, na, nb, nal);
                    }
                }
                if best.1 == a && best.2 == b {
                    break;
                }
                (d, a, b, al) = best;
            }
        }
        (d <= threshold && self.seen.insert((a, b))).then_some((a, b, d, al))
    }
}

/// Every refined local minimum at or below `threshold` (for tests against a naive search).
#[cfg(test)]
fn refine_all(
    f: &Features,
    metric: Metric,
    layout: &Layout,
    minima: &[super::stream::Candidate],
    threshold: f64,
) -> Vec<(usize, usize, f64, Alignment)> {
    let mut r = Refiner::new(f, metric, layout);
    let slack = threshold * 0.05 + 1e-5;
    minima
        .iter()
        .filter(|m| m.d as f64 <= threshold + slack)
        .filter_map(|m| r.refine(m, threshold, false))
        .collect()
}

/// Most downhill steps from a streamed candidate to the true (f64) minimum: f32 rounding moves
/// a minimum by a cell or two, not more.
const MAX_DESCENT: usize = 8;

const NEIGHBOURS: [(isize, isize); 8] = [
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, -1),
    (0, 1),
    (1, -1),
    (1, 0),
    (1, 1),
];

/// The cuts of every clip: global frames where a node starts, plus each clip's end.
///
/// A transition cuts its source clip before `source` (the walk leaves after `source − 1`) and
/// its target clip after `target` (the walk goes on at `target + 1`). Transitions are placed
/// best first; one whose cuts do not coincide with existing cuts and fall closer than
/// `spacing` frames to one (clip ends included) is dropped, as a near-duplicate of a better
/// one or as leaving a piece too short to play.
struct Cuts<'a> {
    starts: &'a [usize],
    spacing: usize,
    /// Whether a node starts at each global frame (clip starts and ends included).
    cut: Vec<bool>,
}

impl<'a> Cuts<'a> {
    fn new(starts: &'a [usize], spacing: usize) -> Self {
        let mut cut = vec![false; starts[starts.len() - 1] + 1];
        for &s in starts {
            cut[s] = true;
        }
        Self {
            starts,
            spacing: spacing.max(1),
            cut,
        }
    }

    fn clip_of(&self, f: usize) -> usize {
        self.starts.partition_point(|&s| s <= f) - 1
    }

    /// The cuts within `spacing` of `c` (excluding `c`), as offsets.
    fn near(&self, c: usize) -> impl Iterator<Item = isize> + '_ {
        let lo = c.saturating_sub(self.spacing - 1);
        let hi = (c + self.spacing).min(self.cut.len());
        (lo..hi)
            .filter(move |&e| e != c && self.cut[e])
            .map(move |e| e as isize - c as isize)
    }

    fn free(&self, c: usize) -> bool {
        self.cut[c] || self.near(c).next().is_none()
    }

    fn fits(&self, t: &Candidate) -> bool {
        let (cs, ct) = (self.clip_of(t.source), self.clip_of(t.target));
        let (sc, tc) = (t.source, t.target + 1);
        // The walk must have a piece to leave from and one to enter.
        sc > self.starts[cs]
            && tc < self.starts[ct + 1]
            && self.free(sc)
            && self.free(tc)
            && (cs != ct || sc == tc || sc.abs_diff(tc) >= self.spacing)
    }

    /// Shifts (in frames) that would put one of `t`'s cuts exactly on an existing cut within
    /// the spacing, smallest first (at most four).
    fn snaps(&self, t: &Candidate) -> Vec<isize> {
        let mut out: Vec<isize> = self.near(t.source).chain(self.near(t.target + 1)).collect();
        out.sort_by_key(|d| d.abs());
        out.dedup();
        out.truncate(4);
        out
    }

    fn insert(&mut self, t: &Candidate) {
        self.cut[t.source] = true;
        self.cut[t.target + 1] = true;
    }

    fn into_sets(self) -> Vec<BTreeSet<usize>> {
        (0..self.starts.len() - 1)
            .map(|c| {
                (self.starts[c]..=self.starts[c + 1])
                    .filter(|&f| self.cut[f])
                    .collect()
            })
            .collect()
    }
}

fn segment_pairs(cuts: &[BTreeSet<usize>]) -> u64 {
    let m: u64 = cuts.iter().map(|c| c.len() as u64 - 1).sum();
    m * m.saturating_sub(1)
}

/// Segment cuts, kept transitions, the threshold, and how many were beyond the per-node cap.
type SegmentCandidates = (Vec<BTreeSet<usize>>, Vec<Candidate>, f64, usize);

/// Segment mode: segment cuts, and the cheapest transitions under the threshold per segment.
fn segment_candidates(
    f: &Features,
    params: &GraphParams,
    starts: &[usize],
    progress: &mut dyn FnMut(f32),
) -> Result<SegmentCandidates, GraphError> {
    let (len, w) = (params.segment, params.window);
    let clips = starts.len() - 1;
    let mut cuts = Vec::with_capacity(clips);
    let mut segments: Vec<(usize, usize, usize)> = Vec::new(); // (clip, start, end exclusive)
    for c in 0..clips {
        let (a, b) = (starts[c], starts[c + 1]);
        let mut set = BTreeSet::from([a, b]);
        if b - a >= 2 * w {
            let count = ((b - a) / len).max(1);
            for s in 0..count {
                let lo = a + s * len;
                let hi = if s + 1 == count { b } else { lo + len };
                set.insert(lo);
                segments.push((c, lo, hi));
            }
        }
        cuts.push(set);
    }
    let m = segments.len();
    let mut all = Vec::with_capacity(m * m);
    for (i, &(ci, _, ei)) in segments.iter().enumerate() {
        if i % 16 == 0 {
            progress(0.05 + 0.9 * i as f32 / m as f32);
        }
        for (j, &(cj, sj, _)) in segments.iter().enumerate() {
            let continuation = ci == cj && sj == ei;
            if i == j || continuation {
                continue;
            }
            let (cost, alignment) = f.exact(params.metric, ei - w, sj);
            all.push((i, cost, ei - w, sj + w - 1, alignment));
        }
    }
    let threshold = match params.threshold {
        Threshold::Absolute(v) => v,
        Threshold::Quantile(q) => {
            let mut costs: Vec<f64> = all.iter().map(|x| x.1).collect();
            if costs.is_empty() {
                return Err(GraphError::NoTransitions {
                    threshold: f64::NAN,
                    best: f64::INFINITY,
                });
            }
            let i = ((costs.len() - 1) as f64 * q).round() as usize;
            *costs.select_nth_unstable_by(i, f64::total_cmp).1
        }
    };
    let best = all.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    all.retain(|x| x.1 <= threshold);
    if all.is_empty() {
        return Err(GraphError::NoTransitions { threshold, best });
    }
    all.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
    let mut kept = Vec::new();
    let mut pruned = 0;
    let mut per: HashMap<usize, usize> = HashMap::new();
    for (i, cost, source, target, alignment) in all {
        let n = per.entry(i).or_default();
        if *n < params.max_transitions_per_node {
            *n += 1;
            kept.push(Candidate {
                source,
                target,
                cost,
                alignment,
                shift: 0,
            });
        } else {
            pruned += 1;
        }
    }
    Ok((cuts, kept, threshold, pruned))
}

/// Nodes from cuts, continuation edges along clips, transition edges between nodes.
fn assemble(
    starts: &[usize],
    cuts: &[BTreeSet<usize>],
    transitions: &[Candidate],
    k: usize,
    segments: bool,
) -> (Vec<Node>, Vec<Edge>) {
    let mut nodes = Vec::new();
    let mut edges = Vec::new();
    // Global start frame -> node, and global last frame -> node.
    let mut by_start = HashMap::new();
    let mut by_end = HashMap::new();
    for (c, set) in cuts.iter().enumerate() {
        let points: Vec<usize> = set.iter().copied().collect();
        let mut prev: Option<u32> = None;
        for w in points.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let id = nodes.len() as u32;
            nodes.push(Node {
                clip: c as u32,
                start: (lo - starts[c]) as u32,
                end: (hi - 1 - starts[c]) as u32,
            });
            by_start.insert(lo, id);
            by_end.insert(hi - 1, id);
            if let Some(p) = prev {
                let pn = nodes[p as usize];
                edges.push(Edge {
                    from: p,
                    to: id,
                    kind: EdgeKind::Continuation,
                    source: FrameRef {
                        clip: c as u32,
                        frame: pn.end,
                    },
                    target: FrameRef {
                        clip: c as u32,
                        frame: (lo - starts[c]) as u32,
                    },
                    cost: 0.0,
                    alignment: Alignment::IDENTITY,
                    shift: 0,
                    probability: 0.0,
                });
            }
            prev = Some(id);
        }
    }
    let clip_of = |f: usize| starts.partition_point(|&s| s <= f) - 1;
    for t in transitions {
        let (cs, ct) = (clip_of(t.source), clip_of(t.target));
        let (from, to) = if segments {
            // The blend covers the segment's last and the next segment's first `k` frames.
            (
                by_end.get(&(t.source + k - 1)),
                by_start.get(&(t.target + 1 - k)),
            )
        } else {
            // The blended frames belong to the edge: the walk leaves the node ending just
            // before them and enters the node starting just after.
            (by_end.get(&(t.source - 1)), by_start.get(&(t.target + 1)))
        };
        let (Some(&from), Some(&to)) = (from, to) else {
            continue;
        };
        edges.push(Edge {
            from,
            to,
            kind: EdgeKind::Transition,
            source: FrameRef {
                clip: cs as u32,
                frame: (t.source - starts[cs]) as u32,
            },
            target: FrameRef {
                clip: ct as u32,
                frame: (t.target - starts[ct]) as u32,
            },
            cost: t.cost,
            alignment: t.alignment,
            shift: t.shift,
            probability: 0.0,
        });
    }
    (nodes, edges)
}

/// Keeps the largest strongly connected component; returns its nodes (renumbered), edges, and
/// how many edges were removed.
fn largest_scc(nodes: Vec<Node>, edges: Vec<Edge>) -> (Vec<Node>, Vec<Edge>, usize) {
    let mut g = DiGraph::<(), ()>::with_capacity(nodes.len(), edges.len());
    for _ in &nodes {
        g.add_node(());
    }
    for e in &edges {
        g.add_edge(
            NodeIndex::new(e.from as usize),
            NodeIndex::new(e.to as usize),
            (),
        );
    }
    let components = petgraph::algo::tarjan_scc(&g);
    let Some(largest) = components.iter().max_by_key(|c| c.len()) else {
        return (Vec::new(), Vec::new(), edges.len());
    };
    let mut keep: Vec<usize> = largest.iter().map(|i| i.index()).collect();
    keep.sort_unstable();
    let mut new_id = vec![u32::MAX; nodes.len()];
    for (i, &old) in keep.iter().enumerate() {
        new_id[old] = i as u32;
    }
    let total = edges.len();
    let kept_nodes = keep.iter().map(|&i| nodes[i]).collect();
    let kept_edges: Vec<Edge> = edges
        .into_iter()
        .filter(|e| new_id[e.from as usize] != u32::MAX && new_id[e.to as usize] != u32::MAX)
        .map(|mut e| {
            e.from = new_id[e.from as usize];
            e.to = new_id[e.to as usize];
            e
        })
        .collect();
    let removed = total - kept_edges.len();
    (kept_nodes, kept_edges, removed)
}

/// Continuation share, transitions by `exp(−cost/σ)`; each node's edges sum to 1.
fn assign_probabilities(edges: &mut [Edge], edge_start: &[u32], params: &GraphParams) {
    let sigma = params.sigma.unwrap_or_else(|| {
        let mut costs: Vec<f64> = edges
            .iter()
            .filter(|e| e.kind == EdgeKind::Transition)
            .map(|e| e.cost)
            .collect();
        if costs.is_empty() {
            return 1.0;
        }
        let mid = costs.len() / 2;
        let m = *costs.select_nth_unstable_by(mid, f64::total_cmp).1;
        if m > 0.0 { m } else { 1.0 }
    });
    for n in 0..edge_start.len() - 1 {
        let out = &mut edges[edge_start[n] as usize..edge_start[n + 1] as usize];
        let has_cont = out.iter().any(|e| e.kind == EdgeKind::Continuation);
        let has_trans = out.iter().any(|e| e.kind == EdgeKind::Transition);
        let trans_share = match (has_cont, has_trans) {
            (true, true) => 1.0 - params.continuation_share,
            (false, true) => 1.0,
            _ => 0.0,
        };
        let cont_share = 1.0 - trans_share;
        let z: f64 = out
            .iter()
            .filter(|e| e.kind == EdgeKind::Transition)
            .map(|e| (-e.cost / sigma).exp())
            .sum();
        for e in out.iter_mut() {
            e.probability = match e.kind {
                EdgeKind::Continuation => cont_share,
                EdgeKind::Transition => trans_share * (-e.cost / sigma).exp() / z,
            };
        }
        // Exact normalisation against rounding.
        let total: f64 = out.iter().map(|e| e.probability).sum();
        if total > 0.0 {
            for e in out.iter_mut() {
                e.probability /= total;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::Clip;
    use crate::graph::metric::default_joint_weights;

    /// ~1,500 frames of the sample: the first 500 frames of three clips.
    fn small_db() -> Database {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = Database::load_dir(&dir, None, 120.0).unwrap();
        let clips = db
            .clips
            .iter()
            .take(3)
            .map(|c| {
                let w = c.channels_per_frame();
                Clip::from_channels(
                    c.name.clone(),
                    w,
                    c.data()[..500 * w].to_vec(),
                    c.fps,
                    c.angle_unit,
                )
                .unwrap()
            })
            .collect();
        Database::new(db.skeleton, clips).unwrap()
    }

    /// The fast path (f32 GEMM stream, then f64 refinement) against a naive search: every
    /// compared cell evaluated exactly, local minima by the same 8-neighbour rule.
    #[test]
    fn fast_path_equals_a_naive_search() {
        let db = small_db();
        let k = 16;
        let weights = default_joint_weights(&db.skeleton);
        let (poses, positions) = db.poses_and_positions();
        let features = Features::new(&db, Metric::PointCloud, &weights, k, &positions, &poses);
        let starts = db.clip_starts();
        let layout = Layout::new(&starts, k, k);
        let n = layout.n;
        // Naive: the whole upper triangle in f64.
        let mut full = vec![f64::INFINITY; n * n];
        for a in 0..n {
            for b in a..n {
                if layout.comparable(a, b) {
                    full[a * n + b] = features.point_cloud(a, b).0;
                }
            }
        }
        let at = |a: isize, b: isize| -> f64 {
            if a < 0 || b < 0 || a as usize >= n || b as usize >= n {
                return f64::INFINITY;
            }
            let (a, b) = (a.min(b) as usize, a.max(b) as usize);
            full[a * n + b]
        };
        let mut naive_minima = Vec::new();
        for a in 0..n as isize {
            for b in a..n as isize {
                let d = at(a, b);
                if d.is_finite()
                    && NEIGHBOURS.iter().all(|(da, db)| {
                        let v = at(a + da, b + db);
                        v.is_finite() && d <= v
                    })
                {
                    naive_minima.push((a as usize, b as usize, d));
                }
            }
        }
        let mut values: Vec<f64> = naive_minima.iter().map(|m| m.2).collect();
        values.sort_by(f64::total_cmp);
        let threshold = values[values.len() / 3];
        let mut naive: Vec<(usize, usize)> = naive_minima
            .iter()
            .filter(|m| m.2 <= threshold)
            .map(|m| (m.0, m.1))
            .collect();
        naive.sort();

        // Fast: the streamed f32 values, close to the exact ones everywhere.
        let mut mean = 0.0;
        let mut count = 0.0;
        for v in full.iter().filter(|v| v.is_finite()) {
            mean += v;
            count += 1.0;
        }
        mean /= count;
        let mut worst = 0.0f64;
        let mut sink = |a: usize, row: &[f32]| {
            for b in a..n {
                let exact = full[a * n + b];
                if exact.is_finite() {
                    assert!(row[b].is_finite(), "cell ({a}, {b}) not streamed");
                    worst = worst.max((row[b] as f64 - exact).abs() / exact.max(mean));
                } else {
                    assert!(
                        !row[b].is_finite(),
                        "cell ({a}, {b}) streamed but not comparable"
                    );
                }
            }
        };
        let found = stream(
            &features,
            Metric::PointCloud,
            &layout,
            f32::INFINITY,
            &mut |_| {},
            Some(&mut sink),
        );
        // The f32 screen is within 1e-3 of each value (relative to it, or to the mean distance
        // for values below the mean); the transitions themselves are exact.
        assert!(
            worst <= 1e-3,
            "f32 stream off by {worst:e} relative (mean distance {mean:e})"
        );
        eprintln!("f32 screen: worst relative error {worst:e}");
        let refined = refine_all(
            &features,
            Metric::PointCloud,
            &layout,
            &found.minima,
            threshold,
        );
        let mut fast: Vec<(usize, usize)> = refined.iter().map(|r| (r.0, r.1)).collect();
        fast.sort();
        assert!(naive.len() > 20, "only {} naive transitions", naive.len());
        assert_eq!(fast, naive, "the fast path found other transitions");
        for r in &refined {
            let exact = full[r.0 * n + r.1];
            assert!((r.2 - exact).abs() <= 1e-4 * exact.abs().max(1e-12));
        }
    }
}
