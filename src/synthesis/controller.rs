//! Which edge a character takes next (Kovar et al. 2002 §4–5): a random walk by the edge
//! probabilities, or a search toward a path, a point or a heading, re-planned at every node.

use super::pace::{PaceCache, PaceValues};
use super::plan::{Goal, GroundPath, PlanConfig, PlanStart, plan};
use super::route::route_to;
use super::table::PoseTable;
use super::variety::Variety;
#[cfg(doc)]
use super::variety::{BALANCE, NOVELTY};
use crate::graph::MotionGraph;
use crate::ground::ground_distance;
use crate::motion::STILL_SPEED;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::sync::Arc;

/// How many of the last nodes entered count as recent for `random_edge`.
pub(crate) const RECENT_NODES: usize = 24;
/// Target speeds whose cost-to-go a controller keeps.
const PACE_CACHE: usize = 4;
/// The weight factor of an edge into a recent node.
pub(crate) const RECENT_WEIGHT: f64 = 0.2;

/// What chooses a character's next edge.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Control {
    /// A random walk by the edge probabilities, never straight back to the previous node.
    #[default]
    Random,
    /// Follow a ground path (branch and bound over walks, Kovar et al. 2002 §5); back to
    /// [`Control::Random`] at its end (within [`Controller::arrive_radius`] of its last point, or
    /// after walking twice its length). Each search starts from the walker's progress along the
    /// path (its closest point ahead of the last progress), so a walker pushed off the path is led
    /// back to it.
    Path(GroundPath),
    /// Walk toward a point on the ground (x, z), re-planned at every node; back to
    /// [`Control::Random`] once within [`Controller::arrive_radius`].
    Toward([f64; 2]),
    /// Walk along a heading (radians about +Y, 0 = +Z), re-planned at every node.
    Heading(f64),
    /// A player's stick along a heading: motion matching ([`super::matching`]) answers
    /// the direction; at a node's end the graph only keeps the pace ([`Controller::speed`],
    /// as [`Control::Random`] does), without the branch-and-bound search
    /// [`Control::Heading`] runs at every node (which would cost a search at every jump).
    Stick(f64),
}

/// A one-off request: play this kind of motion as soon as the graph allows, then go on as
/// before.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// The nearest airborne motion ([`crate::motion::NodeMotion::is_jump`]).
    Jump,
}

/// Picks edges: the control mode, its random source and planning state.
#[derive(Debug, Clone)]
pub struct Controller {
    /// The current mode.
    pub control: Control,
    /// The ground speed (m/s) to keep, with any mode (0 stands still): the search picks walks
    /// whose root moves at this speed (the character changes pace through the graph, never by
    /// playing faster). `None` leaves the pace to the mode.
    pub speed: Option<f64>,
    /// A one-off action (a jump) to play as soon as the graph allows; taken when it starts.
    pub action: Option<Action>,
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
    /// What became of the last action request, until [`Controller::take_action`].
    action_state: Option<ActionOutcome>,
    /// The cost-to-go for the current target speed.
    /// The cost-to-go of the last few target speeds, the latest first: a stick moves among a
    /// few paces, and each costs a value iteration over the graph to compute again.
    pace: Vec<Arc<PaceValues>>,
    /// Tables shared with the other characters of the graph, when the caller gives them.
    pub pace_cache: Option<Arc<PaceCache>>,
    /// What the walk has played, for the variety weights.
    variety: Variety,
    /// The frame rate of the graph's database (the last seen), for the variety prior.
    fps: f64,
}

/// What became of an action request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ActionOutcome {
    /// The requested motion started playing.
    Started(Action),
    /// The graph holds no such motion (or none reachable); the request was dropped.
    Unavailable(Action),
}

