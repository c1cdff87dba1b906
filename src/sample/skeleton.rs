//! The sample skeleton: CMU's bone names, hierarchy and degrees of freedom with the project's
//! own proportions, so files written from it read like CMU's.

use crate::formats::{AngleUnit, Asf, AsfBone, AsfRoot, Dof, RotationOrder, Units};

/// CMU's length unit: inches × 0.45, so one unit is 0.0254 / 0.45 m.
const UNITS_LENGTH: f64 = 0.45;
pub(super) const METRE: f64 = 0.45 / 0.0254;

struct BoneSpec {
    name: &'static str,
    parent: &'static str,
    direction: [f64; 3],
    length_m: f64,
    axis: [f64; 3],
    dof: &'static [Dof],
    limits: &'static [(f64, f64)],
}

use Dof::{Rx, Ry, Rz};

const RXYZ: &[Dof] = &[Rx, Ry, Rz];
const LIM3: &[(f64, f64)] = &[(-160.0, 160.0), (-90.0, 90.0), (-90.0, 90.0)];

const fn bone(
    name: &'static str,
    parent: &'static str,
    direction: [f64; 3],
    length_m: f64,
    axis: [f64; 3],
    dof: &'static [Dof],
    limits: &'static [(f64, f64)],
) -> BoneSpec {
    BoneSpec {
        name,
        parent,
        direction,
        length_m,
        axis,
        dof,
        limits,
    }
}

/// The bones of the sample skeleton: CMU's names, hierarchy and dof sets, the project's own
/// proportions (a 1.75 m adult) and rest frames.
const BONES: &[BoneSpec] = &[
    bone(
        "lhipjoint",
        "root",
        [0.55, -0.8, 0.23],
        0.12,
        [0.0; 3],
        &[],
        &[],
    ),
    bone(
        "lfemur",
        "lhipjoint",
        [0.0, -1.0, 0.0],
        0.43,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "ltibia",
        "lfemur",
        [0.0, -1.0, 0.0],
        0.42,
        [0.0; 3],
        &[Rx],
        &[(-10.0, 170.0)],
    ),
    bone(
        "lfoot",
        "ltibia",
        [0.0, -0.3, 0.954],
        0.13,
        [0.0; 3],
        &[Rx, Rz],
        &[(-45.0, 90.0), (-70.0, 20.0)],
    ),
    bone(
        "ltoes",
        "lfoot",
        [0.0, 0.0, 1.0],
        0.06,
        [0.0; 3],
        &[Rx],
        &[(-90.0, 20.0)],
    ),
    bone(
        "rhipjoint",
        "root",
        [-0.55, -0.8, 0.23],
        0.12,
        [0.0; 3],
        &[],
        &[],
    ),
    bone(
        "rfemur",
        "rhipjoint",
        [0.0, -1.0, 0.0],
        0.43,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "rtibia",
        "rfemur",
        [0.0, -1.0, 0.0],
        0.42,
        [0.0; 3],
        &[Rx],
        &[(-10.0, 170.0)],
    ),
    bone(
        "rfoot",
        "rtibia",
        [0.0, -0.3, 0.954],
        0.13,
        [0.0; 3],
        &[Rx, Rz],
        &[(-45.0, 90.0), (-20.0, 70.0)],
    ),
    bone(
        "rtoes",
        "rfoot",
        [0.0, 0.0, 1.0],
        0.06,
        [0.0; 3],
        &[Rx],
        &[(-90.0, 20.0)],
    ),
    bone(
        "lowerback",
        "root",
        [0.0, 0.995, -0.1],
        0.12,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "upperback",
        "lowerback",
        [0.0, 0.998, 0.06],
        0.13,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "thorax",
        "upperback",
        [0.0, 1.0, 0.0],
        0.12,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "lowerneck",
        "thorax",
        [0.0, 0.95, 0.3],
        0.09,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "upperneck",
        "lowerneck",
        [0.0, 0.99, -0.12],
        0.08,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "head",
        "upperneck",
        [0.0, 1.0, 0.0],
        0.1,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "lclavicle",
        "thorax",
        [0.92, 0.38, 0.0],
        0.17,
        [0.0; 3],
        &[Ry, Rz],
        &[(-20.0, 10.0), (-20.0, 0.0)],
    ),
    bone(
        "lhumerus",
        "lclavicle",
        [1.0, 0.0, 0.0],
        0.28,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "lradius",
        "lhumerus",
        [1.0, 0.0, 0.0],
        0.25,
        [0.0, 0.0, 90.0],
        &[Rx],
        &[(-170.0, 10.0)],
    ),
    bone(
        "lwrist",
        "lradius",
        [1.0, 0.0, 0.0],
        0.05,
        [0.0, 0.0, 90.0],
        &[Ry],
        &[(-90.0, 90.0)],
    ),
    bone(
        "lhand",
        "lwrist",
        [1.0, 0.0, 0.0],
        0.08,
        [0.0, 0.0, 90.0],
        &[Rx, Rz],
        &[(-90.0, 90.0), (-20.0, 20.0)],
    ),
    bone(
        "lfingers",
        "lhand",
        [1.0, 0.0, 0.0],
        0.06,
        [0.0, 0.0, 90.0],
        &[Rx],
        &[(0.0, 90.0)],
    ),
    bone(
        "lthumb",
        "lwrist",
        [0.707, 0.0, 0.707],
        0.05,
        [0.0, 0.0, 90.0],
        &[Rx, Rz],
        &[(-45.0, 45.0), (-45.0, 45.0)],
    ),
    bone(
        "rclavicle",
        "thorax",
        [-0.92, 0.38, 0.0],
        0.17,
        [0.0; 3],
        &[Ry, Rz],
        &[(-10.0, 20.0), (0.0, 20.0)],
    ),
    bone(
        "rhumerus",
        "rclavicle",
        [-1.0, 0.0, 0.0],
        0.28,
        [0.0; 3],
        RXYZ,
        LIM3,
    ),
    bone(
        "rradius",
        "rhumerus",
        [-1.0, 0.0, 0.0],
        0.25,
        [0.0, 0.0, -90.0],
        &[Rx],
        &[(-170.0, 10.0)],
    ),
    bone(
        "rwrist",
        "rradius",
        [-1.0, 0.0, 0.0],
        0.05,
        [0.0, 0.0, -90.0],
        &[Ry],
        &[(-90.0, 90.0)],
    ),
    bone(
        "rhand",
        "rwrist",
        [-1.0, 0.0, 0.0],
        0.08,
        [0.0, 0.0, -90.0],
        &[Rx, Rz],
        &[(-90.0, 90.0), (-20.0, 20.0)],
    ),
    bone(
        "rfingers",
        "rhand",
        [-1.0, 0.0, 0.0],
        0.06,
        [0.0, 0.0, -90.0],
        &[Rx],
        &[(0.0, 90.0)],
    ),
    bone(
        "rthumb",
        "rwrist",
        [-0.707, 0.0, 0.707],
        0.05,
        [0.0, 0.0, -90.0],
        &[Rx, Rz],
        &[(-45.0, 45.0), (-45.0, 45.0)],
    ),
];

