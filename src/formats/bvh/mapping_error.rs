//! Why BVH files do not map onto one skeleton ([`super::BvhMapping`]).

/// Why BVH files do not make one skeleton, or a clip does not fit it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BvhMappingError {
    /// No file, or a file without frames.
    #[error("{0}")]
    Empty(String),
    /// A file's hierarchy is not the first file's.
    #[error("clip `{clip}` has another hierarchy than `{first}`: {difference}")]
    Hierarchy {
        /// The first file's clip name.
        first: String,
        /// The clip that differs.
        clip: String,
        /// The first difference found.
        difference: String,
    },
    /// A joint below the motion root whose position channels change.
    #[error(
        "joint `{0}` has position channels that change from frame to frame; only the moving root may translate"
    )]
    MovingJoint(String),
    /// Names a skeleton cannot hold (`root`, duplicates with the link names).
    #[error("the hierarchy does not make a skeleton: {0}")]
    Skeleton(#[from] crate::skeleton::InvalidSkeleton),
    /// A clip does not have this skeleton's channels.
    #[error("the clip has {clip} channels per frame, the skeleton {skeleton}")]
    Mismatch {
        /// The clip's width.
        clip: usize,
        /// The skeleton's.
        skeleton: usize,
    },
}
