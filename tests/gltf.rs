//! `.glb` out: the file read back by hand (GLB chunks, accessors, the node hierarchy and the
//! animation's keys) puts every joint where forward kinematics of the motion puts it.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::gltf::write_glb;
use bevy_motion_graph::graph::{GraphParams, build_graph};
use bevy_motion_graph::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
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

/// Three seconds synthesized on the bundled sample, and the database (its skeleton and rate).
pub(crate) fn sample_walk() -> (Database, Vec<Pose>) {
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
    (db, motion.poses)
}

/// Where forward kinematics puts every joint on every frame.
pub(crate) fn joint_positions(skeleton: &Skeleton, poses: &[Pose]) -> Vec<Vec<Vec3>> {
    let mut fk = JointTransforms::default();
    poses
        .iter()
        .map(|pose| {
            forward_kinematics(skeleton, pose, &mut fk);
            fk.positions.clone()
        })
        .collect()
}

#[test]
fn a_glb_animation_reproduces_the_synthesized_joint_positions() {
    let (db, poses) = sample_walk();
    let sk = &db.skeleton;
    let mesh = bevy_motion_graph::mannequin::mannequin(sk);
    let glb = write_glb(sk, &mesh, &poses, db.fps(), "walk");
    let (json, bin) = chunks(&glb);
    let n = sk.joint_count();
    let nodes = json["nodes"].as_array().unwrap();
    // Leaf bones (toes, fingers, the head) end at a node of their own, after the mannequin's.
    let leaves: Vec<usize> = (0..sk.bone_count())
        .filter(|&i| sk.bones().iter().all(|b| b.parent != Some(i)))
        .collect();
    assert!(leaves.len() >= 5, "{leaves:?}");
    assert_eq!(
        nodes.len(),
        n + 1 + leaves.len(),
        "a node per joint, the mannequin's, one per leaf's end"
    );
    for (j, node) in nodes.iter().take(n).enumerate() {
        assert_eq!(node["name"], sk.joint_name(j));
    }
    for (k, &i) in leaves.iter().enumerate() {
        let end = &nodes[n + 1 + k];
        assert_eq!(end["name"], format!("{}_end", sk.bones()[i].name));
        let v: Vec<f32> = serde_json::from_value(end["translation"].clone()).unwrap();
        assert_eq!(Vec3::from_slice(&v), sk.bone_offset(i));
        assert!(
            nodes[i + 1]["children"]
                .as_array()
                .unwrap()
                .contains(&(n + 1 + k).into())
        );
    }
    assert_eq!(
        json["skins"][0]["joints"].as_array().unwrap().len(),
        n + leaves.len()
    );
    // Each node's translation and rotation, at rest, then as the animation keys them.
    let mut t: Vec<Vec<Vec3>> = (0..n)
        .map(|j| {
            let v: Vec<f32> = serde_json::from_value(nodes[j]["translation"].clone()).unwrap();
            vec![Vec3::from_slice(&v); poses.len()]
        })
        .collect();
    let mut r: Vec<Vec<Quat>> = (0..n)
        .map(|j| {
            let v: Vec<f32> = serde_json::from_value(nodes[j]["rotation"].clone()).unwrap();
            vec![Quat::from_slice(&v); poses.len()]
        })
        .collect();
    let animation = &json["animations"][0];
    let mut keyed = 0;
    for c in animation["channels"].as_array().unwrap() {
        let s = &animation["samplers"][c["sampler"].as_u64().unwrap() as usize];
        let times = floats(&json, &bin, s["input"].as_u64().unwrap() as usize);
        assert_eq!(times.len(), poses.len());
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
    let expected = joint_positions(sk, &poses);
    let mut worst = 0.0f32;
    for k in 0..poses.len() {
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
            worst = worst.max((end - expected[k][j]).length());
        }
    }
    assert!(
        // Measured 1.43e-6 m (f32 keys and node transforms); about 3x.
        worst <= 4e-6,
        "a joint is {worst} m from its synthesized position"
    );
    eprintln!("glb read by hand: worst joint {worst:.2e} m");
}

