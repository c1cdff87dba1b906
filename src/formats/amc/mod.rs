//! The Acclaim Motion Capture file (`.amc`): parsing against a skeleton, and writing.
//!
//! A header (`#` comments, `:FULLY-SPECIFIED`, `:DEGREES` or `:RADIANS`), then numbered frames,
//! each a line per bone with that bone's dof values in `dof` order. Bone lines may come in any
//! order; bones without dof are absent. The frame rate is not in the file.

mod channels;
mod from_poses;

pub use channels::{Amc, DEFAULT_FPS, NotWholeFrames};

use super::error::{MAX_FILE_VALUE, ParseError, ParseErrorKind, decode_utf8};
use crate::formats::{AngleUnit, Asf};
use std::collections::HashMap;
use std::fmt::Write as _;

/// Options for reading an AMC file.
#[derive(Debug, Clone)]
pub struct AmcOptions {
    /// The clip's name.
    pub name: String,
    /// Frames per second (not stored in AMC files; CMU captures at 120).
    pub fps: f64,
}

impl Default for AmcOptions {
    fn default() -> Self {
        Self {
            name: String::new(),
            fps: DEFAULT_FPS,
        }
    }
}

/// Parses an `.amc` file's text, or its bytes (checked to be UTF-8), validating every line
/// against `skeleton`.
pub fn parse_amc(
    text: impl AsRef<[u8]>,
    skeleton: &Asf,
    options: &AmcOptions,
) -> Result<Amc, ParseError> {
    parse_amc_text(decode_utf8(text.as_ref())?, skeleton, options)
}

/// Where a bone's values go in a frame.
#[derive(Clone, Copy)]
struct Slot {
    offset: usize,
    count: usize,
}

