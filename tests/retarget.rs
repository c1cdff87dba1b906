//! Retargeting on real capture: CMU 16 onto the Bandai rig and onto the CMU BVH rig, Bandai onto
//! CMU 16's skeleton. Each is judged on the target's own body: bone lengths, the ground, toe
//! sliding and ground speed against the source's.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::read_bvh;
use bevy_motion_graph::retarget::{
    GroundOptions, JointMap, Retarget, RetargetedMotion, planted_toe_height, reference_pose,
    retarget_motion,
};
use bevy_motion_graph::skeleton::{Foot, JointTransforms, Pose, Skeleton, forward_kinematics};
use bevy_motion_graph::synthesis::motion_stats;
use std::path::Path;

/// What one retargeted database measures.
#[derive(Debug, Default)]
struct Judged {
    frames: usize,
    /// Largest |bone length − the target's rest length| (m).
    bone_error: f32,
    non_finite: usize,
    /// Stance frames (the source has a foot planted) and how many of them have the target's
    /// lowest toe more than 3 cm from the ground.
    stance: usize,
    off_ground: usize,
    source_off_ground: usize,
    /// 95th percentile of |lowest toe height| over stance frames, target and source (m).
    ground_p95: f32,
    source_ground_p95: f32,
    /// Median lowest toe height over stance frames, target and source (m).
    planted: f32,
    source_planted: f32,
    /// Mean planted toe slide (m/frame), target and source.
    slide: f32,
    source_slide: f32,
    /// Total ground distance of the root, target and source (m).
    distance: f64,
    source_distance: f64,
}

fn lowest_toes(skeleton: &Skeleton, poses: &[Pose], feet: &[Foot]) -> Vec<f32> {
    let mut fk = JointTransforms::default();
    poses
        .iter()
        .map(|p| {
            forward_kinematics(skeleton, p, &mut fk);
            feet.iter()
                .map(|f| fk.positions[f.toes + 1].y)
                .fold(f32::INFINITY, f32::min)
        })
        .collect()
}

fn distance(poses: &[Pose]) -> f64 {
    poses
        .windows(2)
        .map(|w| {
            let d = w[1].root_translation - w[0].root_translation;
            (d.x as f64).hypot(d.z as f64)
        })
        .sum()
}

fn median(mut v: Vec<f32>) -> f32 {
    bevy_motion_graph::stats::quantile(&mut v, 0.5).unwrap_or(0.0)
}

fn p95(mut v: Vec<f32>) -> f32 {
    bevy_motion_graph::stats::quantile(&mut v, 0.95).unwrap_or(0.0)
}

/// Retargets every clip of `db` onto `target` and measures it.
fn judge(db: &Database, rig: &Rig) -> (Judged, Retarget) {
    let (target, target_reference) = (&rig.skeleton, &rig.reference);
    let map = JointMap::new(&db.skeleton, target, &[]).expect("the rigs map");
    let first: Vec<Pose> = (0..db.clips[0].frame_count())
        .map(|f| db.clips[0].pose(f))
        .collect();
    let reference = reference_pose(&db.skeleton, &first);
    let r = Retarget::with_references(&db.skeleton, &reference, target, target_reference, map);
    let mut j = Judged::default();
    let (mut sources, mut targets) = (Vec::new(), Vec::new());
    let source_feet = Foot::find(&db.skeleton);
    let (mut ground, mut source_ground) = (Vec::new(), Vec::new());
    let (mut signed, mut source_signed) = (Vec::new(), Vec::new());
    let mut fk = JointTransforms::default();
    let source_height = toe_height(db);
    let floor = rig.toe_height.unwrap_or(source_height * r.scale);
    for clip in &db.clips {
        let poses: Vec<Pose> = (0..clip.frame_count()).map(|f| clip.pose(f)).collect();
        let m: RetargetedMotion = retarget_motion(
            &r,
            &poses,
            clip.fps,
            GroundOptions {
                toe_height: rig.toe_height,
                no_cleanup: false,
            },
        );
        let nf = m.feet.len();
        assert_eq!(nf, 2, "both feet drive the target's");
        let low = lowest_toes(target, &m.poses, &m.feet);
        let source_low = lowest_toes(&db.skeleton, &poses, &source_feet);
        for (f, pose) in m.poses.iter().enumerate() {
            j.frames += 1;
            let finite =
                pose.root_translation.is_finite() && pose.rotations.iter().all(|q| q.is_finite());
            if !finite {
                j.non_finite += 1;
                continue;
            }
            forward_kinematics(target, pose, &mut fk);
            for b in 0..target.bone_count() {
                let parent = target.joint_parent(b + 1).unwrap_or(0);
                let length = (fk.positions[b + 1] - fk.positions[parent]).length();
                let rest = target.bone_offset(b).length();
                j.bone_error = j.bone_error.max((length - rest).abs());
            }
            if (0..nf).any(|k| m.contacts[f * nf + k]) {
                j.stance += 1;
                ground.push(low[f].abs());
                signed.push(low[f]);
                source_signed.push(source_low[f]);
                source_ground.push(source_low[f].abs());
                if (low[f] - floor).abs() > 0.03 {
                    j.off_ground += 1;
                }
                if (source_low[f] - source_height).abs() > 0.03 {
                    j.source_off_ground += 1;
                }
            }
        }
        j.distance += distance(&m.poses);
        j.source_distance += distance(&poses);
        sources.push(poses);
        targets.push(m.poses);
    }
    j.planted = median(signed.clone());
    j.source_planted = median(source_signed.clone());
    j.ground_p95 = p95(ground);
    j.source_ground_p95 = p95(source_ground);
    j.slide = motion_stats(target, &targets, db.fps()).toe_slide;
    j.source_slide = motion_stats(&db.skeleton, &sources, db.fps()).toe_slide;
    eprintln!(
        "{} -> {}: scale {:.3} {j:?}",
        db.skeleton.name, target.name, r.scale
    );
    (j, r)
}

