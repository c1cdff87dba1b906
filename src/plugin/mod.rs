//! The Bevy glue: assets and loaders for Acclaim files ([`MocapAssetPlugin`]), and the runtime
//! that builds graphs and drives characters ([`MotionGraphPlugin`]).
//!
//! Everything outside this module is plain Rust; this module turns bytes from Bevy's asset
//! sources into those values, runs builds on Bevy's task pools, and writes `Transform`s.

mod bind;
mod components;
#[cfg(feature = "debug-gizmos")]
mod debug;
mod error;
mod feet;
mod folder;
mod joint_out;
mod load;
mod loaders;
mod motion;
mod playback;
mod resources;
mod resume;
mod rig;
mod rig_legs;
mod rig_spawn;
mod write;

pub use components::{
    ActionStarted, CharacterArrived, DesiredSpeed, FollowPath, GraphFailed, GraphReady,
    GraphStatus, Joint, MotionCharacter, MotionDatabase, MovementInput, Paused, RequestAction,
    SteerHeading, SteerTarget, TransitionTaken,
};
#[cfg(feature = "debug-gizmos")]
pub use debug::{MotionGraphDebugPlugin, MotionGraphGizmos};
pub use error::BuildError;
pub use feet::{Ground, NoFootLock};
pub use motion::{CharacterMotion, CharacterPose};
pub use resources::{MotionGraphs, PlaybackConfig, ReadyGraph, TransformWrites};
pub use rig::{CharacterRig, RigUnbound};
pub use rig_spawn::spawn_skeleton_rig;

pub use loaders::{
    BvhAsset, BvhLoader, BvhLoaderSettings, ClipAsset, ClipLoader, ClipLoaderSettings,
    GltfMotionAsset, GltfMotionLoader, MocapLoadError, MotionGraphAsset, MotionGraphLoader,
    SkeletonAsset, SkeletonLoader,
};

use crate::synthesis::matching::MatchConfig;
use crate::synthesis::{BlendCurve, FootLock, TransitionStyle};
use bevy::app::{App, Plugin, PostUpdate, Update};
use bevy::asset::AssetApp;
use bevy::ecs::hierarchy::ChildOf;
use bevy::ecs::lifecycle::{Discard, Insert};
use bevy::ecs::schedule::{IntoScheduleConfigs, SystemSet};
use bevy::transform::TransformSystems;
use bevy::transform::systems::{mark_dirty_trees, propagate_parent_transforms};

/// Registers the [`SkeletonAsset`], [`ClipAsset`], [`BvhAsset`], [`MotionGraphAsset`] and
/// [`GltfMotionAsset`] asset types and their loaders ([`SkeletonLoader`] for `.asf`,
/// [`ClipLoader`] for `.amc`, [`BvhLoader`] for `.bvh`, [`MotionGraphLoader`] for prebuilt
/// `.mgraph` graphs, [`GltfMotionLoader`] for a `.glb`/`.gltf` asked for by type).
///
/// Needs Bevy's `AssetPlugin`. It adds no systems. Loading a `.amc` file also loads its
/// skeleton (a load dependency), so `LoadedWithDependencies` on a clip means both are ready;
/// loading a folder (`AssetServer::load_folder`) loads every skeleton and clip in it.
#[derive(Debug, Default, Clone)]
pub struct MocapAssetPlugin;

