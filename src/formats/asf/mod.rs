//! The Acclaim Skeleton File (`.asf`): parsing and writing.
//!
//! Follows the Acclaim spec as the CMU database uses it: `:version`, `:name`, `:units`,
//! `:documentation`, `:root`, `:bonedata` and `:hierarchy`, `#` comments anywhere.

mod bone;
mod channels;
mod compare;
mod euler;
mod file;
mod pose;
mod write;

pub(crate) use channels::axis_quat;
pub use channels::{AngleUnit, Axis, Dof, RotationOrder};
pub use compare::SkeletonDifference;
pub(crate) use euler::closest_euler;
pub(crate) use euler::quat_to_euler;
pub use file::{Asf, AsfBone, AsfRoot, Units};
pub use pose::pose_from_channels;
pub use write::write_asf;

use super::error::{MAX_FILE_VALUE, ParseError, ParseErrorKind, decode_utf8, parse_finite};

use bone::{PartialBone, finish_bone, parse_limits, vec3};
use std::collections::HashMap;

/// Parses an `.asf` file's text, or its bytes (checked to be UTF-8; the line of a bad byte is
/// reported).
pub fn parse_asf(text: impl AsRef<[u8]>) -> Result<Asf, ParseError> {
    parse_asf_text(decode_utf8(text.as_ref())?)
}

#[derive(Clone, Copy, PartialEq)]
enum Section {
    Start,
    Units,
    Documentation,
    Root,
    BoneData,
    Hierarchy,
}

/// The smallest `:units length` taken: one unit is then 254 m (`0.0254 / length`).
const MIN_UNITS_LENGTH: f64 = 1e-4;

