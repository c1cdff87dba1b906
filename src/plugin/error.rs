//! Why a [`super::MotionDatabase`] produced no graph: carried by [`super::GraphFailed`] and
//! [`super::GraphStatus::Failed`], so game code can match on the cause.

use crate::database::{BvhDatabaseError, DatabaseError};
use crate::graph::GraphError;
use bevy::reflect::Reflect;

/// Why a database's graph could not be built.
///
/// Reflected as an opaque value: inspectors show its `Debug` form.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Reflect)]
#[reflect(opaque, Debug, PartialEq, Clone)]
pub enum BuildError {
    /// The asset folder could not be listed (missing, or not a folder of that asset source).
    #[error("{folder}: cannot list the folder: {reason}")]
    ListFolder {
        /// The database's folder.
        folder: String,
        /// What the asset source said.
        reason: String,
    },
    /// The folder holds no `.amc`, `.bvh` or `.glb`/`.gltf` clips.
    #[error("{folder}: no .amc, .bvh, .glb or .gltf clips in the folder")]
    NoClips {
        /// The database's folder.
        folder: String,
    },
    /// Every clip failed to load.
    #[error("{folder}: no clip loaded: {}", skipped.join("; "))]
    NoClipLoaded {
        /// The database's folder.
        folder: String,
        /// Each clip's loader message.
        skipped: Vec<String>,
    },
    /// The clips' skeleton did not load.
    #[error("{folder}: the clips' skeleton did not load")]
    SkeletonNotLoaded {
        /// The database's folder.
        folder: String,
    },
    /// The folder's BVH files do not make one database (another hierarchy, a moving joint,
    /// no unit known).
    #[error("{folder}: {source}")]
    Bvh {
        /// The database's folder.
        folder: String,
        /// Why.
        source: BvhDatabaseError,
    },
    /// The loaded clips do not make a database.
    #[error("{folder}: {source}")]
    Database {
        /// The database's folder.
        folder: String,
        /// Why.
        source: DatabaseError,
    },
    /// The graph build failed (parameters, or no transitions).
    #[error("{0}")]
    Graph(#[from] GraphError),
}
