//! The runtime's resources: the ready graphs, and how characters play them.

use crate::database::Database;
use crate::graph::MotionGraph;
use crate::synthesis::matching::{MatchConfig, MatchFeatures, MatchIndex, MatchWeights};
use crate::synthesis::{BlendCurve, FootLock, PaceCache, PoseTable, TransitionStyle};
use bevy::prelude::*;
use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

/// A graph ready for characters: the database, the graph, and the decoded poses.
#[derive(Debug)]
pub struct ReadyGraph {
    /// The database's name.
    pub name: String,
    /// Increases each time the database's graph is rebuilt.
    pub generation: u64,
    /// Skeleton and clips.
    pub database: Database,
    /// The graph.
    pub graph: MotionGraph,
    /// Every frame decoded.
    pub table: PoseTable,
    /// Clips that could not be loaded, with the loader's message.
    pub skipped: Vec<String>,
    /// Seconds the build took.
    pub build_seconds: f64,
    /// The motion-matching index, made with the graph (with [`PlaybackConfig::matching`]'s
    /// weights), or when first asked for if the graph was made elsewhere.
    pub(crate) matching: OnceLock<MatchIndex>,
    /// The cost-to-go tables of the target speeds asked so far, shared by its characters.
    pub(crate) paces: Arc<PaceCache>,
}

impl ReadyGraph {
    /// The motion-matching index over this graph's frames ([`crate::synthesis::matching`]).
    /// The plugin makes it in the graph's build task, its features weighted by
    /// [`PlaybackConfig::matching`]'s weights, so `weights` is not read then; a `ReadyGraph`
    /// made without it computes it on first use with `weights` (later calls get the same
    /// index): at 100,000 frames 0.3 s on one core here (features 0.12 s, tree 0.2 s), too
    /// long for a frame.
    pub(crate) fn match_index(&self, weights: MatchWeights) -> &MatchIndex {
        self.matching.get_or_init(|| {
            MatchIndex::new(
                MatchFeatures::new(&self.database.skeleton, &self.table, weights),
                &self.graph,
                &self.table,
            )
        })
    }
}

/// How characters play (from [`super::MotionGraphPlugin`]); `curve` and `blend` are read when
/// a character is bound, `transform_writes` every frame.
#[derive(Resource, Reflect, Debug, Clone, Copy, Default)]
#[reflect(Resource)]
pub struct PlaybackConfig {
    /// Blend weight shape.
    #[reflect(ignore)]
    pub curve: BlendCurve,
    /// Blend length in frames (the graph's window when `None`).
    pub blend: Option<usize>,
    /// How pose writes reach the `GlobalTransform`s.
    pub transform_writes: TransformWrites,
    /// How the graph's transitions play.
    #[reflect(ignore)]
    pub transitions: TransitionStyle,
    /// Motion matching for characters with a [`super::MovementInput`]; its orientation
    /// adjustment ([`MatchConfig::adjust_rate`]) also turns characters following a
    /// `FollowPath`, a `SteerTarget` or a `SteerHeading` toward it.
    #[reflect(ignore)]
    pub matching: MatchConfig,
    /// How planted feet are held and put on the ground (on by default; off for one character
    /// with [`super::NoFootLock`]).
    #[reflect(ignore)]
    pub feet: FootLock,
}

/// How the runtime's pose writes reach the joints' and characters' `GlobalTransform`s.
#[derive(Reflect, Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum TransformWrites {
    /// The runtime writes the joints' `Transform`s without change ticks and writes the
    /// `GlobalTransform`s of the character entity, its joints and whatever hangs under them
    /// itself, from the pose it has just computed: every joint moves every frame, so Bevy's
    /// `propagate_parent_transforms` would otherwise redo that work per joint, through an
    /// entity lookup each. The result is Bevy's. The character entity's own `Transform` (root
    /// motion) is written with its change tick: `Changed<Transform>` on a character fires every
    /// frame it moves; on its joints it does not (`Changed<GlobalTransform>` does).
    #[default]
    Direct,
    /// Plain `Transform` writes with change ticks, and Bevy's propagation for everything. Use it
    /// when your systems filter joint entities by `Changed<Transform>`.
    Propagate,
}

/// Every ready graph, by database name.
#[derive(Resource, Reflect, Debug, Default)]
#[reflect(Resource)]
pub struct MotionGraphs {
    #[reflect(ignore)]
    pub(crate) graphs: HashMap<String, Arc<ReadyGraph>>,
}

impl MotionGraphs {
    /// The graph of database `name`, once ready.
    pub fn get(&self, name: &str) -> Option<&Arc<ReadyGraph>> {
        self.graphs.get(name)
    }

    /// Names of the ready graphs.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.graphs.keys().map(String::as_str)
    }
}
