//! Motion clips: every frame's pose (the root's translation, each bone's rotation relative to
//! its parent), its name and its rate, whatever file it came from. What a file format needs
//! beyond that (AMC's channels, frame numbers and comments; BVH's channel order) lives in that
//! format's own types under [`crate::formats`], which read into and write from this.

use crate::skeleton::{Pose, Skeleton};
use glam::{Quat, Vec3};

/// One motion clip: a pose per frame at `fps` frames per second.
///
/// The poses are stored flat (frame after frame) for a database's whole build: a CMU frame
/// takes 31 rotations and a translation, about 0.5 KB, what its AMC channels took as `f64`s.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// A name for the clip (the file stem, for loaded files).
    pub name: String,
    /// Frames per second.
    pub fps: f64,
    joints: usize,
    roots: Vec<Vec3>,
    rotations: Vec<Quat>,
    /// Each bone's offset per frame (`joints - 1` a frame), for skeletons whose bones translate
    /// ([`Pose::offsets`]); empty otherwise.
    offsets: Vec<Vec3>,
}

impl Clip {
    /// An empty clip of poses with `joints` rotations each, to be filled with [`Clip::push`].
    pub fn new(name: impl Into<String>, fps: f64, joints: usize) -> Self {
        Self {
            name: name.into(),
            fps,
            joints,
            roots: Vec::new(),
            rotations: Vec::new(),
            offsets: Vec::new(),
        }
    }

    /// The clip of `poses` (each of the first's joint count; bone offsets kept when every pose
    /// has them).
    pub fn from_poses(name: impl Into<String>, fps: f64, poses: &[Pose]) -> Self {
        let joints = poses.first().map_or(0, |p| p.rotations.len());
        let mut clip = Self::new(name, fps, joints);
        for p in poses {
            clip.push(p);
        }
        clip
    }

    /// Appends one frame.
    ///
    /// # Panics
    /// When `pose` has another joint count than the clip, or bone offsets where earlier frames
    /// had none (or none where they had them): a programming error, not bad input.
    pub fn push(&mut self, pose: &Pose) {
        assert_eq!(pose.rotations.len(), self.joints, "wrong joint count");
        let bones = self.joints.saturating_sub(1);
        let with_offsets = !pose.offsets.is_empty();
        assert!(
            self.roots.is_empty() || with_offsets == !self.offsets.is_empty(),
            "bone offsets in some frames only"
        );
        if with_offsets {
            assert_eq!(pose.offsets.len(), bones, "wrong bone offset count");
            self.offsets.extend_from_slice(&pose.offsets);
        }
        self.roots.push(pose.root_translation);
        self.rotations.extend_from_slice(&pose.rotations);
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.roots.len()
    }

    /// Duration in seconds (`frames / fps`).
    pub fn duration_s(&self) -> f64 {
        self.frame_count() as f64 / self.fps
    }

    /// Rotations in each pose (the skeleton's joint count).
    pub fn joint_count(&self) -> usize {
        self.joints
    }

    /// Whether this clip's poses are poses of `skeleton`: as many joints, and bone offsets
    /// exactly when its bones translate.
    pub fn fits(&self, skeleton: &Skeleton) -> bool {
        self.joints == skeleton.joint_count()
            && (self.roots.is_empty() || self.offsets.is_empty() != skeleton.has_bone_translation())
    }

    /// Writes the pose of frame `i` (0-based) into `pose`, reusing its storage.
    pub(crate) fn pose_into(&self, i: usize, pose: &mut Pose) {
        let j = self.joints;
        pose.root_translation = self.roots[i];
        pose.rotations.clear();
        pose.rotations
            .extend_from_slice(&self.rotations[i * j..(i + 1) * j]);
        pose.offsets.clear();
        if !self.offsets.is_empty() {
            let b = j - 1;
            pose.offsets
                .extend_from_slice(&self.offsets[i * b..(i + 1) * b]);
        }
    }

    /// The pose of frame `i` (0-based).
    pub fn pose(&self, i: usize) -> Pose {
        let mut pose = Pose {
            root_translation: Vec3::ZERO,
            rotations: Vec::with_capacity(self.joints),
            offsets: Vec::new(),
        };
        self.pose_into(i, &mut pose);
        pose
    }

    /// Every frame's pose.
    pub fn poses(&self) -> Vec<Pose> {
        (0..self.frame_count()).map(|i| self.pose(i)).collect()
    }

    /// Every frame's root translation (metres).
    pub fn roots(&self) -> &[Vec3] {
        &self.roots
    }

    /// Every frame's root translation, to move the clip on the ground.
    pub(crate) fn roots_mut(&mut self) -> &mut [Vec3] {
        &mut self.roots
    }

    /// Every frame's rotations, frame after frame ([`Clip::joint_count`] a frame).
    pub fn rotations(&self) -> &[Quat] {
        &self.rotations
    }

    /// Every frame's bone offsets, frame after frame (empty unless the bones translate).
    pub fn offsets(&self) -> &[Vec3] {
        &self.offsets
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::{AmcOptions, parse_amc, parse_asf};

    fn tiny() -> (crate::formats::Asf, Clip) {
        let s = parse_asf(include_str!("../../tests/fixtures/tiny.asf")).unwrap();
        let amc = parse_amc(
            include_str!("../../tests/fixtures/tiny.amc"),
            &s,
            &AmcOptions::default(),
        )
        .unwrap();
        let clip = amc.to_clip(&s);
        (s, clip)
    }

    #[test]
    fn poses_come_back_as_they_went_in() {
        let (s, clip) = tiny();
        assert_eq!(clip.frame_count(), 2);
        assert_eq!(clip.joint_count(), s.joint_count());
        assert!(clip.fits(&s));
        let poses = clip.poses();
        let again = Clip::from_poses("again", clip.fps, &poses);
        assert_eq!(again.poses(), poses);
        assert_eq!(again.roots().len(), 2);
        assert_eq!(again.rotations().len(), 2 * s.joint_count());
        assert!(again.offsets().is_empty());
    }

    #[test]
    fn a_clip_fits_only_a_skeleton_of_its_joints() {
        let (_, clip) = tiny();
        let other = crate::sample::generate_frames(10, 120.0, 1).0;
        assert!(!clip.fits(&other));
    }
}
