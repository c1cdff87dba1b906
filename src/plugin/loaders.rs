//! Asset loaders for `.asf` (skeleton), `.amc` (clip), `.bvh` (BVH motion), `.mgraph`
//! (prebuilt graph) and, asked for by type, `.glb`/`.gltf` (a character's clips) files.

use crate::clip::Clip;
use crate::formats::Asf;
use crate::formats::gltf::{GltfMotion, GltfOptions, external_buffer_uris, parse_gltf_reading};
use crate::formats::{
    AmcOptions, Bvh, DEFAULT_FPS, ParseError, default_skeleton_name, parse_amc, parse_asf,
    parse_bvh,
};
use crate::graph::{CacheError, MotionGraph};
use bevy::asset::io::Reader;
use bevy::asset::{
    Asset, AssetLoader, AssetPath, Handle, LoadContext, LoadDirectError, ParseAssetPathError,
};
use bevy::reflect::TypePath;
use serde::{Deserialize, Serialize};
use std::ops::Deref;

/// A skeleton loaded from an `.asf` file (the file, which dereferences to its [`Skeleton`](crate::skeleton::Skeleton)).
#[derive(Asset, TypePath, Debug, Clone)]
pub struct SkeletonAsset(pub Asf);

impl Deref for SkeletonAsset {
    type Target = Asf;
    fn deref(&self) -> &Asf {
        &self.0
    }
}

/// A motion clip loaded from an `.amc` file, with a handle to the skeleton it was read against.
#[derive(Asset, TypePath, Debug, Clone)]
pub struct ClipAsset {
    /// The frames, as poses of the skeleton the file was read against.
    pub clip: Clip,
    /// The skeleton the channels belong to (a load dependency of the clip).
    #[dependency]
    pub skeleton: Handle<SkeletonAsset>,
    /// The skeleton's asset path.
    pub skeleton_path: AssetPath<'static>,
}

impl Deref for ClipAsset {
    type Target = Clip;
    fn deref(&self) -> &Clip {
        &self.clip
    }
}

/// Why a motion file did not load (an `.asf`, `.amc`, `.bvh` or `.mgraph` file, or a glTF
/// file's motion): the error of every loader here.
#[derive(Debug, thiserror::Error)]
pub enum MocapLoadError {
    /// The bytes could not be read.
    #[error("could not read the file: {0}")]
    Io(#[from] std::io::Error),
    /// The text is not a valid file of its format (`FILE:LINE: cause`).
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// A clip's skeleton path in its settings is not a valid asset path.
    #[error("invalid skeleton path in the clip settings: {0}")]
    SkeletonPath(#[from] ParseAssetPathError),
    /// A clip's skeleton could not be loaded.
    #[error("the clip's skeleton did not load: {0}")]
    Skeleton(#[from] Box<LoadDirectError>),
    /// Not a motion graph file, or one of another format version.
    #[error("{path}: {source}")]
    Graph {
        /// The asset path.
        path: String,
        /// What is wrong.
        source: CacheError,
    },
    /// A BVH file's settings give a scale that is not a positive number.
    #[error("{path}: scale must be a positive number of metres per unit, got {scale}")]
    Scale {
        /// The asset path.
        path: String,
        /// The scale given.
        scale: f64,
    },
    /// A glTF file gives no motion.
    #[error("{path}: {cause}")]
    Gltf {
        /// The asset path.
        path: String,
        /// Why.
        cause: String,
    },
}

/// Loads `.asf` files as [`SkeletonAsset`]s.
#[derive(Default, TypePath)]
pub struct SkeletonLoader;

impl AssetLoader for SkeletonLoader {
    type Asset = SkeletonAsset;
    type Settings = ();
    type Error = MocapLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<SkeletonAsset, MocapLoadError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let skeleton = parse_asf(&bytes).map_err(|e| e.with_file(load_context.path().path()))?;
        Ok(SkeletonAsset(skeleton))
    }

    fn extensions(&self) -> &[&str] {
        &["asf"]
    }
}

/// Settings of [`ClipLoader`], usable from a `.amc.meta` file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ClipLoaderSettings {
    /// The skeleton's asset path, relative to the clip's folder (or absolute, e.g.
    /// `"/mocap/16/16.asf"`). `None`: the CMU rule, `16_01.amc` → `16.asf` in the same folder.
    pub skeleton: Option<String>,
    /// Frames per second (AMC files do not say; CMU captures at 120).
    pub fps: f64,
}

impl Default for ClipLoaderSettings {
    fn default() -> Self {
        Self {
            skeleton: None,
            fps: DEFAULT_FPS,
        }
    }
}

/// Loads `.amc` files as [`ClipAsset`]s, loading their skeleton first.
#[derive(Default, TypePath)]
pub struct ClipLoader;

impl AssetLoader for ClipLoader {
    type Asset = ClipAsset;
    type Settings = ClipLoaderSettings;
    type Error = MocapLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &ClipLoaderSettings,
        load_context: &mut LoadContext<'_>,
    ) -> Result<ClipAsset, MocapLoadError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let own_path = load_context.path().clone();
        let file_name = own_path
            .path()
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let skeleton_ref = settings
            .skeleton
            .clone()
            .unwrap_or_else(|| default_skeleton_name(&file_name));
        let skeleton_path = own_path.resolve_embed_str(&skeleton_ref)?;
        let skeleton = load_context
            .load_builder()
            .load_value::<SkeletonAsset>(skeleton_path.clone())
            .await
            .map_err(Box::new)?;
        let handle = load_context.load::<SkeletonAsset>(skeleton_path.clone());
        let options = AmcOptions {
            name: own_path
                .path()
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            fps: settings.fps,
        };
        let skeleton = &skeleton.get().0;
        let clip = parse_amc(&bytes, skeleton, &options)
            .map_err(|e| e.with_file(own_path.path()))?
            .to_clip(skeleton);
        Ok(ClipAsset {
            clip,
            skeleton: handle,
            skeleton_path,
        })
    }

    fn extensions(&self) -> &[&str] {
        &["amc"]
    }
}