/// Bevy's own glTF loader (`bevy_gltf`, with its animations) reads the file back: the scene's
/// joint entities, posed by an `AnimationPlayer` seeked to each key, stand where forward
/// kinematics puts the synthesized joints.
#[test]
fn bevy_loads_the_glb_and_its_animation_reproduces_the_joint_positions() {
    use bevy::animation::AnimationPlayer;
    use bevy::animation::graph::{AnimationGraph, AnimationGraphHandle};
    use bevy::asset::{AssetPlugin, LoadState, UnapprovedPathMode};
    use bevy::gltf::Gltf;
    use bevy::prelude::*;
    use bevy::world_serialization::WorldAssetRoot;

    let (db, poses) = sample_walk();
    let sk = &db.skeleton;
    let dir = tempfile::tempdir().unwrap();
    let mesh = bevy_motion_graph::mannequin::mannequin(sk);
    std::fs::write(
        dir.path().join("walk.glb"),
        write_glb(sk, &mesh, &poses, db.fps(), "walk"),
    )
    .unwrap();

    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.path().to_string_lossy().into_owned(),
            unapproved_path_mode: UnapprovedPathMode::Allow,
            ..Default::default()
        },
        TransformPlugin,
    ));
    common::app::gltf_plugins(&mut app);
    app.finish();
    app.cleanup();
    let gltf: Handle<Gltf> = app.world().resource::<AssetServer>().load("walk.glb");
    for _ in 0..10_000 {
        app.update();
        match app.world().resource::<AssetServer>().load_state(&gltf) {
            LoadState::Loaded => break,
            LoadState::Failed(e) => panic!("Bevy's glTF loader refused the file: {e}"),
            _ => std::thread::sleep(std::time::Duration::from_millis(1)),
        }
    }
    let (scene, clip) = {
        let g = app.world().resource::<Assets<Gltf>>().get(&gltf).unwrap();
        assert_eq!(g.scenes.len(), 1);
        (g.scenes[0].clone(), g.named_animations["walk"].clone())
    };
    let (graph, animation) = AnimationGraph::from_clip(clip);
    let graph = app
        .world_mut()
        .resource_mut::<Assets<AnimationGraph>>()
        .add(graph);
    app.world_mut().spawn(WorldAssetRoot(scene));
    let mut player = None;
    for _ in 0..100 {
        app.update();
        let mut q = app
            .world_mut()
            .query_filtered::<Entity, With<AnimationPlayer>>();
        player = q.iter(app.world()).next();
        if player.is_some() {
            break;
        }
    }
    let player = player.expect("the scene spawned an AnimationPlayer on its animation root");
    app.world_mut()
        .entity_mut(player)
        .insert(AnimationGraphHandle(graph));

    // The joint entities by name, as the skeleton orders its joints.
    let n = sk.joint_count();
    let mut named = app.world_mut().query::<(Entity, &Name)>();
    let entity: Vec<Entity> = (0..n)
        .map(|j| {
            named
                .iter(app.world())
                .find(|(_, name)| name.as_str() == sk.joint_name(j))
                .unwrap_or_else(|| panic!("no entity named {}", sk.joint_name(j)))
                .0
        })
        .collect();
    let expected = joint_positions(sk, &poses);
    let first_child = |j: usize| (1..n).find(|&c| sk.joint_parent(c) == Some(j));
    let mut worst = 0.0f32;
    for (k, at) in expected.iter().enumerate() {
        let mut p = app.world_mut().get_mut::<AnimationPlayer>(player).unwrap();
        p.play(animation)
            .pause()
            .seek_to(k as f32 / db.fps() as f32);
        app.update();
        let world = |j: usize| *app.world().get::<GlobalTransform>(entity[j]).unwrap();
        for (j, want) in at.iter().enumerate() {
            // Joint 0 is the root node's origin; a bone's end is its first child's origin, or
            // its rest vector from its own node.
            let got = match (j, first_child(j)) {
                (0, _) => world(0).translation(),
                (_, Some(c)) => world(c).translation(),
                (_, None) => world(j).transform_point(sk.bone_offset(j - 1)),
            };
            worst = worst.max((got - *want).length());
        }
    }
    assert!(
        // Measured 1.43e-6 m (f32 keys and node transforms); about 3x.
        worst <= 4e-6,
        "Bevy's glTF animation puts a joint {worst} m from its synthesized position"
    );
    eprintln!(
        "Bevy's glTF loader: {} keys, worst joint {worst:.2e} m",
        expected.len()
    );
}
