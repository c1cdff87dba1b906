//! Databases of several subjects (the large-database issue): CMU subjects 16, 09 and 02 in one
//! database played on 16's skeleton, from several folders or from one folder holding several
//! skeletons; carried clips keep each bone's world direction and scale the root's travel by the
//! leg-length ratio; another rig is refused with its file named.

mod common;

use bevy_motion_graph::database::{Database, carry_clip, leg_length};
use bevy_motion_graph::formats::{ReadError, read_amc, read_asf};
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::skeleton::{JointTransforms, Skeleton, forward_kinematics};
use glam::Vec3;
use std::path::PathBuf;

fn subject(id: &str) -> PathBuf {
    let dir = common::mocap_dir("subjects").join(id);
    assert!(dir.is_dir(), "no subject {id} in {}", dir.display());
    dir
}

/// World joint positions of every frame of `clip` on `skeleton`.
fn positions(skeleton: &Skeleton, clip: &bevy_motion_graph::clip::Clip) -> Vec<Vec<Vec3>> {
    let mut fk = JointTransforms::with_joints(skeleton.joint_count());
    (0..clip.frame_count())
        .map(|f| {
            forward_kinematics(skeleton, &clip.pose(f), &mut fk);
            fk.positions.clone()
        })
        .collect()
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn three_subjects_play_on_one_skeleton_and_build_one_graph() {
    let dirs = [subject("16"), subject("09"), subject("02")];
    let db = Database::load_subjects(&dirs, None, 120.0).unwrap();
    let own: Vec<Database> = dirs
        .iter()
        .map(|d| Database::load_dir(d, None, 120.0).unwrap())
        .collect();
    assert_eq!(
        db.clips.len(),
        own.iter().map(|d| d.clips.len()).sum::<usize>()
    );
    assert_eq!(
        db.frame_count(),
        own.iter().map(Database::frame_count).sum::<usize>()
    );
    assert_eq!(
        bevy_motion_graph::formats::write_asf(db.asf.as_ref().unwrap()),
        bevy_motion_graph::formats::write_asf(own[0].asf.as_ref().unwrap()),
        "the first folder's skeleton plays every clip"
    );
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    // Every subject's clips are in the graph.
    let kept = g.frames_kept_per_clip();
    for prefix in ["16_", "09_", "02_"] {
        let frames: usize = g
            .clips
            .iter()
            .zip(&kept)
            .filter(|(c, _)| c.name.starts_with(prefix))
            .map(|(_, k)| *k)
            .sum();
        assert!(frames > 1000, "subject {prefix}: {frames} frames kept");
    }
    eprintln!(
        "16+09+02: {} frames, {} nodes, {} transitions ({} bridges), {:.1} % of frames kept",
        g.report.frames,
        g.nodes.len(),
        g.transition_count(),
        g.report.bridges,
        100.0 * g.report.frames_kept as f64 / g.report.frames as f64
    );
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn a_carried_clip_keeps_bone_directions_and_scales_travel_by_leg_length() {
    let from = read_asf(subject("02").join("02.asf")).unwrap();
    let to = read_asf(subject("16").join("16.asf")).unwrap();
    let clip = read_amc(subject("02").join("02_01.amc"), &from, 120.0)
        .unwrap()
        .to_clip(&from);
    let carried = carry_clip(&clip, &from, &to);
    assert_eq!(carried.frame_count(), clip.frame_count());
    let (src, dst) = (positions(&from, &clip), positions(&to, &carried));
    let ratio = leg_length(&to) / leg_length(&from);
    assert!((0.8..1.25).contains(&ratio), "leg ratio {ratio}");
    // Bone directions in the world: the angle between source and carried bone, worst over
    // every bone of every frame, and the median.
    let mut angles = Vec::new();
    for (s, d) in src.iter().zip(&dst) {
        for j in 1..to.joint_count() {
            let p = to.joint_parent(j).unwrap();
            let (u, v) = (s[j] - s[p], d[j] - d[p]);
            if u.length() > 0.02 && v.length() > 0.02 {
                angles.push(u.angle_between(v).to_degrees());
            }
        }
    }
    angles.sort_by(f32::total_cmp);
    let (median, p99) = (angles[angles.len() / 2], angles[angles.len() * 99 / 100]);
    eprintln!(
        "carried 02_01 onto 16: bone direction error median {median:.2}°, p99 {p99:.2}°, leg ratio {ratio:.3}"
    );
    // The two subjects' rest directions differ (their calibrations): a few degrees.
    assert!(median <= 3.0 && p99 <= 12.0, "median {median}°, p99 {p99}°");
    // Ground travel scales by the leg ratio.
    let travel = |p: &[Vec<Vec3>]| {
        let (a, b) = (p[0][0], p[p.len() - 1][0]);
        Vec3::new(b.x - a.x, 0.0, b.z - a.z).length() as f64
    };
    let (ts, td) = (travel(&src), travel(&dst));
    assert!(ts > 1.0, "02_01 travels {ts} m");
    assert!(
        (td / ts / ratio - 1.0).abs() < 0.01,
        "travel {td} vs {ts} × {ratio}"
    );
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn one_folder_of_several_skeletons_pairs_clips_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    for (id, clip) in [("16", "16_01"), ("09", "09_01")] {
        let d = subject(id);
        std::fs::copy(
            d.join(format!("{id}.asf")),
            tmp.path().join(format!("{id}.asf")),
        )
        .unwrap();
        std::fs::copy(
            d.join(format!("{clip}.amc")),
            tmp.path().join(format!("{clip}.amc")),
        )
        .unwrap();
    }
    let db = Database::load_dir(tmp.path(), None, 120.0).unwrap();
    assert_eq!(db.clips.len(), 2);
    // Sorted by name, 09.asf comes first and plays both.
    let nine = read_asf(subject("09").join("09.asf")).unwrap();
    assert_eq!(
        bevy_motion_graph::formats::write_asf(db.asf.as_ref().unwrap()),
        bevy_motion_graph::formats::write_asf(&nine)
    );
    // A clip no skeleton is named for is an error naming it.
    std::fs::copy(
        subject("16").join("16_02.amc"),
        tmp.path().join("other_02.amc"),
    )
    .unwrap();
    let e = Database::load_dir(tmp.path(), None, 120.0).unwrap_err();
    assert!(matches!(e, ReadError::NoSkeleton { .. }), "{e}");
    assert!(e.to_string().contains("other_02.amc"), "{e}");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn another_rig_is_refused_with_its_file_named() {
    // Subject 16 with its thighs renamed: another rig.
    let tmp = tempfile::tempdir().unwrap();
    let asf = std::fs::read_to_string(subject("16").join("16.asf")).unwrap();
    std::fs::write(
        tmp.path().join("other.asf"),
        asf.replace("lfemur", "lthigh"),
    )
    .unwrap();
    std::fs::write(
        tmp.path().join("other_01.amc"),
        std::fs::read_to_string(subject("16").join("16_01.amc"))
            .unwrap()
            .replace("lfemur", "lthigh"),
    )
    .unwrap();
    let e = match Database::load_subjects(&[subject("16"), tmp.path().to_path_buf()], None, 120.0) {
        Ok(_) => panic!("another rig was accepted"),
        Err(e) => e,
    };
    assert!(matches!(e, ReadError::OtherRig { .. }), "{e}");
    let line = e.to_string();
    assert!(
        line.contains("other.asf") && line.contains("lthigh"),
        "{line}"
    );
    assert!(!line.contains('\n') && line.len() < 300, "{line}");
}
