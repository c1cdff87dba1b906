//! Motion graphs (Kovar, Gleicher & Pighin, *Motion Graphs*, SIGGRAPH 2002) for Bevy.
//!
//! Give it an unlabelled motion-capture database (Acclaim `.asf` and `.amc` files as in the CMU
//! database, BVH files, or a game character's glTF clips): it builds a graph whose edges are
//! good transitions between clips, then drives any number of characters through that graph,
//! continuous and steerable.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_motion_graph::prelude::*;
//!
//! fn setup(mut commands: Commands) {
//!     // A folder under `assets/` with one .asf and its .amc clips; the graph builds off the
//!     // main thread, then the characters naming it start walking.
//!     commands.spawn(MotionDatabase::new("walks", "mocap/sample"));
//!     for i in 0..8 {
//!         commands.spawn((
//!             MotionCharacter::new("walks").with_seed(i),
//!             Transform::from_xyz(i as f32 * 2.0, 0.0, 0.0),
//!         ));
//!     }
//! }
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, MotionGraphPlugin::default()))
//!     .add_systems(Startup, setup)
//!     .run();
//! ```
//!
//! Steer characters with a player's stick ([`plugin::MovementInput`]), [`plugin::SteerTarget`],
//! [`plugin::SteerHeading`] and [`plugin::FollowPath`]; hear about them through
//! [`plugin::TransitionTaken`] and [`plugin::CharacterArrived`].
//!
//! The stages, each usable without Bevy: [`skeleton`] and [`clip`] (the core: skeletons, poses,
//! clips, forward kinematics), [`formats`] (ASF/AMC, BVH and glTF reading and writing, into and out
//! of the core), [`database`], [`graph`] (construction, cache), [`synthesis`] (playback, blending,
//! random walks, path following, motion matching, foot placement, foot-skate cleanup); then
//! [`plugin`], the Bevy side. Features: `cli` (the `mograph` binary), `heatmap`, `file_watcher`
//! (hot reload), `debug-gizmos`, `viewer` (the example scene), `animation-compare`.
#![warn(missing_docs)]

pub mod clip;
pub mod database;
pub mod formats;
pub mod graph;
pub mod ground;
pub mod mannequin;
pub mod motion;
pub mod plugin;
pub mod retarget;
pub mod sample;
pub mod skeleton;
pub mod stats;
pub mod surface;
pub mod synthesis;

pub use clip::Clip;

/// The README's and `docs/`'s code blocks, compiled as doc tests so they stay true.
#[cfg(doctest)]
mod documentation {
    #[doc = include_str!("../README.md")]
    struct Readme;
    #[doc = include_str!("../docs/formats.md")]
    struct Formats;
    #[doc = include_str!("../docs/graph.md")]
    struct Graph;
    #[doc = include_str!("../docs/synthesis.md")]
    struct Synthesis;
    #[doc = include_str!("../docs/retargeting.md")]
    struct Retargeting;
}
pub use skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};

/// The types most users need: the plugin and its components, messages and assets, the graph
/// parameters, and the plain-Rust core (skeletons, poses, clips, parsers).
pub mod prelude {
    pub use crate::clip::Clip;
    pub use crate::database::Database;
    pub use crate::formats::{
        Amc, ParseError, ParseErrorKind, parse_amc, parse_asf, write_amc, write_asf,
    };
    pub use crate::graph::{GraphMode, GraphParams, Metric, MotionGraph, Threshold};
    pub use crate::plugin::{
        ActionStarted, BuildError, CharacterArrived, CharacterMotion, CharacterPose, CharacterRig,
        ClipAsset, DesiredSpeed, FollowPath, GraphFailed, GraphReady, GraphStatus, Ground, Joint,
        MocapAssetPlugin, MotionCharacter, MotionDatabase, MotionGraphAsset, MotionGraphPlugin,
        MotionGraphSystems, MotionGraphs, MovementInput, NoFootLock, Paused, PlaybackConfig,
        RequestAction, RigUnbound, SkeletonAsset, SteerHeading, SteerTarget, TransformWrites,
        TransitionTaken,
    };
    #[cfg(feature = "debug-gizmos")]
    pub use crate::plugin::{MotionGraphDebugPlugin, MotionGraphGizmos};
    pub use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
    pub use crate::surface::{GroundPoint, GroundSurface};
    pub use crate::synthesis::FootLock;
}