/// A rig from a BVH file, with its reference pose: its rest, or (where its rest does not
/// stand, as Bandai's) the most upright frame of the file's own motion.
fn rig_from_bvh(file: &Path, own_floor: bool) -> Rig {
    let bvh = read_bvh(file).expect("rig file reads");
    let db = Database::from_bvh(vec![("rig".into(), bvh)], None).expect("rig");
    let poses: Vec<Pose> = (0..db.clips[0].frame_count())
        .map(|f| db.clips[0].pose(f))
        .collect();
    Rig {
        reference: reference_pose(&db.skeleton, &poses),
        toe_height: own_floor.then(|| {
            planted_toe_height(&db.skeleton, &poses, db.fps()).expect("the rig's feet plant")
        }),
        skeleton: db.skeleton,
    }
}

/// A target rig: its skeleton, the pose its rotations are measured from, and how high its toe
/// joints stand when planted in its own capture (`None`: as the source's, scaled; CMU's 01_01
/// is a playground take whose plants are not on the floor).
struct Rig {
    skeleton: Skeleton,
    reference: Pose,
    toe_height: Option<f32>,
}

fn clip_poses(db: &Database, c: usize) -> Vec<Pose> {
    (0..db.clips[c].frame_count())
        .map(|f| db.clips[c].pose(f))
        .collect()
}

/// The median over a database's clips of each clip's planted toe height.
fn toe_height(db: &Database) -> f32 {
    let heights: Vec<f32> = (0..db.clips.len())
        .filter_map(|c| planted_toe_height(&db.skeleton, &clip_poses(db, c), db.fps()))
        .collect();
    median(heights)
}

fn bandai_rig(root: &Path) -> Rig {
    rig_from_bvh(
        &root.join("bandai/locomotion-normal/dataset-2_walk_normal_001.bvh"),
        true,
    )
}

fn cmu_bvh_rig(root: &Path) -> Rig {
    rig_from_bvh(&root.join("bvh-cmu/01_01.bvh"), false)
}

