//! `mograph synth --onto RIG` and `mograph convert --onto RIG`: motion written for another
//! skeleton, in its names, units and format.

mod common;

use common::cli::mograph;

use bevy_motion_graph::formats::{read_amc, read_asf, read_bvh, write_asf};
use bevy_motion_graph::retarget::JointMap;
use bevy_motion_graph::skeleton::{JointTransforms, Skeleton, forward_kinematics};
use std::path::Path;

fn bone_vector(fk: &JointTransforms, s: &Skeleton, j: usize) -> glam::Vec3 {
    fk.positions[j] - fk.positions[s.joint_parent(j).unwrap_or(0)]
}

/// The same seed written for the sample's own skeleton and onto the Mixamo-style rig: the rig's
/// `.asf` lands beside the `.amc`, and every mapped bone above the legs (which the cleanup
/// re-solves on the rig's own legs) points where the source's does.
#[test]
fn synth_onto_an_asf_rig_writes_its_skeleton_and_the_same_motion() {
    let tmp = tempfile::tempdir().unwrap();
    let rig = tmp.path().join("rig.asf");
    let target = common::mixamo::mixamo_rig();
    std::fs::write(&rig, write_asf(&target)).unwrap();
    let db = common::sample_dir();
    let (own, onto) = (tmp.path().join("own.amc"), tmp.path().join("onto.amc"));
    let args = |out: &Path| {
        vec![
            "synth".to_string(),
            "--db".into(),
            db.to_str().unwrap().into(),
            "--seconds".into(),
            "6".into(),
            "--seed".into(),
            "5".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let run = |a: Vec<String>| mograph(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (code, _, err) = run(args(&own));
    assert_eq!(code, 0, "{err}");
    let mut with_rig = args(&onto);
    with_rig.extend(["--onto".into(), rig.to_str().unwrap().into()]);
    let (code, out, err) = run(with_rig);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("onto `mixamo-style`"), "{out}");

    let written = read_asf(tmp.path().join("onto.asf")).expect("the rig's .asf beside the clip");
    assert_eq!(written.bone_count(), target.bone_count());
    let source = read_asf(db.join("sample.asf")).unwrap();
    let a = read_amc(&own, &source, 120.0).unwrap().to_clip(&source);
    let b = read_amc(&onto, &written, 120.0).unwrap().to_clip(&written);
    assert_eq!(a.frame_count(), b.frame_count());
    let map = JointMap::new(&source, &written, &[]).unwrap();
    let legs: Vec<usize> = bevy_motion_graph::skeleton::Foot::find(&written)
        .iter()
        .flat_map(|f| [f.femur, f.tibia, f.foot, f.toes])
        .map(|b| b + 1)
        .collect();
    let (mut fa, mut fb) = (JointTransforms::default(), JointTransforms::default());
    let mut worst = 0.0f32;
    for f in (0..a.frame_count()).step_by(10) {
        forward_kinematics(&source, &a.pose(f), &mut fa);
        forward_kinematics(&written, &b.pose(f), &mut fb);
        for (t, s) in map.source_of.iter().enumerate().skip(1) {
            let Some(s) = s.filter(|&s| s > 0 && !legs.contains(&t)) else {
                continue;
            };
            let angle = bone_vector(&fa, &source, s).angle_between(bone_vector(&fb, &written, t));
            worst = worst.max(angle.to_degrees());
        }
    }
    // Measured 0.034°; about 3x.
    assert!(worst < 0.1, "a mapped bone is {worst:.2}° off the source's");
    eprintln!("cli onto the Mixamo-style rig: worst mapped bone {worst:.4}°");
}

#[test]
fn onto_refuses_what_it_cannot_use_on_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let db = common::sample_dir();
    let out = tmp.path().join("x.amc");
    let readme = Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let asf = db.join("sample.asf");
    for (extra, says) in [
        (
            vec!["--onto", readme.to_str().unwrap()],
            "--onto takes an .asf or a .bvh",
        ),
        (
            vec!["--onto", asf.to_str().unwrap(), "--map", "nope=lfemur"],
            "no bone `nope`",
        ),
        (
            vec!["--onto", asf.to_str().unwrap(), "--map", "lfemur"],
            "expected SOURCE=TARGET",
        ),
    ] {
        let mut args = vec![
            "synth",
            "--db",
            db.to_str().unwrap(),
            "--seconds",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, _, err) = mograph(&args);
        assert_ne!(code, 0);
        assert!(err.contains(says), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    assert!(!out.exists());
}

/// A Bandai run converted onto CMU 16's skeleton (`.amc` with the `.asf` beside it), and a CMU
/// clip onto the Bandai rig (`.bvh` in Bandai's hierarchy and centimetres).
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR, MOCAP_ROOT)"]
fn convert_onto_moves_clips_between_cmu_and_bandai() {
    let root = common::mocap_root("convert_onto_moves_clips_between_cmu_and_bandai");
    let cmu = common::cmu_16("convert_onto");
    let bandai = root.join("bandai/locomotion-normal/dataset-2_run_normal_001.bvh");
    let tmp = tempfile::tempdir().unwrap();
    let amc = tmp.path().join("run.amc");
    let asf16 = cmu.join("16.asf");
    let (code, out, err) = mograph(&[
        "convert",
        "--motion",
        bandai.to_str().unwrap(),
        "--onto",
        asf16.to_str().unwrap(),
        "--out",
        amc.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("68 frames at 30.000 fps"), "{out}");
    let s = read_asf(tmp.path().join("run.asf")).unwrap();
    assert_eq!(s, read_asf(&asf16).unwrap());
    assert_eq!(read_amc(&amc, &s, 30.0).unwrap().frame_count(), 68);

    let bvh = tmp.path().join("walk.bvh");
    let clip = cmu.join("16_15.amc");
    let (code, _, err) = mograph(&[
        "convert",
        "--motion",
        clip.to_str().unwrap(),
        "--onto",
        bandai.to_str().unwrap(),
        "--out",
        bvh.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let written = read_bvh(&bvh).unwrap();
    let rig = read_bvh(&bandai).unwrap();
    assert_eq!(written.joints.len(), rig.joints.len());
    assert!(
        written
            .joints
            .iter()
            .zip(&rig.joints)
            .all(|(a, b)| a.name == b.name)
    );
    assert!(written.frame_count() > 100);
}

/// `--out X.glb` from synthesis (the sample), from a Bandai clip and retargeted onto the Bandai
/// rig: the Khronos glTF-Validator (tools/gltf-validator/validate.sh, from npm) finds no error
/// and no warning in any of them.
#[test]
#[ignore = "needs ../shared/mocap (MOCAP_ROOT) and node with npm's registry (the validator)"]
fn written_glb_files_pass_the_khronos_validator() {
    let root = common::mocap_root("written_glb_files_pass_the_khronos_validator");
    let tmp = tempfile::tempdir().unwrap();
    let db = common::sample_dir();
    let bandai = root.join("bandai/locomotion-normal/dataset-2_run_normal_001.bvh");
    let walk = root.join("bandai/locomotion-normal/dataset-2_walk_normal_001.bvh");
    let files: Vec<_> = ["synth.glb", "convert.glb", "onto.glb"]
        .iter()
        .map(|f| tmp.path().join(f))
        .collect();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let synth = |out: &Path| {
        let mut a = ["synth", "--db", &s(&db), "--seconds", "4", "--seed", "2"]
            .map(String::from)
            .to_vec();
        a.extend(["--out".to_string(), s(out)]);
        a
    };
    let mut onto = synth(&files[2]);
    onto.extend(["--onto".to_string(), s(&walk)]);
    let convert = ["convert", "--motion", &s(&bandai), "--out", &s(&files[1])].map(String::from);
    for args in [synth(&files[0]), convert.to_vec(), onto] {
        let args: Vec<&str> = args.iter().map(|a| a.as_ref()).collect();
        let (code, out, err) = mograph(&args);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("glTF"), "{out}");
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/gltf-validator/validate.sh");
    let out = std::process::Command::new("bash")
        .arg(script)
        .args(&files)
        .output()
        .expect("bash runs the validator");
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        report.matches(": 0 errors, 0 warnings").count(),
        3,
        "{report}"
    );
}