/// A prebuilt motion graph loaded from a `.mgraph` file (written by `mograph build --out` or
/// [`MotionGraph::save`]).
#[derive(Asset, TypePath, Debug, Clone)]
pub struct MotionGraphAsset(pub MotionGraph);

impl Deref for MotionGraphAsset {
    type Target = MotionGraph;
    fn deref(&self) -> &MotionGraph {
        &self.0
    }
}

/// Loads `.mgraph` files as [`MotionGraphAsset`]s.
#[derive(Default, TypePath)]
pub struct MotionGraphLoader;

impl AssetLoader for MotionGraphLoader {
    type Asset = MotionGraphAsset;
    type Settings = ();
    type Error = MocapLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<MotionGraphAsset, MocapLoadError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        MotionGraph::from_bytes(&bytes)
            .map(MotionGraphAsset)
            .map_err(|source| MocapLoadError::Graph {
                path: load_context.path().to_string(),
                source,
            })
    }

    fn extensions(&self) -> &[&str] {
        &["mgraph"]
    }
}

/// A BVH file: its hierarchy and frames, and the length unit it is read in.
#[derive(Asset, TypePath, Debug, Clone)]
pub struct BvhAsset {
    /// The parsed file (lengths in the file's units).
    pub bvh: Bvh,
    /// Metres per file unit: [`BvhLoaderSettings::scale`], else the unit guessed from the
    /// standing height ([`Bvh::guess_unit`]); `None` when neither is known.
    pub metres_per_unit: Option<f64>,
}

impl Deref for BvhAsset {
    type Target = Bvh;
    fn deref(&self) -> &Bvh {
        &self.bvh
    }
}

/// Settings of [`BvhLoader`], usable from a `.bvh.meta` file.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct BvhLoaderSettings {
    /// Metres per file unit (BVH states none); `None` to guess it from the standing height.
    pub scale: Option<f64>,
}

/// Loads `.bvh` files as [`BvhAsset`]s.
#[derive(Default, TypePath)]
pub struct BvhLoader;

impl AssetLoader for BvhLoader {
    type Asset = BvhAsset;
    type Settings = BvhLoaderSettings;
    type Error = MocapLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &BvhLoaderSettings,
        load_context: &mut LoadContext<'_>,
    ) -> Result<BvhAsset, MocapLoadError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let bvh = parse_bvh(&bytes).map_err(|e| e.with_file(load_context.path().path()))?;
        let metres_per_unit = match settings.scale {
            Some(scale) if scale.is_finite() && scale > 0.0 => Some(scale),
            Some(scale) => {
                return Err(MocapLoadError::Scale {
                    path: load_context.path().to_string(),
                    scale,
                });
            }
            None => {
                let guess = bvh.guess_unit();
                match guess {
                    Some(u) => bevy::log::info!(
                        "{}: lengths read as {} ({} m per unit, guessed from the standing height; set `scale` in its .meta to override)",
                        load_context.path(),
                        u.name,
                        u.metres
                    ),
                    None => bevy::log::warn!(
                        "{}: no length unit can be guessed (the first frame has no height); set `scale` in its .meta",
                        load_context.path()
                    ),
                }
                guess.map(|u| u.metres)
            }
        };
        Ok(BvhAsset {
            bvh,
            metres_per_unit,
        })
    }

    fn extensions(&self) -> &[&str] {
        &["bvh"]
    }
}

/// A glTF file's skin and animations as motion ([`crate::formats::gltf::read_gltf`]): a game
/// character's own clips, for a [`super::MotionDatabase`] of `.glb`/`.gltf` files.
#[derive(Asset, TypePath, Debug, Clone)]
pub struct GltfMotionAsset(pub GltfMotion);

/// Loads `.glb` and `.gltf` files as [`GltfMotionAsset`]s, external buffers through the
/// asset source; its settings are the reader's options ([`MotionDatabase::with_gltf_options`](super::MotionDatabase::with_gltf_options)). It claims no extension, so Bevy's own glTF loader keeps loading scenes
/// (`hero.glb#Scene0`): a load asking for a [`GltfMotionAsset`] by type comes here.
#[derive(Default, TypePath)]
pub struct GltfMotionLoader;

impl AssetLoader for GltfMotionLoader {
    type Asset = GltfMotionAsset;
    type Settings = GltfOptions;
    type Error = MocapLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &GltfOptions,
        load_context: &mut LoadContext<'_>,
    ) -> Result<GltfMotionAsset, MocapLoadError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let path = load_context.path().clone_owned();
        let fail = |cause: String| MocapLoadError::Gltf {
            path: path.to_string(),
            cause,
        };
        let mut external = std::collections::HashMap::new();
        for uri in external_buffer_uris(&bytes).map_err(|e| fail(e.to_string()))? {
            let at = path
                .resolve_embed_str(&uri)
                .map_err(|e| fail(format!("buffer `{uri}`: {e}")))?;
            let data = load_context
                .read_asset_bytes(at)
                .await
                .map_err(|e| e.to_string());
            external.insert(uri, data);
        }
        let mut read = |uri: &str| {
            external
                .get(uri)
                .cloned()
                .unwrap_or_else(|| Err(format!("buffer `{uri}` was not read")))
        };
        parse_gltf_reading(&bytes, &mut read, settings)
            .map(GltfMotionAsset)
            .map_err(|e| fail(e.to_string()))
    }

    fn extensions(&self) -> &[&str] {
        &[]
    }
}
