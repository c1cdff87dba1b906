//! Motion graph construction (Kovar, Gleicher & Pighin 2002, and a simpler graph of fixed-length
//! segments): pose distances, transitions, edge probabilities, pruning to the largest strongly
//! connected component, and a versioned cache.
//!
//! Plain Rust on `glam`; the Bevy asset for prebuilt graphs lives in [`crate::plugin`].
//!
//! # How edges are drawn and weighted
//! - **Transition points** ([`GraphMode::Transitions`], Kovar §3): the windowed distance
//!   `D(a, b)` between the `k`-frame windows starting at every pair of frames `a`, `b` of the
//!   database is streamed (see `stream.rs`); its local minima (all 8 neighbours compared and not
//!   lower) below the threshold become transitions. A pair gives two transitions, `a → b+k−1`
//!   and `b → a+k−1`: the blend overlaps the source's frames `a…a+k−1` with the target's
//!   `b…b+k−1`; as in Kovar's graph the blended frames belong to the edge, which leaves the
//!   node ending at `a−1` and enters the node starting at `a+k` (resp. `b+k`). Transitions are
//!   taken best first; one whose cuts would fall closer than [`GraphParams::min_node`] frames
//!   to an existing cut is slid along its diagonal (both windows by the same few frames) so the
//!   cut lands on that existing cut, if it stays under the threshold; otherwise it is dropped
//!   (a near-duplicate of a better one, or a piece too short to play). Nodes are the clip
//!   pieces between cuts.
//! - **Segments** ([`GraphMode::Segments`]): every clip is cut into segments of
//!   `L` frames (the remainder joins the last); the distance from segment `i` to `j` compares
//!   `i`'s last `W` frames with `j`'s first `W`; consecutive segments of a clip are joined by a
//!   continuation edge. Pairs below the threshold become transitions, at most
//!   [`GraphParams::max_transitions_per_node`] per segment (the cheapest).
//! - **Probabilities**: a node's continuation edge takes [`GraphParams::continuation_share`]
//!   when the node also has transitions (all of it otherwise); the transitions share the rest in
//!   proportion to `exp(−cost/σ)`, σ the median transition cost unless set. Each node's
//!   outgoing probabilities sum to 1.
//! - **Pruning**: everything outside the largest strongly connected component (Tarjan's
//!   algorithm, iterative: `build/scc.rs`) is removed, so no walk can dead-end; probabilities
//!   are recomputed after.

mod build;
mod cache;
mod check;
pub use check::GraphInconsistency;
mod distance;
mod features;
#[cfg(feature = "heatmap")]
mod heatmap;
mod layout;
pub mod metric;
mod stream;
#[cfg(test)]
mod test_data;

use crate::ground::Alignment;

pub use build::{BuildOptions, build_graph, build_graph_with};
pub use cache::{CacheError, FORMAT_VERSION};
pub use distance::DistanceField;
#[cfg(feature = "heatmap")]
pub use heatmap::{HeatmapOptions, write_heatmap};
pub use metric::{Metric, default_joint_weights};

use crate::motion::{FrameMotion, NodeMotion};

use serde::{Deserialize, Serialize};

/// How the nodes of the graph are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
pub enum GraphMode {
    /// Fixed-length segments, each end joined to the segment starts most like it: no search
    /// for transition points, coarser transitions.
    Segments,
    /// Clip pieces between transition points at local minima of the distance matrix (Kovar).
    #[default]
    Transitions,
}

/// Which distances become transitions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Threshold {
    /// Distances at most this value (the metric's units: m² for the point cloud, radians for
    /// joint angles).
    Absolute(f64),
    /// Distances at most this quantile (0–1) of all compared distances: a scale-free choice
    /// for users who do not know the metric's units. Transition mode estimates it from every
    /// 16th row and column of the matrix.
    Quantile(f64),
}

