//! glTF in: the `.glb` the library writes, read back as a skin and its animation, puts every
//! joint where forward kinematics of the written motion puts it; broken files are one-line
//! errors.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::gltf::{parse_gltf, write_glb};
use bevy_motion_graph::skeleton::{JointTransforms, Skeleton, forward_kinematics};
use glam::Vec3;

/// World positions of every joint by name, frame after frame.
fn positions(skeleton: &Skeleton, poses: &[bevy_motion_graph::Pose]) -> Vec<Vec<(String, Vec3)>> {
    let mut fk = JointTransforms::default();
    poses
        .iter()
        .map(|p| {
            forward_kinematics(skeleton, p, &mut fk);
            (0..skeleton.joint_count())
                .map(|j| (skeleton.joint_name(j).to_string(), fk.positions[j]))
                .collect()
        })
        .collect()
}

/// Writes `db`'s first clip as `.glb`, reads it back and returns the largest distance between a
/// joint written and the same joint read, over every frame and every joint the file holds.
fn round_trip(db: &Database, frames: usize) -> (f32, usize) {
    let clip = &db.clips[0];
    let poses: Vec<_> = clip.poses().into_iter().take(frames).collect();
    let mesh = bevy_motion_graph::mannequin::mannequin(&db.skeleton);
    let glb = write_glb(&db.skeleton, &mesh, &poses, clip.fps, &clip.name);
    let read = parse_gltf(&glb, None, &Default::default()).expect("our own .glb reads");
    assert_eq!(read.clips.len(), 1);
    assert_eq!(read.fps, clip.fps);
    assert_eq!(read.clips[0].name, clip.name);
    assert_eq!(read.clips[0].frame_count(), poses.len());
    let written = positions(&db.skeleton, &poses);
    let back = positions(&read.skeleton, &read.clips[0].poses());
    let mut worst = 0.0f32;
    let mut compared = 0;
    for (w, b) in written.iter().zip(&back) {
        for (name, p) in b {
            if let Some((_, q)) = w.iter().find(|(n, _)| n == name) {
                worst = worst.max(p.distance(*q));
                compared += 1;
            }
        }
    }
    (worst, compared / poses.len())
}

#[test]
fn the_sample_written_as_glb_reads_back_joint_for_joint() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let (worst, joints) = round_trip(&db, 240);
    assert!(
        joints >= db.skeleton.joint_count() - 1,
        "{joints} joints compared"
    );
    assert!(worst < 1e-4, "worst joint {worst} m");
}

/// Every frame of every CMU 16 clip, written as `.glb` and read back: the joints within 1e-4 m
/// (measured: 1.2e-6 m) of forward kinematics of the clip.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_clips_written_as_glb_read_back_joint_for_joint() {
    let db = Database::load_dir(&common::cmu_16("gltf_in"), None, 120.0).unwrap();
    let mut worst = 0.0f32;
    for clip in &db.clips {
        let one = Database::new(db.skeleton.clone(), vec![clip.clone()]).unwrap();
        let (w, joints) = round_trip(&one, usize::MAX);
        assert_eq!(joints, db.skeleton.joint_count(), "{}", clip.name);
        worst = worst.max(w);
    }
    eprintln!("CMU 16, {} clips: worst joint {worst:e} m", db.clips.len());
    assert!(worst < 1e-4, "worst joint {worst} m");
}

/// A `.gltf` in `dir` with its buffer beside it (`buf.bin`): two joints (`hips`, its child
/// `spine`), an animation turning the spine through the keys `times`, `values` (quaternions).
fn two_joints(dir: &std::path::Path, times: &[f32], values: &[[f32; 4]]) -> std::path::PathBuf {
    let nodes = serde_json::json!([
        {"name": "hips", "children": [1], "translation": [0.0, 1.0, 0.0]},
        {"name": "spine", "translation": [0.0, 0.3, 0.0]},
    ]);
    gltf_file(dir, nodes, times, values)
}

