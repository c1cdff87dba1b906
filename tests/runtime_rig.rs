//! A character driving its own rig: the Mixamo-style test rig (A-pose, other proportions,
//! turned joint frames) built as a Bevy hierarchy under an armature node, as a glTF scene
//! spawns it, keeps the world directions of the database character's bones.

mod common;

use bevy::prelude::*;
use bevy_motion_graph::prelude::*;
use common::app::{named, wait_ready};
use std::path::Path;

/// A headless app with the bundled sample's database and a plain character seeded `seed`
/// (what a rig character with the same seed is compared to): app, database, character.
fn sample_with_plain_character(seed: u64) -> (App, Entity, Entity) {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    // Bone by bone against the plain character's pose: foot locking off, since it places
    // each character's legs in its own world (a rig's scaled to its size), by design not
    // alike (tests/runtime_feet.rs measures it).
    let plugin = MotionGraphPlugin {
        feet: FootLock {
            enabled: false,
            ..Default::default()
        },
        ..Default::default()
    };
    with_plain_character(common::app::headless_app(&assets, plugin), seed)
}

/// `app` with the bundled sample's database and a plain character seeded `seed`.
fn with_plain_character(mut app: App, seed: u64) -> (App, Entity, Entity) {
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("sample", "mocap/sample"))
        .id();
    let plain = app
        .world_mut()
        .spawn(MotionCharacter::new("sample").with_seed(seed))
        .id();
    (app, db, plain)
}

fn at(app: &App, e: Entity) -> Vec3 {
    app.world().get::<GlobalTransform>(e).unwrap().translation()
}

/// What walking a plain and a rig character side by side showed: the largest angle in degrees
/// between a database bone and its rig bone, and how far each travelled on the ground.
struct SideBySide {
    worst: f32,
    plain_travel: f32,
    rig_travel: f32,
}

/// Walks both characters for `frames` updates, comparing (every 20th) each database bone of the
/// plain character with its rig bone: `(database bone, rig node, the node's child)`, the rig
/// bone running from the node to the child.
fn side_by_side(
    app: &mut App,
    (plain, rigged): (Entity, Entity),
    pairs: &[(&str, &str, &str)],
    frames: usize,
) -> SideBySide {
    let sample =
        bevy_motion_graph::formats::read_asf(common::sample_dir().join("sample.asf")).unwrap();
    let (plain_start, rig_start) = (at(app, plain), at(app, rigged));
    let mut worst = 0.0f32;
    for step in 0..frames {
        app.update();
        if step % 20 != 19 {
            continue;
        }
        for &(bone, node, child) in pairs {
            let b = named(app, plain, bone);
            let parent = sample
                .joint_parent(sample.bone_index(bone).unwrap() + 1)
                .unwrap();
            let p = named(app, plain, sample.joint_name(parent));
            let want = at(app, b) - at(app, p);
            let (n, c) = (named(app, rigged, node), named(app, rigged, child));
            let got = at(app, c) - at(app, n);
            assert!(got.is_finite(), "{node} is not finite");
            worst = worst.max(want.angle_between(got).to_degrees());
        }
    }
    SideBySide {
        worst,
        plain_travel: (at(app, plain) - plain_start).with_y(0.0).length(),
        rig_travel: (at(app, rigged) - rig_start).with_y(0.0).length(),
    }
}