fn parse_asf_text(text: &str) -> Result<Asf, ParseError> {
    let text = &*super::text::plain_text(text);
    let mut section = Section::Start;
    let mut version = String::new();
    let mut name = String::new();
    let mut units = Units::default();
    let mut documentation: Vec<&str> = Vec::new();
    let mut root = AsfRoot::default();
    let mut seen_root = false;
    let mut bones: Vec<AsfBone> = Vec::new();
    let mut bone_lines: Vec<usize> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut current: Option<PartialBone> = None;
    let mut in_limits = false;
    let mut hierarchy: Vec<(Option<usize>, Vec<usize>)> = Vec::new();
    let mut has_parent: Vec<bool> = Vec::new();
    let mut hierarchy_open = false;
    let mut hierarchy_closed = false;
    let mut hierarchy_line = 0;
    let mut seen_bonedata = false;
    let mut last_line = 1;

    for (idx, raw) in text.lines().enumerate() {
        let line = idx + 1;
        last_line = line;
        if section == Section::Documentation && !raw.trim_start().starts_with(':') {
            documentation.push(raw.trim());
            continue;
        }
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let tokens: Vec<&str> = content.split_whitespace().collect();
        let keyword = tokens[0];
        let args = &tokens[1..];

        if keyword.starts_with(':') {
            if let Some(b) = &current {
                return Err(ParseError::new(
                    line,
                    ParseErrorKind::Structure,
                    format!(
                        "bone block opened on line {} has no `end` before `{keyword}`",
                        b.begin_line
                    ),
                ));
            }
            if hierarchy_open {
                return Err(ParseError::new(
                    line,
                    ParseErrorKind::Structure,
                    format!("`:hierarchy` has no `end` before `{keyword}`"),
                ));
            }
            let rest = content[keyword.len()..].trim();
            section = match keyword {
                ":version" => {
                    version = rest.to_string();
                    Section::Start
                }
                ":name" => {
                    name = rest.to_string();
                    Section::Start
                }
                ":units" => Section::Units,
                ":documentation" => {
                    if !rest.is_empty() {
                        documentation.push(rest);
                    }
                    Section::Documentation
                }
                ":root" => {
                    seen_root = true;
                    Section::Root
                }
                ":bonedata" => {
                    seen_bonedata = true;
                    Section::BoneData
                }
                ":hierarchy" => {
                    hierarchy_line = line;
                    Section::Hierarchy
                }
                other => {
                    return Err(ParseError::new(
                        line,
                        ParseErrorKind::Structure,
                        format!("unknown section `{other}`"),
                    ));
                }
            };
            continue;
        }

        match section {
            Section::Start => {
                return Err(ParseError::new(
                    line,
                    ParseErrorKind::Structure,
                    format!("`{keyword}` outside any section (expected a `:keyword` line)"),
                ));
            }
            Section::Documentation => unreachable!("documentation lines are taken above"),
            Section::Units => {
                let want_one = |what: &str| -> Result<&str, ParseError> {
                    match args {
                        [v] => Ok(v),
                        _ => Err(ParseError::new(
                            line,
                            ParseErrorKind::Count,
                            format!("units: `{what}` takes one value, found {}", args.len()),
                        )),
                    }
                };
                match keyword {
                    "mass" => units.mass = parse_finite(want_one("mass")?, line, "units mass")?,
                    "length" => {
                        let v = parse_finite(want_one("length")?, line, "units length")?;
                        // Metres per unit are 0.0254 / length: outside this range they are
                        // not finite (1e-320 gave infinity) or nothing a skeleton is measured in.
                        if !(MIN_UNITS_LENGTH..=MAX_FILE_VALUE).contains(&v) {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Value,
                                format!(
                                    "units length must be between {MIN_UNITS_LENGTH} and 10,000,000, found {v:?}"
                                ),
                            ));
                        }
                        units.length = v;
                    }
                    "angle" => {
                        units.angle = match want_one("angle")?.to_ascii_lowercase().as_str() {
                            "deg" | "degree" | "degrees" => AngleUnit::Degrees,
                            "rad" | "radian" | "radians" => AngleUnit::Radians,
                            other => {
                                return Err(ParseError::new(
                                    line,
                                    ParseErrorKind::Token,
                                    format!(
                                        "units angle: expected `deg` or `rad`, found `{other}`"
                                    ),
                                ));
                            }
                        }
                    }
                    other => {
                        return Err(ParseError::new(
                            line,
                            ParseErrorKind::Token,
                            format!("units: unknown unit `{other}` (expected mass, length, angle)"),
                        ));
                    }
                }
            }
            Section::Root => match keyword {
                "order" => {
                    let mut order = Vec::with_capacity(args.len());
                    for t in args {
                        let dof = Dof::parse(t).filter(|d| *d != Dof::L).ok_or_else(|| {
                            ParseError::new(
                                line,
                                ParseErrorKind::Token,
                                format!("root order: `{t}` is not one of TX TY TZ RX RY RZ"),
                            )
                        })?;
                        if order.contains(&dof) {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Duplicate,
                                format!("root order: `{t}` appears twice"),
                            ));
                        }
                        order.push(dof);
                    }
                    root.order = order;
                }
                "axis" => {
                    root.axis = match args {
                        [t] => RotationOrder::parse(t).ok_or_else(|| {
                            ParseError::new(
                                line,
                                ParseErrorKind::Token,
                                format!("root axis: `{t}` is not a permutation of XYZ"),
                            )
                        })?,
                        _ => {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Count,
                                "root axis: expected one order token",
                            ));
                        }
                    }
                }
                "position" => root.position = vec3(args, line, "root position")?,
                "orientation" => root.orientation = vec3(args, line, "root orientation")?,
                other => {
                    return Err(ParseError::new(
                        line,
                        ParseErrorKind::Token,
                        format!(
                            "root: unknown field `{other}` (expected order, axis, position, orientation)"
                        ),
                    ));
                }
            },
            Section::BoneData => {
                if keyword == "begin" {
                    if let Some(b) = &current {
                        return Err(ParseError::new(
                            line,
                            ParseErrorKind::Structure,
                            format!(
                                "`begin` inside the bone block opened on line {}",
                                b.begin_line
                            ),
                        ));
                    }
                    current = Some(PartialBone {
                        begin_line: line,
                        ..Default::default()
                    });
                    in_limits = false;
                    continue;
                }
                let Some(b) = current.as_mut() else {
                    return Err(ParseError::new(
                        line,
                        ParseErrorKind::Structure,
                        format!("`{keyword}` outside a `begin … end` bone block"),
                    ));
                };
                if keyword.starts_with('(') && in_limits {
                    parse_limits(content, line, &mut b.limits)?;
                    continue;
                }
                in_limits = false;
                match keyword {
                    "end" => {
                        let b = current.take().unwrap_or_default();
                        let bone = finish_bone(b, line)?;
                        if names.insert(bone.name.clone(), bones.len()).is_some() {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Duplicate,
                                format!("bone `{}` is defined twice", bone.name),
                            ));
                        }
                        bones.push(bone);
                        bone_lines.push(line);
                    }
                    "id" => {
                        b.id = Some(match args {
                            [t] => t.parse::<i64>().map_err(|_| {
                                ParseError::new(
                                    line,
                                    ParseErrorKind::Number,
                                    format!("id: expected an integer, found `{t}`"),
                                )
                            })?,
                            _ => {
                                return Err(ParseError::new(
                                    line,
                                    ParseErrorKind::Count,
                                    "id: expected one integer",
                                ));
                            }
                        })
                    }
                    "name" => match args {
                        [t] if *t != "root" => b.name = Some(t.to_string()),
                        [_] => {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Value,
                                "name: `root` is reserved for the root",
                            ));
                        }
                        _ => {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Count,
                                "name: expected one word",
                            ));
                        }
                    },
                    "direction" => b.direction = Some(vec3(args, line, "direction")?),
                    "length" => {
                        b.length = Some(match args {
                            [t] => {
                                let v = parse_finite(t, line, "length")?;
                                if v < 0.0 {
                                    return Err(ParseError::new(
                                        line,
                                        ParseErrorKind::Value,
                                        format!("length must not be negative, found {v}"),
                                    ));
                                }
                                v
                            }
                            _ => {
                                return Err(ParseError::new(
                                    line,
                                    ParseErrorKind::Count,
                                    "length: expected one number",
                                ));
                            }
                        })
                    }
                    "axis" => {
                        if args.len() != 4 {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Count,
                                format!(
                                    "axis: expected 3 angles and an order token, found {} values",
                                    args.len()
                                ),
                            ));
                        }
                        let angles = vec3(&args[..3], line, "axis")?;
                        let order = RotationOrder::parse(args[3]).ok_or_else(|| {
                            ParseError::new(
                                line,
                                ParseErrorKind::Token,
                                format!("axis: `{}` is not a permutation of XYZ", args[3]),
                            )
                        })?;
                        b.axis = Some((angles, order));
                    }
                    "dof" => {
                        if args.is_empty() {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Count,
                                "dof: expected at least one channel",
                            ));
                        }
                        for t in args {
                            let d = Dof::parse(t).ok_or_else(|| {
                                ParseError::new(
                                    line,
                                    ParseErrorKind::Token,
                                    format!("dof: `{t}` is not one of rx ry rz tx ty tz l"),
                                )
                            })?;
                            if b.dof.contains(&d) {
                                return Err(ParseError::new(
                                    line,
                                    ParseErrorKind::Duplicate,
                                    format!("dof: `{t}` appears twice"),
                                ));
                            }
                            b.dof.push(d);
                        }
                    }
                    "limits" => {
                        b.limits_line = line;
                        parse_limits(content["limits".len()..].trim(), line, &mut b.limits)?;
                        in_limits = true;
                    }
                    other => {
                        let rest = content[other.len()..].trim().to_string();
                        b.extra.push((other.to_string(), rest));
                    }
                }
            }
            Section::Hierarchy => match keyword {
                "begin" if !hierarchy_open && !hierarchy_closed => hierarchy_open = true,
                "end" if hierarchy_open => {
                    hierarchy_open = false;
                    hierarchy_closed = true;
                }
                _ if !hierarchy_open => {
                    return Err(ParseError::new(
                        line,
                        ParseErrorKind::Structure,
                        format!("hierarchy: expected `begin`, found `{keyword}`"),
                    ));
                }
                _ => {
                    let lookup = |n: &str| -> Result<usize, ParseError> {
                        names.get(n).copied().ok_or_else(|| {
                            ParseError::new(
                                line,
                                ParseErrorKind::UnknownBone,
                                format!("hierarchy: unknown bone `{n}`"),
                            )
                        })
                    };
                    let parent = if keyword == "root" {
                        None
                    } else {
                        Some(lookup(keyword)?)
                    };
                    if args.is_empty() {
                        return Err(ParseError::new(
                            line,
                            ParseErrorKind::Hierarchy,
                            format!("hierarchy: `{keyword}` is listed with no children"),
                        ));
                    }
                    let mut children = Vec::with_capacity(args.len());
                    for c in args {
                        if *c == "root" {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Hierarchy,
                                "hierarchy: `root` cannot be a child",
                            ));
                        }
                        let ci = lookup(c)?;
                        // A flag per bone, not a scan of the lines so far (100,000 bones took
                        // 12 s).
                        if has_parent.len() <= ci {
                            has_parent.resize(bones.len().max(ci + 1), false);
                        }
                        if std::mem::replace(&mut has_parent[ci], true) {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Hierarchy,
                                format!("hierarchy: bone `{c}` already has a parent"),
                            ));
                        }
                        if parent == Some(ci) {
                            return Err(ParseError::new(
                                line,
                                ParseErrorKind::Hierarchy,
                                format!("hierarchy: bone `{c}` is its own parent"),
                            ));
                        }
                        children.push(ci);
                    }
                    hierarchy.push((parent, children));
                }
            },
        }
    }

    if let Some(b) = &current {
        return Err(ParseError::new(
            last_line,
            ParseErrorKind::Truncated,
            format!(
                "end of file inside the bone block opened on line {}",
                b.begin_line
            ),
        ));
    }
    if hierarchy_open {
        return Err(ParseError::new(
            last_line,
            ParseErrorKind::Truncated,
            format!("end of file inside `:hierarchy` (opened on line {hierarchy_line})"),
        ));
    }
    if !seen_bonedata || bones.is_empty() {
        return Err(ParseError::new(
            last_line,
            ParseErrorKind::Truncated,
            "no bones: the file has no `:bonedata` section with `begin … end` blocks",
        ));
    }
    let _ = seen_root;
    let err_line = if hierarchy_line > 0 {
        hierarchy_line
    } else {
        last_line
    };
    Asf::new(
        version,
        name,
        units,
        documentation.join("\n").trim().to_string(),
        root,
        bones,
        hierarchy,
    )
    .map_err(|cause| ParseError::new(err_line, ParseErrorKind::Hierarchy, cause.to_string()))
}

