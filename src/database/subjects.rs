//! Databases of several subjects: clips captured on skeletons of one rig (the same bone names,
//! parents and dofs, as every CMU subject's) but other proportions and bone axes, played on one
//! skeleton. Each bone's rotation relative to its parent is carried over (so the limb turns the
//! same way in the world, whatever axes each file writes its angles in), and the root's translation
//! is scaled by the ratio of the two skeletons' leg lengths, so strides fit the target's legs.
//!
//! A folder may hold one skeleton for all its clips, or several: then each `.amc` goes with the
//! `.asf` whose name its own starts with, then `_` (CMU's `16_01.amc` → `16.asf`).

use super::Database;
use crate::clip::Clip;
use crate::formats::{Asf, ReadError, files_with_extension, read_amc, read_asf};
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use std::path::{Path, PathBuf};

impl Database {
    /// Every clip of every folder in `dirs`, played on one skeleton: `skeleton` when given,
    /// else the first folder's (its first `.asf` by name). Clips of other skeletons are carried
    /// onto it ([`carry_clip`]); a skeleton that is not the same rig is an error naming its
    /// file. Clips keep their file names, folder after folder.
    pub fn load_subjects(
        dirs: &[PathBuf],
        skeleton: Option<&Path>,
        fps: f64,
    ) -> Result<Self, ReadError> {
        let mut subjects: Vec<(PathBuf, Asf, Vec<PathBuf>)> = Vec::new();
        for dir in dirs {
            subjects.extend(subjects_in(dir, skeleton)?);
        }
        let (target_path, target) = match skeleton {
            Some(p) => (p.to_path_buf(), read_asf(p)?),
            None => {
                let (p, s, _) = subjects.first().ok_or_else(|| ReadError::NoClips {
                    path: dirs.first().cloned().unwrap_or_default(),
                    cause: "no folder given".into(),
                })?;
                (p.clone(), s.clone())
            }
        };
        let mut clips = Vec::new();
        for (path, own, files) in &subjects {
            let difference = own.difference(&target);
            if let Some(cause) = difference.as_ref().filter(|d| !d.same_rig()) {
                return Err(ReadError::OtherRig {
                    path: path.clone(),
                    cause: format!(
                        "{cause}, so its clips cannot play on {}",
                        target_path.display()
                    ),
                });
            }
            let same = difference.is_none();
            for file in files {
                let clip = read_amc(file, own, fps)?.to_clip(own);
                clips.push(if same {
                    clip
                } else {
                    carry_clip(&clip, own, &target)
                });
            }
        }
        Database::from_acclaim(target, clips).map_err(|e| ReadError::NoClips {
            path: dirs.first().cloned().unwrap_or_default(),
            cause: e.to_string(),
        })
    }
}

/// The skeletons of `dir` and the clips of each: all `.amc` files with the only `.asf` (or with
/// `skeleton` where the folder has none), or, with several `.asf` files, each `.amc` with the
/// one whose name its own starts with, then `_` (the longest such).
fn subjects_in(
    dir: &Path,
    skeleton: Option<&Path>,
) -> Result<Vec<(PathBuf, Asf, Vec<PathBuf>)>, ReadError> {
    let io = |source| ReadError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let asfs = files_with_extension(dir, "asf").map_err(io)?;
    let amcs = files_with_extension(dir, "amc").map_err(io)?;
    if amcs.is_empty() {
        return Err(ReadError::NoClips {
            path: dir.to_path_buf(),
            cause: "the folder has no .amc clips".into(),
        });
    }
    let stem = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().into_owned());
    match (asfs.len(), skeleton) {
        (0, Some(s)) => Ok(vec![(s.to_path_buf(), read_asf(s)?, amcs)]),
        (0, None) => Err(ReadError::NoSkeleton {
            path: dir.to_path_buf(),
            cause: "the folder has no .asf file (name one with --skeleton)".into(),
        }),
        (1, _) => Ok(vec![(asfs[0].clone(), read_asf(&asfs[0])?, amcs)]),
        _ => {
            let mut out: Vec<(PathBuf, Asf, Vec<PathBuf>)> = Vec::new();
            for asf in &asfs {
                out.push((asf.clone(), read_asf(asf)?, Vec::new()));
            }
            for amc in amcs {
                let name = stem(&amc).unwrap_or_default();
                // The longest skeleton name the clip's starts with, then `_`.
                let owner = asfs
                    .iter()
                    .enumerate()
                    .filter_map(|(i, a)| Some((i, stem(a)?)))
                    .filter(|(_, s)| {
                        name.strip_prefix(s.as_str())
                            .is_some_and(|r| r.starts_with('_'))
                    })
                    .max_by_key(|(_, s)| s.len())
                    .map(|(i, _)| i);
                let Some(i) = owner else {
                    return Err(ReadError::NoSkeleton {
                        path: amc,
                        cause: format!(
                            "the folder has {} .asf files and none is named for this clip \
                             (SUBJECT_….amc goes with SUBJECT.asf)",
                            asfs.len()
                        ),
                    });
                };
                out[i].2.push(amc);
            }
            out.retain(|s| !s.2.is_empty());
            Ok(out)
        }
    }
}

/// A skeleton's leg length (metres): the mean over its legs of thigh plus shin (hip to ankle
/// along the bones, whatever the rest pose), or, without legs [`crate::skeleton::Foot::find`]
/// knows, the height of the root above the lowest joint at rest. The root's translation is
/// scaled by the ratio of two skeletons' leg lengths.
pub fn leg_length(skeleton: &Skeleton) -> f64 {
    if let Some(legs) = crate::skeleton::legs_length(skeleton) {
        return legs as f64;
    }
    let mut fk = JointTransforms::with_joints(skeleton.joint_count());
    forward_kinematics(skeleton, &Pose::rest(skeleton), &mut fk);
    let lowest = fk
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    (fk.positions[0].y - lowest) as f64
}

/// `clip`, of `from`, played on `to` (the same rig: the same joints and channels, other proportions
/// at most, [`crate::formats::SkeletonDifference`]): each bone's rotation relative to its parent
/// kept (what a [`Pose`] holds, whatever `axis` frames the two files write angles in), the root's
/// rotation kept, its translation scaled by `leg_length(to) / leg_length(from)`.
pub fn carry_clip(clip: &Clip, from: &Skeleton, to: &Skeleton) -> Clip {
    let ratio = leg_length(to) / leg_length(from);
    let ratio = if ratio.is_finite() && ratio > 0.0 {
        ratio as f32
    } else {
        1.0
    };
    let mut carried = Clip::new(clip.name.clone(), clip.fps, clip.joint_count());
    let mut pose = Pose::rest(from);
    for f in 0..clip.frame_count() {
        clip.pose_into(f, &mut pose);
        pose.root_translation *= ratio;
        carried.push(&pose);
    }
    carried
}
