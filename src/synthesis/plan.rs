//! Path following by branch and bound over graph walks (Kovar et al. 2002 §5), steering toward
//! a point or a heading built on it, and keeping a ground speed (alone or with either).
//!
//! A walk's cost is the sum, over root positions sampled every few frames, of the squared
//! ground distance between the walk's root and the target path's point at the same arc length
//! (past the path's end, its end point), plus, with a speed goal, the squared error of the
//! ground speed between samples. The search looks `horizon` frames ahead, and returns the
//! first edge of the cheapest walk; the caller commits that node and searches again
//! (incremental search).

use super::blend::blend_frames;
use super::table::PoseTable;
use crate::graph::{EdgeKind, MotionGraph};
use crate::ground::{Alignment, ground_distance};
use crate::motion::STILL_SPEED;
use serde::{Deserialize, Serialize};

/// A polyline on the ground (x, z in metres), parametrised by arc length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundPath {
    points: Vec<[f64; 2]>,
    cumulative: Vec<f64>,
    /// A ground speed (m/s) per point, or none.
    #[serde(default)]
    speeds: Vec<f64>,
}

/// The farthest a path point may lie from the origin (m): far beyond any game level, and
/// near enough that lengths and projections stay finite (`1e308` overflows them).
pub(crate) const MAX_PATH_COORDINATE: f64 = 1e6;

/// Why a path was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// Fewer than two distinct points.
    #[error("a path needs at least two distinct points")]
    TooShort,
    /// A coordinate is NaN or infinite.
    #[error("path point {0} is not finite")]
    NotFinite(usize),
    /// A coordinate lies farther than 10⁶ m from the origin.
    #[error("path point {0} lies more than 1,000 km from the origin")]
    TooFar(usize),
    /// A speed is negative, NaN or infinite, or there is not one per point.
    #[error("path point {0} has no valid speed (m/s, finite and ≥ 0)")]
    BadSpeed(usize),
}

impl GroundPath {
    /// A path through `points` (x, z); repeated consecutive points are dropped.
    pub fn new(points: &[[f64; 2]]) -> Result<Self, PathError> {
        Self::build(points, None)
    }

    /// A path through `points` with a ground speed (m/s) to keep at each, interpolated along
    /// the path (`GroundPath::speed_at`): "run along this street, walk across the square".
    pub fn with_speeds(points: &[[f64; 2]], speeds: &[f64]) -> Result<Self, PathError> {
        if let Some(i) =
            (0..points.len()).find(|&i| speeds.get(i).is_none_or(|v| !(v.is_finite() && *v >= 0.0)))
        {
            return Err(PathError::BadSpeed(i));
        }
        Self::build(points, Some(speeds))
    }

    fn build(points: &[[f64; 2]], speeds: Option<&[f64]>) -> Result<Self, PathError> {
        let mut kept: Vec<[f64; 2]> = Vec::with_capacity(points.len());
        let mut kept_speeds = Vec::new();
        for (i, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(PathError::NotFinite(i));
            }
            if p[0].abs().max(p[1].abs()) > MAX_PATH_COORDINATE {
                return Err(PathError::TooFar(i));
            }
            if kept.last().is_none_or(|q| ground_distance(*q, *p) > 1e-9) {
                kept.push(*p);
                if let Some(v) = speeds {
                    kept_speeds.push(v[i]);
                }
            }
        }
        if kept.len() < 2 {
            return Err(PathError::TooShort);
        }
        let mut cumulative = vec![0.0];
        for w in kept.windows(2) {
            cumulative.push(cumulative.last().unwrap() + ground_distance(w[0], w[1]));
        }
        Ok(Self {
            points: kept,
            cumulative,
            speeds: kept_speeds,
        })
    }

    /// The speed to keep at arc length `s` (linear between points), when the path has speeds.
    pub(crate) fn speed_at(&self, s: f64) -> Option<f64> {
        if self.speeds.is_empty() {
            return None;
        }
        let i = self.cumulative.partition_point(|&c| c <= s);
        if i == 0 {
            return Some(self.speeds[0]);
        }
        if i >= self.points.len() {
            return self.speeds.last().copied();
        }
        let t = (s - self.cumulative[i - 1]) / (self.cumulative[i] - self.cumulative[i - 1]);
        Some(self.speeds[i - 1] + t * (self.speeds[i] - self.speeds[i - 1]))
    }

    /// The points.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// Total length (m).
    pub fn length(&self) -> f64 {
        *self.cumulative.last().unwrap()
    }

    /// The arc length of the point of the path closest to `q`, among points at arc length
    /// `from` or more.
    pub(crate) fn project(&self, q: [f64; 2], from: f64) -> f64 {
        let mut best = (f64::INFINITY, from.max(0.0));
        for (i, w) in self.points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (s0, len) = (
                self.cumulative[i],
                self.cumulative[i + 1] - self.cumulative[i],
            );
            if s0 + len < from {
                continue;
            }
            let ab = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
            let t =
                ((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1]).clamp((from - s0).max(0.0), len);
            let d = ground_distance(q, [a[0] + t * ab[0], a[1] + t * ab[1]]);
            if d < best.0 {
                best = (d, s0 + t);
            }
        }
        best.1
    }

    /// The point at arc length `s`, clamped to the path.
    pub(crate) fn at(&self, s: f64) -> [f64; 2] {
        if s <= 0.0 {
            return self.points[0];
        }
        let i = self.cumulative.partition_point(|&c| c <= s);
        if i >= self.points.len() {
            return *self.points.last().unwrap();
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        let t = (s - self.cumulative[i - 1]) / (self.cumulative[i] - self.cumulative[i - 1]);
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }
}

