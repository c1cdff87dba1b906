//! BVH as the core's skeleton and clips, and as Acclaim ([`BvhMapping`]): every joint sits where
//! BVH forward kinematics puts the BVH joint it stands for, in every frame, the clips are those of
//! the Acclaim files the hierarchy converts to bit for bit, and writing the channels back gives the
//! BVH file's own values. On a hand-made hierarchy (a still, turned joint above the moving root,
//! joints with several, one and no children, channel orders and counts that differ) and on every
//! shared BVH file.

mod common;

use bevy_motion_graph::Clip;
use bevy_motion_graph::formats::bvh::fk::{BvhPose, bvh_forward_kinematics};
use bevy_motion_graph::formats::bvh::{BvhMapping, BvhMappingError};
use bevy_motion_graph::formats::{Bvh, files_with_extension, parse_bvh, read_bvh};
use bevy_motion_graph::skeleton::{JointTransforms, Skeleton, forward_kinematics};
use glam::DVec3;

/// Where BVH puts the point each Acclaim joint stands for (file units): the root is the motion
/// root; bone `P` ends at `P`'s first child, else its End Site, else at `P`; bone `P>K` at `K`.
fn expected(skeleton: &Skeleton, s: &BvhMapping, pose: &BvhPose) -> Vec<DVec3> {
    let index = |n: &str| s.joints.iter().position(|j| j.name == n).unwrap();
    let mut out = vec![pose.positions[s.motion_root]];
    for bone in skeleton.bones() {
        let p = match bone.name.split_once('>') {
            Some((_, k)) => pose.positions[index(k)],
            None => {
                let j = index(&bone.name);
                let first_child = s.joints.iter().position(|c| c.parent == Some(j));
                match first_child {
                    Some(c) => pose.positions[c],
                    None => pose
                        .end_sites
                        .iter()
                        .find(|(k, _)| *k == j)
                        .map_or(pose.positions[j], |e| e.1),
                }
            }
        };
        out.push(p);
    }
    out
}

/// Every number of a clip, bit for bit (a sign of zero included).
fn bits(clip: &Clip) -> (Vec<u32>, String, u64) {
    let roots = clip.roots().iter().flat_map(|v| v.to_array());
    let rotations = clip.rotations().iter().flat_map(|q| q.to_array());
    let offsets = clip.offsets().iter().flat_map(|v| v.to_array());
    let numbers = roots.chain(rotations).chain(offsets).map(f32::to_bits);
    (numbers.collect(), clip.name.clone(), clip.fps.to_bits())
}

/// Converts `files` together; returns frames compared, the largest position difference
/// (metres) and the largest channel difference after writing each clip back as BVH.
fn check(files: &[(String, Bvh)], scale: f64) -> (usize, f64, f64) {
    let named: Vec<(&str, &Bvh)> = files.iter().map(|(n, b)| (n.as_str(), b)).collect();
    let (skeleton, s) = BvhMapping::new(&named, scale).unwrap();
    // The skeleton is the one of the Acclaim file the hierarchy converts to.
    assert_eq!(&skeleton, s.acclaim().skeleton());
    // Every BVH joint below the still ones is some joint's position.
    let mut fk = JointTransforms::default();
    let mut pose = BvhPose::default();
    let (mut frames, mut worst, mut channels) = (0, 0.0f64, 0.0f64);
    for (name, bvh) in files {
        let poses = s.clip(bvh, name).unwrap();
        assert_eq!(poses.frame_count(), bvh.frame_count());
        // Read straight from the file, the clip is the one its Acclaim channels play.
        let clip = s.channels(bvh, name).unwrap();
        assert_eq!(bits(&poses), bits(&clip.to_clip(s.acclaim())), "{name}");
        for f in 0..bvh.frame_count() {
            forward_kinematics(&skeleton, &poses.pose(f), &mut fk);
            bvh_forward_kinematics(bvh, f, &mut pose);
            for (got, want) in fk.positions.iter().zip(expected(&skeleton, &s, &pose)) {
                worst = worst.max((got.as_dvec3() - want * scale).length());
            }
        }
        let back = s.to_bvh(&clip).unwrap();
        assert_eq!(back.joints, bvh.joints, "{name}");
        assert_eq!(back.frame_count(), bvh.frame_count(), "{name}");
        for (a, b) in back.data.iter().zip(&bvh.data) {
            channels = channels.max((a - b).abs());
        }
        frames += bvh.frame_count();
    }
    (frames, worst, channels)
}

