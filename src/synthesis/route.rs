//! The quickest way through the graph to a kind of motion: Dijkstra over nodes, each weighing
//! the frames it plays, to the nearest node that holds what was asked for (a jump). What the
//! controller follows for a one-off action request.

use crate::graph::MotionGraph;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The first edge out of `from` on the shortest walk (in frames played) to a node for which
/// `wanted` holds, and that walk's length in frames; `None` when no such node can be reached.
/// `from` itself is not a goal: it is the node being played.
pub(crate) fn route_to(
    graph: &MotionGraph,
    from: usize,
    wanted: impl Fn(usize) -> bool,
) -> Option<(usize, usize)> {
    let n = graph.nodes.len();
    let mut dist = vec![usize::MAX; n];
    // The first edge of the best walk to each node.
    let mut first = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    let base = graph.edge_start[from] as usize;
    for (i, e) in graph.out_edges(from).iter().enumerate() {
        let to = e.to as usize;
        if dist[to] > 0 {
            dist[to] = 0;
            first[to] = base + i;
            heap.push(Reverse((0usize, to)));
        }
    }
    while let Some(Reverse((d, node))) = heap.pop() {
        if d > dist[node] {
            continue;
        }
        if wanted(node) {
            return Some((first[node], d));
        }
        let len = graph.nodes[node].len();
        for e in graph.out_edges(node) {
            let to = e.to as usize;
            let nd = d + len;
            if nd < dist[to] {
                dist[to] = nd;
                first[to] = first[node];
                heap.push(Reverse((nd, to)));
            }
        }
    }
    None
}
