//! Why a glTF file gave no motion.

/// Why a glTF file gave no motion: what is wrong, in one line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct GltfError(pub(super) String);

impl GltfError {
    /// An error saying `why`.
    pub(crate) fn new(why: String) -> Self {
        Self(why)
    }
}
