//! Exact windowed distances between frames of a database, for inspection and tests.

use super::features::Features;
use super::layout::WindowLayout;
use super::metric::Metric;
use super::{FrameRef, GraphParams};
use crate::database::Database;
use crate::ground::Alignment;

/// The windowed distance of a database under some parameters, evaluated exactly (f64) on
/// demand: what the graph builder's fast path approximates and then refines.
///
/// Frames are numbered globally, clip after clip ([`DistanceField::global`]).
pub struct DistanceField {
    features: Features,
    layout: WindowLayout,
    metric: Metric,
    starts: Vec<usize>,
}

impl DistanceField {
    /// Computes poses, forward kinematics and the metric's per-frame features.
    pub fn new(db: &Database, params: &GraphParams) -> Self {
        let (features, layout) = Features::for_params(db, params);
        let starts = db.clip_starts();
        Self {
            features,
            layout,
            metric: params.metric,
            starts,
        }
    }

    /// The global index of a clip frame.
    pub fn global(&self, f: FrameRef) -> usize {
        self.starts[f.clip as usize] + f.frame as usize
    }

    /// Whether the windows starting at `a` and `b` are compared by the builder (both inside
    /// their clips, and not closer than the minimum gap within one clip).
    pub fn comparable(&self, a: usize, b: usize) -> bool {
        self.layout.comparable(a.min(b), a.max(b))
    }

    /// The distance between the windows starting at global frames `a` and `b`, and the
    /// alignment that carries window `b` onto window `a`.
    ///
    /// # Panics
    /// When either window runs past the end of the database.
    pub fn distance(&self, a: usize, b: usize) -> (f64, Alignment) {
        self.features.exact(self.metric, a, b)
    }
}
