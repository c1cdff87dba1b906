//! The Bevy glue: assets and loaders for Acclaim files.
//!
//! Everything below `formats`, `skeleton` and `clip` is plain Rust; this module only turns bytes
//! from Bevy's asset sources into those values and maps their errors.

mod loaders;

pub use loaders::{
    ClipAsset, ClipLoader, ClipLoaderError, ClipLoaderSettings, MotionGraphAsset,
    MotionGraphLoader, MotionGraphLoaderError, SkeletonAsset, SkeletonLoader, SkeletonLoaderError,
};

use bevy::app::{App, Plugin};
use bevy::asset::AssetApp;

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