/// A still `World` joint turned 30° about Y and lifted, above a moving `Hips` with three
/// children; a two-channel joint, a joint without channels, a leaf without an End Site.
const HAND_MADE: &str = "HIERARCHY
ROOT World
{
  OFFSET 1 2 3
  CHANNELS 3 Yrotation Xrotation Zrotation
  JOINT Hips
  {
    OFFSET 0 90 0
    CHANNELS 6 Zrotation Xposition Yrotation Yposition Xrotation Zposition
    JOINT Spine
    {
      OFFSET 0 10 0
      CHANNELS 2 Xrotation Zrotation
      JOINT Head
      {
        OFFSET 0 40 0
        CHANNELS 0
        End Site
        {
          OFFSET 0 20 0
        }
      }
      JOINT Arm
      {
        OFFSET 15 35 2
        CHANNELS 3 Xrotation Yrotation Zrotation
      }
    }
    JOINT LeftUpLeg
    {
      OFFSET 10 -5 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftLeg
      {
        OFFSET 0 -45 1
        CHANNELS 1 Xrotation
        End Site
        {
          OFFSET 0 -45 0
        }
      }
    }
    JOINT RightUpLeg
    {
      OFFSET -10 -5 0
      CHANNELS 3 Zrotation Xrotation Yrotation
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
30 0 0 10 5 20 91 -5 2 3 -20 12 30 40 -60 5 170 4 5 6 20
30 0 0 -40 7 -170 89 100 -3 -8 25 -12 -30 -40 60 -5 -170 -4 -5 -6 40
30 0 0 179 9 95 92 0 4 0 0 0 0 0 0 0 0 0 0 0 90
";

#[test]
fn a_hand_made_hierarchy_keeps_every_joint_position_and_channel() {
    let b = parse_bvh(HAND_MADE).unwrap();
    let (frames, worst, channels) = check(&[("hand made".into(), b.clone())], 0.01);
    assert_eq!(frames, 3);
    assert!(worst < 1e-6, "{worst} m");
    assert!(channels < 1e-9, "{channels}");
    let (skeleton, s) = BvhMapping::new(&[("a", &b)], 0.01).unwrap();
    assert_eq!(s.joints[s.motion_root].name, "Hips");
    let names: Vec<&str> = skeleton.bones().iter().map(|b| b.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "Hips>Spine",
            "Hips>LeftUpLeg",
            "Hips>RightUpLeg",
            "Spine",
            "Spine>Arm",
            "Head",
            "Arm",
            "LeftUpLeg",
            "LeftLeg",
            "RightUpLeg",
        ]
    );
}

#[test]
fn moving_joints_and_other_hierarchies_are_refused_by_name() {
    let b = parse_bvh(HAND_MADE).unwrap();
    // Arm gets a position channel that changes (its values come after the Spine's, at 11).
    let text = HAND_MADE.replace(
        "CHANNELS 3 Xrotation Yrotation Zrotation\n      }",
        "CHANNELS 4 Xposition Xrotation Yrotation Zrotation\n      }",
    );
    let rows: Vec<String> = (0..3)
        .map(|f| {
            let mut v: Vec<String> = b.frame(f).iter().map(f64::to_string).collect();
            v.insert(11, format!("{}", 15 + f));
            v.join(" ")
        })
        .collect();
    let head = text.split("MOTION").next().unwrap();
    let moving = parse_bvh(format!(
        "{head}MOTION\nFrames: 3\nFrame Time: 0.0333333\n{}\n",
        rows.join("\n")
    ))
    .unwrap();
    assert_eq!(
        BvhMapping::new(&[("m", &moving)], 0.01).unwrap_err(),
        BvhMappingError::MovingJoint("Arm".into())
    );
    let e = BvhMapping::new(&[("a", &b), ("m", &moving)], 0.01).unwrap_err();
    assert!(
        matches!(&e, BvhMappingError::Hierarchy { clip, .. } if clip == "m"),
        "{e}"
    );
    assert!(
        e.to_string().contains("joint `Arm` has other channels"),
        "{e}"
    );
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn every_shared_bvh_file_as_acclaim_keeps_every_joint_position_and_channel() {
    let root = common::mocap_root("bvh as acclaim");
    for (folder, scale, expected_frames) in [
        ("bandai/locomotion-normal", 0.01, 21_791),
        ("bvh-cmu", 0.0254 / 0.45, 2_752),
    ] {
        let files: Vec<(String, Bvh)> = files_with_extension(&root.join(folder), "bvh")
            .unwrap()
            .into_iter()
            .map(|p| {
                let name = p.file_stem().unwrap().to_string_lossy().into_owned();
                (name, read_bvh(&p).unwrap())
            })
            .collect();
        let (frames, worst, channels) = check(&files, scale);
        eprintln!(
            "{folder} as Acclaim: {frames} frames, largest joint difference {worst:.2e} m, largest channel difference written back {channels:.2e}"
        );
        assert_eq!(frames, expected_frames);
        assert!(worst <= 1e-5, "{folder}: {worst} m");
        assert!(channels <= 1e-9, "{folder}: {channels}");
    }
}

/// AMC → BVH → AMC: the skeleton that comes back has the original's bone names (BVH joints at
/// one parent's end get no link bones), and every joint stays where it was.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_through_bvh_and_back_keeps_every_world_joint_position() {
    use bevy_motion_graph::formats::bvh::acclaim_to_bvh;
    use bevy_motion_graph::formats::{only_asf_in, read_amc, read_asf, write_bvh};
    let dir = common::cmu_16("amc to bvh to amc");
    let original = read_asf(only_asf_in(&dir).unwrap()).unwrap();
    let (mut frames, mut worst) = (0usize, 0.0f64);
    let (mut a, mut b) = (JointTransforms::default(), JointTransforms::default());
    for path in files_with_extension(&dir, "amc").unwrap() {
        let clip = read_amc(&path, &original, 120.0)
            .unwrap()
            .to_clip(&original);
        let bvh = parse_bvh(write_bvh(&acclaim_to_bvh(&original, &clip).unwrap())).unwrap();
        let (skeleton, s) = BvhMapping::new(&[("clip", &bvh)], 0.01).unwrap();
        let names = |k: &Skeleton| {
            let mut v: Vec<String> = k.bones().iter().map(|b| b.name.clone()).collect();
            v.sort();
            v
        };
        assert_eq!(names(&skeleton), names(&original));
        let back = s.clip(&bvh, "clip").unwrap();
        let at: Vec<usize> = (0..original.joint_count())
            .map(|j| match j {
                0 => 0,
                _ => 1 + skeleton.bone_index(original.joint_name(j)).unwrap(),
            })
            .collect();
        for f in 0..clip.frame_count() {
            forward_kinematics(&original, &clip.pose(f), &mut a);
            forward_kinematics(&skeleton, &back.pose(f), &mut b);
            for (j, &k) in at.iter().enumerate() {
                worst = worst.max((a.positions[j] - b.positions[k]).length() as f64);
            }
        }
        frames += clip.frame_count();
    }
    eprintln!("CMU 16 → BVH → AMC: {frames} frames, largest joint difference {worst:.2e} m");
    assert_eq!(frames, 17_691);
    assert!(worst <= 1e-5, "{worst} m");
}

/// A BVH folder with files at two rates plays at the higher one (the slower file resampled,
/// keeping its duration and its path); a scale given replaces the guessed unit.
#[test]
fn a_bvh_folder_at_two_rates_plays_at_one_and_takes_a_given_scale() {
    use bevy_motion_graph::database::Database;
    use bevy_motion_graph::formats::bvh::{acclaim_to_bvh, resample};
    use bevy_motion_graph::formats::{read_amc, read_asf, write_bvh};
    let sample = common::sample_dir();
    let skeleton = read_asf(sample.join("sample.asf")).unwrap();
    let clip = read_amc(sample.join("sample_walk_01.amc"), &skeleton, 120.0)
        .unwrap()
        .to_clip(&skeleton);
    let fast = acclaim_to_bvh(&skeleton, &clip).unwrap();
    let slow = resample(fast.clone(), 40.0);
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("a_fast.bvh"), write_bvh(&fast)).unwrap();
    std::fs::write(tmp.path().join("b_slow.bvh"), write_bvh(&slow)).unwrap();
    let db = Database::load_dir(tmp.path(), None, 30.0).unwrap();
    assert!((db.fps() - 120.0).abs() < 1e-9, "{}", db.fps());
    assert!(db.bvh.as_ref().unwrap().unit.starts_with("centimetres"));
    let (a, b) = (&db.clips[0], &db.clips[1]);
    assert_eq!(a.fps, b.fps);
    // 1200 frames at 120 fps are 9.99 s; at 40 fps 400 frames, back at 120 fps 1198.
    assert_eq!(a.frame_count(), 1_200);
    assert_eq!(b.frame_count(), 1_198);
    for f in (0..1_198).step_by(3) {
        let (p, q) = (a.pose(f), b.pose(f));
        assert!(
            (p.root_translation - q.root_translation).length() < 1e-4,
            "frame {f}"
        );
    }
    let doubled = Database::load_bvh_dir(tmp.path(), Some(0.02)).unwrap();
    let (p, q) = (
        a.pose(500).root_translation,
        doubled.clips[0].pose(500).root_translation,
    );
    assert!((q - 2.0 * p).length() < 1e-5, "{p} {q}");
    assert!(Database::load_bvh_dir(tmp.path(), Some(-1.0)).is_err());
    // A folder with a broken hierarchy names that file.
    std::fs::write(
        tmp.path().join("c_other.bvh"),
        write_bvh(&fast).replace("lhumerus", "LeftArm"),
    )
    .unwrap();
    let e = Database::load_dir(tmp.path(), None, 120.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("c_other.bvh:0:"), "{e}");
    assert!(e.contains("another hierarchy"), "{e}");
}
