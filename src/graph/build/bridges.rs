//! Bridges: the transitions above the threshold that join what the threshold leaves apart.
//!
//! A single global threshold (Kovar et al. 2002 §3.2) keeps the motions that resemble each other
//! often — on CMU subject 16 the walks — and leaves the rest (jogs, runs, jumps) as islands or
//! dead ends that the pruning to the largest strongly connected component (§3.3) throws away.
//! Yet the data holds transitions into and out of them, only costlier. Bridges are local minima
//! of the distance matrix above the threshold (up to a cap), added cheapest first and only where
//! they bring frames into the main component (the one with the most frames): a *closing* bridge
//! leaves a frame the main component reaches and enters one that plays back into it; a *detour*
//! pair enters a clip the main component does not reach and leaves it further on, back into it.
//! A bridge that only repeats a connection that already exists is never added, so the costlier
//! transitions appear only where they are the only way between two kinds of motion.
//!
//! After every round the nodes, edges and components are rebuilt from the cuts (a bridge cuts
//! its clips, and a cut changes which frames a piece can still reach), so each test is exact.

use super::candidate::{TransitionCandidate, pair};
use super::cuts::Cuts;
use super::refine::Refiner;
use super::scc::strong_components;
use crate::graph::layout::WindowLayout;
use crate::graph::stream::LocalMinimum;

/// The graph's strongly connected components as the bridge search sees them: the main one
/// (most frames), and which frames it reaches and which reach it.
struct Components {
    /// Component of each global frame.
    of_frame: Vec<u32>,
    /// The component with the most frames.
    main: u32,
    /// Whether the main component reaches each component.
    from_main: Vec<bool>,
    /// Whether each component reaches the main one.
    to_main: Vec<bool>,
}

impl Components {
    /// The components of the graph the cuts and transitions make (the nodes and edges
    /// `edges::nodes_and_edges` would build, numbered by frame, without building them: a round
    /// of bridges rebuilds this, on Bandai's 89,000 transitions 29 times).
    fn new(starts: &[usize], cuts: &Cuts, kept: &[TransitionCandidate]) -> Self {
        let total = starts[starts.len() - 1];
        // Node of each frame: a node starts at every cut.
        let mut node_of = vec![0u32; total];
        let mut node_start = Vec::new();
        for (f, slot) in node_of.iter_mut().enumerate() {
            if cuts.is_cut(f) {
                node_start.push(f);
            }
            *slot = node_start.len() as u32 - 1;
        }
        let nodes = node_start.len();
        let mut clip_start = vec![false; total + 1];
        for &s in starts {
            clip_start[s] = true;
        }
        // Continuations (node to the next in its clip), then transitions: leave the node
        // ending just before the blend, enter the node starting just after it.
        let mut pairs: Vec<(u32, u32)> = (1..nodes)
            .filter(|&i| !clip_start[node_start[i]])
            .map(|i| (i as u32 - 1, i as u32))
            .collect();
        pairs.extend(
            kept.iter()
                .filter(|t| cuts.is_cut(t.source) && cuts.is_cut(t.target + 1))
                .map(|t| (node_of[t.source - 1], node_of[t.target + 1])),
        );
        let comp_of_node = strong_components(nodes, &pairs);
        let comps = comp_of_node
            .iter()
            .map(|&c| c as usize + 1)
            .max()
            .unwrap_or(0);
        let of_frame: Vec<u32> = node_of.iter().map(|&n| comp_of_node[n as usize]).collect();
        let mut frames = vec![0usize; comps];
        for &c in &of_frame {
            frames[c as usize] += 1;
        }
        let main = (0..comps).max_by_key(|&c| frames[c]).unwrap_or(0) as u32;
        let mut succ: Vec<Vec<u32>> = vec![Vec::new(); comps];
        let mut pred: Vec<Vec<u32>> = vec![Vec::new(); comps];
        for &(from, to) in &pairs {
            let (a, b) = (comp_of_node[from as usize], comp_of_node[to as usize]);
            if a != b {
                succ[a as usize].push(b);
                pred[b as usize].push(a);
            }
        }
        Self {
            of_frame,
            main,
            from_main: reachable(&succ, main),
            to_main: reachable(&pred, main),
        }
    }

    fn in_main(&self, f: usize) -> bool {
        self.of_frame[f] == self.main
    }

    /// The main component reaches frame `f` (and plays on from it).
    fn reached(&self, f: usize) -> bool {
        self.from_main[self.of_frame[f] as usize]
    }