#[test]
fn a_mixamo_style_rig_in_a_hierarchy_keeps_the_bone_directions() {
    let (mut app, db, plain) = sample_with_plain_character(7);
    let rigged = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(7),
            CharacterRig::default(),
        ))
        .id();
    let hips = common::mixamo::spawn_rig(&mut app, rigged);
    assert!(matches!(
        wait_ready(&mut app, db),
        GraphStatus::Ready { .. }
    ));
    app.update();
    let joints = app
        .world()
        .get::<CharacterMotion>(rigged)
        .expect("the rig is bound")
        .joints()
        .to_vec();
    assert_eq!(joints[0], hips, "the hips lead the rig's joints");
    // (database bone, rig node): the database bone's vector is its joint entity minus its
    // parent's; the rig's is its node's first child minus the node.
    let pairs = [
        ("lfemur", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg"),
        ("rtibia", "mixamorig:RightLeg", "mixamorig:RightFoot"),
        ("lfoot", "mixamorig:LeftFoot", "mixamorig:LeftToeBase"),
        ("lhumerus", "mixamorig:LeftArm", "mixamorig:LeftForeArm"),
        ("rradius", "mixamorig:RightForeArm", "mixamorig:RightHand"),
        ("lclavicle", "mixamorig:LeftShoulder", "mixamorig:LeftArm"),
        ("lowerback", "mixamorig:Spine", "mixamorig:Spine1"),
        ("head", "mixamorig:Head", "mixamorig:Head_End"),
    ];
    let SideBySide {
        worst,
        plain_travel,
        rig_travel,
    } = side_by_side(&mut app, (plain, rigged), &pairs, 240);
    // Measured 0.034°: f32 rotations through two reference poses; about 3x.
    assert!(
        worst <= 0.1,
        "a rig bone is {worst:.3}° off its database bone"
    );
    // Both play the same walk, so both poses are the same pose of the database skeleton.
    let pose = |e| app.world().get::<CharacterPose>(e).unwrap().pose();
    let (a, b) = (pose(plain), pose(rigged));
    assert_eq!(a.rotations.len(), 31);
    assert_eq!(b.rotations.len(), a.rotations.len());
    for (j, (p, q)) in a.rotations.iter().zip(&b.rotations).enumerate() {
        assert!(p.dot(*q).abs() > 1.0 - 1e-6, "joint {j}: {p} vs {q}");
    }
    assert!(a.root_translation.abs_diff_eq(b.root_translation, 1e-5));
    // It walked the same walk, its travel scaled to its legs (thigh + shin).
    let sample =
        bevy_motion_graph::formats::read_asf(common::sample_dir().join("sample.asf")).unwrap();
    let k = (0.40 + 0.39) / bevy_motion_graph::database::leg_length(&sample) as f32;
    assert!(plain_travel > 0.5, "the character moved {plain_travel} m");
    assert!(
        // Measured 2.4e-7 off the leg ratio.
        (rig_travel / plain_travel / k - 1.0).abs() < 1e-6,
        "the rig travelled {rig_travel} m, the database character {plain_travel} m, legs x{k}"
    );
    eprintln!(
        "rig bone directions: worst {worst:.4}°; travel x{:.3} (legs x{k:.3}, off by {:.2e})",
        rig_travel / plain_travel,
        (rig_travel / plain_travel / k - 1.0).abs()
    );
}

/// `CharacterRig::skeleton`: an `.asf` asset spawned as the character's rig and driven like a
/// glTF scene; here the database's own skeleton, so its joints land where the plain
/// character's do.
#[test]
fn a_skeleton_asset_is_spawned_as_the_rig_and_driven() {
    let (mut app, db, plain) = sample_with_plain_character(3);
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load("mocap/sample/sample.asf");
    let rigged = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(3),
            CharacterRig::skeleton(handle),
        ))
        .id();
    assert!(matches!(
        wait_ready(&mut app, db),
        GraphStatus::Ready { .. }
    ));
    for _ in 0..120 {
        app.update();
    }
    let sample =
        bevy_motion_graph::formats::read_asf(common::sample_dir().join("sample.asf")).unwrap();
    let mut worst = 0.0f32;
    for bone in [
        "ltibia",
        "rfoot",
        "lhumerus",
        "rradius",
        "upperback",
        "head",
    ] {
        // The plain character's joint is the bone's end; the rig's node is the bone's start,
        // its first child (or `_End`) the end.
        let e = named(&mut app, plain, bone);
        let end = at(&app, e);
        let b = sample.bone_index(bone).unwrap();
        let child = sample
            .bones
            .iter()
            .position(|c| c.parent == Some(b))
            .map_or(format!("{bone}_End"), |c| sample.bones[c].name.clone());
        let e = named(&mut app, rigged, &child);
        let rig_end = at(&app, e);
        worst = worst.max((end - rig_end).length());
    }
    // Measured 1.3e-7 m; 1.5e-6 m since the sample holds a stop and go (the walk ends
    // elsewhere, metres from the origin, where an f32's step is 5e-7 m).
    assert!(
        worst < 2e-6,
        "a rig joint is {worst} m from the database character's"
    );
    eprintln!("skeleton rig: worst joint {worst:.2e} m from the database character's");
}

