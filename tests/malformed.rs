//! Every file in `tests/malformed/` is rejected with an error that names its line and cause —
//! through the parser, through the file reader (which adds the file name) and through the CLI.

use bevy_motion_graph::formats::{read_amc, read_asf};
use std::path::PathBuf;

struct Case {
    file: PathBuf,
    line: usize,
    says: String,
}

fn cases() -> Vec<Case> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed");
    let manifest = std::fs::read_to_string(dir.join("expected.tsv")).unwrap();
    let cases: Vec<Case> = manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut parts = l.splitn(3, '\t');
            let file = dir.join(parts.next().unwrap());
            let line = parts.next().unwrap().parse().unwrap();
            let says = parts.next().unwrap().to_string();
            Case { file, line, says }
        })
        .collect();
    // Every broken file is listed, and every listed file exists.
    let on_disk = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            let p = e.as_ref().unwrap().path();
            matches!(p.extension().and_then(|e| e.to_str()), Some("asf" | "amc"))
        })
        .count();
    assert_eq!(on_disk, cases.len(), "expected.tsv must list every file");
    assert!(cases.len() >= 20);
    cases
}

fn tiny_skeleton() -> bevy_motion_graph::Skeleton {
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
            Ok(Err(e)) => e.to_string(),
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

#[test]
fn the_cli_reports_malformed_files_on_one_line_with_a_failing_exit_code() {
    let tiny = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tiny.asf");
    for case in cases() {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_mograph"));
        cmd.arg("inspect").arg(&case.file);
        if case.file.extension().unwrap() == "amc" {
            cmd.arg("--skeleton").arg(&tiny);
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(!out.status.success(), "{}", case.file.display());
        assert_eq!(
            out.status.code(),
            Some(1),
            "{}: {stderr}",
            case.file.display()
        );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.starts_with(&format!("{}:{}: ", case.file.display(), case.line)),
            "{stderr}"
        );
    }
}