/// A `.gltf` of `nodes` (node 0 the scene's root, every node a joint of the skin) whose
/// animation turns node 1 through the keys `times`, `values`.
fn gltf_file(
    dir: &std::path::Path,
    nodes: serde_json::Value,
    times: &[f32],
    values: &[[f32; 4]],
) -> std::path::PathBuf {
    let joints: Vec<usize> = (0..nodes.as_array().unwrap().len()).collect();
    let mut bin: Vec<u8> = times.iter().flat_map(|t| t.to_le_bytes()).collect();
    let at = bin.len();
    bin.extend(values.iter().flatten().flat_map(|v| v.to_le_bytes()));
    std::fs::write(dir.join("buf.bin"), &bin).unwrap();
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": nodes,
        "skins": [{"joints": joints}],
        "buffers": [{"uri": "buf.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": at},
            {"buffer": 0, "byteOffset": at, "byteLength": bin.len() - at},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": times.len(), "type": "SCALAR",
             "min": [times[0]], "max": [times[times.len() - 1]]},
            {"bufferView": 1, "componentType": 5126, "count": values.len(), "type": "VEC4"},
        ],
        "animations": [{"name": "bend", "samplers": [{"input": 0, "output": 1}],
                        "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}],
    });
    let path = dir.join("two.gltf");
    std::fs::write(&path, json.to_string()).unwrap();
    path
}

/// A `.gltf` with an external buffer reads (keys resampled to the file's rate, the bone
/// turning as the keys say); a broken one is a one-line error naming the file and the fault.
#[test]
fn a_gltf_file_reads_or_says_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let quarter = glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2).to_array();
    let path = two_joints(
        dir.path(),
        &[0.0, 0.5, 1.0],
        &[[0.0, 0.0, 0.0, 1.0], quarter, quarter],
    );
    let m = bevy_motion_graph::formats::gltf::read_gltf(&path, &Default::default()).unwrap();
    assert_eq!(m.fps, 2.0);
    assert_eq!(m.clips[0].name, "bend");
    assert_eq!(m.clips[0].frame_count(), 3);
    let mut fk = JointTransforms::default();
    forward_kinematics(&m.skeleton, &m.clips[0].pose(0), &mut fk);
    assert!(
        fk.positions[0].distance(Vec3::Y) < 1e-6,
        "{:?}",
        fk.positions
    );
    // The spine turns as its keys say: at rest, then a quarter turn at 0.5 s and held.
    let spine = m.skeleton.bone_index("spine").unwrap() + 1;
    let turned = |f: usize| m.clips[0].pose(f).rotations[spine];
    let quarter = glam::Quat::from_array(quarter);
    assert!(turned(0).angle_between(glam::Quat::IDENTITY) < 1e-5);
    assert!(turned(1).angle_between(quarter) < 1e-5 && turned(2).angle_between(quarter) < 1e-5);

    let error = |times: &[f32], values: &[[f32; 4]]| {
        let path = two_joints(dir.path(), times, values);
        let e = bevy_motion_graph::formats::gltf::read_gltf(&path, &Default::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&path.display().to_string()), "{e}");
        assert!(!e.contains('\n'), "{e}");
        e
    };
    let still = [0.0, 0.0, 0.0, 1.0];
    let e = error(&[0.0, 0.0], &[still, still]);
    assert!(e.contains("do not increase"), "{e}");
    let e = error(&[0.0, 1.0], &[still, [f32::NAN, 0.0, 0.0, 1.0]]);
    assert!(e.contains("not finite"), "{e}");
    std::fs::remove_file(dir.path().join("buf.bin")).unwrap();
    let e = bevy_motion_graph::formats::gltf::read_gltf(&path, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("buf.bin"), "{e}");

    // Our own .glb, cut short, without its animation, or with no skin at all.
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let mesh = bevy_motion_graph::mannequin::mannequin(&db.skeleton);
    let poses = db.clips[0].poses();
    let glb = write_glb(&db.skeleton, &mesh, &poses[..10], 120.0, "walk");
    let e = parse_gltf(&glb[..glb.len() / 2], None, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("not a glTF file"), "{e}");
    let still = write_glb(&db.skeleton, &mesh, &[], 120.0, "none");
    let e = parse_gltf(&still, None, &Default::default())
        .unwrap_err()
        .to_string();
    assert_eq!(e, "the file has no animations");
    let bare = br#"{"asset": {"version": "2.0"}, "nodes": [{"name": "a"}]}"#;
    let e = parse_gltf(bare, None, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no skin"), "{e}");
}