/// Search settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanConfig {
    /// Frames searched ahead (Kovar's n).
    pub horizon: usize,
    /// Most transitions in one searched walk (continuations are free).
    pub max_transitions: usize,
    /// Root positions are compared every `stride` frames.
    pub stride: usize,
    /// Most walk prefixes expanded per search; the best walk found within the budget is used.
    pub max_expansions: usize,
    /// The frame rate `horizon` and `stride` are counted at: `Some(120.0)` by default (5 s
    /// ahead, every 1/6 s, whatever the database's rate); `None` counts them in the
    /// database's own frames.
    #[serde(default)]
    pub frame_rate: Option<f64>,
}

impl PlanConfig {
    /// These settings in frames of a database playing at `fps` (`frame_rate` then `None`).
    pub(crate) fn at_rate(&self, fps: f64) -> PlanConfig {
        match self.frame_rate.filter(|r| r.is_finite() && *r > 0.0) {
            Some(rate) if fps.is_finite() && fps > 0.0 => {
                let frames = |n: usize| ((n as f64 * fps / rate).round() as usize).max(1);
                PlanConfig {
                    horizon: frames(self.horizon),
                    stride: frames(self.stride),
                    frame_rate: None,
                    ..*self
                }
            }
            _ => PlanConfig {
                frame_rate: None,
                ..*self
            },
        }
    }
}

impl Default for PlanConfig {
    fn default() -> Self {
        Self {
            horizon: 600,
            max_transitions: 5,
            stride: 20,
            // Graphs that keep every kind of motion have more, shorter nodes: 20,000 let a
            // walker on the bundled sample circle before turning onto a path.
            max_expansions: 40_000,
            frame_rate: Some(120.0),
        }
    }
}

/// Where a search starts: the node about to be played, the clip frame it is entered at, the
/// placement of its clip, and the arc length and root position reached so far.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlanStart {
    /// Node index.
    pub node: usize,
    /// Clip frame the node is entered at.
    pub entry: i64,
    /// Placement of the node's clip in the world.
    pub placement: Alignment,
    /// Arc length along the walk so far (m).
    pub arc: f64,
    /// Root position now (x, z).
    pub position: [f64; 2],
}

/// The outcome of a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Plan {
    /// The first edge of the best walk (index into `MotionGraph::edges`).
    pub edge: usize,
    /// That walk's cost (m²).
    pub cost: f64,
    /// Walk prefixes expanded.
    pub expansions: usize,
}

/// What a search steers toward: a path to follow, a ground speed to keep, or both (Kovar et
/// al. 2002 §5: the search takes any goal that sums over the walk).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Goal<'a> {
    /// Follow this path (its point at the walk's arc length, squared ground distance, m²).
    pub path: Option<&'a GroundPath>,
    /// Keep this ground speed (m/s): each sample adds the squared speed
    /// error, so a 1 m/s error weighs as a 1 m position error. A path's own speeds
    /// ([`GroundPath::with_speeds`]) take precedence.
    pub speed: Option<f64>,
}

/// The weight (s²) of a squared speed error against a squared position error (m²).
pub(crate) const SPEED_WEIGHT: f64 = 1.0;

/// How far a walk prefix has come: its cost so far, the path arc length it has reached, its
/// last sampled ground position, the error of its last sample and the frames it has played.
#[derive(Debug, Clone, Copy)]
struct Progress {
    cost: f64,
    arc: f64,
    pos: [f64; 2],
    err: f64,
    frames: usize,
}

/// Where a walk prefix enters a node: the node, the clip frame it starts playing at, and the
/// placement of that clip on the ground.
#[derive(Debug, Clone, Copy)]
struct Entry {
    node: usize,
    frame: i64,
    placement: Alignment,
}

/// A walk prefix one edge longer.
struct Child {
    edge: usize,
    progress: Progress,
    next: Entry,
}

