//! Biovision Hierarchy (`.bvh`): reading, writing, and forward kinematics in BVH's own
//! convention.
//!
//! A file is a `HIERARCHY` (one `ROOT`, nested `JOINT`s and `End Site`s, each with an `OFFSET`
//! and, for joints, `CHANNELS` of any count from 0 to 6 in any order) and a `MOTION` block
//! (`Frames:`, `Frame Time:`, then one row of numbers per frame, the channels of every joint in
//! hierarchy order). The semantics are those Blender's importer and fairmotion use (see
//! [`fk`]): a joint's local transform is `T · R`, `T` its offset or, where it has position
//! channels, their values; `R` the product of its rotation channels in the listed order, in
//! degrees. BVH states no unit; lengths stay in the file's units here, and
//! [`Bvh::guess_unit`] proposes one from the rest pose's height.
//!
//! Tabs, CRLF line ends, a UTF-8 byte-order mark and blank lines are accepted; anything else
//! unexpected is a [`ParseError`] naming its line.

mod acclaim;
mod bones;
pub mod fk;
mod from_acclaim;
mod from_core;
mod hierarchy;
mod mapping;
mod mapping_error;
mod resample;
mod skeleton;
mod units;
mod write;

pub use from_acclaim::acclaim_to_bvh;
pub use from_core::{ToBvhError, poses_to_bvh};
pub use mapping::{BvhMapping, BvhMappingError};
pub use resample::resample;
pub use units::BvhUnit;
pub use write::write_bvh;

use super::error::{ParseError, ParseErrorKind, decode_utf8, parse_finite};
use hierarchy::Lines;

/// One channel of a BVH joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BvhChannel {
    /// Translation along X (file units).
    Xposition,
    /// Translation along Y.
    Yposition,
    /// Translation along Z.
    Zposition,
    /// Rotation about X (degrees).
    Xrotation,
    /// Rotation about Y.
    Yrotation,
    /// Rotation about Z.
    Zrotation,
}

impl BvhChannel {
    /// The channel named by a `CHANNELS` token (exact spelling, as every exporter writes it).
    pub(crate) fn from_token(token: &str) -> Option<Self> {
        Some(match token {
            "Xposition" => Self::Xposition,
            "Yposition" => Self::Yposition,
            "Zposition" => Self::Zposition,
            "Xrotation" => Self::Xrotation,
            "Yrotation" => Self::Yrotation,
            "Zrotation" => Self::Zrotation,
            _ => return None,
        })
    }

    /// Its `CHANNELS` token.
    pub(crate) fn token(self) -> &'static str {
        match self {
            Self::Xposition => "Xposition",
            Self::Yposition => "Yposition",
            Self::Zposition => "Zposition",
            Self::Xrotation => "Xrotation",
            Self::Yrotation => "Yrotation",
            Self::Zrotation => "Zrotation",
        }
    }

    /// The axis (0 = X, 1 = Y, 2 = Z) and whether it is a rotation.
    pub(crate) fn axis(self) -> (usize, bool) {
        match self {
            Self::Xposition => (0, false),
            Self::Yposition => (1, false),
            Self::Zposition => (2, false),
            Self::Xrotation => (0, true),
            Self::Yrotation => (1, true),
            Self::Zrotation => (2, true),
        }
    }
}

/// A joint of the hierarchy (the root, a `JOINT`), in file order: parents come before children.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    /// Its name (unique in the file).
    pub name: String,
    /// Index of its parent joint; `None` for the root.
    pub parent: Option<usize>,
    /// `OFFSET`: where it sits in its parent's frame (file units).
    pub offset: [f64; 3],
    /// `CHANNELS`, in the listed order.
    pub channels: Vec<BvhChannel>,
    /// Index of its first channel in a frame row.
    pub first_channel: usize,
    /// The `OFFSET` of its `End Site`, when it has one.
    pub end_site: Option<[f64; 3]>,
}

/// A parsed `.bvh` file: the hierarchy and every frame's channel values.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    /// The joints, in file order.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame (`Frame Time:`), positive.
    pub frame_time: f64,
    /// Channel values, `frames × channel_count()`, in file order.
    pub data: Vec<f64>,
}

impl Bvh {
    /// Values per frame row (the sum of every joint's channel count).
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.data
            .len()
            .checked_div(self.channel_count())
            .unwrap_or(0)
    }

    /// The channel values of frame `i` (0-based).
    pub fn frame(&self, i: usize) -> &[f64] {
        let w = self.channel_count();
        &self.data[i * w..(i + 1) * w]
    }

    /// Frames per second (`1 / frame_time`).
    pub fn fps(&self) -> f64 {
        1.0 / self.frame_time
    }

    /// The index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}

/// Parses a `.bvh` file's text, or its bytes: they must be UTF-8 (the line of the first bad
/// byte is reported); a byte-order mark is skipped.
pub fn parse_bvh(text: impl AsRef<[u8]>) -> Result<Bvh, ParseError> {
    parse_bvh_text(decode_utf8(text.as_ref())?)
}

