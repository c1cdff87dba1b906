//! Endless random walks over a motion graph, by its edge probabilities.

use super::controller::Controller;
use crate::graph::MotionGraph;

/// One move of a walk: the node it arrives at, and the edge it took (index into
/// `MotionGraph::edges`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// The node now being played.
    pub node: usize,
    /// The edge taken to get there.
    pub edge: usize,
}

/// A random walk over nodes: at each node's end, an outgoing edge is drawn by its probability
/// ([`Controller::walk`]: never straight back to the node it just came from when the node has
/// another way out, recently played nodes weighted down), and it never dead-ends (the graph is
/// one strongly connected component).
///
/// Without a seed every walk differs (seeded from OS entropy); an explicit seed reproduces a
/// walk exactly.
#[derive(Debug, Clone)]
pub struct RandomWalk<'g> {
    graph: &'g MotionGraph,
    controller: Controller,
    node: usize,
}

impl<'g> RandomWalk<'g> {
    /// A walk starting at a random node.
    pub fn new(graph: &'g MotionGraph, seed: Option<u64>) -> Self {
        let mut controller = Controller::new(seed);
        let node = controller.start_node(graph);
        Self {
            graph,
            controller,
            node,
        }
    }

    /// The node being played.
    pub fn node(&self) -> usize {
        self.node
    }

    /// Takes the next edge.
    pub fn step(&mut self) -> Step {
        let edge = self.controller.walk(self.graph, self.node);
        self.node = self.graph.edges[edge].to as usize;
        Step {
            node: self.node,
            edge,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::database::Database;
    use crate::graph::{GraphParams, build_graph};
    use std::collections::HashSet;

    fn graph() -> MotionGraph {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = Database::load_dir(&dir, None, 120.0).unwrap();
        build_graph(&db, &GraphParams::default()).unwrap()
    }

    fn nodes(g: &MotionGraph, seed: Option<u64>, steps: usize) -> Vec<usize> {
        let mut w = RandomWalk::new(g, seed);
        (0..steps).map(|_| w.step().node).collect()
    }

    #[test]
    fn seeds_reproduce_and_unseeded_walks_differ() {
        let g = graph();
        assert_eq!(nodes(&g, Some(7), 500), nodes(&g, Some(7), 500));
        assert_ne!(nodes(&g, Some(7), 500), nodes(&g, Some(8), 500));
        assert_ne!(nodes(&g, None, 500), nodes(&g, None, 500));
    }

    #[test]
    fn walks_follow_edges_without_ping_pong_and_cover_the_graph() {
        let g = graph();
        let mut w = RandomWalk::new(&g, Some(1));
        let mut prev = w.node();
        let mut before: Option<usize> = None;
        let mut seen = HashSet::from([prev]);
        let mut frames = 0usize;
        // Ten minutes of motion at 120 Hz, counting each node's frames.
        while frames < 10 * 60 * 120 {
            let s = w.step();
            let e = g.edges[s.edge];
            assert_eq!(
                e.from as usize, prev,
                "the walk left along an edge of its node"
            );
            assert_eq!(e.to as usize, s.node);
            if let Some(b) = before {
                let has_other = g.out_edges(prev).iter().any(|e| e.to as usize != b);
                assert!(
                    !(has_other && s.node == b),
                    "ping-pong {b} -> {prev} -> {b}"
                );
            }
            frames += g.nodes[s.node].len();
            seen.insert(s.node);
            before = Some(prev);
            prev = s.node;
        }
        let share = seen.len() as f64 / g.nodes.len() as f64;
        assert!(
            share >= 0.8,
            "ten minutes visited {:.0} % of the nodes",
            share * 100.0
        );
    }
}