    /// Frame `f` plays on into the main component.
    fn returns(&self, f: usize) -> bool {
        self.to_main[self.of_frame[f] as usize]
    }

    /// Whether `c` closes a loop through the main component that brings frames into it.
    fn closes(&self, c: &Candidate) -> bool {
        self.reached(c.leaves())
            && self.returns(c.enters())
            && !(self.in_main(c.leaves()) && self.in_main(c.enters()))
    }
}

/// Which nodes of a graph given by its adjacency `next` can be reached from `from`.
fn reachable(next: &[Vec<u32>], from: u32) -> Vec<bool> {
    let mut seen = vec![false; next.len()];
    let mut stack = vec![from];
    seen[from as usize] = true;
    while let Some(c) = stack.pop() {
        for &d in &next[c as usize] {
            if !std::mem::replace(&mut seen[d as usize], true) {
                stack.push(d);
            }
        }
    }
    seen
}

/// A transition a bridge could be: one side of a local minimum, its f32 cost.
#[derive(Clone, Copy)]
struct Candidate {
    t: TransitionCandidate,
    /// Index of the minimum (the pair the exact cost is computed for).
    minimum: usize,
    d: f64,
}

impl Candidate {
    /// The last frame played before the blend.
    fn leaves(&self) -> usize {
        self.t.source - 1
    }
    /// The first frame played after the blend.
    fn enters(&self) -> usize {
        self.t.target + 1
    }
}

/// What bridging works on: the build's clips and layout, and what the transition search made
/// that bridges add to.
pub(super) struct Bridging<'a, 'd> {
    /// Each clip's first frame, and the frame count last.
    pub(super) starts: &'a [usize],
    /// The blend window (frames).
    pub(super) k: usize,
    pub(super) layout: &'a WindowLayout,
    pub(super) cuts: &'a mut Cuts<'d>,
    pub(super) refiner: &'a mut Refiner<'d>,
    /// The transitions kept so far; bridges are pushed here.
    pub(super) kept: &'a mut Vec<TransitionCandidate>,
}

/// Adds bridges from `minima` (the local minima above the threshold, each at most
/// `cap(a, b)`) to `build.kept`, cutting `build.cuts`; returns how many were added. Each
/// bridge is marked [`TransitionCandidate::bridge`].
///
/// Each round adds what joins the most for the least: either one closing bridge (it leaves a
/// frame the main component reaches and enters one that plays back into it, so every frame
/// between joins the main component), or a detour pair (into a clip at frame `e`, out of the
/// same clip at a frame after `e`: playing on along the clip joins them), whichever has the
/// lower cost (a pair costs its dearer bridge).
pub(super) fn add_bridges(
    build: &mut Bridging<'_, '_>,
    minima: &[LocalMinimum],
    cap: &dyn Fn(usize, usize) -> f64,
) -> usize {
    let (starts, k, layout) = (build.starts, build.k, build.layout);
    let (cuts, refiner, kept) = (&mut *build.cuts, &mut *build.refiner, &mut *build.kept);
    let mut candidates: Vec<Candidate> = Vec::new();
    for (i, m) in minima.iter().enumerate() {
        let (a, b) = (m.a as usize, m.b as usize);
        if !layout.comparable(a, b) {
            continue;
        }
        for t in pair(a, b, k, m.d as f64, crate::ground::Alignment::IDENTITY) {
            if cuts.fits(&t) {
                candidates.push(Candidate {
                    t,
                    minimum: i,
                    d: m.d as f64,
                });
            }
        }
    }
    candidates.sort_by(|x, y| x.d.total_cmp(&y.d));
    let clip_of = |f: usize| super::clip_of(starts, f);
    let mut added = 0;
    loop {
        let comps = Components::new(starts, cuts, kept);
        candidates.retain(|c| cuts.fits(&c.t));
        // The cheapest closing bridge.
        let closing = candidates.iter().position(|c| comps.closes(c));
        // The cheapest detour pair: per clip, entries from the reached part and exits back,
        // an exit at least the cut spacing after its entry.
        let mut exits_by_clip: Vec<Vec<(usize, f64, usize)>> = vec![Vec::new(); starts.len() - 1];
        for (i, c) in candidates.iter().enumerate() {
            if !comps.reached(c.leaves()) && comps.returns(c.enters()) {
                exits_by_clip[clip_of(c.leaves())].push((c.leaves(), c.d, i));
            }
        }
        // Cheapest exit at or after each frame, per clip: suffix minima over sorted exits.
        for exits in &mut exits_by_clip {
            exits.sort_by_key(|e| e.0);
            for j in (0..exits.len().saturating_sub(1)).rev() {
                if exits[j + 1].1 < exits[j].1 {
                    exits[j].1 = exits[j + 1].1;
                    exits[j].2 = exits[j + 1].2;
                }
            }
        }
        let mut detour: Option<(f64, usize, usize)> = None;
        for (i, c) in candidates.iter().enumerate() {
            if detour.is_some_and(|d| c.d >= d.0) {
                break;
            }
            if !comps.reached(c.leaves()) || comps.reached(c.enters()) {
                continue;
            }
            let exits = &exits_by_clip[clip_of(c.enters())];
            let j = exits.partition_point(|e| e.0 < c.enters() + cuts.spacing());
            if let Some(&(_, d, out)) = exits.get(j) {
                let cost = c.d.max(d);
                if detour.is_none_or(|best| cost < best.0) {
                    detour = Some((cost, i, out));
                }
            }
        }
        let chosen: Vec<usize> = match (closing, detour) {
            (Some(c), Some((cost, _, _))) if candidates[c].d <= cost => {
                closing_batch(&candidates, &comps, c, cost)
            }
            (Some(c), None) => closing_batch(&candidates, &comps, c, f64::INFINITY),
            (_, Some((_, i, o))) => vec![i, o],
            (None, None) => break,
        };
        let mut placed = 0;
        for &i in &chosen {
            let c = candidates[i];
            let m = &minima[c.minimum];
            let side = usize::from(c.t.source != m.a as usize);
            let (a, b, d, al) = refiner.settle(layout, m);
            let t = pair(a, b, k, d, al)[side];
            if d <= cap(a, b) && cuts.fits(&t) {
                cuts.insert(&t);
                kept.push(TransitionCandidate { bridge: true, ..t });
                placed += 1;
            }
        }
        added += placed;
        // What could not be placed (too costly in f64, or its cuts now clash) is dropped.
        let mut drop = chosen.clone();
        drop.sort_unstable();
        for i in drop.into_iter().rev() {
            candidates.remove(i);
        }
    }
    added
}

