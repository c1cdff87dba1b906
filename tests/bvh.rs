//! BVH reading and writing: every broken file in `tests/malformed/bvh/` is an error naming its
//! file, line, kind and cause; parse → write → parse is exact (random hierarchies and motions,
//! and the shared files); every frame of the shared BVH capture parses, and its forward
//! kinematics equals an independent 4×4-matrix implementation of the convention.

mod common;

use bevy_motion_graph::formats::bvh::acclaim_to_bvh;
use bevy_motion_graph::formats::bvh::fk::{BvhPose, bvh_forward_kinematics};
use bevy_motion_graph::formats::{
    Bvh, BvhChannel, BvhJoint, ReadError, files_with_extension, parse_bvh, read_bvh, write_bvh,
};
use bevy_motion_graph::formats::{read_amc, read_asf};
use bevy_motion_graph::skeleton::{JointTransforms, forward_kinematics};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

#[test]
fn every_malformed_bvh_is_an_error_naming_file_line_kind_and_cause() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed/bvh");
    let manifest = std::fs::read_to_string(dir.join("expected.tsv")).unwrap();
    let mut failures = Vec::new();
    let mut listed = 0;
    for l in manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let mut parts = l.splitn(4, '\t');
        let file = dir.join(parts.next().unwrap());
        let line: usize = parts.next().unwrap().parse().unwrap();
        let kind = parts.next().unwrap();
        let says = parts.next().unwrap();
        listed += 1;
        let result = std::panic::catch_unwind(|| read_bvh(&file));
        let e = match result {
            Err(_) => {
                failures.push(format!("{}: panicked", file.display()));
                continue;
            }
            Ok(Ok(_)) => {
                failures.push(format!("{}: parsed without error", file.display()));
                continue;
            }
            Ok(Err(ReadError::Parse(e))) => e,
            Ok(Err(other)) => {
                failures.push(format!("{}: not a parse error: {other}", file.display()));
                continue;
            }
        };
        let message = e.to_string();
        let prefix = format!("{}:{line}: ", file.display());
        if !message.starts_with(&prefix)
            || !message.contains(says)
            || format!("{:?}", e.kind) != kind
        {
            failures.push(format!(
                "{}\n    got:      {message} ({:?})\n    expected: {prefix}…{says}… ({kind})",
                file.display(),
                e.kind
            ));
        }
    }
    let on_disk = files_with_extension(&dir, "bvh").unwrap().len();
    assert_eq!(on_disk, listed, "expected.tsv must list every file");
    assert!(listed >= 20);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// A 4×4 homogeneous matrix, row-major, on column vectors.
type M4 = [[f64; 4]; 4];

fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn translation(t: [f64; 3]) -> M4 {
    [
        [1.0, 0.0, 0.0, t[0]],
        [0.0, 1.0, 0.0, t[1]],
        [0.0, 0.0, 1.0, t[2]],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

/// The elementary rotation about `axis` by `degrees`, written out.
fn rotation(axis: usize, degrees: f64) -> M4 {
    let (s, c) = degrees.to_radians().sin_cos();
    match axis {
        0 => [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, c, -s, 0.0],
            [0.0, s, c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
        1 => [
            [c, 0.0, s, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [-s, 0.0, c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
        _ => [
            [c, -s, 0.0, 0.0],
            [s, c, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ],
    }
}

/// World matrices of every joint of frame `f`: `M = M_parent · T · R`, `T` the offset with each
/// position channel replacing its component, `R` the rotation channels multiplied in order.
fn reference_fk(bvh: &Bvh, f: usize) -> Vec<M4> {
    let row = bvh.frame(f);
    let mut world: Vec<M4> = Vec::with_capacity(bvh.joints.len());
    for joint in &bvh.joints {
        let mut t = joint.offset;
        let mut r = translation([0.0; 3]);
        for (k, c) in joint.channels.iter().enumerate() {
            let v = row[joint.first_channel + k];
            match c {
                BvhChannel::Xposition => t[0] = v,
                BvhChannel::Yposition => t[1] = v,
                BvhChannel::Zposition => t[2] = v,
                BvhChannel::Xrotation => r = mul(&r, &rotation(0, v)),
                BvhChannel::Yrotation => r = mul(&r, &rotation(1, v)),
                BvhChannel::Zrotation => r = mul(&r, &rotation(2, v)),
            }
        }
        let local = mul(&translation(t), &r);
        world.push(match joint.parent {
            Some(p) => mul(&world[p], &local),
            None => local,
        });
    }
    world
}

/// Parses every `.bvh` in `dir` once: checks that the unit guessed for each is `unit`, and
/// compares FK with the reference on every frame, in metres at that guessed unit. Returns the
/// frames checked, the largest difference (m) and the range of first-frame heights (m).
fn check_folder(dir: &Path, unit: &str) -> (usize, f64, f64, f64) {
    let files = files_with_extension(dir, "bvh").unwrap();
    assert!(!files.is_empty(), "no .bvh files in {}", dir.display());
    let (mut frames, mut worst) = (0, 0.0f64);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    let mut pose = BvhPose::default();
    for path in files {
        let bvh = read_bvh(&path).unwrap_or_else(|e| panic!("{e}"));
        let guess = bvh.guess_unit().unwrap();
        assert_eq!(guess.name, unit, "{}", path.display());
        let metres_per_unit = guess.metres;
        let height = bvh.pose_height() * metres_per_unit;
        (lo, hi) = (lo.min(height), hi.max(height));
        for f in 0..bvh.frame_count() {
            bvh_forward_kinematics(&bvh, f, &mut pose);
            let reference = reference_fk(&bvh, f);
            for (j, m) in reference.iter().enumerate() {
                let want = [m[0][3], m[1][3], m[2][3]];
                let d = (pose.positions[j] - glam::DVec3::from_array(want)).length();
                worst = worst.max(d * metres_per_unit);
            }
            for &(j, p) in &pose.end_sites {
                let e = bvh.joints[j].end_site.unwrap();
                let m = mul(&reference[j], &translation(e));
                let d = (p - glam::DVec3::new(m[0][3], m[1][3], m[2][3])).length();
                worst = worst.max(d * metres_per_unit);
            }
        }
        frames += bvh.frame_count();
    }
    (frames, worst, lo, hi)
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn every_shared_bvh_frame_parses_with_exact_fk_and_its_unit_guessed() {
    let root = common::mocap_root("bvh");
    // Bandai writes centimetres; CMU's BVH conversion keeps the ASF's unit (inches / 0.45).
    for (folder, unit, expected_frames) in [
        ("bandai/locomotion-normal", "centimetres", 21_791),
        ("bvh-cmu", "CMU units (inches / 0.45)", 2_752),
    ] {
        let (frames, worst, lo, hi) = check_folder(&root.join(folder), unit);
        eprintln!(
            "{folder}: {frames} frames, largest FK difference {worst:.2e} m, {unit} guessed for every file, first-frame heights {lo:.2}–{hi:.2} m"
        );
        assert_eq!(frames, expected_frames, "{folder}");
        assert!(worst <= 1e-5, "{folder}: FK differs by {worst} m");
    }
}

const CHANNELS: [BvhChannel; 6] = [
    BvhChannel::Xposition,
    BvhChannel::Yposition,
    BvhChannel::Zposition,
    BvhChannel::Xrotation,
    BvhChannel::Yrotation,
    BvhChannel::Zrotation,
];

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1000.0..1000.0f64,
        (-1e-12..1e-12f64),
        (-3i32..3).prop_map(f64::from),
    ]
}

/// A random hierarchy: each joint's parent is an earlier joint, 0–6 distinct channels in a
/// random order, an optional End Site; then random frames.
fn random_bvh() -> impl Strategy<Value = Bvh> {
    let joint = (
        any::<prop::sample::Index>(),
        [number(), number(), number()],
        Just(CHANNELS.to_vec()).prop_shuffle(),
        0usize..=6,
        proptest::option::of([number(), number(), number()]),
    );
    (
        proptest::collection::vec(joint, 1..8),
        1usize..5,
        0.001..0.1f64,
    )
        .prop_flat_map(|(specs, frames, frame_time)| {
            let mut joints: Vec<BvhJoint> = Vec::new();
            let mut channels = 0;
            for (i, (parent, offset, order, count, end_site)) in specs.into_iter().enumerate() {
                // Pre-order: a joint's parent is the previous joint or one of its ancestors,
                // so the file's nesting gives back the same list.
                let parent = if i == 0 {
                    None
                } else {
                    let mut chain = vec![i - 1];
                    while let Some(p) = joints[*chain.last().unwrap()].parent {
                        chain.push(p);
                    }
                    Some(chain[parent.index(chain.len())])
                };
                joints.push(BvhJoint {
                    name: format!("j{i}"),
                    parent,
                    offset,
                    channels: order[..count].to_vec(),
                    first_channel: channels,
                    end_site,
                });
                channels += count;
            }
            let width = channels;
            (
                Just(joints),
                proptest::collection::vec(number(), width * frames..=width * frames),
                Just(frame_time),
            )
        })
        .prop_map(|(joints, data, frame_time)| Bvh {
            joints,
            frame_time,
            data,
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn bvh_survives_write_and_reparse_exactly(bvh in random_bvh()) {
        let text = write_bvh(&bvh);
        let again = parse_bvh(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&again.joints, &bvh.joints);
        prop_assert_eq!(again.frame_time, bvh.frame_time);
        prop_assert_eq!(&again.data, &bvh.data);
    }
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn shared_bvh_files_survive_write_and_reparse_exactly() {
    let root = common::mocap_root("bvh roundtrip");
    let mut files = files_with_extension(&root.join("bandai/locomotion-normal"), "bvh").unwrap();
    files.truncate(10);
    files.push(root.join("bvh-cmu/01_01.bvh"));
    for path in files {
        let b = read_bvh(&path).unwrap();
        let again = parse_bvh(write_bvh(&b)).unwrap();
        assert_eq!(again, b, "{}", path.display());
    }
}

/// Converts every clip in `dir` to BVH (through its text, so the writer and parser are in the
/// loop) and returns the frames compared and the largest world-position difference (m) between
/// Acclaim FK and BVH FK: each Acclaim joint (a bone's end) is its BVH child's origin, or its
/// End Site for a bone without children.
fn check_conversion(dir: &Path, limit: usize) -> (usize, f64, usize) {
    let skeleton: bevy_motion_graph::formats::Asf =
        read_asf(bevy_motion_graph::formats::only_asf_in(dir).unwrap()).unwrap();
    let (mut frames, mut worst, mut jumps) = (0, 0.0f64, 0usize);
    let mut fk = JointTransforms::default();
    let mut pose = BvhPose::default();
    for path in files_with_extension(dir, "amc")
        .unwrap()
        .into_iter()
        .take(limit)
    {
        let clip = read_amc(&path, &skeleton, 120.0)
            .unwrap()
            .to_clip(&skeleton);
        let bvh = parse_bvh(write_bvh(&acclaim_to_bvh(&skeleton, &clip).unwrap())).unwrap();
        assert_eq!(bvh.frame_count(), clip.frame_count());
        // Rotation channels are continuous: a jump of 90° or more between frames is a flip of
        // the Euler solution, or a one-frame spike of the capture itself.
        for f in 1..bvh.frame_count() {
            // The first three channels are the root's position.
            for (a, b) in bvh.frame(f - 1).iter().zip(bvh.frame(f)).skip(3) {
                if (a - b).abs() >= 90.0 {
                    jumps += 1;
                }
            }
        }
        for f in 0..clip.frame_count() {
            forward_kinematics(&skeleton, &clip.pose(f), &mut fk);
            bvh_forward_kinematics(&bvh, f, &mut pose);
            let at = |name: &str| bvh.joint_index(name).unwrap();
            let mut compare = |asf: glam::Vec3, bvh_cm: glam::DVec3| {
                worst = worst.max((asf.as_dvec3() - bvh_cm / 100.0).length());
            };
            compare(fk.positions[0], pose.positions[0]);
            for (i, bone) in skeleton.bones().iter().enumerate() {
                let child = skeleton.bones().iter().position(|b| b.parent == Some(i));
                let end = match child {
                    Some(c) => pose.positions[at(&skeleton.bones()[c].name)],
                    None => {
                        let j = at(&bone.name);
                        pose.end_sites.iter().find(|(k, _)| *k == j).unwrap().1
                    }
                };
                compare(fk.positions[1 + i], end);
            }
        }
        frames += clip.frame_count();
    }
    (frames, worst, jumps)
}

#[test]
fn acclaim_motion_written_as_bvh_keeps_every_world_joint_position() {
    let (frames, worst, jumps) = check_conversion(&common::sample_dir(), 3);
    eprintln!(
        "sample → BVH: {frames} frames, largest difference {worst:.2e} m, {jumps} jumps ≥ 90°"
    );
    assert_eq!(jumps, 0, "Euler flips in smooth synthetic motion");
    assert!(frames > 2_000);
    assert!(worst <= 1e-5, "{worst} m");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_motion_written_as_bvh_keeps_every_world_joint_position() {
    let (frames, worst, jumps) = check_conversion(&common::cmu_16("amc to bvh"), usize::MAX);
    eprintln!(
        "CMU 16 → BVH: {frames} frames, largest difference {worst:.2e} m, {jumps} jumps ≥ 90°"
    );
    assert_eq!(frames, 17_691);
    assert!(worst <= 1e-5, "{worst} m");
}
