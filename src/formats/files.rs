//! Reading motion files from disk, with the file name in every error.

use super::{Amc, AmcOptions, Bvh, ParseError, parse_amc, parse_asf, parse_bvh};
use crate::formats::Asf;
use std::path::{Path, PathBuf};

/// An error reading a motion file: the file could not be read, or what it holds is malformed.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{}:0: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file was read but does not parse (the error names file and line).
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// No skeleton could be chosen for a clip or folder.
    #[error("{}:0: {cause}", path.display())]
    NoSkeleton {
        /// The clip or folder.
        path: PathBuf,
        /// Why.
        cause: String,
    },
    /// BVH files that do not make one database (another hierarchy, a joint that moves where
    /// only the root may, no unit to guess).
    #[error("{}:0: {cause}", path.display())]
    BvhDatabase {
        /// The first file at fault (the folder when no one file is).
        path: PathBuf,
        /// Why.
        cause: String,
    },
    /// A subject's skeleton in a database of several subjects is not the same rig as the one
    /// the clips are played on (other bone names, parents or dofs).
    #[error("{}:0: {cause}", path.display())]
    OtherRig {
        /// The subject's skeleton file.
        path: PathBuf,
        /// The first difference.
        cause: String,
    },
    /// A glTF file gives no motion (no skin, no animation, broken accessors; the error names
    /// the file).
    #[error(transparent)]
    Gltf(#[from] super::gltf::GltfError),
    /// A folder yields no clip: it has no `.amc` files, or none of them reads.
    #[error("{}:0: {cause}", path.display())]
    NoClips {
        /// The folder.
        path: PathBuf,
        /// Why (the first clip's error when there were clips).
        cause: String,
    },
}

fn read(path: &Path) -> Result<Vec<u8>, ReadError> {
    std::fs::read(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads and parses an `.asf` file.
pub fn read_asf(path: impl AsRef<Path>) -> Result<Asf, ReadError> {
    let path = path.as_ref();
    parse_asf(&read(path)?).map_err(|e| e.with_file(path).into())
}

/// Reads and parses a `.bvh` file.
pub fn read_bvh(path: impl AsRef<Path>) -> Result<Bvh, ReadError> {
    let path = path.as_ref();
    parse_bvh(&read(path)?).map_err(|e| e.with_file(path).into())
}

/// Reads and parses an `.amc` file against `skeleton`; the clip is named after the file stem.
pub fn read_amc(path: impl AsRef<Path>, skeleton: &Asf, fps: f64) -> Result<Amc, ReadError> {
    let path = path.as_ref();
    let options = AmcOptions {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        fps,
    };
    parse_amc(&read(path)?, skeleton, &options).map_err(|e| e.with_file(path).into())
}

/// The skeleton file a clip uses by default: the CMU naming rule, `DIR/16_01.amc` →
/// `DIR/16.asf` (the stem up to its first `_`; the whole stem when it has none).
pub(crate) fn default_skeleton_name(clip_file_name: &str) -> String {
    let stem = clip_file_name
        .rsplit_once('.')
        .map_or(clip_file_name, |(s, _)| s);
    let prefix = stem.split_once('_').map_or(stem, |(p, _)| p);
    format!("{prefix}.asf")
}

/// Finds the skeleton for a clip file: the one the CMU naming rule gives beside it (`16_01.amc`
/// → `16.asf`) when that exists, else the only `.asf` in its folder.
pub fn find_skeleton_for(clip: &Path) -> Result<PathBuf, ReadError> {
    let dir = clip.parent().unwrap_or(Path::new("."));
    let name = clip
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let candidate = dir.join(default_skeleton_name(&name));
    if candidate.is_file() {
        return Ok(candidate);
    }
    single_asf_in(dir).map_err(|cause| ReadError::NoSkeleton {
        path: clip.to_path_buf(),
        cause: format!("no {} beside the clip, and {cause}", candidate.display()),
    })
}

/// The single `.asf` file in `dir` ([`ReadError::NoSkeleton`] for the folder when there is
/// none or more than one).
pub fn only_asf_in(dir: &Path) -> Result<PathBuf, ReadError> {
    single_asf_in(dir).map_err(|cause| ReadError::NoSkeleton {
        path: dir.to_path_buf(),
        cause,
    })
}

/// The single `.asf` file in `dir`, or why there is none.
fn single_asf_in(dir: &Path) -> Result<PathBuf, String> {
    let mut found = files_with_extension(dir, "asf").map_err(|e| e.to_string())?;
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(format!("{} has no .asf file", dir.display())),
        n => Err(format!("{} has {n} .asf files", dir.display())),
    }
}

/// The files in `dir` whose extension is `ext` (case-insensitive), sorted by name.
pub fn files_with_extension(dir: &Path, ext: &str) -> std::io::Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.extension()
                    .is_some_and(|e| e.to_string_lossy().eq_ignore_ascii_case(ext))
        })
        .collect();
    out.sort();
    Ok(out)
}
