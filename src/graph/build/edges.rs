//! From transitions to the graph: nodes between cuts, continuation and transition edges, the
//! largest strongly connected component (Kovar et al. 2002 §3.3: pruning dead ends and sinks),
//! and the transition probabilities of random walks.

use super::super::{Edge, EdgeKind, FrameRef, GraphParams, Node};
use super::candidate::TransitionCandidate;
use super::clip_of;
use super::scc::strong_components;
use crate::ground::Alignment;
use crate::stats::quantile;
use bevy::platform::collections::HashMap;
use std::collections::BTreeSet;

/// Nodes from cuts, continuation edges along clips, transition edges between nodes.
pub(super) fn nodes_and_edges(
    starts: &[usize],
    cuts: &[BTreeSet<usize>],
    transitions: &[TransitionCandidate],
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
                    bridge: false,
                    probability: 0.0,
                });
            }
            prev = Some(id);
        }
    }
    for t in transitions {
        let (cs, ct) = (clip_of(starts, t.source), clip_of(starts, t.target));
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
            bridge: t.bridge,
            probability: 0.0,
        });
    }
    (nodes, edges)
}

/// Keeps the largest strongly connected component; returns its nodes (renumbered), edges, and
/// how many edges were removed.
pub(super) fn largest_scc(nodes: Vec<Node>, edges: Vec<Edge>) -> (Vec<Node>, Vec<Edge>, usize) {
    let pairs: Vec<(u32, u32)> = edges.iter().map(|e| (e.from, e.to)).collect();
    let comp = strong_components(nodes.len(), &pairs);
    let mut size = vec![0usize; comp.iter().map(|&c| c as usize + 1).max().unwrap_or(0)];
    for &c in &comp {
        size[c as usize] += 1;
    }
    // The largest (among equal ones, the last to complete).
    let Some(largest) = (0..size.len()).max_by_key(|&c| size[c]) else {
        return (Vec::new(), Vec::new(), edges.len());
    };
    let mut new_id = vec![u32::MAX; nodes.len()];
    let mut kept_nodes = Vec::with_capacity(size[largest]);
    for (i, node) in nodes.iter().enumerate() {
        if comp[i] as usize == largest {
            new_id[i] = kept_nodes.len() as u32;
            kept_nodes.push(*node);
        }
    }
    let total = edges.len();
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
///
/// A cost above the threshold (a bridge, or a transition between fast motions under its
/// pace-relative threshold) weighs as σ, a typical transition: the graph kept it as the way
/// into motion it has no cheaper way into, and a random walk that almost never took it would
/// never play that motion. σ is the median of the costs under the threshold.
pub(super) fn assign_probabilities(
    edges: &mut [Edge],
    edge_start: &[u32],
    params: &GraphParams,
    threshold: f64,
) {
    let above = |c: f64| threshold > 0.0 && c > threshold;
    let sigma = params.sigma.unwrap_or_else(|| {
        let mut costs: Vec<f64> = edges
            .iter()
            .filter(|e| e.kind == EdgeKind::Transition && !above(e.cost))
            .map(|e| e.cost)
            .collect();
        match quantile(&mut costs, 0.5) {
            Some(m) if m > 0.0 => m,
            _ => 1.0,
        }
    });
    let weight_cost = |c: f64| if above(c) { sigma } else { c };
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
        // Weights relative to the node's cheapest transition (the softmax's usual shift): the
        // same probabilities, but a small σ cannot underflow every weight to 0 (0/0 = NaN).
        let cheapest = out
            .iter()
            .filter(|e| e.kind == EdgeKind::Transition)
            .map(|e| weight_cost(e.cost))
            .fold(f64::INFINITY, f64::min);
        let weight = |c: f64| (-(weight_cost(c) - cheapest) / sigma).exp();
        let z: f64 = out
            .iter()
            .filter(|e| e.kind == EdgeKind::Transition)
            .map(|e| weight(e.cost))
            .sum();
        for e in out.iter_mut() {
            e.probability = match e.kind {
                EdgeKind::Continuation => cont_share,
                EdgeKind::Transition => trans_share * weight(e.cost) / z,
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
