//! Databases of BVH files: one hierarchy, one frame rate, the skeleton and clips graphs and
//! synthesis run on, and the [`BvhMapping`] kept so motion can be written back as BVH (or as
//! Acclaim files).

use super::Database;
use crate::formats::bvh::{BvhMapping, BvhMappingError, resample};
use crate::formats::{Bvh, ReadError, files_with_extension, read_bvh};
use std::path::Path;

/// Why BVH motions do not make a database.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BvhDatabaseError {
    /// The files do not make one skeleton.
    #[error(transparent)]
    Skeleton(#[from] BvhMappingError),
    /// No scale was given and the first clip's pose has no height to guess a unit from.
    #[error("clip `{0}`: the first frame has no height to guess a unit from; give a scale")]
    NoUnit(String),
    /// The scale given is not a positive number.
    #[error("the scale must be a positive number of metres per unit, got {0}")]
    BadScale(f64),
}

impl Database {
    /// A database of BVH motions (clip name and motion), all with the first one's hierarchy
    /// (joint names, parents, channels and offsets). Motions at other rates are resampled to
    /// the highest rate among them ([`resample`]). `scale` is metres per file unit; `None`
    /// guesses it from the first motion's standing height ([`Bvh::guess_unit`]), and
    /// [`BvhMapping::unit`] says which was used.
    pub fn from_bvh(
        files: Vec<(String, Bvh)>,
        scale: Option<f64>,
    ) -> Result<Self, BvhDatabaseError> {
        let Some((first_name, first)) = files.first() else {
            return Err(BvhMappingError::Empty("no BVH clips".into()).into());
        };
        let (scale, unit) = match scale {
            Some(s) if s.is_finite() && s > 0.0 => (s, format!("{s} m per unit (given)")),
            Some(s) => return Err(BvhDatabaseError::BadScale(s)),
            None => {
                let guess = first
                    .guess_unit()
                    .ok_or_else(|| BvhDatabaseError::NoUnit(first_name.clone()))?;
                let height = first.pose_height() * guess.metres;
                let unit = format!("{} (guessed: {height:.2} m tall)", guess.name);
                (guess.metres, unit)
            }
        };
        let fps = files.iter().map(|(_, b)| b.fps()).fold(0.0, f64::max);
        let files: Vec<(String, Bvh)> = files
            .into_iter()
            .map(|(n, b)| (n, resample(b, fps)))
            .collect();
        let named: Vec<(&str, &Bvh)> = files.iter().map(|(n, b)| (n.as_str(), b)).collect();
        let (skeleton, mut mapping) = BvhMapping::new(&named, scale)?;
        mapping.unit = unit;
        let clips = files
            .iter()
            .map(|(n, b)| Ok(mapping.clip(b, n)?))
            .collect::<Result<_, BvhDatabaseError>>()?;
        Ok(Self {
            skeleton,
            asf: None,
            clips,
            bvh: Some(mapping),
        })
    }

    /// Loads every `.bvh` in `dir` (sorted by name) as one database (see
    /// [`Database::from_bvh`]); any unreadable file is an error.
    pub fn load_bvh_dir(dir: &Path, scale: Option<f64>) -> Result<Self, ReadError> {
        let (db, skipped) = Self::load_bvh_dir_lenient(dir, scale)?;
        match skipped.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(db),
        }
    }

    /// Like [`Database::load_bvh_dir`], but files that fail to parse are skipped and returned
    /// with their errors. Files that parse but do not fit together are an error naming the
    /// first file at fault.
    pub(crate) fn load_bvh_dir_lenient(
        dir: &Path,
        scale: Option<f64>,
    ) -> Result<(Self, Vec<ReadError>), ReadError> {
        let paths = files_with_extension(dir, "bvh").map_err(|source| ReadError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let mut files = Vec::with_capacity(paths.len());
        let mut read_paths = Vec::with_capacity(paths.len());
        let mut skipped = Vec::new();
        for path in paths {
            match read_bvh(&path) {
                Ok(b) => {
                    let name = path
                        .file_stem()
                        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                    files.push((name, b));
                    read_paths.push(path);
                }
                Err(error) => skipped.push(error),
            }
        }
        if files.is_empty() {
            return Err(ReadError::NoClips {
                path: dir.to_path_buf(),
                cause: match skipped.first() {
                    Some(e) => format!("no readable .bvh file (first error: {e})"),
                    None => "the folder has no .bvh files".into(),
                },
            });
        }
        let names: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
        let db = Self::from_bvh(files, scale).map_err(|e| {
            let named = match &e {
                BvhDatabaseError::Skeleton(BvhMappingError::Hierarchy { clip, .. })
                | BvhDatabaseError::Skeleton(BvhMappingError::Empty(clip))
                | BvhDatabaseError::NoUnit(clip) => names.iter().position(|n| n == clip),
                BvhDatabaseError::BadScale(_) => None,
                // A moving joint or an unusable name: the first file's hierarchy says so.
                _ => Some(0),
            };
            ReadError::BvhDatabase {
                path: named.map_or_else(|| dir.to_path_buf(), |i| read_paths[i].clone()),
                cause: e.to_string(),
            }
        })?;
        Ok((db, skipped))
    }
}
