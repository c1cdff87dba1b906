//! Shared helpers for the integration tests.
#![allow(dead_code)]

pub mod app;
#[cfg(feature = "cli")]
pub mod cli;
pub mod feet;
pub mod malformed;
pub mod mixamo;
pub mod mutate;

use std::path::PathBuf;

/// The CMU data folder (`$MOCAP_DIR`, default `../shared/mocap/cmu` beside the repository).
///
/// The tests that call it are `#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]`: a plain
/// `cargo test` lists them as ignored, and `cargo test -- --include-ignored` runs them, failing
/// here, by name, when the data is not there (never passing without having looked at it).
pub fn mocap_dir(test: &str) -> PathBuf {
    let dir = std::env::var_os("MOCAP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"));
    assert!(
        dir.is_dir(),
        "{test}: needs the CMU capture at {} (set MOCAP_DIR)",
        dir.display()
    );
    dir
}

/// The shared capture folder (`$MOCAP_ROOT`, default `../shared/mocap` beside the repository),
/// which holds `cmu/`, `bandai/` and `bvh-cmu/`. For `#[ignore]`d data tests, like
/// [`mocap_dir`].
pub fn mocap_root(test: &str) -> PathBuf {
    let dir = std::env::var_os("MOCAP_ROOT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap"));
    assert!(
        dir.join("bandai").is_dir(),
        "{test}: needs the shared capture at {} (set MOCAP_ROOT)",
        dir.display()
    );
    dir
}

/// CMU subject 16 (`$MOCAP_DIR/16`), which the data tests are written against.
pub fn cmu_16(test: &str) -> PathBuf {
    let dir = mocap_dir(test).join("16");
    assert!(dir.is_dir(), "{test}: no subject 16 in {}", dir.display());
    dir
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

/// The skeleton `scale` times its size.
pub fn scaled_skeleton(
    sk: &bevy_motion_graph::Skeleton,
    scale: f32,
) -> bevy_motion_graph::Skeleton {
    let bones = sk
        .bones()
        .iter()
        .map(|b| bevy_motion_graph::skeleton::Bone {
            offset: b.offset * scale,
            ..b.clone()
        })
        .collect();
    bevy_motion_graph::Skeleton::new(
        sk.name.clone(),
        bones,
        sk.rest_translation() * scale,
        sk.rest_orientation(),
    )
    .unwrap()
}
