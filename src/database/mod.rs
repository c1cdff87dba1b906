//! A motion database: one skeleton and the clips captured with it, from Acclaim files or
//! from BVH files ([`Database::from_bvh`]), or the clips of several subjects of one rig played
//! on one skeleton ([`Database::load_subjects`]).

mod bvh;
mod gltf;
mod subjects;

pub use bvh::BvhDatabaseError;
pub(crate) use gltf::join_clips;
pub use gltf::{gltf_sources, is_gltf_file};
pub use subjects::{carry_clip, leg_length};

use crate::clip::Clip;
use crate::formats::bvh::BvhMapping;
use crate::formats::{Asf, ReadError, files_with_extension, only_asf_in, read_amc, read_asf};
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use glam::Vec3;
use std::path::Path;

/// A skeleton and its clips, in a fixed order (frames are numbered globally in that order).
#[derive(Debug, Clone)]
pub struct Database {
    /// The skeleton every clip plays on.
    pub skeleton: Skeleton,
    /// The Acclaim skeleton file the clips were read with, its skeleton [`Database::skeleton`].
    /// `None` for a database of BVH files (their mapping converts to one:
    /// [`Database::acclaim`]) or made from a [`Skeleton`] alone.
    pub asf: Option<Asf>,
    /// The clips.
    pub clips: Vec<Clip>,
    /// For a database of BVH files, their hierarchy and how it maps onto [`Database::skeleton`]
    /// (to write motion back as BVH); `None` for Acclaim files.
    pub bvh: Option<BvhMapping>,
}

/// Why clips and a skeleton do not make a database.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DatabaseError {
    /// No clips at all.
    #[error("the database has no clips")]
    NoClips,
    /// A clip's channels are not the skeleton's.
    #[error("clip `{0}` does not fit the skeleton")]
    ClipDoesNotFit(String),
    /// A clip without frames.
    #[error("clip `{0}` has no frames")]
    EmptyClip(String),
}

impl Database {
    /// A database of `clips` on `skeleton`, whatever file (or program) they came from; every
    /// clip must fit the skeleton and have at least one frame.
    pub fn new(skeleton: Skeleton, clips: Vec<Clip>) -> Result<Self, DatabaseError> {
        Self::checked(skeleton, None, clips)
    }

    /// A database of `clips` read with the Acclaim skeleton `asf`, which it keeps for writing
    /// motion back as `.amc` (see [`Database::new`]).
    pub fn from_acclaim(asf: Asf, clips: Vec<Clip>) -> Result<Self, DatabaseError> {
        Self::checked(asf.skeleton().clone(), Some(asf), clips)
    }

    fn checked(
        skeleton: Skeleton,
        asf: Option<Asf>,
        clips: Vec<Clip>,
    ) -> Result<Self, DatabaseError> {
        if clips.is_empty() {
            return Err(DatabaseError::NoClips);
        }
        for c in &clips {
            if !c.fits(&skeleton) {
                return Err(DatabaseError::ClipDoesNotFit(c.name.clone()));
            }
            if c.frame_count() == 0 {
                return Err(DatabaseError::EmptyClip(c.name.clone()));
            }
        }
        Ok(Self {
            skeleton,
            asf,
            clips,
            bvh: None,
        })
    }