/// Everything that shapes a graph; part of the cache key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraphParams {
    /// Node shape.
    pub mode: GraphMode,
    /// Pose distance.
    pub metric: Metric,
    /// Window `k` (`W` in segment mode): frames compared, and the blend length, at a transition
    /// (counted at [`GraphParams::frame_rate`]).
    pub window: usize,
    /// Segment length `L` (segment mode), counted at [`GraphParams::frame_rate`].
    pub segment: usize,
    /// The frame rate `window`, `segment`, `min_gap` and `min_node` are counted at.
    /// `Some(120.0)` by default: the defaults are durations (a 28-frame window is 0.23 s), so a
    /// 30 fps database compares 10-frame windows. `None` counts them in the database's own
    /// frames. A built graph records the values it used, with `None` here.
    #[serde(default)]
    pub frame_rate: Option<f64>,
    /// Which distances become transitions.
    pub threshold: Threshold,
    /// One weight per joint (root first); `None` for [`default_joint_weights`].
    pub joint_weights: Option<Vec<f64>>,
    /// Probability of the continuation edge at a node that also has transitions: higher plays
    /// longer stretches of capture, lower jumps more (0.7 by default; the node coverage of
    /// random walks for 0.5 and 0.9 is in `docs/measurements.md`, "Continuation share and the
    /// exhaustive search").
    pub continuation_share: f64,
    /// σ of `exp(−cost/σ)`; `None` for the median transition cost.
    pub sigma: Option<f64>,
    /// Same-clip window pairs closer than this many frames are not compared (transition mode);
    /// `None` for the window length.
    pub min_gap: Option<usize>,
    /// Transition mode: the fewest frames between two cuts of one clip (a node's shortest
    /// length); transitions whose cuts would fall closer to an existing cut are dropped as
    /// near-duplicates. `None` for a quarter of the window.
    pub min_node: Option<usize>,
    /// Most transitions kept per segment (segment mode).
    pub max_transitions_per_node: usize,
    /// Transition mode: also screen cells that f32 rounding keeps from being local minima, so
    /// every true minimum under the threshold is a candidate (as a naive f64 search finds
    /// them). Off by default: on CMU 16 it keeps 374 more transitions for 1.3–1.5× the build
    /// time and no smoother a walk (`docs/measurements.md`, "Continuation share and the
    /// exhaustive search").
    pub exhaustive: bool,
    /// Transition mode: the most a bridge may cost, as a multiple of the threshold. Bridges
    /// are local minima above the threshold added, cheapest first, only where they let one
    /// part of the graph reach another it could not (the jogs, runs and jumps that a single
    /// threshold leaves as islands); `None` for none (Kovar's plain threshold graph).
    #[serde(default)]
    pub bridge_cap: Option<f64>,
    /// Transition mode: scale the threshold of each window pair by how fast its poses change
    /// (`v_a·v_b / v_median²`, 1 to 16), so fast motion (runs) keeps transitions among itself
    /// as slow motion does under the plain threshold. On by default; off is Kovar's single
    /// threshold.
    #[serde(default)]
    pub pace_threshold: bool,
    /// Transition mode: the frame rate the distance matrix is searched at (coarse-to-fine,
    /// Kovar et al. compare at 30 fps) on databases of more than
    /// [`GraphParams::coarse_above`] frames: a database at least twice as fast is searched on
    /// every `⌊fps / coarse_rate⌋`-th frame of each clip, and each minimum found there is
    /// refined at full rate. `Some(30.0)` by default (CMU's 120 fps is searched at 30, a 30 fps
    /// database at full rate); `None` searches every frame. What it loses against the
    /// full-rate search is measured in `docs/graph.md`.
    #[serde(default)]
    pub coarse_rate: Option<f64>,
    /// Transition mode: databases of at most this many frames are searched at full rate
    /// whatever [`GraphParams::coarse_rate`] says. 30,000 by default: on CMU 16 (17,691 frames)
    /// the coarse search keeps 73.4 % of the frames instead of 75.8 % (`docs/graph.md`), and the
    /// full-rate search costs under a second there; it grows as the frames squared.
    #[serde(default)]
    pub coarse_above: usize,
    /// Transition mode: the most local minima one row of the distance matrix keeps (the
    /// cheapest; `None`: all). A quantile threshold is a share of all cells, so on
    /// self-similar motion the minima under it grow as the frames squared and placing them,
    /// not the stream, becomes the build's cost; a per-row bound makes them grow with the
    /// frames. `Some(32)` by default: CMU 16's rows hold 2.6 minima on average; its graph, CMU
    /// 16 + 09 + 02's and Bandai's keep the same nodes and frames with or without the bound
    /// (Bandai 6 % fewer transitions; `docs/graph.md`).
    #[serde(default)]
    pub minima_per_row: Option<usize>,
    /// Transition mode: the most frames the coarse search streams (`None`: no bound). Where
    /// [`GraphParams::coarse_rate`] would still search more, the step grows until at most this
    /// many are searched, so the stream's cells, which grow as the searched frames squared,
    /// stay bounded: 200,000 by default (2 × 10¹⁰ cells, about 80 s on the reference
    /// machine's two threads). It changes nothing below 200,000 searched frames, the size of
    /// CMU 16 + 09 + 02 eleven times over; LaFAN1-sized 30 fps databases (500,000 frames) are
    /// searched at 10 fps, the CMU database at 120 fps (4 M frames) at 6. What it loses is
    /// measured in `docs/measurements.md` (generated motion at scale).
    #[serde(default)]
    pub search_frames: Option<usize>,
}

