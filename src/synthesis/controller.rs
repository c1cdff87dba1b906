//! Which edge a character takes next (Kovar et al. 2002 §4–5): a random walk by the edge
//! probabilities, or a search toward a path, a point or a heading, re-planned at every node.

use super::plan::{GroundPath, PlanConfig, PlanStart, plan_path};
use super::table::PoseTable;
use crate::graph::MotionGraph;
use crate::ground::ground_distance;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// How many of the last nodes entered count as recent for [`Controller::random_edge`].
pub const RECENT_NODES: usize = 24;
/// The weight factor of an edge into a recent node.
pub const RECENT_WEIGHT: f64 = 0.2;

/// What chooses a character's next edge.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Control {
    /// A random walk by the edge probabilities, never straight back to the previous node.
    #[default]
    Random,
    /// Follow a ground path (branch and bound, [`plan_path`]); back to [`Control::Random`] at
    /// its end (within [`Controller::arrive_radius`] of its last point, or after walking twice
    /// its length). Each search starts from the walker's progress along the path (its closest
    /// point ahead of the last progress), so a walker pushed off the path is led back to it.
    Path(GroundPath),
    /// Walk toward a point on the ground (x, z), re-planned at every node; back to
    /// [`Control::Random`] once within [`Controller::arrive_radius`].
    Toward([f64; 2]),
    /// Walk along a heading (radians about +Y, 0 = +Z), re-planned at every node.
    Heading(f64),
}

/// Picks edges: the control mode, its random source and planning state.
#[derive(Debug, Clone)]
pub struct Controller {
    /// The current mode.
    pub control: Control,
    /// Search settings for paths and steering.
    pub plan: PlanConfig,
    /// Distance (m) at which [`Control::Toward`] and [`Control::Path`] count as arrived.
    pub arrive_radius: f64,
    rng: ChaCha8Rng,
    previous: Option<usize>,
    recent: VecDeque<u32>,
    /// Progress (arc length) along the current path.
    path_arc: f64,
    /// Distance walked since the current path started.
    path_walked: f64,
    path_started: bool,
    /// Set when a path or a target was reached; cleared by [`Controller::take_arrived`].
    arrived: bool,
}

impl Controller {
    /// A random-walk controller; seeded from OS entropy unless `seed` is given.
    pub fn new(seed: Option<u64>) -> Self {
        let seed = seed.unwrap_or_else(|| rand::rng().random());
        Self {
            control: Control::Random,
            plan: PlanConfig::default(),
            arrive_radius: 0.6,
            rng: ChaCha8Rng::seed_from_u64(seed),
            previous: None,
            recent: VecDeque::with_capacity(RECENT_NODES),
            path_arc: 0.0,
            path_walked: 0.0,
            path_started: false,
            arrived: false,
        }
    }

    /// Switches mode (a new path starts counting arc length from the next decision).
    pub fn set(&mut self, control: Control) {
        if self.control != control {
            self.control = control;
            self.path_started = false;
            self.arrived = false;
        }
    }

    /// Whether the last path or target was reached since the previous call.
    pub fn take_arrived(&mut self) -> bool {
        std::mem::take(&mut self.arrived)
    }

    /// Draws a start node.
    pub fn start_node(&mut self, graph: &MotionGraph) -> usize {
        self.rng.random_range(0..graph.nodes.len().max(1))
    }

    /// A random edge out of `node` by probability, never straight back to the previous node
    /// when there is another way out, and with edges into recently played nodes weighted down
    /// by [`RECENT_WEIGHT`] (fewer loops, more of the graph visited).
    pub fn random_edge(&mut self, graph: &MotionGraph, node: usize) -> usize {
        let start = graph.edge_start[node] as usize;
        let out = graph.out_edges(node);
        let back = |e: &crate::graph::Edge| Some(e.to as usize) == self.previous;
        let avoid = out.iter().any(|e| !back(e) && e.probability > 0.0);
        let weight = |e: &crate::graph::Edge| {
            if avoid && back(e) {
                0.0
            } else if self.recent.contains(&e.to) {
                e.probability * RECENT_WEIGHT
            } else {
                e.probability
            }
        };
        let total: f64 = out.iter().map(weight).sum();
        let mut r = self.rng.random::<f64>() * total;
        let mut chosen = out.len() - 1;
        for (i, e) in out.iter().enumerate() {
            let w = weight(e);
            if w <= 0.0 {
                continue;
            }
            chosen = i;
            if r < w {
                break;
            }
            r -= w;
        }
        start + chosen
    }

    /// The next edge out of the node described by `start` (its `arc` is ignored: the
    /// controller keeps its own).
    pub fn choose(
        &mut self,
        graph: &MotionGraph,
        table: &PoseTable,
        mut start: PlanStart,
        moved: f64,
        blend: Option<usize>,
    ) -> usize {
        let node = start.node;
        let planned = match &self.control {
            Control::Random => None,
            Control::Path(path) => {
                // Progress along the path: the closest point ahead of the last progress.
                if !self.path_started {
                    self.path_started = true;
                    self.path_arc = 0.0;
                    self.path_walked = 0.0;
                }
                self.path_walked += moved;
                self.path_arc = path.project(start.position, self.path_arc);
                let end = *path.points().last().unwrap();
                // Arrived within the arrival radius of the end, or given up after walking twice
                // as far as the path is long.
                if ground_distance(start.position, end) < self.arrive_radius
                    || self.path_walked >= 2.0 * path.length()
                {
                    None
                } else {
                    start.arc = self.path_arc;
                    Some(plan_path(graph, table, path, start, &self.plan, blend).edge)
                }
            }
            Control::Toward(target) => {
                if ground_distance(start.position, *target) < self.arrive_radius {
                    None
                } else {
                    let path = GroundPath::new(&[start.position, *target]).ok();
                    path.map(|p| {
                        start.arc = 0.0;
                        plan_path(graph, table, &p, start, &self.plan, blend).edge
                    })
                }
            }
            Control::Heading(angle) => {
                let far = self.plan.at_rate(table.fps).horizon as f64 / table.fps * 4.0;
                let to = [
                    start.position[0] + far * angle.sin(),
                    start.position[1] + far * angle.cos(),
                ];
                let p = GroundPath::new(&[start.position, to]).ok();
                p.map(|p| {
                    start.arc = 0.0;
                    plan_path(graph, table, &p, start, &self.plan, blend).edge
                })
            }
        };
        let edge = match planned {
            Some(e) => e,
            None => {
                if !matches!(self.control, Control::Random | Control::Heading(_)) {
                    self.control = Control::Random;
                    self.arrived = true;
                }
                self.random_edge(graph, node)
            }
        };
        self.record(graph, node, edge);
        edge
    }

    /// A random-walk step: [`Controller::random_edge`], remembered as taken.
    pub fn walk(&mut self, graph: &MotionGraph, node: usize) -> usize {
        let edge = self.random_edge(graph, node);
        self.record(graph, node, edge);
        edge
    }

    /// Forgets the nodes played so far (the previous and the recent ones).
    pub fn forget(&mut self) {
        self.previous = None;
        self.recent.clear();
    }

    fn record(&mut self, graph: &MotionGraph, node: usize, edge: usize) {
        self.previous = Some(node);
        if self.recent.len() >= RECENT_NODES {
            self.recent.pop_front();
        }
        self.recent.push_back(graph.edges[edge].to);
    }
}
