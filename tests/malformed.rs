//! Every file in `tests/malformed/` is rejected with an error that names its file, line, kind
//! and cause, through the file reader (which adds the file name); `tests/cli.rs` checks that the
//! CLI reports each on one line.

mod common;

use bevy_motion_graph::formats::{ReadError, read_amc, read_asf};
use common::malformed::cases;
use std::path::PathBuf;

fn tiny_skeleton() -> bevy_motion_graph::formats::Asf {
    read_asf(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tiny.asf")).unwrap()
}

#[test]
fn every_malformed_file_is_an_error_naming_file_line_and_cause() {
    let skeleton = tiny_skeleton();
    let mut failures = Vec::new();
    for case in cases() {
        let is_asf = case.file.extension().unwrap() == "asf";
        let result = std::panic::catch_unwind(|| {
            if is_asf {
                read_asf(&case.file).map(|_| ())
            } else {
                read_amc(&case.file, &skeleton, 120.0).map(|_| ())
            }
        });
        let message = match result {
            Err(_) => {
                failures.push(format!("{}: panicked", case.file.display()));
                continue;
            }
            Ok(Ok(())) => {
                failures.push(format!("{}: parsed without error", case.file.display()));
                continue;
            }
            Ok(Err(e)) => {
                let kind = match &e {
                    ReadError::Parse(p) => format!("{:?}", p.kind),
                    other => format!("not a parse error: {other}"),
                };
                if kind != case.kind {
                    failures.push(format!(
                        "{}: kind {kind}, expected {}",
                        case.file.display(),
                        case.kind
                    ));
                }
                e.to_string()
            }
        };
        let prefix = format!("{}:{}: ", case.file.display(), case.line);
        if !message.starts_with(&prefix) || !message.contains(&case.says) {
            failures.push(format!(
                "{}\n    got:      {message}\n    expected: {prefix}…{}…",
                case.file.display(),
                case.says
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// What real files carry and the parsers once refused or echoed: a UTF-8 byte-order mark and
/// old Mac (CR-only) line ends are read; a 4-million-character token and a NUL byte come back
/// cut and escaped, in one short line.
#[test]
fn marks_line_ends_long_tokens_and_control_bytes() {
    let fixtures = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let asf = std::fs::read_to_string(fixtures.join("tiny.asf")).unwrap();
    let amc = std::fs::read_to_string(fixtures.join("tiny.amc")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = tmp.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let skeleton = tiny_skeleton();
    for (name, text) in [
        ("bom.asf", format!("\u{feff}{asf}")),
        ("cr.asf", asf.replace('\n', "\r")),
    ] {
        let s = read_asf(write(name, &text)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.bones.len(), skeleton.bones.len(), "{name}");
    }
    let plain = read_amc(write("plain.amc", &amc), &skeleton, 120.0).unwrap();
    for (name, text) in [
        ("bom.amc", format!("\u{feff}{amc}")),
        ("cr.amc", amc.replace('\n', "\r")),
    ] {
        let c = read_amc(write(name, &text), &skeleton, 120.0)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(c.data(), plain.data(), "{name}");
    }
    let long = "x".repeat(4_000_000);
    for (name, text, says) in [
        (
            "long.amc",
            amc.replacen("hand 90 90 0", &format!("{long} 90 90 0"), 1),
            "… (3,99",
        ),
        (
            "nul.amc",
            amc.replacen("hand 90 90 0", "ha\0nd 90 90 0", 1),
            "unknown bone `ha\\u{0}nd`",
        ),
    ] {
        let e = read_amc(write(name, &text), &skeleton, 120.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{name}: {e}");
        assert!(
            e.chars().count() < 300 + 100,
            "{name}: {} characters",
            e.len()
        );
        assert!(!e.contains('\0') && !e.contains('\n'), "{name}: {e:?}");
    }
}