/// The default [`GraphParams::coarse_rate`] (fps).
pub(crate) const COARSE_RATE: f64 = 30.0;

/// The default [`GraphParams::coarse_above`] (frames).
pub(crate) const COARSE_ABOVE: usize = 30_000;

/// The default [`GraphParams::minima_per_row`].
pub(crate) const MINIMA_PER_ROW: usize = 32;

/// The default [`GraphParams::search_frames`].
pub(crate) const SEARCH_FRAMES: usize = 200_000;

/// The fewest frames a window scaled to a lower frame rate keeps ([`GraphParams::at_rate`]):
/// below that a blend is a handful of poses and the window compares too little motion to tell
/// gait phases apart (on Bandai's 30 fps capture, 8-frame windows give 92,000 transitions on
/// 8,000 nodes of 2–3 frames, 10-frame windows 75,000 on 7,800).
pub(crate) const MIN_SCALED_WINDOW: usize = 10;

/// A database of at most this many clips is a small clip set (a game pack: idle, walk, run, a
/// jump, turns): its window fits its shortest clip ([`GraphParams::for_database`]).
pub(crate) const SMALL_CLIP_SET: usize = 16;

/// The fewest frames a window fitted to a small clip set keeps: 0.2 s at 24 fps.
pub(crate) const MIN_FITTED_WINDOW: usize = 5;

/// The default [`GraphParams::bridge_cap`].
pub(crate) const BRIDGE_CAP: f64 = 16.0;

impl Default for GraphParams {
    fn default() -> Self {
        Self {
            mode: GraphMode::Transitions,
            metric: Metric::PointCloud,
            window: 28,
            segment: 60,
            frame_rate: Some(120.0),
            threshold: Threshold::Quantile(0.02),
            joint_weights: None,
            continuation_share: 0.7,
            sigma: None,
            min_gap: None,
            min_node: None,
            max_transitions_per_node: 8,
            exhaustive: false,
            bridge_cap: Some(BRIDGE_CAP),
            pace_threshold: true,
            coarse_rate: Some(COARSE_RATE),
            coarse_above: COARSE_ABOVE,
            minima_per_row: Some(MINIMA_PER_ROW),
            search_frames: Some(SEARCH_FRAMES),
        }
    }
}

