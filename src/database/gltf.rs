//! A database of glTF files: a game character's clips, in one file or in several (a pack with
//! one file per clip). The first file's skin plays everything, as the first folder's skeleton
//! does for Acclaim subjects; every other file must have the same joints under the same
//! parents, and is sampled at the first file's rate.

use super::Database;
use crate::clip::Clip;
use crate::formats::ReadError;
use crate::formats::gltf::{GltfError, GltfMotion, GltfOptions, read_gltf};
use crate::skeleton::Skeleton;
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
        let name = first.display().to_string();
        for file in &files[1..] {
            let more = read_gltf(file, &same_rate)?;
            let path = file.display().to_string();
            join_clips(&mut clips, (&skeleton, fps), &name, &path, &more)
                .map_err(GltfError::new)?;
        }
        Self::new(skeleton, clips).map_err(|e| ReadError::NoClips {
            path: first.clone(),
            cause: e.to_string(),
        })
    }
}

/// Appends the clips of `more` (the file `path`) to `clips`, which play on the first file's
/// (`first`) skeleton at its rate (`played`): the rule `mograph` and the runtime share. A clip
/// whose name an earlier file took is called `NAME (FILE STEM)`. Why not, when `more`'s skin
/// has other joints or its clips another rate, in one line naming the file.
pub(crate) fn join_clips(
    clips: &mut Vec<Clip>,
    played: (&Skeleton, f64),
    first: &str,
    path: &str,
    more: &GltfMotion,
) -> Result<(), String> {
    let (skeleton, fps) = played;
    if let Some(why) = more.skeleton.hierarchy_difference(skeleton) {
        return Err(format!("{path}: its skin is not {first}'s ({why})"));
    }
    if more.fps != fps {
        return Err(format!(
            "{path}: sampled at {} fps, not {first}'s {fps}",
            more.fps
        ));
    }
    let stem = Path::new(path)
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    for clip in &more.clips {
        let mut clip = clip.clone();
        if clips.iter().any(|c| c.name == clip.name) {
            clip.name = format!("{} ({stem})", clip.name);
        }
        clips.push(clip);
    }
    Ok(())
}
