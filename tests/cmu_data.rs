//! Data tests over every `.asf`/`.amc` under `$MOCAP_DIR` (real CMU capture): everything parses,
//! frame counts are right, and forward kinematics equals an independent implementation of the
//! Acclaim convention to 1e-5 m on every frame of every clip.

mod common;

use bevy_motion_graph::formats::{files_with_extension, only_asf_in, read_amc, read_asf};
use bevy_motion_graph::skeleton::{
    Dof, JointTransforms, RotationOrder, Skeleton, forward_kinematics,
};
use glam::{DMat3, DVec3};
use std::collections::HashMap;
use std::path::Path;

/// An independent reading of the convention, in f64 matrices: rotation matrices built axis by
/// axis, `M_j = M_parent · C_j · R_j · C_jᵀ`, `p_j = p_parent + length_j · M_j · direction_j`,
/// walked recursively from the root; channels read from the AMC text by name.
fn reference_fk(s: &Skeleton, frame: &HashMap<String, Vec<f64>>) -> Vec<DVec3> {
    let rad = |v: f64| v.to_radians();
    let euler = |order: RotationOrder, angles: [f64; 3]| {
        let mut m = DMat3::IDENTITY;
        for axis in order.0 {
            let a = angles[axis as usize];
            let r = match axis {
                bevy_motion_graph::skeleton::Axis::X => DMat3::from_rotation_x(a),
                bevy_motion_graph::skeleton::Axis::Y => DMat3::from_rotation_y(a),
                bevy_motion_graph::skeleton::Axis::Z => DMat3::from_rotation_z(a),
            };
            m = r * m;
        }
        m
    };
    let scale = 0.0254 / s.units.length;
    let root = &frame["root"];
    let mut t = DVec3::ZERO;
    let mut r = DMat3::IDENTITY;
    for (k, dof) in s.root.order.iter().enumerate() {
        let v = root[k];
        match dof {
            Dof::Tx => t.x = v * scale,
            Dof::Ty => t.y = v * scale,
            Dof::Tz => t.z = v * scale,
            Dof::Rx => r = DMat3::from_rotation_x(rad(v)) * r,
            Dof::Ry => r = DMat3::from_rotation_y(rad(v)) * r,
            Dof::Rz => r = DMat3::from_rotation_z(rad(v)) * r,
            Dof::L => unreachable!(),
        }
    }
    let mut out = vec![DVec3::ZERO; s.bones.len() + 1];
    out[0] = t;
    fn walk(
        s: &Skeleton,
        parent: Option<usize>,
        m_parent: DMat3,
        p_parent: DVec3,
        frame: &HashMap<String, Vec<f64>>,
        euler: &dyn Fn(RotationOrder, [f64; 3]) -> DMat3,
        scale: f64,
        out: &mut [DVec3],
    ) {
        for (i, b) in s
            .bones
            .iter()
            .enumerate()
            .filter(|(_, b)| b.parent == parent)
        {
            let c = euler(b.axis_order, b.axis.map(f64::to_radians));
            let mut r = DMat3::IDENTITY;
            if let Some(values) = frame.get(&b.name) {
                for (dof, v) in b.dof.iter().zip(values) {
                    let a = v.to_radians();
                    r = match dof {
                        Dof::Rx => DMat3::from_rotation_x(a),
                        Dof::Ry => DMat3::from_rotation_y(a),
                        Dof::Rz => DMat3::from_rotation_z(a),
                        _ => panic!("CMU bones have rotations only"),
                    } * r;
                }
            }
            let m = m_parent * c * r * c.transpose();
            let d = DVec3::from_array(b.direction) * b.length * scale;
            let p = p_parent + m * d;
            out[i + 1] = p;
            walk(s, Some(i), m, p, frame, euler, scale, out);
        }
    }
    walk(s, None, r, t, frame, &euler, scale, &mut out);
    out
}

/// Frames of an AMC file read naively: each numbered frame's bone lines by name.
fn naive_frames(path: &Path) -> Vec<HashMap<String, Vec<f64>>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut frames: Vec<HashMap<String, Vec<f64>>> = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with(':') {
            continue;
        }
        if line.bytes().all(|b| b.is_ascii_digit()) {
            frames.push(HashMap::new());
            continue;
        }
        let mut tokens = line.split_whitespace();
        let name = tokens.next().unwrap().to_string();
        let values = tokens.map(|t| t.parse().unwrap()).collect();
        frames.last_mut().unwrap().insert(name, values);
    }
    frames
}

#[test]
fn every_cmu_file_parses_with_right_frame_counts_and_exact_fk() {
    let Some(dir) = common::mocap_dir("cmu_data") else {
        return;
    };
    // Trials and frames per subject, from the data folder's README.
    let expected: HashMap<&str, (usize, usize)> = [
        ("16", (58, 17_691)),
        ("09", (12, 3_460)),
        ("02", (10, 12_815)),
    ]
    .into();
    let subjects = common::subjects(&dir);
    assert!(
        !subjects.is_empty(),
        "no subject folders in {}",
        dir.display()
    );
    let mut checked_frames = 0usize;
    let mut worst = 0.0f64;
    for subject in subjects {
        let asf = only_asf_in(&subject).unwrap();
        let skeleton = read_asf(&asf).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(skeleton.scale, 0.0254 / 0.45);
        let clips = files_with_extension(&subject, "amc").unwrap();
        let mut frames_total = 0;
        let mut fk = JointTransforms::default();
        for path in &clips {
            let clip = read_amc(path, &skeleton, 120.0).unwrap_or_else(|e| panic!("{e}"));
            let naive = naive_frames(path);
            assert_eq!(clip.frame_count(), naive.len(), "{}", path.display());
            frames_total += clip.frame_count();
            for (f, frame) in naive.iter().enumerate() {
                forward_kinematics(&skeleton, &clip.pose(&skeleton, f), &mut fk);
                let reference = reference_fk(&skeleton, frame);
                for (j, (p, r)) in fk.positions.iter().zip(&reference).enumerate() {
                    assert!(
                        p.is_finite(),
                        "{} frame {f} joint {j} not finite",
                        path.display()
                    );
                    let err = (p.as_dvec3() - *r).length();
                    worst = worst.max(err);
                    assert!(
                        err <= 1e-5,
                        "{} frame {f} joint {}: {p} vs reference {r} ({err:e} m)",
                        path.display(),
                        skeleton.joint_name(j)
                    );
                }
            }
            checked_frames += naive.len();
        }
        let name = subject.file_name().unwrap().to_string_lossy().into_owned();
        if let Some(&(trials, frames)) = expected.get(name.as_str()) {
            assert_eq!(clips.len(), trials, "subject {name} trials");
            assert_eq!(frames_total, frames, "subject {name} frames");
        }
    }
    eprintln!("cmu_data: {checked_frames} frames checked, worst FK difference {worst:e} m");
}
