//! A database of glTF files: a game character's clips, in one file or in several (a pack with
//! one file per clip). The first file's skin plays everything, as the first folder's skeleton
//! does for Acclaim subjects; every other file must have the same joints under the same
//! parents, and is sampled at the first file's rate.

use super::Database;
use crate::formats::ReadError;
use crate::formats::gltf::{GltfError, GltfMotion, GltfOptions, read_gltf};
use std::path::{Path, PathBuf};

/// Whether `path` names a glTF file (`.glb` or `.gltf`).
pub fn is_gltf_file(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// The glTF files `sources` name: each a file, or a folder whose `.glb` and `.gltf` files are
/// taken in file-name order; `None` when a source is neither (a folder with Acclaim or BVH
/// files, which are its motion, or with nothing glTF).
pub fn gltf_sources(sources: &[PathBuf]) -> Option<Vec<PathBuf>> {
    let mut files = Vec::new();
    for s in sources {
        if s.is_file() && is_gltf_file(s) {
            files.push(s.clone());
        } else if s.is_dir() {
            let entries: Vec<PathBuf> = std::fs::read_dir(s)
                .ok()?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect();
            let capture = |p: &PathBuf| {
                p.extension().is_some_and(|e| {
                    ["asf", "amc", "bvh"]
                        .iter()
                        .any(|x| e.eq_ignore_ascii_case(x))
                })
            };
            let mut found: Vec<PathBuf> = entries
                .iter()
                .filter(|p| is_gltf_file(p))
                .cloned()
                .collect();
            if found.is_empty() || entries.iter().any(capture) {
                return None;
            }
            found.sort();
            files.extend(found);
        } else {
            return None;
        }
    }
    (!files.is_empty()).then_some(files)
}

impl Database {
    /// The skin of the first of `files` (`.glb` or `.gltf`) and every animation of every file,
    /// one clip each, in file order and then the file's order, sampled at the first file's
    /// rate ([`read_gltf`]); no Acclaim skeleton is kept. A clip whose name an earlier file
    /// took is called `NAME (FILE STEM)`.
    pub fn load_gltf(files: &[PathBuf], options: &GltfOptions) -> Result<Self, ReadError> {
        let first = files.first().ok_or_else(|| ReadError::NoClips {
            path: PathBuf::new(),
            cause: "no glTF file given".into(),
        })?;
        let GltfMotion {
            skeleton,
            mut clips,
            fps,
            ..
        } = read_gltf(first, options)?;
        let same_rate = GltfOptions {
            fps: Some(fps),
            ..options.clone()
        };
        for file in &files[1..] {
            let more = read_gltf(file, &same_rate)?;
            if let Some(why) = more.skeleton.hierarchy_difference(&skeleton) {
                return Err(GltfError::new(format!(
                    "{}: its skin is not {}'s ({why})",
                    file.display(),
                    first.display()
                ))
                .into());
            }
            let stem = file
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
            for mut clip in more.clips {
                if clips.iter().any(|c| c.name == clip.name) {
                    clip.name = format!("{} ({stem})", clip.name);
                }
                clips.push(clip);
            }
        }
        Self::new(skeleton, clips).map_err(|e| ReadError::NoClips {
            path: first.clone(),
            cause: e.to_string(),
        })
    }
}