fn parse_bvh_text(text: &str) -> Result<Bvh, ParseError> {
    let text = &*crate::formats::text::plain_text(text);
    let mut lines = Lines::new(text);
    let joints = hierarchy::parse_hierarchy(&mut lines)?;
    let width: usize = joints.iter().map(|j| j.channels.len()).sum();
    let (frames, frame_time) = parse_motion_header(&mut lines)?;
    // Each row is one frame; a file with fewer rows than `Frames:` is cut short, one with more
    // is not what it says either (nothing is silently dropped).
    let mut data = Vec::with_capacity(frames.saturating_mul(width).min(1 << 26));
    let mut rows = 0usize;
    while let Some((line, content)) = lines.next_nonblank() {
        if rows == frames {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Count,
                format!("more frame rows than `Frames: {frames}`"),
            ));
        }
        let before = data.len();
        for token in content.split_whitespace() {
            data.push(parse_finite(token, line, "frame values")?);
        }
        let got = data.len() - before;
        if got != width {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Count,
                format!("frame {rows} has {got} values, the hierarchy has {width} channels"),
            ));
        }
        rows += 1;
    }
    if rows < frames {
        return Err(ParseError::new(
            lines.last_line(),
            ParseErrorKind::Truncated,
            format!("`Frames: {frames}` but the file ends after {rows} frame rows"),
        ));
    }
    Ok(Bvh {
        joints,
        frame_time,
        data,
    })
}

/// `MOTION`, `Frames: N`, `Frame Time: T`.
fn parse_motion_header(lines: &mut Lines) -> Result<(usize, f64), ParseError> {
    let Some((line, content)) = lines.next_nonblank() else {
        return Err(ParseError::new(
            lines.last_line(),
            ParseErrorKind::Truncated,
            "end of file before `MOTION`",
        ));
    };
    if content.trim_start().starts_with("ROOT") {
        return Err(ParseError::new(
            line,
            ParseErrorKind::Structure,
            "a second `ROOT`: one skeleton per file is supported",
        ));
    }
    if content.trim() != "MOTION" {
        return Err(ParseError::new(
            line,
            ParseErrorKind::Structure,
            format!(
                "expected `MOTION` after the hierarchy, found `{}`",
                content.trim()
            ),
        ));
    }
    let mut value = |label: &str| -> Result<(usize, String), ParseError> {
        let Some((line, content)) = lines.next_nonblank() else {
            return Err(ParseError::new(
                lines.last_line(),
                ParseErrorKind::Truncated,
                format!("end of file before `{label}`"),
            ));
        };
        match content.trim().strip_prefix(label) {
            Some(rest) => Ok((line, rest.trim().to_string())),
            None => Err(ParseError::new(
                line,
                ParseErrorKind::Structure,
                format!("expected `{label}`, found `{}`", content.trim()),
            )),
        }
    };
    let (frames_line, frames) = value("Frames:")?;
    let frames: usize = frames.parse().map_err(|_| {
        ParseError::new(
            frames_line,
            ParseErrorKind::Number,
            format!("Frames: expected a whole number, found `{frames}`"),
        )
    })?;
    let (time_line, time) = value("Frame Time:")?;
    let frame_time = parse_finite(&time, time_line, "Frame Time")?;
    if frame_time <= 0.0 {
        return Err(ParseError::new(
            time_line,
            ParseErrorKind::Value,
            format!("Frame Time must be positive, found {frame_time}"),
        ));
    }
    Ok((frames, frame_time))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n\tJOINT Spine\r\n\t{\r\n\t\tOFFSET 0 10 0\r\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 5 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.0333333\r\n1 2 3 0 0 0 0 0 0\r\n\r\n1 2 3 90 0 0 0 0 45\r\n";

    #[test]
    fn reads_hierarchy_channels_and_frames() {
        let b = parse_bvh(format!("\u{feff}{TINY}").as_bytes()).unwrap();
        assert_eq!(b.joints.len(), 2);
        assert_eq!(b.joints[1].parent, Some(0));
        assert_eq!(b.joints[1].offset, [0.0, 10.0, 0.0]);
        assert_eq!(b.joints[1].end_site, Some([0.0, 5.0, 0.0]));
        assert_eq!(b.joints[1].first_channel, 6);
        assert_eq!(
            b.joints[1].channels,
            vec![
                BvhChannel::Zrotation,
                BvhChannel::Xrotation,
                BvhChannel::Yrotation
            ]
        );
        assert_eq!(b.channel_count(), 9);
        assert_eq!(b.frame_count(), 2);
        assert_eq!(b.frame(1)[3], 90.0);
        assert!((b.fps() - 30.0).abs() < 1e-3);
    }

    #[test]
    fn rows_must_match_the_header_and_the_channels() {
        let short = TINY.replace("1 2 3 90 0 0 0 0 45\r\n", "");
        let e = parse_bvh(&short).unwrap_err();
        assert_eq!(e.kind, ParseErrorKind::Truncated, "{e}");
        let long = format!("{TINY}0 0 0 0 0 0 0 0 0\n");
        assert_eq!(parse_bvh(&long).unwrap_err().kind, ParseErrorKind::Count);
        let narrow = TINY.replace("1 2 3 90 0 0 0 0 45", "1 2 3 90 0 0 0 0");
        let e = parse_bvh(&narrow).unwrap_err();
        assert_eq!((e.line, e.kind), (21, ParseErrorKind::Count), "{e}");
    }
}
