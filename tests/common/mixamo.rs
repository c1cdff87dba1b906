//! A test rig in Mixamo's style: `mixamorig:` names, an A-pose rest (arms 45° down), every
//! bone's local frame turned (its `axis`), proportions unlike CMU's (longer spine, shorter
//! legs). It stands for a game character a user brings.

use bevy::prelude::*;
use bevy_motion_graph::formats::{Asf, AsfBone, AsfRoot, Dof, RotationOrder, Units};
use bevy_motion_graph::skeleton::{JointTransforms, Pose, forward_kinematics};

/// `(name, parent, direction, length in m)`; a parent of `""` is the root (the hips).
const BONES: [(&str, &str, [f64; 3], f64); 23] = {
    let a = std::f64::consts::FRAC_1_SQRT_2;
    [
        ("Hips>LeftUpLeg", "", [1.0, -0.3, 0.0], 0.10),
        (
            "mixamorig:LeftUpLeg",
            "Hips>LeftUpLeg",
            [0.0, -1.0, 0.0],
            0.40,
        ),
        (
            "mixamorig:LeftLeg",
            "mixamorig:LeftUpLeg",
            [0.0, -1.0, 0.0],
            0.39,
        ),
        (
            "mixamorig:LeftFoot",
            "mixamorig:LeftLeg",
            [0.0, -0.6, 0.8],
            0.14,
        ),
        (
            "mixamorig:LeftToeBase",
            "mixamorig:LeftFoot",
            [0.0, 0.0, 1.0],
            0.07,
        ),
        ("Hips>RightUpLeg", "", [-1.0, -0.3, 0.0], 0.10),
        (
            "mixamorig:RightUpLeg",
            "Hips>RightUpLeg",
            [0.0, -1.0, 0.0],
            0.40,
        ),
        (
            "mixamorig:RightLeg",
            "mixamorig:RightUpLeg",
            [0.0, -1.0, 0.0],
            0.39,
        ),
        (
            "mixamorig:RightFoot",
            "mixamorig:RightLeg",
            [0.0, -0.6, 0.8],
            0.14,
        ),
        (
            "mixamorig:RightToeBase",
            "mixamorig:RightFoot",
            [0.0, 0.0, 1.0],
            0.07,
        ),
        ("mixamorig:Spine", "", [0.0, 1.0, 0.0], 0.12),
        ("mixamorig:Spine1", "mixamorig:Spine", [0.0, 1.0, 0.0], 0.14),
        (
            "mixamorig:Spine2",
            "mixamorig:Spine1",
            [0.0, 1.0, 0.0],
            0.16,
        ),
        ("mixamorig:Neck", "mixamorig:Spine2", [0.0, 1.0, 0.1], 0.10),
        ("mixamorig:Head", "mixamorig:Neck", [0.0, 1.0, 0.0], 0.20),
        (
            "mixamorig:LeftShoulder",
            "mixamorig:Spine2",
            [1.0, 0.1, 0.0],
            0.13,
        ),
        (
            "mixamorig:LeftArm",
            "mixamorig:LeftShoulder",
            [a, -a, 0.0],
            0.31,
        ),
        (
            "mixamorig:LeftForeArm",
            "mixamorig:LeftArm",
            [a, -a, 0.0],
            0.28,
        ),
        (
            "mixamorig:LeftHand",
            "mixamorig:LeftForeArm",
            [a, -a, 0.0],
            0.10,
        ),
        (
            "mixamorig:RightShoulder",
            "mixamorig:Spine2",
            [-1.0, 0.1, 0.0],
            0.13,
        ),
        (
            "mixamorig:RightArm",
            "mixamorig:RightShoulder",
            [-a, -a, 0.0],
            0.31,
        ),
        (
            "mixamorig:RightForeArm",
            "mixamorig:RightArm",
            [-a, -a, 0.0],
            0.28,
        ),
        (
            "mixamorig:RightHand",
            "mixamorig:RightForeArm",
            [-a, -a, 0.0],
            0.10,
        ),
    ]
};

