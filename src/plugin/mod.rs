//! The Bevy glue: assets and loaders for Acclaim files ([`MocapAssetPlugin`]), and the runtime
//! that builds graphs and drives characters ([`MotionGraphPlugin`]).
//!
//! Everything outside this module is plain Rust; this module turns bytes from Bevy's asset
//! sources into those values, runs builds on Bevy's task pools, and writes `Transform`s.

#[cfg(feature = "debug-gizmos")]
mod debug;
mod loaders;
mod runtime;

#[cfg(feature = "debug-gizmos")]
pub use debug::{MotionGraphDebugPlugin, RootTrail};
pub use runtime::{
    CharacterArrived, CharacterMotion, FollowPath, GraphFailed, GraphReady, GraphStatus, Joint,
    MotionCharacter, MotionDatabase, MotionGraphs, Paused, PlaybackConfig, ReadyGraph,
    SteerHeading, SteerTarget, TransitionTaken,
};

pub use loaders::{
    ClipAsset, ClipLoader, ClipLoaderError, ClipLoaderSettings, MotionGraphAsset,
    MotionGraphLoader, MotionGraphLoaderError, SkeletonAsset, SkeletonLoader, SkeletonLoaderError,
};

use crate::synthesis::BlendCurve;
use bevy::app::{App, Plugin, PostUpdate, Update};
use bevy::asset::AssetApp;
use bevy::ecs::lifecycle::{Discard, Insert};
use bevy::ecs::schedule::{IntoScheduleConfigs, SystemSet};
use bevy::transform::TransformSystems;

/// Registers the [`SkeletonAsset`], [`ClipAsset`] and [`MotionGraphAsset`] asset types and
/// their loaders ([`SkeletonLoader`] for `.asf`, [`ClipLoader`] for `.amc`,
/// [`MotionGraphLoader`] for prebuilt `.mgraph` graphs).
///
/// Needs Bevy's `AssetPlugin`. It adds no systems. Loading a `.amc` file also loads its
/// skeleton (a load dependency), so `LoadedWithDependencies` on a clip means both are ready;
/// loading a folder (`AssetServer::load_folder`) loads every skeleton and clip in it.
#[derive(Debug, Default, Clone)]
pub struct MocapAssetPlugin;

impl Plugin for MocapAssetPlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<SkeletonAsset>()
            .init_asset::<ClipAsset>()
            .init_asset::<MotionGraphAsset>()
            .preregister_asset_loader::<SkeletonLoader>(&["asf"])
            .preregister_asset_loader::<ClipLoader>(&["amc"])
            .preregister_asset_loader::<MotionGraphLoader>(&["mgraph"]);
    }

    fn finish(&self, app: &mut App) {
        app.register_asset_loader(SkeletonLoader)
            .register_asset_loader(ClipLoader)
            .register_asset_loader(MotionGraphLoader);
    }
}

/// The runtime's system sets, in the order they run.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MotionGraphSystems {
    /// `Update`: notices changed clip/skeleton files, loads database folders, starts graph
    /// builds on the `AsyncComputeTaskPool` and publishes finished graphs ([`GraphReady`],
    /// [`GraphFailed`], [`GraphStatus`]).
    Load,
    /// `PostUpdate`: binds new characters to their graph (spawning or finding one entity per
    /// joint) and rebinds characters whose graph was rebuilt.
    Bind,
    /// `PostUpdate`: each character's clock moves by the frame time × [`MotionCharacter::speed`]
    /// × the capture rate (any game frame rate: poses are interpolated between mocap frames).
    Advance,
    /// `PostUpdate`: applies [`SteerTarget`], [`SteerHeading`], [`FollowPath`]; plays the
    /// pending frames, choosing the next edge at each node's end (random walk, path following
    /// or steering); writes [`TransitionTaken`] and [`CharacterArrived`].
    Transition,
    /// `PostUpdate`: samples each pose, blending inside a transition's window (ease-in/out
    /// SLERP), into joint-local transforms and root motion.
    Blend,
    /// `PostUpdate`, before `TransformSystems::Propagate`: writes the joint entities'
    /// `Transform`s and moves each character entity with its root; unless
    /// [`MotionGraphPlugin::change_ticks`] is set, it also writes the `GlobalTransform`s of the
    /// character entity, its joints and what hangs under them (Bevy's propagation then skips
    /// them; the result is the same).
    ApplyPose,
}