impl Plugin for MocapAssetPlugin {
    fn build(&self, app: &mut App) {
        // The loaders need nothing from other plugins, so they are registered here, not in
        // `finish`: an app stepped with `App::update` alone (a test, a headless tool), which
        // never runs `finish`, loads its databases too.
        app.init_asset::<SkeletonAsset>()
            .init_asset::<ClipAsset>()
            .init_asset::<MotionGraphAsset>()
            .init_asset::<BvhAsset>()
            .init_asset::<GltfMotionAsset>()
            .register_asset_loader(SkeletonLoader)
            .register_asset_loader(ClipLoader)
            .register_asset_loader(MotionGraphLoader)
            .register_asset_loader(BvhLoader)
            .register_asset_loader(GltfMotionLoader);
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
    /// `PostUpdate`: adds the frame time × [`MotionCharacter::playback_rate`] × the capture
    /// rate to the mocap frames each character has yet to play (any game frame rate: poses
    /// are interpolated between mocap frames).
    Clock,
    /// `PostUpdate`: applies [`MovementInput`] (with motion matching), [`SteerTarget`],
    /// [`SteerHeading`], [`FollowPath`], [`DesiredSpeed`] and [`RequestAction`]; plays the pending frames, choosing the next edge
    /// at each node's end (random walk, path following, steering, pace, actions); writes
    /// [`TransitionTaken`], [`CharacterArrived`] and [`ActionStarted`].
    Play,
    /// `PostUpdate`: samples each pose ([`CharacterPose`]), blending inside a transition's
    /// window (ease-in/out SLERP), into joint-local transforms and root motion.
    Sample,
    /// `PostUpdate`, before `TransformSystems::Propagate`: writes the joint entities'
    /// `Transform`s and moves each character entity with its root; with
    /// [`TransformWrites::Direct`] (the default) it also writes the `GlobalTransform`s of the
    /// character entity, its joints and what hangs under them (Bevy's propagation then skips
    /// them; the result is the same).
    Write,
}

/// Motion graphs in a Bevy app: add it, spawn a [`MotionDatabase`] entity naming an asset
/// folder, then spawn entities with [`MotionCharacter`] naming that database.
///
/// It adds [`MocapAssetPlugin`] (the `.asf`, `.amc`, `.bvh` and `.mgraph` loaders) unless
/// present, the [`MotionGraphs`] and [`PlaybackConfig`] resources, the messages [`GraphReady`],
/// [`GraphFailed`], [`TransitionTaken`], [`CharacterArrived`] and [`ActionStarted`], two
/// observers of `ChildOf`
/// (props attached to joints), and these systems (needs `AssetPlugin`, `TransformPlugin` and a
/// `Time` source such as `MinimalPlugins`):
///
/// | set ([`MotionGraphSystems`]) | schedule | systems |
/// |---|---|---|
/// | `Load` | `Update` | `watch_files`, then `drive_databases` |
/// | `Bind` | `PostUpdate` | `bind_characters` |
/// | `Clock` | `PostUpdate` | `accumulate_time` |
/// | `Play` | `PostUpdate` | `play` |
/// | `Sample` | `PostUpdate` | `sample` |
/// | `Write` | `PostUpdate`, before `TransformSystems::Propagate` | `write_bodies`, `write_joints`, `write_attachments` |
/// | (in `TransformSystems::Propagate`) | `PostUpdate`, after Bevy's `mark_dirty_trees`, before `propagate_parent_transforms` | `keep_direct_trees_clean` |
///
/// The `PostUpdate` sets run in that order, so game code that sets control components in
/// `Update` takes effect the same frame. `Bind` also spawns the rigs of
/// [`CharacterRig::skeleton`] characters (`spawn_asset_rigs`) and binds [`CharacterRig`]
/// characters to their own hierarchy (a glTF scene), or marks them [`RigUnbound`].
/// A character's `Transform` is written with its change tick (`Changed<Transform>` sees it
/// move); `keep_direct_trees_clean` keeps Bevy from propagating the joints the runtime
/// has already written (see [`TransformWrites`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct MotionGraphPlugin {
    /// Blend weight shape for every character.
    pub curve: BlendCurve,
    /// Blend length in frames (the graph's window when `None`).
    pub blend: Option<usize>,
    /// How pose writes reach the `GlobalTransform`s ([`TransformWrites::Direct`] by default;
    /// [`TransformWrites::Propagate`] when your systems filter joint entities by
    /// `Changed<Transform>`).
    pub transform_writes: TransformWrites,
    /// How the graph's transitions play (blend by default, or inertialization).
    pub transitions: TransitionStyle,
    /// Motion matching for [`MovementInput`] characters.
    pub matching: MatchConfig,
    /// Foot locking and ground following ([`Ground`]) for every character (on by default;
    /// [`NoFootLock`] turns locking off for one).
    pub feet: FootLock,
}

impl Plugin for MotionGraphPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<MocapAssetPlugin>() {
            app.add_plugins(MocapAssetPlugin);
        }
        app.register_type::<MotionDatabase>()
            .register_type::<GraphStatus>()
            .register_type::<MotionCharacter>()
            .register_type::<CharacterRig>()
            .register_type::<RigUnbound>()
            .register_type::<SteerTarget>()
            .register_type::<SteerHeading>()
            .register_type::<FollowPath>()
            .register_type::<DesiredSpeed>()
            .register_type::<MovementInput>()
            .register_type::<RequestAction>()
            .register_type::<Paused>()
            .register_type::<NoFootLock>()
            .register_type::<Joint>()
            .register_type::<MotionGraphs>()
            .register_type::<PlaybackConfig>()
            .init_resource::<MotionGraphs>()
            .insert_resource(PlaybackConfig {
                curve: self.curve,
                blend: self.blend,
                transform_writes: self.transform_writes,
                transitions: self.transitions,
                matching: self.matching,
                feet: self.feet,
            })
            .add_message::<GraphReady>()
            .add_message::<GraphFailed>()
            .add_message::<TransitionTaken>()
            .add_message::<CharacterArrived>()
            .add_message::<ActionStarted>()
            .init_resource::<write::AttachmentsChanged>()
            .init_resource::<write::DirectlyMoved>()
            .add_observer(write::note_attachment::<Insert<ChildOf>>)
            .add_observer(write::note_attachment::<Discard<ChildOf>>)
            .add_systems(
                Update,
                (load::watch_files, load::drive_databases)
                    .chain()
                    .in_set(MotionGraphSystems::Load),
            )
            .configure_sets(
                PostUpdate,
                (
                    MotionGraphSystems::Bind,
                    MotionGraphSystems::Clock,
                    MotionGraphSystems::Play,
                    MotionGraphSystems::Sample,
                    MotionGraphSystems::Write,
                )
                    .chain()
                    .before(TransformSystems::Propagate),
            )
            .add_systems(
                PostUpdate,
                (
                    (rig_spawn::spawn_asset_rigs, bind::bind_characters)
                        .chain()
                        .in_set(MotionGraphSystems::Bind),
                    playback::accumulate_time.in_set(MotionGraphSystems::Clock),
                    playback::play.in_set(MotionGraphSystems::Play),
                    playback::sample.in_set(MotionGraphSystems::Sample),
                    (
                        write::write_bodies,
                        write::write_joints,
                        write::write_attachments,
                    )
                        .chain()
                        .in_set(MotionGraphSystems::Write),
                    write::keep_direct_trees_clean
                        .after(mark_dirty_trees)
                        .before(propagate_parent_transforms),
                ),
            );
    }
}
