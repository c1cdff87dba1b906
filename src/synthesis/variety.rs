//! What keeps a random walk spread over the whole graph: each edge's probability is weighted by
//! how seldom its target node has been played (novelty), and by how far the time played in its
//! target's kind of motion (standing, walking, jogging, running, jumping; from the node
//! descriptors) falls short of that kind's share of the graph (balance); and a kind the walk has
//! played far less of than the graph holds ([`STARVED`]) is headed for by the shortest way. A
//! graph that holds runs behind a few bridges from a large walking block would otherwise play
//! them almost never: on Bandai's locomotion, 0.0 % of ten minutes above 2.2 m/s with the
//! weights alone.

use super::route::route_to;
use crate::graph::MotionGraph;
use crate::motion::{NodeMotion, STILL_SPEED};
use std::collections::HashMap;

/// How strongly a walk favours the nodes it has played least: an edge's weight is multiplied
/// by `((1 + mean visits) / (1 + its target's visits))^NOVELTY`, within ¼ to 4.
pub(crate) const NOVELTY: f64 = 1.0;
/// How strongly a walk favours the kinds of motion it has played less than the graph holds:
/// the weight is multiplied by `(share in the graph / share played)^BALANCE`, within ¼ to 8.
pub(crate) const BALANCE: f64 = 1.0;
/// A kind counts as starved when the walk has played less than this share of what the graph
/// holds of it; the walk then heads for the nearest node of that kind ([`super::route_to`]).
pub(crate) const STARVED: f64 = 0.25;
/// Seconds of motion the played shares start from (at the graph's own shares), so the first
/// nodes of a walk do not swing the balance.
const PRIOR_S: f64 = 10.0;

/// The kinds of motion the balance tells apart (by a node's descriptors).
const KINDS: usize = 5;

/// A node's kind: 0 jump, 1 standing, 2 walking (< 1.5 m/s), 3 fast walking or jogging
/// (< 2.2 m/s), 4 running.
pub(crate) fn kind_of(m: &NodeMotion) -> usize {
    if m.is_jump() {
        0
    } else if m.speed < STILL_SPEED {
        1
    } else if m.speed < 1.5 {
        2
    } else if m.speed < 2.2 {
        3
    } else {
        4
    }
}

/// Per-walk play counts.
#[derive(Debug, Clone, Default)]
pub(crate) struct Variety {
    visits: Vec<u32>,
    visited: u64,
    /// Frames played per kind, and the graph's frames per kind.
    played: [f64; KINDS],
    held: [f64; KINDS],
    kind: Vec<u8>,
    /// The first edge of the shortest walk from a node to the nearest node of a kind, as
    /// found (the graph does not change under a walk).
    routes: HashMap<(u32, u8), Option<u32>>,
}

impl Variety {
    /// Sizes the counts for `graph` (a new graph starts them afresh).
    pub(crate) fn fit(&mut self, graph: &MotionGraph) {
        if self.visits.len() == graph.nodes.len() {
            return;
        }
        *self = Self::default();
        self.visits = vec![0; graph.nodes.len()];
        self.kind = (0..graph.nodes.len())
            .map(|n| graph.motion.get(n).map_or(2, kind_of) as u8)
            .collect();
        for (n, node) in graph.nodes.iter().enumerate() {
            self.held[self.kind[n] as usize] += node.len() as f64;
        }
    }

    /// The weight factor of an edge into `to` (after [`Variety::fit`] for this graph).
    pub(crate) fn factor(&self, graph: &MotionGraph, fps: f64, to: usize) -> f64 {
        let mean = self.visited as f64 / graph.nodes.len().max(1) as f64;
        let novelty = ((1.0 + mean) / (1.0 + self.visits[to] as f64))
            .powf(NOVELTY)
            .clamp(0.25, 4.0);
        let k = self.kind[to] as usize;
        let total_held: f64 = self.held.iter().sum::<f64>().max(1.0);
        let prior = PRIOR_S * fps;
        let held = self.held[k] / total_held;
        let played = (self.played[k] + held * prior) / (self.played.iter().sum::<f64>() + prior);
        let balance = if played > 0.0 {
            (held / played).powf(BALANCE).clamp(0.25, 8.0)
        } else {
            1.0
        };
        novelty * balance
    }

    /// The kind of motion the walk has played least of, relative to the graph's share, when
    /// below [`STARVED`] of it (after the first [`PRIOR_S`] seconds).
    pub(crate) fn starved(&mut self, graph: &MotionGraph, fps: f64) -> Option<usize> {
        self.fit(graph);
        let total_played: f64 = self.played.iter().sum();
        let total_held: f64 = self.held.iter().sum::<f64>().max(1.0);
        if total_played < PRIOR_S * fps {
            return None;
        }
        (0..KINDS)
            .filter(|&k| self.held[k] > 0.0)
            .map(|k| {
                let ratio = (self.played[k] / total_played) / (self.held[k] / total_held);
                (ratio, k)
            })
            .filter(|(ratio, _)| *ratio < STARVED)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, k)| k)
    }

    /// The kind of node `n`.
    pub(crate) fn kind(&mut self, graph: &MotionGraph, n: usize) -> usize {
        self.fit(graph);
        self.kind.get(n).map_or(2, |&k| k as usize)
    }

    /// The first edge of the shortest walk from `node` to the nearest node of kind `k`
    /// ([`route_to`], remembered).
    pub(crate) fn route(&mut self, graph: &MotionGraph, node: usize, k: usize) -> Option<usize> {
        self.fit(graph);
        if let Some(&edge) = self.routes.get(&(node as u32, k as u8)) {
            return edge.map(|e| e as usize);
        }
        let kind = &self.kind;
        let edge = route_to(graph, node, |n| kind[n] as usize == k).map(|(e, _)| e);
        self.routes
            .insert((node as u32, k as u8), edge.map(|e| e as u32));
        edge
    }

    /// Counts node `to` as entered.
    pub(crate) fn record(&mut self, graph: &MotionGraph, to: usize) {
        self.fit(graph);
        if let Some(v) = self.visits.get_mut(to) {
            *v += 1;
            self.visited += 1;
            self.played[self.kind[to] as usize] += graph.nodes[to].len() as f64;
        }
    }
}