#[cfg(test)]
mod tests {
    use super::Axis;
    use super::*;

    const TINY: &str = include_str!("../../../tests/fixtures/tiny.asf");

    #[test]
    fn parses_every_section_of_the_fixture() {
        let s = parse_asf(TINY).unwrap();
        assert_eq!(s.version, "1.10");
        assert_eq!(s.name, "tiny");
        assert_eq!(s.units.length, 1.0);
        assert_eq!(s.units.angle, AngleUnit::Degrees);
        assert_eq!(s.documentation, "Free text # with a hash\nover two lines");
        assert_eq!(
            s.root.order,
            vec![Dof::Ry, Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Rz]
        );
        assert_eq!(s.bones.len(), 3);
        let hip = &s.bones[0];
        assert!(hip.dof.is_empty() && hip.limits.is_empty());
        let arm = &s.bones[1];
        assert_eq!(arm.axis, [90.0, 0.0, 90.0]);
        assert_eq!(arm.axis_order.0, [Axis::Z, Axis::Y, Axis::X]);
        let hand = &s.bones[2];
        assert_eq!(hand.dof, vec![Dof::Rz, Dof::Rx, Dof::Ry]);
        assert_eq!(hand.limits[0], (-90.0, 90.0));
        assert_eq!(hand.limits[1], (f64::NEG_INFINITY, f64::INFINITY));
        assert_eq!(hand.limits[2], (-45.5, 45.5));
        assert_eq!(hand.parent, Some(1));
        assert_eq!(arm.parent, None);
        assert_eq!(s.channel_count(), 6 + 1 + 3);
        assert!((s.scale - 0.0254).abs() < 1e-12);
    }