impl GraphParams {
    /// Every how many frames the transition search compares, on a database of `frames` frames
    /// playing at `fps` ([`GraphParams::coarse_rate`], [`GraphParams::coarse_above`],
    /// [`GraphParams::search_frames`]); 1 for every frame.
    pub fn coarse_step(&self, fps: f64, frames: usize) -> usize {
        let by_rate = match self.coarse_rate {
            Some(rate)
                if rate > 0.0
                    && fps.is_finite()
                    && fps >= 2.0 * rate
                    && frames > self.coarse_above =>
            {
                (fps / rate).floor() as usize
            }
            _ => 1,
        };
        // The bound applies only where coarse-to-fine search is on at all (a coarse rate, and
        // a database above `coarse_above`).
        match self.search_frames {
            Some(most) if most > 0 && self.coarse_rate.is_some() && frames > self.coarse_above => {
                by_rate.max(frames.div_ceil(most))
            }
            _ => by_rate,
        }
    }

    /// These parameters in frames of `db` (their seconds as frames at its rate); for a small
    /// clip set (at most 16 clips, as a game's pack of idle, walk, run and jump loops is) whose
    /// window was given as a duration, the window is also at most a quarter of the shortest
    /// clip (not under 5 frames), so a one-second loop at 24–30 fps still holds a node between
    /// the blends into and out of it. What a built graph records.
    pub fn for_database(&self, db: &crate::database::Database) -> GraphParams {
        let fitted = self.frame_rate.is_some() && db.clips.len() <= SMALL_CLIP_SET;
        let mut params = self.at_rate(db.fps());
        if fitted {
            let shortest = db.clips.iter().map(|c| c.frame_count()).min().unwrap_or(0);
            params.window = params
                .window
                .min(shortest / 4)
                .max(MIN_FITTED_WINDOW.min(params.window));
        }
        params
    }

    /// These parameters in frames of a database playing at `fps`: the frame counts scaled
    /// from [`GraphParams::frame_rate`] (rounded; windows at least 10
    /// frames, or the unscaled window if shorter), `frame_rate` then `None`. What a built
    /// graph records.
    pub(crate) fn at_rate(&self, fps: f64) -> GraphParams {
        let Some(rate) = self.frame_rate.filter(|r| r.is_finite() && *r > 0.0) else {
            return GraphParams {
                frame_rate: None,
                ..self.clone()
            };
        };
        let ratio = if fps.is_finite() && fps > 0.0 {
            fps / rate
        } else {
            1.0
        };
        let frames = |n: usize| (n as f64 * ratio).round() as usize;
        GraphParams {
            // A scaled window keeps at least MIN_SCALED_WINDOW frames (unless it was shorter).
            window: frames(self.window)
                .max(MIN_SCALED_WINDOW.min(self.window))
                .max(2),
            segment: frames(self.segment),
            min_gap: self.min_gap.map(frames),
            min_node: self.min_node.map(frames),
            frame_rate: None,
            ..self.clone()
        }
    }
}

/// A frame of a clip of the database.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FrameRef {
    /// Clip index in the database.
    pub clip: u32,
    /// Frame index within the clip, from 0.
    pub frame: u32,
}

/// A node: frames `start..=end` of one clip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Node {
    /// Clip index.
    pub clip: u32,
    /// First frame (inclusive).
    pub start: u32,
    /// Last frame (inclusive).
    pub end: u32,
}

impl Node {
    /// Number of frames.
    pub fn len(&self) -> usize {
        (self.end - self.start + 1) as usize
    }

    /// Never true: a node has at least one frame.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// What an edge is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EdgeKind {
    /// The next piece of the same clip: play on, no blend.
    Continuation,
    /// A transition: blend the source's frames `source…source+k−1` with the target's
    /// `target−k+1…target`, then play on after `target`. In transition mode the walk leaves
    /// the source node at its end (`source − 1`) and enters the target node at its start
    /// (`target + 1`); in segment mode the blend overlaps the source segment's last and the
    /// target segment's first `k` frames.
    Transition,
}