impl Controller {
    /// A random-walk controller; seeded from OS entropy unless `seed` is given.
    pub fn new(seed: Option<u64>) -> Self {
        let seed = seed.unwrap_or_else(|| rand::rng().random());
        Self {
            control: Control::Random,
            speed: None,
            action: None,
            action_state: None,
            pace: Vec::new(),
            pace_cache: None,
            variety: Variety::default(),
            fps: 120.0,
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
    pub(crate) fn set(&mut self, control: Control) {
        if self.control != control {
            self.control = control;
            self.path_started = false;
            self.arrived = false;
        }
    }

    /// What became of the last action request since the previous call.
    pub(crate) fn take_action(&mut self) -> Option<ActionOutcome> {
        self.action_state.take()
    }

    /// Progress (arc length, m) along the path being followed ([`Control::Path`]).
    pub(crate) fn path_progress(&self) -> f64 {
        self.path_arc
    }

    /// Whether the last path or target was reached since the previous call.
    pub(crate) fn take_arrived(&mut self) -> bool {
        std::mem::take(&mut self.arrived)
    }

    /// Draws a start node.
    pub(crate) fn start_node(&mut self, graph: &MotionGraph) -> usize {
        self.rng.random_range(0..graph.nodes.len().max(1))
    }

    /// A random edge out of `node` by probability, never straight back to the previous node
    /// when there is another way out, with edges into recently played nodes weighted down by
    /// 0.2 (fewer loops), and each edge weighted by how seldom its target node and its kind of
    /// motion have been played (`variety.rs`), so a
    /// walk reaches the runs and jumps a graph holds behind a few bridges.
    pub(crate) fn random_edge(&mut self, graph: &MotionGraph, node: usize) -> usize {
        let start = graph.edge_start[node] as usize;
        let out = graph.out_edges(node);
        let back = |e: &crate::graph::Edge| Some(e.to as usize) == self.previous;
        let avoid = out.iter().any(|e| !back(e) && e.probability > 0.0);
        self.variety.fit(graph);
        let weight = |i: usize| {
            let e = &out[i];
            let variety = self.variety.factor(graph, self.fps, e.to as usize);
            if avoid && back(e) {
                0.0
            } else if self.recent.contains(&e.to) {
                e.probability * RECENT_WEIGHT * variety
            } else {
                e.probability * variety
            }
        };
        let total: f64 = (0..out.len()).map(weight).sum();
        let mut r = self.rng.random::<f64>() * total;
        let mut chosen = out.len() - 1;
        for i in 0..out.len() {
            let w = weight(i);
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
    pub(crate) fn choose(
        &mut self,
        graph: &MotionGraph,
        table: &PoseTable,
        mut start: PlanStart,
        moved: f64,
        blend: Option<usize>,
    ) -> usize {
        let node = start.node;
        self.fps = table.fps;
        if let Some(edge) = self.act(graph, node) {
            self.record(graph, node, edge);
            return edge;
        }
        let speed = self.speed.filter(|v| v.is_finite() && *v >= 0.0);
        // Standing or shuffling: slower than twice the standing speed.
        let standing = graph
            .motion
            .get(node)
            .is_some_and(|m| m.speed < 2.0 * STILL_SPEED);
        // A goal that needs moving, from a standing node: the search may see no way out of a
        // standing loop within its horizon (standing costs nothing against a path's arc
        // length), so the shortest way to moving motion comes first.
        let unstick = || {
            let moving = |n: usize| {
                graph
                    .motion
                    .get(n)
                    .is_some_and(|m| m.speed >= 2.0 * STILL_SPEED)
            };
            (standing && speed != Some(0.0))
                .then(|| route_to(graph, node, moving))
                .flatten()
                .map(|(e, _)| e)
        };
        let planned = match &self.control {
            Control::Random | Control::Stick(_) => {
                speed.map(|v| self.pace_edge(graph, node, v, table.fps))
            }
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
                // Arrived within the arrival radius of the end (or stopped within 1.5 times that:
                // a graph that holds standing may stop short rather than overshoot), or given
                // up after walking twice as far as the path is long.
                if arrived(
                    ground_distance(start.position, end),
                    standing,
                    self.arrive_radius,
                ) || self.path_walked >= 2.0 * path.length()
                {
                    None
                } else {
                    start.arc = self.path_arc;
                    let goal = Goal {
                        path: Some(path),
                        speed,
                    };
                    unstick()
                        .or_else(|| Some(plan(graph, table, &goal, start, &self.plan, blend).edge))
                }
            }
            Control::Toward(target) => {
                if arrived(
                    ground_distance(start.position, *target),
                    standing,
                    self.arrive_radius,
                ) {
                    None
                } else {
                    let to = *target;
                    unstick().or_else(|| self.plan_to(graph, table, start, to, speed, blend))
                }
            }
            Control::Heading(angle) => {
                let far = self.plan.at_rate(table.fps).horizon as f64 / table.fps * 4.0;
                let to = [
                    start.position[0] + far * angle.sin(),
                    start.position[1] + far * angle.cos(),
                ];
                unstick().or_else(|| self.plan_to(graph, table, start, to, speed, blend))
            }
        };
        let planned = planned.or_else(|| {
            if matches!(self.control, Control::Random | Control::Stick(_)) {
                self.toward_starved(graph, node)
            } else {
                None
            }
        });
        let edge = match planned {
            Some(e) => e,
            None => {
                if !matches!(
                    self.control,
                    Control::Random | Control::Heading(_) | Control::Stick(_)
                ) {
                    self.control = Control::Random;
                    self.arrived = true;
                }
                self.random_edge(graph, node)
            }
        };
        self.record(graph, node, edge);
        edge
    }

    /// The edge toward the requested action, if one is pending: none once the node being
    /// played holds it (the request is then done) or when the graph has none (dropped).
    fn act(&mut self, graph: &MotionGraph, node: usize) -> Option<usize> {
        let action = self.action?;
        let wanted = |n: usize| match action {
            Action::Jump => graph.motion.get(n).is_some_and(|m| m.is_jump()),
        };
        if wanted(node) {
            self.action = None;
            self.action_state = Some(ActionOutcome::Started(action));
            return None;
        }
        match route_to(graph, node, wanted) {
            Some((edge, _)) => Some(edge),
            None => {
                self.action = None;
                self.action_state = Some(ActionOutcome::Unavailable(action));
                None
            }
        }
    }

    /// The first edge of the best walk along the straight path from where the walker is to
    /// `to` (none when it stands there already).
    fn plan_to(
        &self,
        graph: &MotionGraph,
        table: &PoseTable,
        mut start: PlanStart,
        to: [f64; 2],
        speed: Option<f64>,
        blend: Option<usize>,
    ) -> Option<usize> {
        let path = GroundPath::new(&[start.position, to]).ok()?;
        start.arc = 0.0;
        let goal = Goal {
            path: Some(&path),
            speed,
        };
        Some(plan(graph, table, &goal, start, &self.plan, blend).edge)
    }

    /// An edge toward the motion that keeps speed `v` longest ([`PaceValues`], computed once
    /// per target speed and graph), drawn among the near-best.
    fn pace_edge(&mut self, graph: &MotionGraph, node: usize, v: f64, fps: f64) -> usize {
        self.pace
            .retain(|p| p.cost_to_go.len() == graph.nodes.len());
        match self.pace.iter().position(|p| p.speed == v) {
            Some(i) => self.pace[..=i].rotate_right(1),
            None => {
                self.pace.truncate(PACE_CACHE - 1);
                let p = match &self.pace_cache {
                    Some(shared) => shared.get(graph, v, fps),
                    None => Arc::new(PaceValues::new(graph, v, fps)),
                };
                self.pace.insert(0, p);
            }
        }
        let best = self.pace[0].best_edges(graph, node);
        if best.is_empty() {
            return self.random_edge(graph, node);
        }
        best[self.rng.random_range(0..best.len())]
    }

    /// In a random walk, the first edge toward the kind of motion the walk has starved of
    /// (`variety.rs`), if any.
    fn toward_starved(&mut self, graph: &MotionGraph, node: usize) -> Option<usize> {
        let k = self.variety.starved(graph, self.fps)?;
        if self.variety.kind(graph, node) == k {
            return None;
        }
        self.variety.route(graph, node, k)
    }

    /// A random-walk step: `random_edge`, remembered as taken.
    #[cfg(test)]
    pub(crate) fn walk(&mut self, graph: &MotionGraph, node: usize) -> usize {
        let edge = self.random_edge(graph, node);
        self.record(graph, node, edge);
        edge
    }

    fn record(&mut self, graph: &MotionGraph, node: usize, edge: usize) {
        self.previous = Some(node);
        self.variety.record(graph, graph.edges[edge].to as usize);
        if self.recent.len() >= RECENT_NODES {
            self.recent.pop_front();
        }
        self.recent.push_back(graph.edges[edge].to);
    }
}

/// Whether a walker `distance` metres from its goal has arrived: within `radius`, or within
/// 1.5 times that and `standing` (playing a node slower than twice [`STILL_SPEED`]).
fn arrived(distance: f64, standing: bool, radius: f64) -> bool {
    distance < radius || (distance < 1.5 * radius && standing)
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

    /// A walk's first node, then each step's edge and the node it arrives at.
    fn walk(g: &MotionGraph, seed: Option<u64>) -> (usize, impl Iterator<Item = (usize, usize)>) {
        let mut controller = Controller::new(seed);
        let mut node = controller.start_node(g);
        let first = node;
        let steps = std::iter::from_fn(move || {
            let edge = controller.walk(g, node);
            node = g.edges[edge].to as usize;
            Some((edge, node))
        });
        (first, steps)
    }

    fn nodes(g: &MotionGraph, seed: Option<u64>, steps: usize) -> Vec<usize> {
        walk(g, seed).1.take(steps).map(|(_, n)| n).collect()
    }

    /// [`Controller::walk`] as a plain random walk: seeded walks repeat, others differ.
    #[test]
    fn seeds_reproduce_and_unseeded_walks_differ() {
        let g = graph();
        assert_eq!(nodes(&g, Some(7), 500), nodes(&g, Some(7), 500));
        assert_ne!(nodes(&g, Some(7), 500), nodes(&g, Some(8), 500));
        assert_ne!(nodes(&g, None, 500), nodes(&g, None, 500));
    }

    /// Ten minutes of [`Controller::walk`] from one node to the next: along edges, never
    /// straight back where there is another way, most of the graph seen.
    #[test]
    fn walks_follow_edges_without_ping_pong_and_cover_the_graph() {
        let g = graph();
        let (mut prev, mut steps) = walk(&g, Some(1));
        let mut before: Option<usize> = None;
        let mut seen = HashSet::from([prev]);
        let mut frames = 0usize;
        // Ten minutes of motion at 120 Hz, counting each node's frames.
        while frames < 10 * 60 * 120 {
            let (edge, node) = steps.next().unwrap();
            let e = g.edges[edge];
            assert_eq!(
                e.from as usize, prev,
                "the walk left along an edge of its node"
            );
            assert_eq!(e.to as usize, node);
            if let Some(b) = before {
                let has_other = g.out_edges(prev).iter().any(|e| e.to as usize != b);
                assert!(!(has_other && node == b), "ping-pong {b} -> {prev} -> {b}");
            }
            frames += g.nodes[node].len();
            seen.insert(node);
            before = Some(prev);
            prev = node;
        }
        let share = seen.len() as f64 / g.nodes.len() as f64;
        assert!(
            share >= 0.8,
            "ten minutes visited {:.0} % of the nodes",
            share * 100.0
        );
    }
}
