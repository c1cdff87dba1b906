//! Keeping a ground speed: the discounted cost-to-go of every node for a target speed, by
//! value iteration over the graph (the per-node descriptors, [`crate::motion::NodeMotion`]).
//!
//! The branch-and-bound search of Kovar et al. 2002 §5 looks a few seconds ahead; a sustained
//! run may lie further than that (through a jog, over a bridge), and a search that cannot see
//! it settles in the nearest fast loop. The cost-to-go `J(n) = c(n) + γ^len(n) · min J(next)`,
//! `c(n)` the squared speed error summed over the node's frames, sees the whole graph: taking
//! the edge toward the least `J` leads to the motion that holds the speed longest, and stays.

use crate::graph::MotionGraph;

/// The time (s) a speed error counts over: errors further ahead are discounted by `e^(−t/T)`.
pub(crate) const PACE_HORIZON_S: f64 = 4.0;
/// Edges whose cost-to-go is within this share of the best are drawn among at random (the walk
/// keeps the speed without repeating one loop forever).
pub(crate) const PACE_TOLERANCE: f64 = 0.05;

/// Cost-to-go tables shared by the characters of one graph: each target speed's is computed
/// once (a value iteration over the graph), not once per character.
#[derive(Debug, Default)]
pub struct PaceCache(std::sync::Mutex<Vec<std::sync::Arc<PaceValues>>>);

/// Target speeds a [`PaceCache`] keeps (the oldest is dropped after).
const SHARED_PACES: usize = 32;

impl PaceCache {
    /// The table for `speed` on `graph` at `fps`, computed on first use.
    pub(crate) fn get(
        &self,
        graph: &MotionGraph,
        speed: f64,
        fps: f64,
    ) -> std::sync::Arc<PaceValues> {
        let mut kept = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = kept
            .iter()
            .find(|p| p.speed == speed && p.cost_to_go.len() == graph.nodes.len())
        {
            return p.clone();
        }
        let p = std::sync::Arc::new(PaceValues::new(graph, speed, fps));
        if kept.len() >= SHARED_PACES {
            kept.remove(0);
        }
        kept.push(p.clone());
        p
    }
}

/// The cost-to-go of every node for one target speed.
#[derive(Debug, Clone, PartialEq)]
pub struct PaceValues {
    /// The target ground speed (m/s).
    pub speed: f64,
    /// `J(n)` per node, in s·(m/s)².
    pub cost_to_go: Vec<f64>,
}

impl PaceValues {
    /// Value iteration for `speed` on `graph` at `fps` frames per second.
    pub fn new(graph: &MotionGraph, speed: f64, fps: f64) -> Self {
        let fps = if fps.is_finite() && fps > 0.0 {
            fps
        } else {
            120.0
        };
        let starts = graph.clip_starts();
        let cost: Vec<f64> = (0..graph.nodes.len())
            .map(|n| {
                graph
                    .node_frame_motion(&starts, n)
                    .iter()
                    .map(|f| (f.speed as f64 - speed).powi(2))
                    .sum::<f64>()
                    / fps
            })
            .collect();
        let discount: Vec<f64> = graph
            .nodes
            .iter()
            .map(|n| (-(n.len() as f64) / fps / PACE_HORIZON_S).exp())
            .collect();
        let mut j = cost.clone();
        for _ in 0..500 {
            let mut change = 0.0f64;
            for n in 0..graph.nodes.len() {
                let best = graph
                    .out_edges(n)
                    .iter()
                    .map(|e| j[e.to as usize])
                    .fold(f64::INFINITY, f64::min);
                let v = cost[n] + discount[n] * if best.is_finite() { best } else { 0.0 };
                change = change.max((v - j[n]).abs());
                j[n] = v;
            }
            if change < 1e-9 {
                break;
            }
        }
        Self {
            speed,
            cost_to_go: j,
        }
    }

    /// The edges out of `node` (indices into the graph's edges) whose target's cost-to-go is
    /// within 5 % of the best.
    pub(crate) fn best_edges(&self, graph: &MotionGraph, node: usize) -> Vec<usize> {
        let base = graph.edge_start[node] as usize;
        let out = graph.out_edges(node);
        let best = out
            .iter()
            .map(|e| self.cost_to_go[e.to as usize])
            .fold(f64::INFINITY, f64::min);
        let limit = best * (1.0 + PACE_TOLERANCE) + 1e-9;
        (0..out.len())
            .filter(|&i| self.cost_to_go[out[i].to as usize] <= limit)
            .map(|i| base + i)
            .collect()
    }
}