/// A character's file holds several clips: each animation reads back as its own clip, by name,
/// with its own length, joint for joint.
#[test]
fn each_animation_of_a_file_is_a_clip() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let clips: Vec<(String, Vec<bevy_motion_graph::Pose>)> = db
        .clips
        .iter()
        .take(3)
        .enumerate()
        .map(|(i, c)| (c.name.clone(), c.poses()[..100 + 50 * i].to_vec()))
        .collect();
    let named: Vec<(&str, &[bevy_motion_graph::Pose])> = clips
        .iter()
        .map(|(n, p)| (n.as_str(), p.as_slice()))
        .collect();
    let mesh = bevy_motion_graph::mannequin::mannequin(&db.skeleton);
    let glb = bevy_motion_graph::formats::gltf::write_glb_clips(&db.skeleton, &mesh, &named, 120.0);
    let read = parse_gltf(&glb, None, &Default::default()).unwrap();
    assert_eq!(read.clips.len(), 3);
    for ((name, poses), clip) in clips.iter().zip(&read.clips) {
        assert_eq!(&clip.name, name);
        assert_eq!(clip.frame_count(), poses.len());
        let (w, b) = (
            positions(&db.skeleton, poses),
            positions(&read.skeleton, &clip.poses()),
        );
        for (w, b) in w.iter().zip(&b) {
            for (n, p) in b {
                let q = w.iter().find(|(m, _)| m == n).map(|(_, q)| *q);
                assert!(q.is_none_or(|q| q.distance(*p) < 1e-4), "{name} {n}");
            }
        }
    }
}

/// A node's bone ends at its first child in the file's order (the chest at the neck, not at a
/// shoulder listed after it), and a hierarchy with a cycle is an error, not a hang.
#[test]
fn a_bone_ends_at_its_first_child_in_file_order() {
    let dir = tempfile::tempdir().unwrap();
    let still = [0.0, 0.0, 0.0, 1.0];
    let nodes = serde_json::json!([
        {"name": "hips", "children": [1], "translation": [0.0, 1.0, 0.0]},
        {"name": "chest", "children": [2, 3], "translation": [0.0, 0.3, 0.0]},
        {"name": "neck", "translation": [0.0, 0.2, 0.0]},
        {"name": "shoulder", "translation": [0.2, 0.1, 0.0]},
    ]);
    let path = gltf_file(dir.path(), nodes, &[0.0, 1.0], &[still, still]);
    let m = bevy_motion_graph::formats::gltf::read_gltf(&path, &Default::default()).unwrap();
    let chest = m.skeleton.bone_index("chest").unwrap();
    assert!(
        m.skeleton
            .bone_offset(chest)
            .distance(Vec3::new(0.0, 0.2, 0.0))
            < 1e-6
    );
    let shoulder = m.skeleton.bone_index("chest>shoulder").unwrap();
    assert!(
        m.skeleton
            .bone_offset(shoulder)
            .distance(Vec3::new(0.2, -0.1, 0.0))
            < 1e-6
    );

    let cycle = serde_json::json!([
        {"name": "a", "children": [1]},
        {"name": "b", "children": [0]},
    ]);
    let path = gltf_file(dir.path(), cycle, &[0.0, 1.0], &[still, still]);
    let e = bevy_motion_graph::formats::gltf::read_gltf(&path, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("several roots") && !e.contains('\n'), "{e}");
}