/// A directed edge between nodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Edge {
    /// Source node index.
    pub from: u32,
    /// Target node index.
    pub to: u32,
    /// Continuation or transition.
    pub kind: EdgeKind,
    /// First frame of the blend in the source clip (the source node's last frame for a
    /// continuation).
    pub source: FrameRef,
    /// Last frame of the blend in the target clip (the target node's first frame for a
    /// continuation).
    pub target: FrameRef,
    /// The windowed distance (0 for continuations).
    pub cost: f64,
    /// The rigid 2D motion that carries the target clip onto the source clip at the blend.
    pub alignment: Alignment,
    /// Frames this transition was slid along its diagonal from a local minimum of the distance
    /// matrix to share a cut with a better transition (0: it sits at a local minimum; always 0
    /// for continuations and segment graphs).
    pub shift: i32,
    /// A bridge: a transition above the threshold, kept because it is the cheapest way
    /// between two parts of the graph that would otherwise be pruned apart (see
    /// [`GraphParams::bridge_cap`]).
    #[serde(default)]
    pub bridge: bool,
    /// Probability of taking this edge from its source node.
    pub probability: f64,
}

/// The name and length of a clip the graph was built from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClipInfo {
    /// Clip name.
    pub name: String,
    /// Frames.
    pub frames: u32,
}

/// Seconds spent in each stage of a build.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Timings {
    /// Poses and forward kinematics of every frame.
    pub fk: f64,
    /// Distances and transition candidates.
    pub distance: f64,
    /// Cuts, nodes and edges.
    pub graph: f64,
    /// SCC pruning and probabilities.
    pub prune: f64,
    /// All of the above.
    pub total: f64,
}

/// What a build found and removed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct BuildReport {
    /// Clips in the database.
    pub clips: usize,
    /// Frames in the database.
    pub frames: usize,
    /// Window pairs compared.
    pub pairs_compared: u64,
    /// Local minima found (transition mode).
    pub local_minima: usize,
    /// The threshold in the metric's units.
    pub threshold: f64,
    /// Candidate transitions at or below the threshold.
    pub candidates: usize,
    /// Candidates dropped as near-duplicates or too short to blend (transition mode), or
    /// beyond the per-node cap (segment mode).
    pub pruned_close: usize,
    /// Transitions kept by sliding them a few frames along their diagonal onto an existing cut.
    pub snapped: usize,
    /// Bridges added above the threshold (see [`GraphParams::bridge_cap`]).
    #[serde(default)]
    pub bridges: usize,
    /// Nodes before SCC pruning.
    pub nodes_before_scc: usize,
    /// Nodes in the largest strongly connected component (the graph's nodes).
    pub nodes_in_scc: usize,
    /// Nodes removed by SCC pruning.
    pub nodes_removed: usize,
    /// Edges removed by SCC pruning.
    pub edges_removed: usize,
    /// Frames of the database that the graph's nodes still cover.
    pub frames_kept: usize,
    /// Time per stage.
    pub seconds: Timings,
}

/// A motion graph: nodes are frame ranges of clips, edges continuations and transitions.
///
/// Invariants (checked by the tests): every node has at least one outgoing edge and their
/// probabilities sum to 1; every node reaches every other; continuation edges join
/// consecutive pieces of one clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionGraph {
    /// The parameters it was built with.
    pub params: GraphParams,
    /// Hash of the database content ([`crate::database::Database::content_hash`]).
    pub database_hash: u64,
    /// The database's clips.
    pub clips: Vec<ClipInfo>,
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Edges, grouped by source node (see [`MotionGraph::out_edges`]).
    pub edges: Vec<Edge>,
    /// `edges[edge_start[n]..edge_start[n + 1]]` leave node `n`.
    pub edge_start: Vec<u32>,
    /// What the build found and removed.
    pub report: BuildReport,
    /// What each node does (its speed, turning, height, flight, standing), from
    /// [`Self::frame_motion`]: what the controller asks for a kind of motion by.
    #[serde(default)]
    pub motion: Vec<NodeMotion>,
    /// What every frame of the database does, clip after clip (pruned frames included, so the
    /// source's descriptors can be compared with what the graph keeps).
    #[serde(default)]
    pub frame_motion: Vec<FrameMotion>,
    /// The database folder it was built from, when known (`mograph build --out` records it,
    /// so `mograph synth --graph G.mgraph` finds the clips without `--db`).
    #[serde(default)]
    pub source: Option<std::path::PathBuf>,
}