/// Motion graphs in a Bevy app: add it, spawn a [`MotionDatabase`] entity naming an asset
/// folder, then spawn entities with [`MotionCharacter`] naming that database.
///
/// It adds [`MocapAssetPlugin`] (the `.asf`, `.amc` and `.mgraph` loaders) unless present, the
/// [`MotionGraphs`] and [`PlaybackConfig`] resources, the messages [`GraphReady`],
/// [`GraphFailed`], [`TransitionTaken`] and [`CharacterArrived`], and these systems (needs
/// `AssetPlugin`, `TransformPlugin` and a `Time` source such as `MinimalPlugins`):
///
/// | set ([`MotionGraphSystems`]) | schedule | systems |
/// |---|---|---|
/// | `Load` | `Update` | `watch_files`, then `drive_databases` |
/// | `Bind` | `PostUpdate` | `bind_characters` |
/// | `Advance` | `PostUpdate` | `advance` |
/// | `Transition` | `PostUpdate` | `transition` |
/// | `Blend` | `PostUpdate` | `blend` |
/// | `ApplyPose` | `PostUpdate`, before `TransformSystems::Propagate` | `apply_pose` |
///
/// The `PostUpdate` sets run in that order, so game code that sets control components in
/// `Update` takes effect the same frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct MotionGraphPlugin {
    /// Blend weight shape for every character.
    pub curve: BlendCurve,
    /// Blend length in frames (the graph's window when `None`).
    pub blend: Option<usize>,
    /// Whether the pose writes set Bevy's change ticks (`Changed<Transform>` on joint and
    /// character entities) and leave transform propagation to Bevy. Off by default: every
    /// joint moves every frame, so the runtime writes the `GlobalTransform`s of a character's
    /// entities (joints, character entity, what hangs under them) itself, from the pose it has
    /// just computed, which is the same result for less work (see the README's benchmark).
    /// Turn it on when your systems filter these entities by `Changed<Transform>`.
    pub change_ticks: bool,
}

impl Plugin for MotionGraphPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<MocapAssetPlugin>() {
            app.add_plugins(MocapAssetPlugin);
        }
        app.init_resource::<MotionGraphs>()
            .insert_resource(PlaybackConfig {
                curve: self.curve,
                blend: self.blend,
                change_ticks: self.change_ticks,
            })
            .add_message::<GraphReady>()
            .add_message::<GraphFailed>()
            .add_message::<TransitionTaken>()
            .add_message::<CharacterArrived>()
            .init_resource::<runtime::AttachmentsChanged>()
            .add_observer(runtime::note_attachment::<Insert>)
            .add_observer(runtime::note_attachment::<Discard>)
            .add_systems(
                Update,
                (runtime::watch_files, runtime::drive_databases)
                    .chain()
                    .in_set(MotionGraphSystems::Load),
            )
            .configure_sets(
                PostUpdate,
                (
                    MotionGraphSystems::Bind,
                    MotionGraphSystems::Advance,
                    MotionGraphSystems::Transition,
                    MotionGraphSystems::Blend,
                    MotionGraphSystems::ApplyPose,
                )
                    .chain()
                    .before(TransformSystems::Propagate),
            )
            .add_systems(
                PostUpdate,
                (
                    runtime::bind_characters.in_set(MotionGraphSystems::Bind),
                    runtime::advance.in_set(MotionGraphSystems::Advance),
                    runtime::transition.in_set(MotionGraphSystems::Transition),
                    runtime::blend.in_set(MotionGraphSystems::Blend),
                    runtime::apply_pose.in_set(MotionGraphSystems::ApplyPose),
                ),
            );
    }
}
