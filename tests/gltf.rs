//! `.glb` out: the file read back by hand (GLB chunks, accessors, the node hierarchy and the
//! animation's keys) puts every joint where forward kinematics of the motion puts it.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::gltf::write_glb;
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::skeleton::{JointTransforms, forward_kinematics};
use bevy_motion_graph::synthesis::{PoseTable, SynthesisOptions, synthesize};
use glam::{Mat4, Quat, Vec3};
use serde_json::Value;

/// The JSON and binary chunks of a GLB.
fn chunks(glb: &[u8]) -> (Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&glb[0..4], b"glTF");
    assert_eq!(word(4), 2);
    assert_eq!(word(8), glb.len());
    let json_len = word(12);
    assert_eq!(&glb[16..20], b"JSON");
    let json: Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let at = 20 + json_len;
    assert_eq!(&glb[at + 4..at + 8], b"BIN\0");
    (json, glb[at + 8..at + 8 + word(at)].to_vec())
}

/// Accessor `i`'s floats.
fn floats(json: &Value, bin: &[u8], i: usize) -> Vec<f32> {
    let a = &json["accessors"][i];
    assert_eq!(a["componentType"], 5126);
    let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let (offset, length) = (
        view["byteOffset"].as_u64().unwrap() as usize,
        view["byteLength"].as_u64().unwrap() as usize,
    );
    bin[offset..offset + length]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

#[test]
fn a_glb_animation_reproduces_the_synthesized_joint_positions() {
    let db = Database::load_dir(&common::sample_dir(), None, 120.0).unwrap();
    let graph = build_graph(&db, &GraphParams::default()).unwrap();
    let table = PoseTable::new(&db);
    let motion = synthesize(
        &db,
        &graph,
        &table,
        &SynthesisOptions {
            frames: 360,
            seed: Some(4),
            ..Default::default()
        },
    );
    let sk = &db.skeleton;
    let mesh = bevy_motion_graph::mannequin::mannequin(sk);
    let glb = write_glb(sk, &mesh, &motion.poses, db.fps(), "walk");
    let (json, bin) = chunks(&glb);
    let n = sk.joint_count();
    let nodes = json["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), n + 1, "a node per joint and the mannequin's");
    for (j, node) in nodes.iter().take(n).enumerate() {
        assert_eq!(node["name"], sk.joint_name(j));
    }
    assert_eq!(json["skins"][0]["joints"].as_array().unwrap().len(), n);
    // Each node's translation and rotation, at rest, then as the animation keys them.
    let mut t: Vec<Vec<Vec3>> = (0..n)
        .map(|j| {
            let v: Vec<f32> = serde_json::from_value(nodes[j]["translation"].clone()).unwrap();
            vec![Vec3::from_slice(&v); motion.poses.len()]
        })
        .collect();
    let mut r: Vec<Vec<Quat>> = (0..n)
        .map(|j| {
            let v: Vec<f32> = serde_json::from_value(nodes[j]["rotation"].clone()).unwrap();
            vec![Quat::from_slice(&v); motion.poses.len()]
        })
        .collect();
    let animation = &json["animations"][0];
    let mut keyed = 0;
    for c in animation["channels"].as_array().unwrap() {
        let s = &animation["samplers"][c["sampler"].as_u64().unwrap() as usize];
        let times = floats(&json, &bin, s["input"].as_u64().unwrap() as usize);
        assert_eq!(times.len(), motion.poses.len());
        assert!(times.windows(2).all(|w| w[1] > w[0]));
        let values = floats(&json, &bin, s["output"].as_u64().unwrap() as usize);
        let node = c["target"]["node"].as_u64().unwrap() as usize;
        match c["target"]["path"].as_str().unwrap() {
            "translation" => {
                for (k, v) in values.chunks_exact(3).enumerate() {
                    t[node][k] = Vec3::from_slice(v);
                }
            }
            "rotation" => {
                for (k, v) in values.chunks_exact(4).enumerate() {
                    r[node][k] = Quat::from_slice(v);
                }
            }
            other => panic!("unexpected path {other}"),
        }
        keyed += 1;
    }
    assert_eq!(keyed, n + 1, "every rotation and the root's translation");
    let parent = |j: usize| {
        nodes.iter().position(|p| {
            p["children"]
                .as_array()
                .is_some_and(|c| c.iter().any(|c| c == j))
        })
    };
    let mut fk = JointTransforms::default();
    let mut worst = 0.0f32;
    for (k, pose) in motion.poses.iter().enumerate() {
        forward_kinematics(sk, pose, &mut fk);
        let mut world = vec![Mat4::IDENTITY; n];
        for j in 0..n {
            let local = Mat4::from_rotation_translation(r[j][k], t[j][k]);
            world[j] = parent(j).map_or(local, |p| world[p] * local);
        }
        // Joint 0 is the root node's origin; a bone's end is a child node's origin, or (for a
        // bone without children) its rest vector from its own node.
        for j in 0..n {
            let end = if j == 0 {
                world[0].transform_point3(Vec3::ZERO)
            } else {
                match (1..n).find(|&c| sk.joint_parent(c) == Some(j)) {
                    Some(c) => world[c].transform_point3(Vec3::ZERO),
                    None => world[j].transform_point3(sk.bone_offset(j - 1)),
                }
            };
            worst = worst.max((end - fk.positions[j]).length());
        }
    }
    assert!(
        worst <= 1e-4,
        "a joint is {worst} m from its synthesized position"
    );
}