fn check(name: &str, j: &Judged, r: &Retarget) {
    assert_eq!(j.non_finite, 0, "{name}: non-finite frames");
    assert!(
        // Measured 3.6e-7 and 4.2e-7 m (f32 positions); about 3x.
        j.bone_error < 1.2e-6,
        "{name}: bone lengths drift {} m",
        j.bone_error
    );
    // The lowest toe within 3 cm of where the rig's toes stand on its floor through the
    // stance frames: at least 96 % of them, and no more misses than 1.5 times the source's
    // own (CMU's floor varies by take; a rig whose toe joint is at the ball, as Bandai's, rises
    // off the floor as the heel lifts where CMU's toe tip stays down).
    assert!(
        j.off_ground * 100 <= j.stance * 4 && j.off_ground * 2 <= j.source_off_ground * 3,
        "{name}: {} of {} stance frames have the lowest toe over 3 cm from the ground (the source {})",
        j.off_ground,
        j.stance,
        j.source_off_ground
    );
    assert!(
        j.slide <= j.source_slide * r.scale.max(1.0),
        "{name}: toes slide {} m/frame, the source {}",
        j.slide,
        j.source_slide
    );
    let ratio = j.distance / (j.source_distance * r.scale as f64);
    assert!(
        (0.85..=1.15).contains(&ratio),
        "{name}: ground speed {ratio:.3} of the source's times the leg ratio"
    );
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR, MOCAP_ROOT)"]
fn cmu_16_onto_the_bandai_and_cmu_bvh_rigs() {
    let root = common::mocap_root("cmu_16_onto_the_bandai_and_cmu_bvh_rigs");
    let db = Database::load_dir(&common::cmu_16("retarget"), None, 120.0).expect("CMU 16");
    let (a, ra) = judge(&db, &bandai_rig(&root));
    let (b, rb) = judge(&db, &cmu_bvh_rig(&root));
    check("CMU 16 -> Bandai", &a, &ra);
    check("CMU 16 -> CMU BVH", &b, &rb);
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR, MOCAP_ROOT)"]
fn bandai_onto_the_cmu_skeleton() {
    let root = common::mocap_root("bandai_onto_the_cmu_skeleton");
    let db = Database::load_bvh_dir(&root.join("bandai/locomotion-normal"), None).expect("Bandai");
    let target = bevy_motion_graph::formats::read_asf(common::cmu_16("retarget").join("16.asf"))
        .expect("16.asf");
    let cmu = Database::load_dir(&common::cmu_16("retarget"), None, 120.0).expect("CMU 16");
    let rig = Rig {
        reference: Pose::rest(&target),
        toe_height: Some(toe_height(&cmu)),
        skeleton: target.skeleton().clone(),
    };
    let (j, r) = judge(&db, &rig);
    check("Bandai -> CMU 16", &j, &r);
}

/// The bundled sample (CMU's names, T-pose rest) onto the Mixamo-style A-pose rig: every mapped
/// bone points where its source bone points, in every frame, to within 2°.
#[test]
fn a_mixamo_style_a_pose_rig_keeps_the_source_bone_directions() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).expect("sample");
    let target = common::mixamo::mixamo_rig();
    let map = JointMap::new(&db.skeleton, &target, &[]).expect("the rigs map");
    let pairs = map.named_pairs(&db.skeleton, &target);
    for (s, t) in [
        ("lfemur", "mixamorig:LeftUpLeg"),
        ("rtoes", "mixamorig:RightToeBase"),
        ("lhumerus", "mixamorig:LeftArm"),
        ("rradius", "mixamorig:RightForeArm"),
        ("lclavicle", "mixamorig:LeftShoulder"),
        ("lowerback", "mixamorig:Spine"),
        ("thorax", "mixamorig:Spine2"),
        ("head", "mixamorig:Head"),
    ] {
        assert!(pairs.contains(&(s, t)), "{s} -> {t} missing from {pairs:?}");
    }
    let r = Retarget::new(&db.skeleton, &target, map.clone());
    let (mut fs, mut ft) = (JointTransforms::default(), JointTransforms::default());
    let mut scratch = bevy_motion_graph::retarget::TransferScratch::default();
    let mut out = Pose::rest(&target);
    let mut worst = 0.0f32;
    let mut checked = 0;
    for clip in &db.clips {
        for f in (0..clip.frame_count()).step_by(7) {
            let pose = clip.pose(f);
            r.pose(&pose, &mut scratch, &mut out);
            forward_kinematics(&db.skeleton, &pose, &mut fs);
            forward_kinematics(&target, &out, &mut ft);
            for b in 0..target.bone_count() {
                let Some(s) = map.source_of[b + 1].filter(|&s| s > 0) else {
                    continue;
                };
                let along = |fk: &JointTransforms, j: usize, sk: &Skeleton| {
                    fk.positions[j] - fk.positions[sk.joint_parent(j).unwrap_or(0)]
                };
                let (a, t) = (along(&fs, s, &db.skeleton), along(&ft, b + 1, &target));
                worst = worst.max(a.angle_between(t).to_degrees());
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "{checked} bone directions checked");
    assert!(
        // Measured 0.040°; about 3x.
        worst <= 0.12,
        "a mapped bone is {worst:.3}° off its source's direction"
    );
    eprintln!("Mixamo-style rig: {checked} bone directions, worst {worst:.4}°");
}