struct Search<'a> {
    graph: &'a MotionGraph,
    table: &'a PoseTable,
    goal: Goal<'a>,
    /// The pace (m/s) a path follower is expected to keep: the goal's speed, or the graph's
    /// typical moving speed.
    pace: f64,
    /// The path arc length the search starts from.
    start_arc: f64,
    cfg: PlanConfig,
    blend: Option<usize>,
    best: f64,
    best_edge: Option<usize>,
    expansions: usize,
    budget: usize,
}

impl Search<'_> {
    /// Adds the cost of playing `clip` frames `from..=to` under `placement`, sampled every
    /// `stride` frames.
    fn run(&self, clip: u32, from: i64, to: i64, placement: &Alignment, p: Progress) -> Progress {
        let Progress {
            mut cost,
            mut arc,
            mut pos,
            mut err,
            mut frames,
        } = p;
        let stride = self.cfg.stride.max(1) as i64;
        let mut f = from;
        while f <= to {
            let f2 = (f + stride - 1).min(to);
            let r = self.table.roots[self.table.row(clip, f2)];
            let p = placement.apply(r);
            let q = [p.x as f64, p.z as f64];
            let step = ground_distance(pos, q);
            arc += step;
            pos = q;
            err = 0.0;
            if let Some(path) = self.goal.path {
                let target = path.at(arc);
                err += (q[0] - target[0]).powi(2) + (q[1] - target[1]).powi(2);
            }
            let speed = self.goal.path.and_then(|p| p.speed_at(arc));
            if let Some(v) = speed.or(self.goal.speed) {
                let dt = (f2 - f + 1) as f64 / self.table.fps;
                err += SPEED_WEIGHT * (step / dt - v).powi(2);
            }
            cost += err;
            frames += (f2 - f + 1) as usize;
            f = f2 + 1;
        }
        Progress {
            cost,
            arc,
            pos,
            err,
            frames,
        }
    }

    /// Plays edge `e` from `at`: the progress after it, and where and how the next node is
    /// entered.
    fn step(&self, e: usize, at: &Entry, p: Progress) -> Child {
        let edge = self.graph.edges[e];
        let n = self.graph.nodes[at.node];
        let (last, next_frame, next_place) = match edge.kind {
            EdgeKind::Continuation => (n.end as i64, edge.target.frame as i64, at.placement),
            EdgeKind::Transition => {
                let (a_first, b_first, b) = blend_frames(self.graph, e, at.frame, self.blend);
                // The blend region moves roughly like the source side.
                (
                    a_first + b as i64 - 1,
                    b_first + b as i64,
                    edge.alignment.then(&at.placement),
                )
            }
        };
        Child {
            edge: e,
            progress: self.run(n.clip, at.frame, last, &at.placement, p),
            next: Entry {
                node: edge.to as usize,
                frame: next_frame,
                placement: next_place,
            },
        }
    }

    /// Depth-first search below a walk prefix: children are tried cheapest first, and any
    /// prefix already costlier than the best walk is cut (costs only grow).
    fn dfs(
        &mut self,
        transitions: usize,
        limit: usize,
        at: Entry,
        p: Progress,
        first: Option<usize>,
    ) {
        let start = self.graph.edge_start[at.node] as usize;
        let end = self.graph.edge_start[at.node + 1] as usize;
        let mut children: Vec<Child> = (start..end)
            .filter(|&e| self.graph.edges[e].kind == EdgeKind::Continuation || transitions < limit)
            .map(|e| self.step(e, &at, p))
            .collect();
        self.expansions += children.len();
        if children.is_empty() {
            // A walk cut short by the transition limit is scored (its missing frames charged
            // at its last error) only in the last, deepest round.
            if first.is_some() && limit == self.cfg.max_transitions {
                self.leaf(p, first);
            }
            return;
        }
        children.sort_by(|a, b| a.progress.cost.total_cmp(&b.progress.cost));
        for c in children {
            if c.progress.cost >= self.best
                || (self.expansions >= self.budget && self.best_edge.is_some())
            {
                continue;
            }
            let first = first.or(Some(c.edge));
            let past_end = self
                .goal
                .path
                .is_some_and(|path| c.progress.arc >= path.length() + 1.0);
            if c.progress.frames >= self.cfg.horizon || past_end {
                self.leaf(c.progress, first);
                continue;
            }
            let is_transition = self.graph.edges[c.edge].kind == EdgeKind::Transition;
            self.dfs(
                transitions + usize::from(is_transition),
                limit,
                c.next,
                c.progress,
                first,
            );
        }
    }

    /// Scores a walk that ends here: frames it falls short of the horizon are charged at its
    /// last error.
    ///
    /// Following a path, a walk is also charged the square of how far it falls behind a
    /// walker at half the `pace` (up to a metre before the path's end), for half the horizon's
    /// samples: the arc-length error
    /// alone is zero for a character standing still at the start, and a graph that holds
    /// standing would stand there.
    fn leaf(&mut self, p: Progress, first: Option<usize>) {
        let missing = self.cfg.horizon.saturating_sub(p.frames) as f64 / self.cfg.stride as f64;
        let mut total = p.cost + missing * p.err;
        if let Some(path) = self.goal.path {
            let time = self.cfg.horizon as f64 / self.table.fps;
            let expected = (self.start_arc + 0.5 * self.pace * time).min(path.length() - 1.0);
            // As if half the samples were that far behind.
            let samples = self.cfg.horizon as f64 / self.cfg.stride.max(1) as f64;
            total += (expected - p.arc).max(0.0).powi(2) * samples / 2.0;
        }
        if total < self.best {
            self.best = total;
            self.best_edge = first;
        }
    }
}

