//! Mutation fuzzing of everything that reads a file: the ASF, AMC and BVH parsers and the
//! `.mgraph` loader, over real files (the bundled sample, the test fixtures, the malformed
//! corpus). A mutated file must give a value or one clean error line: no panic, no error over
//! 400 characters or holding a control character, and what parses poses finitely (forward
//! kinematics of its frames; a random walk on a loaded graph).
//!
//! A few seconds in CI (`FUZZ_CASES` cases per target, 96 by default); a long campaign runs
//! each target for `FUZZ_SECONDS` seconds instead, e.g.
//! `FUZZ_SECONDS=600 cargo test --release --test fuzz -- --nocapture`.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::bvh::acclaim_to_bvh;
use bevy_motion_graph::formats::{
    AmcOptions, parse_amc, parse_asf, parse_bvh, read_amc, read_asf, write_bvh,
};
use bevy_motion_graph::graph::{GraphParams, MotionGraph, build_graph};
use bevy_motion_graph::skeleton::{JointTransforms, Pose, forward_kinematics};
use bevy_motion_graph::synthesis::{BlendCurve, PoseTable, SynthesisOptions, synthesize};
use common::mutate::{campaign, clean};
use std::path::{Path, PathBuf};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// The seeds of one kind: the bundled and fixture files of that extension, and the malformed
/// corpus's.
fn seeds(extension: &str, extra: &[PathBuf]) -> Vec<Vec<u8>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/malformed");
    let mut malformed: Vec<PathBuf> = Vec::new();
    for dir in [root.clone(), root.join("bvh")] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|e| e == extension) {
                malformed.push(p);
            }
        }
    }
    malformed.sort();
    // The well-formed files weigh as much as the malformed corpus together, so about half the
    // cases start from a file that parses (and gentle changes keep many of them parsing).
    let copies = (malformed.len() / extra.len().max(1)).max(1);
    let read = |p: &PathBuf| std::fs::read(p).unwrap();
    let mut out: Vec<Vec<u8>> = Vec::new();
    for _ in 0..copies {
        out.extend(extra.iter().map(read));
    }
    out.extend(malformed.iter().map(read));
    out
}

/// The first `frames` frames of an AMC text (header included).
fn head_amc(path: &Path, frames: usize) -> Vec<u8> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::new();
    let mut seen = 0;
    for line in text.lines() {
        if line.trim().parse::<u64>().is_ok() {
            seen += 1;
            if seen > frames {
                break;
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    out.into_bytes()
}

fn finite_fk(skeleton: &bevy_motion_graph::Skeleton, pose: &Pose) -> Result<(), String> {
    let mut out = JointTransforms::default();
    forward_kinematics(skeleton, pose, &mut out);
    match out.positions.iter().position(|p| !p.is_finite()) {
        Some(j) => Err(format!("joint {j} posed at {:?}", out.positions[j])),
        None => Ok(()),
    }
}

#[test]
fn mutated_asf_files_parse_or_fail_cleanly() {
    let sample = common::sample_dir().join("sample.asf");
    let seeds = seeds("asf", &[sample, fixtures().join("tiny.asf")]);
    campaign("asf", &seeds, 96, 15, &|bytes| match parse_asf(bytes) {
        Ok(s) => finite_fk(&s, &Pose::rest(&s)).map(|()| true),
        Err(e) => clean(&e.to_string()),
    });
}

#[test]
fn mutated_amc_files_parse_or_fail_cleanly() {
    let tiny = read_asf(fixtures().join("tiny.asf")).unwrap();
    let sample = read_asf(common::sample_dir().join("sample.asf")).unwrap();
    let walk = head_amc(&common::sample_dir().join("sample_walk_01.amc"), 40);
    let mut tiny_seeds = seeds("amc", &[fixtures().join("tiny.amc")]);
    tiny_seeds.push(std::fs::read(fixtures().join("tiny.amc")).unwrap());
    let options = AmcOptions::default();
    // The last number: how many of the 96 fixed cases must parse (43 and 10 do).
    for (name, skeleton, seeds, min_parsed) in [
        ("amc (sample)", &sample, vec![walk], 35),
        ("amc (tiny)", &tiny, tiny_seeds, 8),
    ] {
        campaign(
            name,
            &seeds,
            96,
            min_parsed,
            &|bytes| match parse_amc(bytes, skeleton, &options) {
                Ok(clip) => {
                    let clip = clip.to_clip(skeleton);
                    for f in 0..clip.frame_count().min(50) {
                        finite_fk(skeleton, &clip.pose(f))?;
                    }
                    Ok(true)
                }
                Err(e) => clean(&e.to_string()),
            },
        );
    }
}

#[test]
fn mutated_bvh_files_parse_or_fail_cleanly() {
    let dir = common::sample_dir();
    let s = read_asf(dir.join("sample.asf")).unwrap();
    let clip = read_amc(dir.join("sample_walk_01.amc"), &s, 120.0)
        .unwrap()
        .to_clip(&s);
    let clip =
        bevy_motion_graph::Clip::from_poses(clip.name.clone(), clip.fps, &clip.poses()[..30]);
    let sample_bvh = write_bvh(&acclaim_to_bvh(&s, &clip).unwrap()).into_bytes();
    let mut all = seeds("bvh", &[]);
    // As `seeds` weighs its well-formed files: as many copies as malformed ones.
    let malformed = all.len();
    all.extend(std::iter::repeat_n(sample_bvh, malformed.max(1)));
    campaign("bvh", &all, 96, 16, &|bytes| match parse_bvh(bytes) {
        Ok(b) => {
            let mut pose = bevy_motion_graph::formats::bvh::fk::BvhPose::default();
            for f in 0..b.frame_count().min(50) {
                bevy_motion_graph::formats::bvh::fk::bvh_forward_kinematics(&b, f, &mut pose);
                if let Some(p) = pose.positions.iter().find(|p| !p.is_finite()) {
                    return Err(format!("frame {f}: a joint at {p:?}"));
                }
            }
            Ok(true)
        }
        Err(e) => clean(&e.to_string()),
    });
}

/// A mutated `.mgraph` either fails to load (or to fit its database) with a clean error, or
/// loads, fits, and plays a random walk of finite poses.
#[test]
fn mutated_graph_files_load_or_fail_cleanly() {
    let dir = common::sample_dir();
    let full = Database::load_dir(&dir, None, 120.0).unwrap();
    // Two short clips keep each case fast.
    let clips = full
        .clips
        .iter()
        .take(2)
        .map(|c| bevy_motion_graph::Clip::from_poses(c.name.clone(), c.fps, &c.poses()[..400]))
        .collect();
    let db = Database::new(full.skeleton.clone(), clips).unwrap();
    let graph = build_graph(&db, &GraphParams::default()).unwrap();
    let bytes = graph.to_bytes().unwrap();
    campaign("mgraph", &[bytes], 96, 25, &|bytes| {
        let g = match MotionGraph::from_bytes(bytes) {
            Ok(g) => g,
            Err(e) => return clean(&e.to_string()),
        };
        if let Err(e) = g.check_database(&db) {
            return clean(&e.to_string());
        }
        let options = SynthesisOptions {
            frames: 240,
            seed: Some(1),
            curve: BlendCurve::Sine,
            ..Default::default()
        };
        let walk = synthesize(&db, &g, &PoseTable::new(&db), &options);
        for (f, pose) in walk.poses.iter().enumerate() {
            if !pose.root_translation.is_finite() || pose.rotations.iter().any(|q| !q.is_finite()) {
                return Err(format!("frame {f} of the walk is not finite"));
            }
        }
        Ok(true)
    });
}