/// The sample skeleton (CMU topology, 30 bones plus the root, 62 channels).
pub(crate) fn sample_skeleton() -> Asf {
    let bones: Vec<AsfBone> = BONES
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let n = (b.direction.iter().map(|v| v * v).sum::<f64>()).sqrt();
            AsfBone {
                id: Some(i as i64 + 1),
                name: b.name.to_string(),
                direction: b.direction.map(|v| round6(v / n)),
                length: round6(b.length_m * METRE),
                axis: b.axis,
                axis_order: RotationOrder::XYZ,
                dof: b.dof.to_vec(),
                limits: b.limits.to_vec(),
                parent: None,
                extra: Vec::new(),
            }
        })
        .collect();
    let index = |name: &str| BONES.iter().position(|b| b.name == name);
    let mut hierarchy: Vec<(Option<usize>, Vec<usize>)> = Vec::new();
    let mut parents: Vec<Option<usize>> = Vec::new();
    for b in BONES {
        let p = index(b.parent);
        if !parents.contains(&p) {
            parents.push(p);
        }
    }
    for p in parents {
        let children = BONES
            .iter()
            .enumerate()
            .filter(|(_, b)| index(b.parent) == p)
            .map(|(i, _)| i)
            .collect();
        hierarchy.push((p, children));
    }
    Asf::new(
        "1.10".into(),
        "bevy_motion_graph_sample".into(),
        Units {
            mass: 1.0,
            length: UNITS_LENGTH,
            angle: AngleUnit::Degrees,
        },
        "Synthetic skeleton made by bevy_motion_graph (mograph generate-sample).\n\
         CMU topology and dof; lengths are inches x 0.45 as in the CMU database."
            .into(),
        AsfRoot::default(),
        bones,
        hierarchy,
    )
    .expect("the sample skeleton is well formed")
}

fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}
