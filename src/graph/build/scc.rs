//! Strongly connected components (Tarjan 1972), iteratively: a graph of long clips is a long
//! chain of continuation edges, and a recursive search (petgraph's `tarjan_scc`) overflows the
//! stack on it (500,000 generated frames: a 190,000-node graph aborted the build).

/// The strongly connected component of each of `nodes` nodes joined by `edges` (Tarjan's
/// algorithm, iterative; components numbered in the order they complete).
pub(super) fn strong_components(nodes: usize, edges: &[(u32, u32)]) -> Vec<u32> {
    let mut first = vec![0usize; nodes + 1];
    for &(from, _) in edges {
        first[from as usize + 1] += 1;
    }
    for i in 0..nodes {
        first[i + 1] += first[i];
    }
    let mut next = vec![0u32; edges.len()];
    let mut fill = first.clone();
    for &(from, to) in edges {
        next[fill[from as usize]] = to;
        fill[from as usize] += 1;
    }
    const NONE: u32 = u32::MAX;
    let mut index = vec![NONE; nodes];
    let mut low = vec![0u32; nodes];
    let mut comp = vec![NONE; nodes];
    let mut stack: Vec<u32> = Vec::new();
    // (node, next edge to look at)
    let mut calls: Vec<(u32, usize)> = Vec::new();
    let (mut counter, mut comps) = (0u32, 0u32);
    for root in 0..nodes as u32 {
        if index[root as usize] != NONE {
            continue;
        }
        calls.push((root, first[root as usize]));
        index[root as usize] = counter;
        low[root as usize] = counter;
        counter += 1;
        stack.push(root);
        while let Some(&mut (v, ref mut e)) = calls.last_mut() {
            let vi = v as usize;
            if *e < first[vi + 1] {
                let w = next[*e] as usize;
                *e += 1;
                if index[w] == NONE {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w as u32);
                    calls.push((w as u32, first[w]));
                } else if comp[w] == NONE {
                    low[vi] = low[vi].min(index[w]);
                }
                continue;
            }
            calls.pop();
            if let Some(&(parent, _)) = calls.last() {
                low[parent as usize] = low[parent as usize].min(low[vi]);
            }
            if low[vi] == index[vi] {
                while let Some(w) = stack.pop() {
                    comp[w as usize] = comps;
                    if w == v {
                        break;
                    }
                }
                comps += 1;
            }
        }
    }
    comp
}

#[cfg(test)]
mod tests {
    use super::strong_components;

    /// A cycle of a million nodes (a long clip's chain of continuations closed by one
    /// transition) is one component, found without recursion; a tail hanging off it is not.
    #[test]
    fn a_million_node_cycle_is_one_component() {
        let n = 1_000_000u32;
        let mut edges: Vec<(u32, u32)> = (0..n - 1).map(|i| (i, i + 1)).collect();
        edges.push((n - 1, 0));
        edges.push((5, n));
        let comp = strong_components(n as usize + 1, &edges);
        assert!(comp[..n as usize].iter().all(|&c| c == comp[0]));
        assert_ne!(comp[n as usize], comp[0]);
    }
}