    #[test]
    fn writing_then_parsing_gives_the_same_skeleton() {
        let s = parse_asf(TINY).unwrap();
        let again = parse_asf(write_asf(&s)).unwrap();
        assert_eq!(s, again);
    }

    #[test]
    fn radians_and_unknown_extra_fields_are_kept() {
        let text = TINY
            .replace("angle deg", "angle rad")
            .replace("     length 5\n", "     length 5\n     bodymass 3.5\n");
        let s = parse_asf(&text).unwrap();
        assert_eq!(s.units.angle, AngleUnit::Radians);
        assert_eq!(
            s.bones[2].extra,
            vec![("bodymass".to_string(), "3.5".to_string())]
        );
        assert_eq!(parse_asf(write_asf(&s)).unwrap(), s);
    }

    #[test]
    fn errors_name_the_line() {
        let bad = TINY.replace("dof rz rx ry", "dof rz rq ry");
        let e = parse_asf(&bad).unwrap_err();
        assert_eq!(e.line, 40);
        assert!(e.cause.contains("`rq`"), "{e}");
        let e = parse_asf(TINY.replace("arm hand", "arm foot")).unwrap_err();
        assert!(e.cause.contains("unknown bone `foot`"), "{e}");
        assert_eq!(e.line, 48);
    }
}
