//! A transition the build has found but not yet placed: what the transition-point search and
//! the segment graph produce, what the cut spacing accepts or drops, and what becomes an edge.

use crate::ground::Alignment;

/// A transition between global frames: the blend starts at `source` and ends at `target`.
#[derive(Debug, Clone, Copy)]
pub(super) struct TransitionCandidate {
    pub(super) source: usize,
    pub(super) target: usize,
    pub(super) cost: f64,
    pub(super) alignment: Alignment,
    pub(super) shift: i32,
    /// Added above the threshold to join parts of the graph (see `bridges.rs`).
    pub(super) bridge: bool,
}

/// The two transitions of a window pair `(a, b)`: `a → b+k−1` and `b → a+k−1`.
pub(super) fn pair(
    a: usize,
    b: usize,
    k: usize,
    cost: f64,
    alignment: Alignment,
) -> [TransitionCandidate; 2] {
    [
        TransitionCandidate {
            source: a,
            target: b + k - 1,
            cost,
            alignment,
            shift: 0,
            bridge: false,
        },
        TransitionCandidate {
            source: b,
            target: a + k - 1,
            cost,
            alignment: alignment.inverse(),
            shift: 0,
            bridge: false,
        },
    ]
}