/// The mean speed of the graph's moving nodes (faster than [`STILL_SPEED`]), 1 m/s when none.
fn typical_speed(graph: &MotionGraph) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for m in graph.motion.iter().filter(|m| m.speed >= STILL_SPEED) {
        sum += m.speed as f64;
        n += 1;
    }
    if n == 0 { 1.0 } else { sum / n as f64 }
}

/// Searches walks from `start` for the one that best follows `path`, and returns its first
/// edge. `blend` is the blend length used when playing (the graph's window when `None`).
pub(crate) fn plan_path(
    graph: &MotionGraph,
    table: &PoseTable,
    path: &GroundPath,
    start: PlanStart,
    cfg: &PlanConfig,
    blend: Option<usize>,
) -> Plan {
    let goal = Goal {
        path: Some(path),
        speed: None,
    };
    plan(graph, table, &goal, start, cfg, blend)
}

/// Searches walks from `start` for the one that best meets `goal` (a path, a speed, or both;
/// an empty goal returns the first edge), and returns its first edge.
pub(crate) fn plan(
    graph: &MotionGraph,
    table: &PoseTable,
    goal: &Goal,
    start: PlanStart,
    cfg: &PlanConfig,
    blend: Option<usize>,
) -> Plan {
    let mut s = Search {
        graph,
        table,
        goal: *goal,
        pace: goal.speed.unwrap_or_else(|| typical_speed(graph)),
        start_arc: start.arc,
        cfg: cfg.at_rate(table.fps),
        blend,
        best: f64::INFINITY,
        best_edge: None,
        expansions: 0,
        budget: cfg.max_expansions,
    };
    // Iterative deepening on the number of transitions: walks with few transitions are searched
    // completely first, and their best cost bounds the deeper searches.
    for limit in 0..=cfg.max_transitions {
        if s.expansions >= s.budget {
            break;
        }
        let at = Entry {
            node: start.node,
            frame: start.entry,
            placement: start.placement,
        };
        let progress = Progress {
            cost: 0.0,
            arc: start.arc,
            pos: start.position,
            err: 0.0,
            frames: 0,
        };
        s.dfs(0, limit, at, progress, None);
    }
    Plan {
        edge: s.best_edge.unwrap_or(graph.edge_start[start.node] as usize),
        cost: s.best,
        expansions: s.expansions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_parametrised_by_arc_length() {
        let p = GroundPath::new(&[[0.0, 0.0], [3.0, 0.0], [3.0, 0.0], [3.0, 4.0]]).unwrap();
        assert_eq!(p.length(), 7.0);
        assert_eq!(p.at(-1.0), [0.0, 0.0]);
        assert_eq!(p.at(1.5), [1.5, 0.0]);
        assert_eq!(p.at(5.0), [3.0, 2.0]);
        assert_eq!(p.at(99.0), [3.0, 4.0]);
        assert_eq!(p.project([1.0, -2.0], 0.0), 1.0);
        assert_eq!(p.project([5.0, 3.0], 0.0), 6.0);
        // Never back before `from`.
        assert_eq!(p.project([0.0, 0.0], 2.0), 2.0);
        assert_eq!(
            GroundPath::new(&[[1.0, 1.0], [1.0, 1.0]]),
            Err(PathError::TooShort)
        );
        // Speeds per point, interpolated along the arc; a repeated point drops its speed too.
        let v = GroundPath::with_speeds(&[[0.0, 0.0], [0.0, 0.0], [4.0, 0.0]], &[1.0, 9.0, 3.0])
            .unwrap();
        assert_eq!(v.speed_at(2.0), Some(2.0));
        assert_eq!(v.speed_at(10.0), Some(3.0));
        assert_eq!(p.speed_at(1.0), None);
        assert_eq!(
            GroundPath::with_speeds(&[[0.0, 0.0], [1.0, 0.0]], &[1.0, -1.0]),
            Err(PathError::BadSpeed(1))
        );
        assert_eq!(
            GroundPath::new(&[[0.0, 0.0], [f64::NAN, 1.0]]),
            Err(PathError::NotFinite(1))
        );
    }
}
