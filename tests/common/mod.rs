//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The CMU data folder (`$MOCAP_DIR`, default `../shared/mocap/cmu` beside the repository), or
/// `None` after printing that the test skipped. With `MOCAP_REQUIRED=1` a missing folder fails.
pub fn mocap_dir(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("MOCAP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"));
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("MOCAP_REQUIRED").is_ok_and(|v| v == "1") {
        panic!(
            "{test}: MOCAP_REQUIRED=1 but the mocap folder {} does not exist",
            dir.display()
        );
    }
    eprintln!(
        "{test}: skipped: no mocap folder at {} (set MOCAP_DIR)",
        dir.display()
    );
    None
}

/// The subject folders (those holding an `.asf`) under `dir`, sorted.
pub fn subjects(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("mocap dir readable")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && bevy_motion_graph::formats::only_asf_in(p).is_ok())
        .collect();
    out.sort();
    out
}

/// The bundled synthetic sample.
pub fn sample_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample")
}
