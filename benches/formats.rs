//! Parsing and forward kinematics over CMU subject 16 (`$MOCAP_DIR/16`, default
//! `../shared/mocap/cmu/16`), or the bundled sample when that folder is absent; BVH parsing
//! and FK over the Bandai locomotion set (`$MOCAP_ROOT/bandai/locomotion-normal`, default
//! `../shared/mocap/…`), skipped when it is absent.
//!
//! Targets (one core): parse ≥ 100 MB/s, FK ≥ 1 M frames/s; a 2 MB `.glb` of seven clips read
//! in under 50 ms.

use bevy_motion_graph::formats::bvh::fk::{BvhPose, bvh_forward_kinematics};
use bevy_motion_graph::formats::gltf::{parse_gltf, write_glb_clips};
use bevy_motion_graph::formats::pose_from_channels;
use bevy_motion_graph::formats::{
    AmcOptions, files_with_extension, only_asf_in, parse_amc, parse_asf, parse_bvh,
};
use bevy_motion_graph::skeleton::{JointTransforms, Pose, forward_kinematics};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;

fn database() -> (String, String, Vec<String>) {
    let root = std::env::var_os("MOCAP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"));
    let (label, dir) = if root.join("16").is_dir() {
        ("CMU subject 16".to_string(), root.join("16"))
    } else {
        eprintln!(
            "benches: {} not found; using the bundled sample",
            root.join("16").display()
        );
        (
            "sample".to_string(),
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample"),
        )
    };
    let asf = std::fs::read_to_string(only_asf_in(&dir).unwrap()).unwrap();
    let amcs = files_with_extension(&dir, "amc")
        .unwrap()
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    (label, asf, amcs)
}

fn benches(c: &mut Criterion) {
    let (label, asf, amcs) = database();
    let skeleton = parse_asf(&asf).unwrap();
    let bytes: usize = asf.len() + amcs.iter().map(String::len).sum::<usize>();
    let options = AmcOptions::default();

    let mut g = c.benchmark_group(format!("parse {label}"));
    g.throughput(Throughput::Bytes(bytes as u64));
    g.sample_size(10);
    g.bench_function("asf + every amc", |b| {
        b.iter(|| {
            let s = parse_asf(black_box(&asf)).unwrap();
            let mut frames = 0;
            for text in &amcs {
                frames += parse_amc(black_box(text), &s, &options)
                    .unwrap()
                    .frame_count();
            }
            frames
        })
    });
    g.finish();

    let clips: Vec<_> = amcs
        .iter()
        .map(|t| parse_amc(t, &skeleton, &options).unwrap())
        .collect();
    let poses: Vec<Pose> = clips
        .iter()
        .flat_map(|c| c.to_clip(&skeleton).poses())
        .collect();
    let mut g = c.benchmark_group(format!("fk {label}"));
    g.throughput(Throughput::Elements(poses.len() as u64));
    g.sample_size(20);
    let mut out = JointTransforms::with_joints(skeleton.joint_count());
    g.bench_function("forward kinematics, every frame", |b| {
        b.iter(|| {
            let mut sum = 0.0f32;
            for pose in &poses {
                forward_kinematics(&skeleton, black_box(pose), &mut out);
                sum += out.positions[5].y;
            }
            sum
        })
    });
    let mut pose = Pose::rest(&skeleton);
    g.bench_function("channels to pose + forward kinematics, every frame", |b| {
        b.iter(|| {
            let mut sum = 0.0f32;
            for clip in &clips {
                for f in 0..clip.frame_count() {
                    pose_from_channels(&skeleton, clip.frame(f), clip.angle_unit, &mut pose);
                    forward_kinematics(&skeleton, &pose, &mut out);
                    sum += out.positions[5].y;
                }
            }
            sum
        })
    });
    g.finish();
    gltf_in(c, &label, &skeleton, &amcs);
    bvh_benches(c);
}

/// BVH parsing and FK over the Bandai locomotion folder.
fn bvh_benches(c: &mut Criterion) {
    let root = std::env::var_os("MOCAP_ROOT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap"));
    let dir = root.join("bandai/locomotion-normal");
    if !dir.is_dir() {
        eprintln!("benches: {} not found; no BVH benchmark", dir.display());
        return;
    }
    let files: Vec<Vec<u8>> = files_with_extension(&dir, "bvh")
        .unwrap()
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let bytes: usize = files.iter().map(Vec::len).sum();
    let mut g = c.benchmark_group("parse Bandai locomotion (BVH)");
    g.throughput(Throughput::Bytes(bytes as u64));
    g.sample_size(10);
    g.bench_function("every bvh", |b| {
        b.iter(|| {
            files
                .iter()
                .map(|f| parse_bvh(black_box(f)).unwrap().frame_count())
                .sum::<usize>()
        })
    });
    g.finish();
    let parsed: Vec<_> = files.iter().map(|f| parse_bvh(f).unwrap()).collect();
    let frames: usize = parsed.iter().map(|b| b.frame_count()).sum();
    let mut g = c.benchmark_group("fk Bandai locomotion (BVH)");
    g.throughput(Throughput::Elements(frames as u64));
    g.sample_size(10);
    let mut pose = BvhPose::default();
    g.bench_function("forward kinematics, every frame", |b| {
        b.iter(|| {
            let mut sum = 0.0f64;
            for bvh in &parsed {
                for f in 0..bvh.frame_count() {
                    bvh_forward_kinematics(bvh, f, &mut pose);
                    sum += pose.positions[1].y;
                }
            }
            sum
        })
    });
    g.finish();
}

/// glTF in: the seven longest clips, at the capture's 120 fps, in one `.glb`
/// with the skinned mannequin, as a game character's file holds its clips, parsed into a
/// skeleton and clips. Target: 2 MB with seven clips under 50 ms on the reference machine.
fn gltf_in(
    c: &mut Criterion,
    label: &str,
    skeleton: &bevy_motion_graph::formats::Asf,
    amcs: &[String],
) {
    let options = AmcOptions::default();
    let mut clips: Vec<(String, Vec<Pose>)> = amcs
        .iter()
        .enumerate()
        .map(|(i, text)| {
            let amc = parse_amc(text, skeleton, &options).unwrap();
            (format!("clip_{i}"), amc.to_clip(skeleton).poses())
        })
        .collect();
    // The seven longest: about the 2 MB the target names (CMU 16's clips are 2-5 s walks).
    clips.sort_by_key(|(_, p)| std::cmp::Reverse(p.len()));
    clips.truncate(7);
    let named: Vec<(&str, &[Pose])> = clips
        .iter()
        .map(|(n, p)| (n.as_str(), p.as_slice()))
        .collect();
    let mesh = bevy_motion_graph::mannequin::mannequin(skeleton);
    let glb = write_glb_clips(skeleton, &mesh, &named, 120.0);
    let frames: usize = clips.iter().map(|(_, p)| p.len()).sum();
    let mut g = c.benchmark_group(format!("glTF in {label}"));
    g.throughput(Throughput::Bytes(glb.len() as u64));
    g.sample_size(20);
    g.bench_function(
        format!(
            "{:.1} MB .glb, {} clips, {frames} frames at 120 fps",
            glb.len() as f64 / 1e6,
            clips.len()
        ),
        |b| {
            b.iter(|| {
                parse_gltf(black_box(&glb), None, &Default::default())
                    .unwrap()
                    .clips
                    .len()
            })
        },
    );
    g.finish();
}

criterion_group! {
    name = formats;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(4));
    targets = benches
}
criterion_main!(formats);
