//! One `begin … end` block of `:bonedata`: the fields read so far, their number parsing, and
//! the checks that make it an [`AsfBone`].

use super::super::error::{ParseError, ParseErrorKind, parse_finite};
use super::{AsfBone, Dof, RotationOrder};

/// A bone block being read.
#[derive(Default)]
pub(super) struct PartialBone {
    pub(super) begin_line: usize,
    pub(super) id: Option<i64>,
    pub(super) name: Option<String>,
    pub(super) direction: Option<[f64; 3]>,
    pub(super) length: Option<f64>,
    pub(super) axis: Option<([f64; 3], RotationOrder)>,
    pub(super) dof: Vec<Dof>,
    pub(super) limits: Vec<(f64, f64)>,
    pub(super) limits_line: usize,
    pub(super) extra: Vec<(String, String)>,
}

pub(super) fn vec3(tokens: &[&str], line: usize, what: &str) -> Result<[f64; 3], ParseError> {
    if tokens.len() != 3 {
        return Err(ParseError::new(
            line,
            ParseErrorKind::Count,
            format!("{what}: expected 3 numbers, found {}", tokens.len()),
        ));
    }
    Ok([
        parse_finite(tokens[0], line, what)?,
        parse_finite(tokens[1], line, what)?,
        parse_finite(tokens[2], line, what)?,
    ])
}

fn parse_limit_value(token: &str, line: usize) -> Result<f64, ParseError> {
    match token.parse::<f64>() {
        Ok(v) if !v.is_nan() => Ok(v),
        _ => Err(ParseError::new(
            line,
            ParseErrorKind::Number,
            format!("limits: expected a number or `inf`, found `{token}`"),
        )),
    }
}

/// Reads `(min max)` pairs from the text of a `limits` line (or its continuation).
pub(super) fn parse_limits(
    text: &str,
    line: usize,
    out: &mut Vec<(f64, f64)>,
) -> Result<(), ParseError> {
    let mut rest = text.trim();
    while !rest.is_empty() {
        let Some(open) = rest.strip_prefix('(') else {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Token,
                format!("limits: expected `(min max)`, found `{rest}`"),
            ));
        };
        let Some(close) = open.find(')') else {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Token,
                "limits: `(` without a closing `)`",
            ));
        };
        let inner: Vec<&str> = open[..close].split_whitespace().collect();
        if inner.len() != 2 {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Count,
                format!(
                    "limits: expected 2 numbers in parentheses, found {}",
                    inner.len()
                ),
            ));
        }
        let (lo, hi) = (
            parse_limit_value(inner[0], line)?,
            parse_limit_value(inner[1], line)?,
        );
        if lo > hi {
            return Err(ParseError::new(
                line,
                ParseErrorKind::Value,
                format!("limits: minimum {lo} is greater than maximum {hi}"),
            ));
        }
        out.push((lo, hi));
        rest = open[close + 1..].trim_start();
    }
    Ok(())
}

/// The finished bone of a block: its required fields present, one limit per dof.
pub(super) fn finish_bone(b: PartialBone, line: usize) -> Result<AsfBone, ParseError> {
    let missing = |what: &str| {
        ParseError::new(
            line,
            ParseErrorKind::MissingField,
            format!("bone block opened on line {} has no `{what}`", b.begin_line),
        )
    };
    let name = b.name.clone().ok_or_else(|| missing("name"))?;
    let direction = b.direction.ok_or_else(|| missing("direction"))?;
    let length = b.length.ok_or_else(|| missing("length"))?;
    let (axis, axis_order) = b.axis.unwrap_or(([0.0; 3], RotationOrder::XYZ));
    if !b.limits.is_empty() && b.limits.len() != b.dof.len() {
        return Err(ParseError::new(
            b.limits_line,
            ParseErrorKind::Count,
            format!(
                "bone `{name}`: {} limits for {} dof",
                b.limits.len(),
                b.dof.len()
            ),
        ));
    }
    Ok(AsfBone {
        id: b.id,
        name,
        direction,
        length,
        axis,
        axis_order,
        dof: b.dof,
        limits: b.limits,
        parent: None,
        extra: b.extra,
    })
}
