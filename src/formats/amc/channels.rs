//! The frames of one `.amc` file as raw channels, what writing it back needs; the motion itself
//! is a [`Clip`] of poses ([`Amc::to_clip`]).

use crate::clip::Clip;
use crate::formats::{AngleUnit, Asf, pose_from_channels};
use crate::skeleton::Pose;

/// The CMU database's capture rate; AMC files do not record theirs.
pub const DEFAULT_FPS: f64 = 120.0;

/// One `.amc` file: every frame's channel values, exactly as the file gave them.
///
/// Channels are stored per frame in the skeleton's canonical layout (the root's `order`
/// channels, then each bone's `dof` in `:bonedata` order, bones without dof taking none), in the
/// angle unit of the file. Keeping the file's values makes writing lossless; the poses they
/// describe are [`Amc::to_clip`]'s.
#[derive(Debug, Clone, PartialEq)]
pub struct Amc {
    /// A name for the clip (the file stem, for loaded files).
    pub name: String,
    /// Frames per second (a setting, not in the file; default [`DEFAULT_FPS`]).
    pub fps: f64,
    /// The number the file gave its first frame (CMU files start at 1).
    pub first_frame: i64,
    /// Unit of the rotation channels (`:DEGREES` or `:RADIANS`).
    pub angle_unit: AngleUnit,
    /// Whether the file declared `:FULLY-SPECIFIED`.
    pub fully_specified: bool,
    /// `#` comment lines of the header (without the `#`), kept for writing.
    pub comments: Vec<String>,
    channels_per_frame: usize,
    data: Vec<f64>,
}

impl Amc {
    /// An empty clip for `skeleton`, to be filled with [`Amc::push_frame`].
    pub(crate) fn new(name: impl Into<String>, skeleton: &Asf, fps: f64, unit: AngleUnit) -> Self {
        Self::of_frames(name.into(), skeleton.channel_count(), Vec::new(), fps, unit)
    }

    /// Builds a clip from raw channel data (`frames × channels_per_frame` values).
    ///
    /// Errors when the data length is not a whole number of frames.
    pub fn from_channels(
        name: impl Into<String>,
        channels_per_frame: usize,
        data: Vec<f64>,
        fps: f64,
        unit: AngleUnit,
    ) -> Result<Self, NotWholeFrames> {
        if channels_per_frame == 0 || !data.len().is_multiple_of(channels_per_frame) {
            return Err(NotWholeFrames {
                values: data.len(),
                channels_per_frame,
            });
        }
        Ok(Self::of_frames(
            name.into(),
            channels_per_frame,
            data,
            fps,
            unit,
        ))
    }

    /// A clip of whole frames `data`, numbered from 1, without comments.
    fn of_frames(
        name: String,
        channels_per_frame: usize,
        data: Vec<f64>,
        fps: f64,
        unit: AngleUnit,
    ) -> Self {
        Self {
            name,
            fps,
            first_frame: 1,
            angle_unit: unit,
            fully_specified: true,
            comments: Vec::new(),
            channels_per_frame,
            data,
        }
    }

    /// Appends one frame of channels (length [`Amc::channels_per_frame`]).
    ///
    /// # Panics
    /// When `channels` has the wrong length (a programming error, not bad input).
    pub(crate) fn push_frame(&mut self, channels: &[f64]) {
        assert_eq!(
            channels.len(),
            self.channels_per_frame,
            "wrong channel count"
        );
        self.data.extend_from_slice(channels);
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.data.len() / self.channels_per_frame.max(1)
    }

    /// Duration in seconds (`frames / fps`).
    pub fn duration_s(&self) -> f64 {
        self.frame_count() as f64 / self.fps
    }

    /// Channels in one frame.
    pub fn channels_per_frame(&self) -> usize {
        self.channels_per_frame
    }

    /// The channels of frame `i` (0-based).
    pub fn frame(&self, i: usize) -> &[f64] {
        let c = self.channels_per_frame;
        &self.data[i * c..(i + 1) * c]
    }

    /// All channel values, frame after frame.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Whether this clip's channel layout fits `skeleton`.
    pub(crate) fn fits(&self, skeleton: &Asf) -> bool {
        self.channels_per_frame == skeleton.channel_count()
    }

    /// Writes the pose of frame `i` (0-based) into `pose`.
    fn pose_into(&self, skeleton: &Asf, i: usize, pose: &mut Pose) {
        pose_from_channels(skeleton, self.frame(i), self.angle_unit, pose);
    }

    /// The motion: every frame's pose on `skeleton` (whose channels these must be), under the
    /// same name and rate.
    pub fn to_clip(&self, skeleton: &Asf) -> Clip {
        let mut clip = Clip::new(self.name.clone(), self.fps, skeleton.joint_count());
        let mut pose = Pose::rest(skeleton);
        for i in 0..self.frame_count() {
            self.pose_into(skeleton, i, &mut pose);
            clip.push(&pose);
        }
        clip
    }
}

/// Why [`Amc::from_channels`] refused its data: not a whole number of frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{values} values are not a whole number of {channels_per_frame}-channel frames")]
pub struct NotWholeFrames {
    /// The values given.
    pub values: usize,
    /// The channels a frame was said to hold.
    pub channels_per_frame: usize,
}