/// The rig (metres: `scale` 1).
pub fn mixamo_rig() -> Asf {
    let index = |name: &str| BONES.iter().position(|b| b.0 == name);
    let bones: Vec<AsfBone> = BONES
        .iter()
        .enumerate()
        .map(|(i, &(name, _, d, length))| {
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let link = name.contains('>');
            AsfBone {
                id: Some(i as i64 + 1),
                name: name.to_string(),
                direction: d.map(|v| v / n),
                length,
                // Every bone's local frame turned some other way.
                axis: [
                    (17 * i % 90) as f64 - 45.0,
                    (31 * i % 120) as f64 - 60.0,
                    (53 * i % 70) as f64 - 35.0,
                ],
                axis_order: RotationOrder::XYZ,
                dof: if link {
                    Vec::new()
                } else {
                    vec![Dof::Rx, Dof::Ry, Dof::Rz]
                },
                limits: Vec::new(),
                parent: None,
                extra: Vec::new(),
            }
        })
        .collect();
    let mut hierarchy: Vec<(Option<usize>, Vec<usize>)> = Vec::new();
    for (i, &(_, parent, _, _)) in BONES.iter().enumerate() {
        let p = index(parent);
        match hierarchy.iter_mut().find(|(q, _)| *q == p) {
            Some((_, c)) => c.push(i),
            None => hierarchy.push((p, vec![i])),
        }
    }
    let mut s = Asf::new(
        "1.10".into(),
        "mixamo-style".into(),
        Units {
            mass: 1.0,
            length: 0.0254,
            angle: Default::default(),
        },
        String::new(),
        AsfRoot::default(),
        bones,
        hierarchy,
    )
    .expect("the test rig is a skeleton");
    s.set_scale(1.0);
    s
}

/// The armature's scale: node translations are in centimetres, as many exported rigs have it.
const ARMATURE_SCALE: f32 = 0.01;

/// Spawns the test rig under `parent` as named entities: a node at each bone's start (the
/// hips at the root), an `_End` node at the end of each bone without children, every node's
/// rest frame turned some other way. Returns the hips entity.
pub fn spawn_rig(app: &mut App, parent: Entity) -> Entity {
    let sk = mixamo_rig();
    let mut fk = JointTransforms::default();
    forward_kinematics(&sk, &Pose::rest(&sk), &mut fk);
    let armature = app
        .world_mut()
        .spawn((
            Name::new("Armature"),
            Transform::from_scale(Vec3::splat(ARMATURE_SCALE)),
            ChildOf(parent),
        ))
        .id();
    // (node name, world position in metres, parent node index).
    let mut nodes: Vec<(String, Vec3, Option<usize>)> =
        vec![("mixamorig:Hips".into(), fk.positions[0], None)];
    let mut node_of = vec![0usize; sk.bone_count()];
    for &b in sk.topological_order() {
        let bone = &sk.bones()[b];
        let up = bone.parent.map_or(0, |p| node_of[p]);
        if !bone.rotates {
            node_of[b] = up;
            continue;
        }
        let start = fk.positions[sk.joint_parent(b + 1).unwrap()];
        nodes.push((bone.name.clone(), start, Some(up)));
        node_of[b] = nodes.len() - 1;
        if !sk.bones().iter().any(|c| c.parent == Some(b)) {
            nodes.push((
                format!("{}_End", bone.name),
                fk.positions[b + 1],
                Some(nodes.len() - 1),
            ));
        }
    }
    let turn = |i: usize| Quat::from_euler(EulerRot::XYZ, 0.4 * i as f32, -0.7 * i as f32, 1.1);
    let mut entities: Vec<Entity> = Vec::new();
    for (i, (name, at, up)) in nodes.iter().enumerate() {
        let (parent_at, parent_turn, parent_e) = match up {
            Some(p) => (nodes[*p].1, turn(*p), entities[*p]),
            None => (Vec3::ZERO, Quat::IDENTITY, armature),
        };
        let local = Transform {
            translation: parent_turn.inverse() * (*at - parent_at) / ARMATURE_SCALE,
            rotation: parent_turn.inverse() * turn(i),
            scale: Vec3::ONE,
        };
        let e = app
            .world_mut()
            .spawn((Name::new(name.clone()), local, ChildOf(parent_e)))
            .id();
        entities.push(e);
    }
    entities[0]
}