fn parse_amc_text(text: &str, skeleton: &Asf, options: &AmcOptions) -> Result<Amc, ParseError> {
    let text = &*super::text::plain_text(text);
    if !(options.fps.is_finite() && options.fps > 0.0) {
        return Err(ParseError::new(
            1,
            ParseErrorKind::Value,
            format!("frame rate must be positive, got {}", options.fps),
        ));
    }
    let width = skeleton.channel_count();
    // Slot 0 is the root, slot 1 + i is bone i.
    let mut slots = Vec::with_capacity(skeleton.joint_count());
    slots.push(Slot {
        offset: 0,
        count: skeleton.root.order.len(),
    });
    for (b, o) in skeleton.bones.iter().zip(skeleton.channel_offsets()) {
        slots.push(Slot {
            offset: o,
            count: b.dof.len(),
        });
    }
    let mut by_name: HashMap<&str, usize> = HashMap::with_capacity(slots.len());
    by_name.insert("root", 0);
    for (i, b) in skeleton.bones.iter().enumerate() {
        by_name.insert(b.name.as_str(), i + 1);
    }
    let required = slots.iter().filter(|s| s.count > 0).count();

    let mut unit: Option<AngleUnit> = None;
    let mut fully_specified = false;
    let mut comments = Vec::new();
    let mut data: Vec<f64> = Vec::with_capacity(text.len() / 8);
    let mut first_frame: Option<i64> = None;
    let mut frame_number = 0i64;
    let mut frame_line = 0usize;
    let mut frame_base = 0usize;
    let mut in_frame = false;
    // Stamp of the frame (1-based) in which each slot was last filled, to catch duplicates.
    let mut stamp: Vec<u32> = vec![0; slots.len()];
    let mut frames: u32 = 0;
    let mut filled = 0usize;
    // The order bones came in on the first frame: later frames usually repeat it.
    let mut usual_order: Vec<usize> = Vec::with_capacity(slots.len());
    let mut position_in_frame = 0usize;
    let mut last_line = 0usize;

    let check_complete = |frames: u32,
                          filled: usize,
                          stamp: &[u32],
                          frame_number: i64,
                          frame_line: usize|
     -> Result<(), ParseError> {
        if filled == required {
            return Ok(());
        }
        let missing: Vec<&str> = (0..slots.len())
            .filter(|&s| slots[s].count > 0 && stamp[s] != frames)
            .map(|s| skeleton.joint_name(s))
            .collect();
        Err(ParseError::new(
            frame_line,
            ParseErrorKind::Truncated,
            format!(
                "frame {frame_number} is missing {} (truncated file or missing bone lines)",
                // A few names, and how many more: the message stays one short line.
                if missing.len() > 4 {
                    format!(
                        "{} and {} other bones",
                        missing[..3].join(", "),
                        missing.len() - 3
                    )
                } else {
                    missing.join(", ")
                }
            ),
        ))
    };

    for (idx, raw) in text.split('\n').enumerate() {
        let line = idx + 1;
        let content = raw.trim();
        if content.is_empty() {
            continue;
        }
        last_line = line;
        let first = content.as_bytes()[0];
        if first == b'#' {
            if !in_frame && first_frame.is_none() {
                comments.push(content[1..].to_string());
            }
            continue;
        }
        if first == b':' {
            if first_frame.is_some() {
                return Err(ParseError::new(
                    line,
                    ParseErrorKind::Structure,
                    format!("header keyword `{content}` after the first frame"),
                ));
            }
            match content.to_ascii_uppercase().as_str() {
                ":FULLY-SPECIFIED" => fully_specified = true,
                ":DEGREES" => unit = Some(AngleUnit::Degrees),
                ":RADIANS" => unit = Some(AngleUnit::Radians),
                _ => {
                    return Err(ParseError::new(
                        line,
                        ParseErrorKind::Token,
                        format!(
                            "unknown header keyword `{content}` (expected :FULLY-SPECIFIED, :DEGREES or :RADIANS)"
                        ),
                    ));
                }
            }
            continue;
        }
        if first.is_ascii_digit() || first == b'-' || first == b'+' {
            // A frame number line.
            let n: i64 = content.parse().map_err(|_| {
                ParseError::new(
                    line,
                    ParseErrorKind::Structure,
                    format!("expected a frame number or a bone line, found `{content}`"),
                )
            })?;
            if in_frame {
                check_complete(frames, filled, &stamp, frame_number, frame_line)?;
            }
            match first_frame {
                None => first_frame = Some(n),
                Some(_) if n != frame_number + 1 => {
                    return Err(ParseError::new(
                        line,
                        ParseErrorKind::FrameNumber,
                        format!(
                            "frame number {n} does not follow frame {frame_number} (frames must be consecutive)"
                        ),
                    ));
                }
                Some(_) => {}
            }
            frame_number = n;
            frame_line = line;
            frames += 1;
            frame_base = data.len();
            data.resize(frame_base + width, 0.0);
            in_frame = true;
            filled = 0;
            position_in_frame = 0;
            continue;
        }
        if !in_frame {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Structure,
                format!(
                    "`{}` before the first frame number",
                    content.split_whitespace().next().unwrap_or(content)
                ),
            ));
        }
        let mut tokens = content.split_ascii_whitespace();
        let name = tokens.next().unwrap_or("");
        let guess = usual_order.get(position_in_frame).copied();
        let slot_index = match guess {
            Some(s) if skeleton.joint_name(s) == name => s,
            _ => *by_name.get(name).ok_or_else(|| {
                ParseError::new(
                    line,
                    ParseErrorKind::UnknownBone,
                    format!("unknown bone `{name}` (not in the skeleton)"),
                )
            })?,
        };
        if stamp[slot_index] == frames {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Duplicate,
                format!("bone `{name}` appears twice in frame {frame_number}"),
            ));
        }
        stamp[slot_index] = frames;
        if frames == 1 {
            usual_order.push(slot_index);
        }
        position_in_frame += 1;
        let slot = slots[slot_index];
        let out = &mut data[frame_base + slot.offset..frame_base + slot.offset + slot.count];
        let mut got = 0usize;
        for token in tokens {
            if got < slot.count {
                out[got] = parse_value(token, line, name)?;
            }
            got += 1;
        }
        if got != slot.count {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Count,
                format!(
                    "bone `{name}` has {} dof but the line has {got} values",
                    slot.count
                ),
            ));
        }
        if slot.count > 0 {
            filled += 1;
        }
    }
    let Some(first_frame) = first_frame else {
        return Err(ParseError::new(
            last_line.max(1),
            ParseErrorKind::Truncated,
            "no frames: expected a frame number line after the header",
        ));
    };
    check_complete(frames, filled, &stamp, frame_number, frame_line)?;
    // The capacity was a guess from the text's length (about a fifth too much on CMU files):
    // a database keeps every clip's channels for the whole build.
    data.shrink_to_fit();
    let mut clip = Amc::from_channels(
        options.name.clone(),
        width,
        data,
        options.fps,
        unit.unwrap_or(AngleUnit::Degrees),
    )
    .map_err(|e| ParseError::new(last_line, ParseErrorKind::Value, e.to_string()))?;
    clip.first_frame = first_frame;
    clip.fully_specified = fully_specified;
    clip.comments = comments;
    Ok(clip)
}

#[inline]
fn parse_value(token: &str, line: usize, bone: &str) -> Result<f64, ParseError> {
    match token.parse::<f64>() {
        Ok(v) if v.abs() <= MAX_FILE_VALUE => Ok(v),
        Ok(v) if v.is_finite() => Err(ParseError::new(
            line,
            ParseErrorKind::Number,
            format!(
                "bone `{bone}`: `{token}` is beyond ±10,000,000, no length or angle a pose can hold"
            ),
        )),
        Ok(_) => Err(ParseError::new(
            line,
            ParseErrorKind::Number,
            format!("bone `{bone}`: `{token}` is not a finite number"),
        )),
        Err(_) => Err(ParseError::new(
            line,
            ParseErrorKind::Number,
            format!("bone `{bone}`: expected a number, found `{token}`"),
        )),
    }
}

/// Why a clip cannot be written for a skeleton: its frames hold another number of channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("clip has {clip} channels per frame but the skeleton has {skeleton}")]
pub struct ClipDoesNotFit {
    /// The clip's channels per frame.
    pub clip: usize,
    /// The skeleton's.
    pub skeleton: usize,
}

