//! Data tests over every `.asf`/`.amc` under `$MOCAP_DIR` (real CMU capture): everything parses,
//! frame counts are right, and forward kinematics equals an independent implementation of the
//! Acclaim convention to 1e-5 m on every frame of every clip.

mod common;

use bevy_motion_graph::formats::{Asf, Axis, Dof, RotationOrder};
use bevy_motion_graph::formats::{files_with_extension, only_asf_in, read_amc, read_asf};
use bevy_motion_graph::skeleton::{JointTransforms, forward_kinematics};
use glam::{DMat3, DVec3};
use std::collections::HashMap;
use std::path::Path;

fn axis_matrix(axis: Axis, angle: f64) -> DMat3 {
    match axis {
        Axis::X => DMat3::from_rotation_x(angle),
        Axis::Y => DMat3::from_rotation_y(angle),
        Axis::Z => DMat3::from_rotation_z(angle),
    }
}

/// Angles in radians indexed by axis, applied in `order` (first letter first).
fn euler(order: RotationOrder, angles: [f64; 3]) -> DMat3 {
    order.0.iter().fold(DMat3::IDENTITY, |m, &a| {
        axis_matrix(a, angles[a as usize]) * m
    })
}

/// An independent reading of the convention, in f64 matrices: rotation matrices built axis by
/// axis, `M_j = M_parent · C_j · R_j · C_jᵀ`, `p_j = p_parent + length_j · M_j · direction_j`,
/// walked recursively from the root; channels read from the AMC text by name.
struct Reference<'a> {
    s: &'a Asf,
    frame: &'a HashMap<String, Vec<f64>>,
    scale: f64,
}

impl Reference<'_> {
    fn fk(&self) -> Vec<DVec3> {
        let root = &self.frame["root"];
        let mut t = DVec3::ZERO;
        let mut r = DMat3::IDENTITY;
        for (dof, &v) in self.s.root.order.iter().zip(root) {
            match dof {
                Dof::Tx => t.x = v * self.scale,
                Dof::Ty => t.y = v * self.scale,
                Dof::Tz => t.z = v * self.scale,
                d => r = axis_matrix(d.rotation_axis().unwrap(), v.to_radians()) * r,
            }
        }
        let mut out = vec![DVec3::ZERO; self.s.bones.len() + 1];
        out[0] = t;
        self.walk(None, r, t, &mut out);
        out
    }

    fn walk(&self, parent: Option<usize>, m_parent: DMat3, p_parent: DVec3, out: &mut [DVec3]) {
        for (i, b) in self
            .s
            .bones
            .iter()
            .enumerate()
            .filter(|(_, b)| b.parent == parent)
        {
            let c = euler(b.axis_order, b.axis.map(f64::to_radians));
            let mut r = DMat3::IDENTITY;
            if let Some(values) = self.frame.get(&b.name) {
                for (dof, v) in b.dof.iter().zip(values) {
                    let axis = dof.rotation_axis().expect("CMU bones have rotations only");
                    r = axis_matrix(axis, v.to_radians()) * r;
                }
            }
            let m = m_parent * c * r * c.transpose();
            let p = p_parent + m * (DVec3::from_array(b.direction) * b.length * self.scale);
            out[i + 1] = p;
            self.walk(Some(i), m, p, out);
        }
    }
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
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn every_cmu_file_parses_with_right_frame_counts_and_exact_fk() {
    let dir = common::mocap_dir("cmu_data");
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
            let clip = read_amc(path, &skeleton, 120.0)
                .unwrap_or_else(|e| panic!("{e}"))
                .to_clip(&skeleton);
            let naive = naive_frames(path);
            assert_eq!(clip.frame_count(), naive.len(), "{}", path.display());
            frames_total += clip.frame_count();
            for (f, frame) in naive.iter().enumerate() {
                forward_kinematics(&skeleton, &clip.pose(f), &mut fk);
                let reference = Reference {
                    s: &skeleton,
                    frame,
                    scale: 0.0254 / 0.45,
                }
                .fk();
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