/// A rig whose hierarchy holds no thighs is not driven, and says why on the character
/// (`RigUnbound`); once the legs arrive (here the whole test rig) it binds and the reason goes.
#[test]
fn a_rig_without_legs_says_why_until_its_legs_arrive() {
    let (mut app, db, _) = sample_with_plain_character(5);
    let rigged = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(5),
            CharacterRig::default(),
        ))
        .id();
    let body = app
        .world_mut()
        .spawn((Name::new("Body"), Transform::default(), ChildOf(rigged)))
        .id();
    app.world_mut().spawn((
        Name::new("Arm"),
        Transform::from_xyz(0.2, 0.0, 0.0),
        ChildOf(body),
    ));
    assert!(matches!(
        wait_ready(&mut app, db),
        GraphStatus::Ready { .. }
    ));
    for _ in 0..5 {
        app.update();
    }
    let why = app
        .world()
        .get::<RigUnbound>(rigged)
        .expect("an unbound rig says why")
        .0
        .clone();
    assert!(
        why.contains("2 descendants") && why.contains("thighs"),
        "{why}"
    );
    assert!(app.world().get::<CharacterMotion>(rigged).is_none());
    common::mixamo::spawn_rig(&mut app, rigged);
    app.update();
    app.update();
    assert!(
        app.world().get::<CharacterMotion>(rigged).is_some(),
        "bound once the legs came"
    );
    assert!(app.world().get::<RigUnbound>(rigged).is_none());
}

/// A rig exported by another tool: `tests/fixtures/blender_rig.glb`, made by Blender's glTF
/// exporter (`tools/blender-rig/`) from the sample skeleton with Unreal-style joint names
/// (`pelvis`, `thigh_l`, `calf_l`, `spine_01`, …), Blender's bone frames (each joint's Y along
/// its bone), an armature node above the hips and a mesh skinned by Blender's automatic
/// weights. Loaded with Bevy's glTF loader and spawned as a scene on the character, it binds
/// by body part and keeps the database character's bone directions.
#[test]
fn a_blender_exported_gltf_rig_is_driven_through_the_map() {
    use bevy::gltf::GltfAssetLabel;
    use bevy::world_serialization::WorldAssetRoot;
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let app = common::app::headless_gltf_app(&assets, MotionGraphPlugin::default());
    let (mut app, db, plain) = with_plain_character(app, 9);
    let scene = app
        .world()
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset("fixtures://blender_rig.glb"));
    let rigged = app
        .world_mut()
        .spawn((
            MotionCharacter::new("sample").with_seed(9),
            CharacterRig::default(),
            WorldAssetRoot(scene),
        ))
        .id();
    assert!(matches!(
        wait_ready(&mut app, db),
        GraphStatus::Ready { .. }
    ));
    for _ in 0..5_000 {
        if app.world().get::<CharacterMotion>(rigged).is_some() {
            break;
        }
        app.update();
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let unbound = app.world().get::<RigUnbound>(rigged).map(|r| r.0.clone());
    let joints = app
        .world()
        .get::<CharacterMotion>(rigged)
        .unwrap_or_else(|| panic!("the glTF rig never bound: {unbound:?}"))
        .joints()
        .to_vec();
    assert_eq!(joints[0], named(&mut app, rigged, "pelvis"));
    let pairs = [
        ("lfemur", "thigh_l", "calf_l"),
        ("rtibia", "calf_r", "foot_r"),
        ("lfoot", "foot_l", "ball_l"),
        ("lhumerus", "upperarm_l", "lowerarm_l"),
        ("rradius", "lowerarm_r", "wrist_r"),
        ("lclavicle", "clavicle_l", "upperarm_l"),
        ("lowerback", "spine_01", "spine_02"),
        ("upperneck", "neck_02", "head"),
    ];
    let SideBySide {
        worst,
        plain_travel,
        rig_travel,
    } = side_by_side(&mut app, (plain, rigged), &pairs, 240);
    // Measured 0.028°; about 3x.
    assert!(
        worst <= 0.08,
        "a glTF rig bone is {worst:.3}° off its database bone"
    );
    // The same skeleton's proportions: the same travel.
    assert!(plain_travel > 0.5, "the character moved {plain_travel} m");
    assert!(
        // Measured 3.0e-7 off.
        (rig_travel / plain_travel - 1.0).abs() < 1e-6,
        "the rig travelled {rig_travel} m, the database character {plain_travel} m"
    );
    eprintln!(
        "Blender glTF rig: worst bone direction {worst:.4}°, travel x{:.4} (off by {:.2e})",
        rig_travel / plain_travel,
        (rig_travel / plain_travel - 1.0).abs()
    );
}