/// Writes `clip` as `.amc` text for `skeleton`, values at full precision (lossless).
///
/// Errors when the clip's channel layout does not fit the skeleton.
pub fn write_amc(clip: &Amc, skeleton: &Asf) -> Result<String, ClipDoesNotFit> {
    write_amc_with(clip, skeleton, None)
}

/// Writes `clip` as `.amc` text, each value rounded to `decimals` places when given (smaller
/// files for synthesized motion), else at full precision.
pub fn write_amc_with(
    clip: &Amc,
    skeleton: &Asf,
    decimals: Option<usize>,
) -> Result<String, ClipDoesNotFit> {
    if !clip.fits(skeleton) {
        return Err(ClipDoesNotFit {
            clip: clip.channels_per_frame(),
            skeleton: skeleton.channel_count(),
        });
    }
    let mut s = String::with_capacity(clip.data().len() * 10 + 1024);
    for c in &clip.comments {
        let _ = writeln!(s, "#{c}");
    }
    if clip.fully_specified {
        s.push_str(":FULLY-SPECIFIED\n");
    }
    s.push_str(match clip.angle_unit {
        AngleUnit::Degrees => ":DEGREES\n",
        AngleUnit::Radians => ":RADIANS\n",
    });
    let offsets = skeleton.channel_offsets();
    let root_n = skeleton.root.order.len();
    let push = |s: &mut String, v: f64| {
        s.push(' ');
        let _ = match decimals {
            Some(d) => write!(s, "{v:.d$}"),
            None => write!(s, "{v}"),
        };
    };
    for f in 0..clip.frame_count() {
        let frame = clip.frame(f);
        let _ = writeln!(s, "{}", clip.first_frame + f as i64);
        if root_n > 0 {
            s.push_str("root");
            for &v in &frame[..root_n] {
                push(&mut s, v);
            }
            s.push('\n');
        }
        for (b, &o) in skeleton.bones.iter().zip(&offsets) {
            if b.dof.is_empty() {
                continue;
            }
            s.push_str(&b.name);
            for &v in &frame[o..o + b.dof.len()] {
                push(&mut s, v);
            }
            s.push('\n');
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::parse_asf;

    const TINY_ASF: &str = include_str!("../../../tests/fixtures/tiny.asf");
    const TINY_AMC: &str = include_str!("../../../tests/fixtures/tiny.amc");

    #[test]
    fn reads_frames_with_bones_in_any_order() {
        let s = parse_asf(TINY_ASF).unwrap();
        let c = parse_amc(TINY_AMC, &s, &AmcOptions::default()).unwrap();
        assert_eq!(c.frame_count(), 2);
        assert_eq!(c.first_frame, 1);
        assert!(c.fully_specified);
        assert_eq!(c.angle_unit, AngleUnit::Degrees);
        // Canonical layout: root order channels, then arm (rx), then hand (rz rx ry).
        assert_eq!(
            c.frame(0),
            &[90.0, 1.0, 2.0, 3.0, 0.0, 0.0, 90.0, 90.0, 90.0, 0.0]
        );
        assert_eq!(c.frame(1), &[0.0; 10]);
        assert_eq!(c.comments, vec!["!OML:ASF tiny.asf".to_string()]);
    }

    #[test]
    fn writing_then_parsing_gives_the_same_clip() {
        let s = parse_asf(TINY_ASF).unwrap();
        let c = parse_amc(TINY_AMC, &s, &AmcOptions::default()).unwrap();
        let again = parse_amc(write_amc(&c, &s).unwrap(), &s, &AmcOptions::default()).unwrap();
        assert_eq!(c, again);
    }

    #[test]
    fn radians_header_is_honoured() {
        let s = parse_asf(TINY_ASF).unwrap();
        let text = TINY_AMC.replace(":DEGREES", ":RADIANS");
        let c = parse_amc(&text, &s, &AmcOptions::default()).unwrap();
        assert_eq!(c.angle_unit, AngleUnit::Radians);
        assert!(write_amc(&c, &s).unwrap().contains(":RADIANS"));
    }

    #[test]
    fn validation_errors_name_the_line() {
        let s = parse_asf(TINY_ASF).unwrap();
        let o = AmcOptions::default();
        let e = parse_amc(TINY_AMC.replace("arm 90", "arm 90 1"), &s, &o).unwrap_err();
        assert_eq!(e.line, 6);
        assert!(e.cause.contains("1 dof but the line has 2 values"), "{e}");
        let e = parse_amc(TINY_AMC.replace("\n2\n", "\n3\n"), &s, &o).unwrap_err();
        assert_eq!(e.line, 8);
        assert!(e.cause.contains("does not follow frame 1"), "{e}");
        let e = parse_amc(TINY_AMC.replace("hand 0 0 0\n", ""), &s, &o).unwrap_err();
        assert_eq!(e.line, 8);
        assert!(e.cause.contains("missing hand"), "{e}");
        let e = parse_amc(TINY_AMC.replace("hand 90 90 0", "hand 90 NaN 0"), &s, &o).unwrap_err();
        assert_eq!(e.line, 7);
        assert!(e.cause.contains("not a finite number"), "{e}");
    }
}