/// Joins the clips of a small clip set that the capped bridges left out whole (no frame in the
/// main component: on a game pack of idle, walk and run at 24 fps, the idle and the run, which
/// a cap of 32 times the threshold joins and the default 16 does not) by [`add_bridges`] from the
/// `minima` (any cost, best first) that leave or enter one of them; returns how many were
/// added. A game's pack is a handful of clips, each one there to be played: a rougher
/// transition into its idle is better than an idle never reached (issue 27).
pub(super) fn join_lost_clips(build: &mut Bridging<'_, '_>, minima: &[LocalMinimum]) -> usize {
    let starts = build.starts;
    let comps = Components::new(starts, build.cuts, build.kept);
    let lost: Vec<bool> = starts
        .windows(2)
        .map(|w| (w[0]..w[1]).all(|f| comps.of_frame[f] != comps.main))
        .collect();
    if !lost.contains(&true) {
        return 0;
    }
    let touches = |f: u32| lost[super::clip_of(starts, f as usize)];
    let near: Vec<LocalMinimum> = minima
        .iter()
        .filter(|m| touches(m.a) || touches(m.b))
        .copied()
        .collect();
    add_bridges(build, &near, &|_, _| f64::INFINITY)
}

/// The closing bridges one round adds: from the cheapest (`first`), every closing candidate up
/// to `limit` whose two components no cheaper one of the batch touches. Closing stays closing
/// as the graph grows (reachability only grows), so a batch needs one rebuild of the
/// components instead of one per bridge; keeping the components apart keeps a batch from
/// adding two bridges where one does.
fn closing_batch(
    candidates: &[Candidate],
    comps: &Components,
    first: usize,
    limit: f64,
) -> Vec<usize> {
    let mut used: Vec<u32> = Vec::new();
    let mut batch = Vec::new();
    for (i, c) in candidates.iter().enumerate().skip(first) {
        if c.d > limit || batch.len() >= MAX_BATCH {
            break;
        }
        let (a, b) = (comps.of_frame[c.leaves()], comps.of_frame[c.enters()]);
        let fresh = |x: u32| x == comps.main || !used.contains(&x);
        if comps.closes(c) && fresh(a) && fresh(b) {
            used.extend([a, b].into_iter().filter(|&x| x != comps.main));
            batch.push(i);
        }
    }
    batch
}

/// The most closing bridges one round adds.
const MAX_BATCH: usize = 64;
