//! Errors of the Acclaim parsers: every error names the file (when known), the line and the cause.

use std::fmt;
use std::path::{Path, PathBuf};

/// What went wrong while reading an ASF or AMC file, and where.
///
/// Displays as `FILE:LINE: cause` (or `LINE: cause` when the text did not come from a file), the
/// form compilers use, so editors and terminals can jump to the spot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ParseError {
    /// The file the text came from, when the caller knows it (see [`ParseError::with_file`]).
    pub file: Option<PathBuf>,
    /// 1-based line number the error was found on (the last line for errors at end of file).
    pub line: usize,
    /// What was expected or what was wrong.
    pub cause: String,
}

impl ParseError {
    /// An error on `line` (1-based) with the given cause.
    pub fn new(line: usize, cause: impl Into<String>) -> Self {
        Self {
            file: None,
            line,
            cause: cause.into(),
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
pub fn decode_utf8(bytes: &[u8]) -> Result<&str, ParseError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let valid = &bytes[..e.valid_up_to()];
        let line = 1 + valid.iter().filter(|&&b| b == b'\n').count();
        ParseError::new(
            line,
            format!(
                "invalid UTF-8 (byte 0x{:02x} at offset {}); Acclaim files are ASCII text",
                bytes[e.valid_up_to()],
                e.valid_up_to()
            ),
        )
    })
}

/// Parses one number token, rejecting NaN and infinities (which no pose or bone can hold).
pub(crate) fn parse_finite(token: &str, line: usize, what: &str) -> Result<f64, ParseError> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(ParseError::new(
            line,
            format!("{what}: `{token}` is not a finite number"),
        )),
        Err(_) => Err(ParseError::new(
            line,
            format!("{what}: expected a number, found `{token}`"),
        )),
    }
}
