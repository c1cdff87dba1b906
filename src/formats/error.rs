//! Errors of the Acclaim parsers: every error names the file (when known), the line and the cause.

use std::fmt;
use std::path::{Path, PathBuf};

/// What went wrong while reading an ASF or AMC file, and where.
///
/// Displays as `FILE:LINE: cause` (or `line LINE: cause` when the text did not come from a
/// file), the form compilers use, so editors and terminals can jump to the spot. Code that
/// reacts to errors matches on [`ParseError::kind`]; `cause` is the sentence for people.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ParseError {
    /// The file the text came from, when the caller knows it (see [`ParseError::with_file`]).
    pub file: Option<PathBuf>,
    /// 1-based line number the error was found on (the last line for errors at end of file).
    pub line: usize,
    /// What kind of problem it is.
    pub kind: ParseErrorKind,
    /// What was expected or what was wrong, naming the token, bone or frame.
    pub cause: String,
}

/// The kinds of [`ParseError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ParseErrorKind {
    /// The bytes are not UTF-8 (a motion file must be text).
    Encoding,
    /// A token that should be a number is not one, or is NaN or infinite.
    Number,
    /// A number outside what it may be: a negative length, a non-positive unit or frame rate,
    /// limits whose minimum exceeds their maximum, `root` used as a bone name.
    Value,
    /// A word that is not one of those allowed here: a dof or order token, a unit, a field
    /// or header keyword, limits not written as `(min max)`.
    Token,
    /// The wrong number of values on a line (a direction without 3 numbers, limits that do
    /// not match the dof, a bone line with more or fewer values than its dof).
    Count,
    /// Something given twice that must be given once: a bone, a dof, a root order channel, a
    /// bone within one frame.
    Duplicate,
    /// A bone name the skeleton does not define.
    UnknownBone,
    /// A hierarchy that is not a tree rooted at `root` (two parents, a cycle, an unattached
    /// bone, `root` as a child).
    Hierarchy,
    /// A bone block without a required field (`name`, `direction`, `length`).
    MissingField,
    /// The text ends early: inside a block, in the middle of a frame, or before any bone or
    /// frame.
    Truncated,
    /// Frame numbers that do not count up by one.
    FrameNumber,
    /// A line where it cannot be: an unknown section, a field outside its block, a header
    /// keyword after the frames, a bone line before the first frame number.
    Structure,
}

impl ParseError {
    /// An error of `kind` on `line` (1-based) with the given cause.
    pub(crate) fn new(line: usize, kind: ParseErrorKind, cause: impl Into<String>) -> Self {
        Self {
            file: None,
            line,
            kind,
            // Whatever token the file held, the message stays one short line.
            cause: super::text::one_line(&cause.into()),
        }
    }

    /// Attaches the file name, so the error reads `FILE:LINE: cause`.
    pub fn with_file(mut self, file: impl AsRef<Path>) -> Self {
        self.file = Some(file.as_ref().to_path_buf());
        self
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(file) => write!(f, "{}:{}: {}", file.display(), self.line, self.cause),
            None => write!(f, "line {}: {}", self.line, self.cause),
        }
    }
}

/// Decodes `bytes` as UTF-8, or names the line of the first invalid byte.
pub(crate) fn decode_utf8(bytes: &[u8]) -> Result<&str, ParseError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let valid = &bytes[..e.valid_up_to()];
        let line = 1 + valid.iter().filter(|&&b| b == b'\n').count();
        ParseError::new(
            line,
            ParseErrorKind::Encoding,
            format!(
                "invalid UTF-8 (byte 0x{:02x} at offset {}); a motion file must be text",
                bytes[e.valid_up_to()],
                e.valid_up_to()
            ),
        )
    })
}

/// The largest magnitude a number in a skeleton or motion file may have. Real files stay far
/// below it (a million millimetres is a kilometre; a million degrees is meaningless already);
/// beyond it finite values overflow forward kinematics (a bone `length 1e308` posed NaN, a root
/// value of `1e41` posed infinity).
pub(crate) const MAX_FILE_VALUE: f64 = 1e7;

/// Parses one number token, rejecting NaN, infinities (which no pose or bone can hold) and
/// magnitudes beyond [`MAX_FILE_VALUE`].
pub(crate) fn parse_finite(token: &str, line: usize, what: &str) -> Result<f64, ParseError> {
    match token.parse::<f64>() {
        Ok(v) if v.abs() <= MAX_FILE_VALUE => Ok(v),
        Ok(v) if v.is_finite() => Err(ParseError::new(
            line,
            ParseErrorKind::Number,
            format!("{what}: `{token}` is beyond ±10,000,000, no length or angle a pose can hold"),
        )),
        Ok(_) => Err(ParseError::new(
            line,
            ParseErrorKind::Number,
            format!("{what}: `{token}` is not a finite number"),
        )),
        Err(_) => Err(ParseError::new(
            line,
            ParseErrorKind::Number,
            format!("{what}: expected a number, found `{token}`"),
        )),
    }
}