    /// Loads every `.amc` in `dir` (sorted by name) against `skeleton`, or against the only `.asf`
    /// in `dir` when `skeleton` is `None` (with several, as [`Database::load_subjects`]). Any
    /// unreadable clip is an error.
    ///
    /// A folder of `.bvh` files without `.amc` ones (and no `skeleton` named) loads as
    /// [`Database::load_bvh_dir`] with the unit guessed; BVH files state their own rate, so
    /// `fps` is not used for them.
    pub fn load_dir(dir: &Path, skeleton: Option<&Path>, fps: f64) -> Result<Self, ReadError> {
        if skeleton.is_none() && is_bvh_folder(dir) {
            return Self::load_bvh_dir(dir, None);
        }
        // Several skeletons: several subjects, each clip with its own ([`Self::load_subjects`]).
        if skeleton.is_none() && files_with_extension(dir, "asf").is_ok_and(|f| f.len() > 1) {
            return Self::load_subjects(&[dir.to_path_buf()], None, fps);
        }
        let (db, skipped) = Self::load_dir_lenient(dir, skeleton, fps)?;
        match skipped.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(db),
        }
    }

    /// Like [`Database::load_dir`], but clips that fail to read are skipped and returned with
    /// their errors; only a missing or broken skeleton, or no readable clip at all, is an error.
    pub(crate) fn load_dir_lenient(
        dir: &Path,
        skeleton: Option<&Path>,
        fps: f64,
    ) -> Result<(Self, Vec<ReadError>), ReadError> {
        if skeleton.is_none() && is_bvh_folder(dir) {
            return Self::load_bvh_dir_lenient(dir, None);
        }
        let skeleton_path = match skeleton {
            Some(p) => p.to_path_buf(),
            None => only_asf_in(dir)?,
        };
        let skeleton = read_asf(&skeleton_path)?;
        let files = files_with_extension(dir, "amc").map_err(|source| ReadError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let mut clips = Vec::with_capacity(files.len());
        let mut skipped = Vec::new();
        for path in files {
            match read_amc(&path, &skeleton, fps) {
                Ok(c) => clips.push(c.to_clip(&skeleton)),
                Err(error) => skipped.push(error),
            }
        }
        if clips.is_empty() {
            return Err(ReadError::NoClips {
                path: dir.to_path_buf(),
                cause: match skipped.first() {
                    Some(e) => format!("no readable .amc clip (first error: {e})"),
                    None => "the folder has no .amc clips".into(),
                },
            });
        }
        Ok((
            Self {
                skeleton: skeleton.skeleton().clone(),
                asf: Some(skeleton),
                clips,
                bvh: None,
            },
            skipped,
        ))
    }

    /// The frame rate every clip plays at (the first clip's; BVH databases resample to one
    /// rate, and Acclaim clips are all read at the rate given).
    pub fn fps(&self) -> f64 {
        self.clips
            .first()
            .map_or(crate::formats::DEFAULT_FPS, |c| c.fps)
    }

    /// Total number of frames.
    pub fn frame_count(&self) -> usize {
        self.clips.iter().map(Clip::frame_count).sum()
    }

    /// The global index of each clip's first frame, plus the total at the end.
    pub(crate) fn clip_starts(&self) -> Vec<usize> {
        let mut starts = Vec::with_capacity(self.clips.len() + 1);
        let mut at = 0;
        for c in &self.clips {
            starts.push(at);
            at += c.frame_count();
        }
        starts.push(at);
        starts
    }

    /// Every frame's pose and world joint positions (frame-major, [`Skeleton::joint_count`]
    /// positions per frame), converting each frame once.
    pub(crate) fn poses_and_positions(&self) -> (Vec<Pose>, Vec<Vec3>) {
        let mut poses = Vec::with_capacity(self.frame_count());
        let mut all = Vec::with_capacity(self.frame_count() * self.skeleton.joint_count());
        self.for_each_clip_pose(|_, p, x| {
            poses.extend_from_slice(p);
            all.extend_from_slice(x);
        });
        (poses, all)
    }

    /// Calls `visit(clip, poses, positions)` with one clip's poses and world joint positions
    /// at a time (as [`Database::poses_and_positions`] lays them out), clip after clip: what a
    /// pass over a large database needs, without every frame's pose held at once (a pose and
    /// its positions take ~0.9 KB per frame on a CMU skeleton, 450 MB at 500,000 frames).
    pub(crate) fn for_each_clip_pose(&self, mut visit: impl FnMut(usize, &[Pose], &[Vec3])) {
        let joints = self.skeleton.joint_count();
        let mut fk = JointTransforms::with_joints(joints);
        let (mut poses, mut positions) = (Vec::new(), Vec::new());
        for (i, c) in self.clips.iter().enumerate() {
            poses.clear();
            positions.clear();
            for f in 0..c.frame_count() {
                let pose = c.pose(f);
                forward_kinematics(&self.skeleton, &pose, &mut fk);
                positions.extend_from_slice(&fk.positions);
                poses.push(pose);
            }
            visit(i, &poses, &positions);
        }
    }

    /// Every frame's world joint positions (frame-major, [`Skeleton::joint_count`] per frame).
    pub fn joint_positions(&self) -> Vec<Vec3> {
        self.poses_and_positions().1
    }

    /// The Acclaim skeleton motion of this database is written as `.amc` with: the file the
    /// clips were read with, or the one a BVH database's hierarchy converts to
    /// ([`BvhMapping::acclaim`]); `None` for a database made from a [`Skeleton`] alone.
    pub fn acclaim(&self) -> Option<&Asf> {
        self.asf
            .as_ref()
            .or(self.bvh.as_ref().map(BvhMapping::acclaim))
    }

    /// A stable 64-bit FNV-1a hash of the skeleton and every clip's name, rate and poses: a
    /// cached graph records it to detect a changed database.
    pub fn content_hash(&self) -> u64 {
        let mut h = Fnv::default();
        // A BVH database hashes the Acclaim skeleton it converts to, as it did when it was read
        // through one (graphs saved then stay current).
        match self.acclaim() {
            Some(asf) => {
                h.write(crate::formats::write_asf(asf).as_bytes());
                h.write(&asf.scale.to_le_bytes());
            }
            None => hash_skeleton(&mut h, &self.skeleton),
        }
        for c in &self.clips {
            h.write(c.name.as_bytes());
            h.write(&c.fps.to_le_bytes());
            let floats = c.roots().iter().flat_map(|v| v.to_array());
            let floats = floats.chain(c.rotations().iter().flat_map(|q| q.to_array()));
            let floats = floats.chain(c.offsets().iter().flat_map(|v| v.to_array()));
            for v in floats {
                h.write(&v.to_le_bytes());
            }
        }
        if let Some(b) = &self.bvh {
            let hierarchy = crate::formats::Bvh {
                joints: b.joints.clone(),
                frame_time: 1.0,
                data: Vec::new(),
            };
            h.write(crate::formats::write_bvh(&hierarchy).as_bytes());
        }
        h.finish()
    }
}

/// Everything kinematics reads of a skeleton, for a database without a file's text to hash.
fn hash_skeleton(h: &mut Fnv, skeleton: &Skeleton) {
    h.write(skeleton.name.as_bytes());
    let rest = skeleton.rest_translation().to_array();
    let floats = rest
        .into_iter()
        .chain(skeleton.rest_orientation().to_array());
    for v in floats {
        h.write(&v.to_le_bytes());
    }
    for b in skeleton.bones() {
        h.write(b.name.as_bytes());
        h.write(&b.parent.map_or(u64::MAX, |p| p as u64).to_le_bytes());
        h.write(&[u8::from(b.rotates)]);
        for v in b.offset.to_array().into_iter().chain(b.hinge.to_array()) {
            h.write(&v.to_le_bytes());
        }
    }
}

/// Whether `dir` holds `.bvh` files and no `.amc` ones.
fn is_bvh_folder(dir: &Path) -> bool {
    let has = |ext| files_with_extension(dir, ext).is_ok_and(|f| !f.is_empty());
    has("bvh") && !has("amc")
}

/// FNV-1a, 64 bit: stable across platforms and compiler versions (unlike `DefaultHasher`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub(crate) fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    pub(crate) fn finish(self) -> u64 {
        self.0
    }
}
