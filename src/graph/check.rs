//! What a loaded graph must hold before anything indexes with it: a `.mgraph` file's hashes
//! only say its parts belong together, not that they make sense (a hand-edited or corrupted
//! file can name clip 7 of 2, a node past its clip's end, or an alignment of 1e308 radians).

use super::{EdgeKind, MotionGraph};
use crate::database::Database;

/// The largest alignment angle (radians) a transition can need: builds write angles from
/// `atan2`, in [−π, π].
const MAX_ANGLE: f64 = 4.0 * std::f64::consts::PI;

/// The farthest an alignment may move a clip on the ground (m).
const MAX_TRANSLATION: f64 = 1e7;

/// What [`MotionGraph::check_structure`] or [`MotionGraph::check_database`] found wrong: the
/// first problem, in words ("edge 12 leaves node 40 of 38").
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct GraphInconsistency(String);

impl MotionGraph {
    /// Checks the structure every use of a graph relies on: node ranges inside their clips,
    /// edges between existing nodes and frames, every node with a way out, probabilities
    /// finite and summing to 1 per node, costs and alignments finite, descriptors for every
    /// node and frame. The error is the first problem found.
    pub fn check_structure(&self) -> Result<(), GraphInconsistency> {
        self.structure_problem().map_err(GraphInconsistency)
    }

    /// Whether this graph can be played on `db`: the same clips, by name and frame count, in
    /// order. The database hash a graph records says which data it was built from; this says
    /// that its frame references stay inside that data even when the file was altered after.
    pub fn check_database(&self, db: &Database) -> Result<(), GraphInconsistency> {
        self.database_problem(db).map_err(GraphInconsistency)
    }

    /// [`Self::check_structure`]'s first problem, in words.
    fn structure_problem(&self) -> Result<(), String> {
        let nodes = self.nodes.len();
        if nodes == 0 {
            return Err("the graph has no nodes".into());
        }
        if self.params.window == 0 {
            return Err("the graph's window is 0 frames".into());
        }
        let clip_frames = |clip: u32| self.clips.get(clip as usize).map(|c| c.frames);
        for (i, n) in self.nodes.iter().enumerate() {
            let Some(frames) = clip_frames(n.clip) else {
                return Err(format!(
                    "node {i} is on clip {} of {}",
                    n.clip,
                    self.clips.len()
                ));
            };
            if n.start > n.end || n.end >= frames {
                return Err(format!(
                    "node {i} spans frames {}..={} of a {frames}-frame clip",
                    n.start, n.end
                ));
            }
        }
        let starts = &self.edge_start;
        if starts.len() != nodes + 1
            || starts[0] != 0
            || starts.windows(2).any(|w| w[0] > w[1])
            || starts[nodes] as usize != self.edges.len()
        {
            return Err(format!(
                "the edge index does not cover the {} edges of {nodes} nodes in order",
                self.edges.len()
            ));
        }
        for n in 0..nodes {
            let out = self.out_edges(n);
            if out.is_empty() {
                return Err(format!("node {n} has no way out"));
            }
            let mut total = 0.0;
            for e in out {
                if e.from as usize != n || e.to as usize >= nodes {
                    return Err(format!(
                        "an edge of node {n} goes from {} to {} (of {nodes} nodes)",
                        e.from, e.to
                    ));
                }
                for (what, f) in [("source", e.source), ("target", e.target)] {
                    match clip_frames(f.clip) {
                        Some(frames) if f.frame < frames => {}
                        _ => {
                            return Err(format!(
                                "an edge of node {n} has its {what} at frame {} of clip {}, outside the data",
                                f.frame, f.clip
                            ));
                        }
                    }
                }
                let al = &e.alignment;
                let cost_ok = e.cost.is_finite() && e.cost >= 0.0;
                let angle_ok = al.angle.is_finite() && al.angle.abs() <= MAX_ANGLE;
                let moved_ok = al
                    .translation
                    .iter()
                    .all(|t| t.is_finite() && t.abs() <= MAX_TRANSLATION);
                if !(cost_ok && angle_ok && moved_ok) {
                    return Err(format!(
                        "an edge of node {n} has cost {:?} and alignment {:?}",
                        e.cost, e.alignment
                    ));
                }
                if e.kind == EdgeKind::Transition
                    && e.shift.unsigned_abs() as usize > self.params.window.max(1) * 4
                {
                    return Err(format!(
                        "a transition of node {n} is shifted {} frames",
                        e.shift
                    ));
                }
                if !(e.probability.is_finite() && (0.0..=1.0).contains(&e.probability)) {
                    return Err(format!(
                        "an edge of node {n} has probability {:?}",
                        e.probability
                    ));
                }
                total += e.probability;
            }
            if (total - 1.0).abs() > 1e-6 {
                return Err(format!(
                    "the edges of node {n} have probabilities summing to {total}"
                ));
            }
        }
        if self.motion.len() != nodes {
            return Err(format!(
                "{} node descriptors for {nodes} nodes",
                self.motion.len()
            ));
        }
        let frames: usize = self.clips.iter().map(|c| c.frames as usize).sum();
        if self.frame_motion.len() != frames {
            return Err(format!(
                "{} frame descriptors for {frames} frames",
                self.frame_motion.len()
            ));
        }
        Ok(())
    }

    /// [`Self::check_database`]'s first problem, in words.
    fn database_problem(&self, db: &Database) -> Result<(), String> {
        if self.clips.len() != db.clips.len() {
            return Err(format!(
                "the graph has {} clips, the database {}",
                self.clips.len(),
                db.clips.len()
            ));
        }
        for (i, (g, c)) in self.clips.iter().zip(&db.clips).enumerate() {
            if g.name != c.name || g.frames as usize != c.frame_count() {
                return Err(format!(
                    "clip {i} is `{}` ({} frames) in the graph, `{}` ({} frames) in the database",
                    g.name.escape_debug(),
                    g.frames,
                    c.name.escape_debug(),
                    c.frame_count()
                ));
            }
        }
        Ok(())
    }
}