impl MotionGraph {
    /// The edges leaving node `n`.
    pub fn out_edges(&self, n: usize) -> &[Edge] {
        &self.edges[self.edge_start[n] as usize..self.edge_start[n + 1] as usize]
    }

    /// Number of transition edges.
    pub fn transition_count(&self) -> usize {
        self.edges
            .iter()
            .filter(|e| e.kind == EdgeKind::Transition)
            .count()
    }

    /// Frames of each clip inside the graph's nodes (clip order).
    pub fn frames_kept_per_clip(&self) -> Vec<usize> {
        let mut kept = vec![0; self.clips.len()];
        for n in &self.nodes {
            kept[n.clip as usize] += n.len();
        }
        kept
    }

    /// The global frame each clip starts at (clip order), and the total after the last.
    pub fn clip_starts(&self) -> Vec<usize> {
        let mut starts = Vec::with_capacity(self.clips.len() + 1);
        let mut at = 0usize;
        starts.push(0);
        for c in &self.clips {
            at += c.frames as usize;
            starts.push(at);
        }
        starts
    }

    /// The descriptors of a clip frame.
    pub fn frame_motion_at(&self, frame: FrameRef) -> Option<&FrameMotion> {
        let start: usize = self.clips[..frame.clip as usize]
            .iter()
            .map(|c| c.frames as usize)
            .sum();
        self.frame_motion.get(start + frame.frame as usize)
    }

    /// The descriptors of the frames of each node, given [`Self::clip_starts`] (empty for a
    /// graph saved without descriptors).
    pub fn node_frame_motion<'a>(&'a self, starts: &[usize], n: usize) -> &'a [FrameMotion] {
        let node = &self.nodes[n];
        let s = starts[node.clip as usize];
        self.frame_motion
            .get(s + node.start as usize..=s + node.end as usize)
            .unwrap_or(&[])
    }

    /// Number of bridge edges ([`Edge::bridge`]).
    pub fn bridge_count(&self) -> usize {
        self.edges.iter().filter(|e| e.bridge).count()
    }

    /// The node holding `frame` (None when that frame was pruned away).
    pub(crate) fn node_at(&self, frame: FrameRef) -> Option<usize> {
        self.nodes
            .iter()
            .position(|n| n.clip == frame.clip && n.start <= frame.frame && frame.frame <= n.end)
    }
}

/// Why a graph could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    /// A parameter is out of range.
    #[error("invalid graph parameters: {reason}")]
    InvalidParams {
        /// The [`GraphParams`] field at fault.
        param: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// No pair of windows is at or below the threshold.
    #[error(
        "no transition at or below the threshold {threshold:.4e} (the best candidate costs {best:.4e}); raise the threshold or add clips"
    )]
    NoTransitions {
        /// The threshold in the metric's units.
        threshold: f64,
        /// The cheapest candidate found (infinite when none could be compared).
        best: f64,
    },
    /// Transitions exist, but no strongly connected component has more than one node.
    #[error(
        "the transitions found ({transitions}) do not connect any two nodes both ways; raise the threshold or add clips"
    )]
    NoCycle {
        /// Transitions before pruning.
        transitions: usize,
    },
    /// The build was stopped through its cancellation flag
    /// ([`BuildOptions::cancel`]).
    #[error("the graph build was cancelled")]
    Cancelled,
}
