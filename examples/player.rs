//! A player character: one mannequin driven by the keyboard (or a gamepad) through
//! `MovementInput`, answered by motion matching on the graph's database, with a follow camera.
//!
//! `cargo run --release --example player --features viewer [-- --mocap DIR]`; with a gamepad:
//! `--features viewer,bevy/bevy_gilrs` (gilrs needs udev's development package, `libudev-dev`).
//!
//! Data: `assets/mocap/cmu/16` when present (see `scripts/fetch-cmu.sh`), else the bundled
//! `assets/mocap/sample`; `--mocap DIR` chooses any Acclaim or BVH folder, as for `crowd`.
//! `--screenshot FILE --frames N` plays a scripted stick (ahead, then a turn to the right at
//! frame N/2) at a fixed 60 Hz, saves a screenshot after N frames and exits.
//!
//! Controls: `W`/`A`/`S`/`D` (or the arrows, or the left stick) move relative to the camera,
//! Shift runs, Space jumps, `Q`/`E` (or the right stick) turn the camera.

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use bevy_motion_graph::plugin::{
    CharacterMotion, MotionCharacter, MotionDatabase, MotionGraphDebugPlugin, MotionGraphPlugin,
    MovementInput, RequestAction,
};
use std::path::PathBuf;

#[path = "crowd_body/mod.rs"]
mod body;
#[path = "common/daylight.rs"]
mod daylight;

/// Walking and running paces (m/s) the stick asks for.
const WALK: f32 = 1.3;
const RUN: f32 = 3.0;

#[derive(Resource)]
struct Options {
    folder: String,
    screenshot: Option<PathBuf>,
    frames: u32,
}

/// The camera's yaw about the character (radians), and how far behind and above it sits.
#[derive(Component)]
struct FollowCamera {
    yaw: f32,
    distance: f32,
    height: f32,
}

#[derive(Component)]
struct Player;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap");
    let mut mocap = if root.join("cmu/16").is_dir() {
        root.join("cmu/16")
    } else {
        root.join("sample")
    };
    let (mut screenshot, mut frames) = (None, 300);
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().unwrap_or_else(|| {
            eprintln!("{flag} needs a value");
            std::process::exit(2)
        });
        match flag.as_str() {
            "--mocap" => mocap = PathBuf::from(value),
            "--screenshot" => screenshot = Some(PathBuf::from(value)),
            "--frames" => frames = value.parse().unwrap_or(300),
            other => {
                eprintln!("unknown argument {other}");
                std::process::exit(2)
            }
        }
    }
    let mocap = std::fs::canonicalize(&mocap).unwrap_or_else(|e| {
        eprintln!("{}: {e}", mocap.display());
        std::process::exit(1)
    });
    if let Some(path) = &screenshot {
        let _ = std::fs::remove_file(path);
    }
    let fixed = screenshot.is_some();
    App::new()
        .add_plugins(
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: Some(Window {
                        title: "bevy_motion_graph: player".into(),
                        resolution: (1280, 720).into(),
                        ..Default::default()
                    }),
                    ..Default::default()
                })
                .set(AssetPlugin {
                    file_path: mocap.parent().unwrap().to_string_lossy().into_owned(),
                    unapproved_path_mode: bevy::asset::UnapprovedPathMode::Allow,
                    ..Default::default()
                }),
        )
        .add_plugins((
            MotionGraphPlugin::default(),
            MotionGraphDebugPlugin::default(),
        ))
        .insert_resource(ClearColor(Color::srgb(0.55, 0.72, 0.92)))
        .insert_resource(if fixed {
            bevy::time::TimeUpdateStrategy::ManualDuration(std::time::Duration::from_secs_f64(
                1.0 / 60.0,
            ))
        } else {
            bevy::time::TimeUpdateStrategy::Automatic
        })
        .insert_resource(Options {
            folder: mocap.file_name().unwrap().to_string_lossy().into_owned(),
            screenshot,
            frames,
        })
        .init_resource::<body::Mannequins>()
        .add_systems(Startup, setup)
        .add_systems(Update, (stick, follow, dress, take_screenshot).chain())
        .run();
}

fn setup(
    mut commands: Commands,
    options: Res<Options>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.spawn(MotionDatabase::new("player", options.folder.clone()));
    commands.spawn((
        MotionCharacter::new("player").with_seed(1),
        MovementInput::default(),
        Player,
        Transform::default(),
        Visibility::default(),
    ));
    // A chequered floor, so travel shows.
    let tile = meshes.add(Plane3d::default().mesh().size(2.0, 2.0));
    let (light, dark) = (
        materials.add(Color::srgb(0.42, 0.52, 0.38)),
        materials.add(Color::srgb(0.33, 0.42, 0.30)),
    );
    for i in -25..25 {
        for j in -25..25 {
            let m = if (i + j) % 2 == 0 { &light } else { &dark };
            commands.spawn((
                Mesh3d(tile.clone()),
                MeshMaterial3d(m.clone()),
                Transform::from_xyz(i as f32 * 2.0 + 1.0, 0.0, j as f32 * 2.0 + 1.0),
            ));
        }
    }
    daylight::spawn_daylight(&mut commands);
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(0.0, 2.5, -5.0).looking_at(Vec3::new(0.0, 1.0, 0.0), Vec3::Y),
        FollowCamera {
            yaw: 0.0,
            distance: 5.0,
            height: 2.2,
        },
    ));
}

/// The keyboard and the first gamepad's left stick, relative to the camera, into the
/// player's `MovementInput`; Space (or the south button) asks for a jump. A scripted stick in
/// screenshot mode.
fn stick(
    mut commands: Commands,
    keys: Res<ButtonInput<KeyCode>>,
    pads: Query<&Gamepad>,
    options: Res<Options>,
    frame: Res<bevy::diagnostic::FrameCount>,
    camera: Query<&FollowCamera>,
    mut player: Query<(Entity, &mut MovementInput), With<Player>>,
) {
    let Ok((entity, mut input)) = player.single_mut() else {
        return;
    };
    let yaw = camera.single().map_or(0.0, |c| c.yaw);
    let mut local = Vec2::ZERO;
    let mut run = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    for (key, d) in [
        (KeyCode::KeyW, Vec2::Y),
        (KeyCode::ArrowUp, Vec2::Y),
        (KeyCode::KeyS, -Vec2::Y),
        (KeyCode::ArrowDown, -Vec2::Y),
        (KeyCode::KeyA, -Vec2::X),
        (KeyCode::ArrowLeft, -Vec2::X),
        (KeyCode::KeyD, Vec2::X),
        (KeyCode::ArrowRight, Vec2::X),
    ] {
        if keys.pressed(key) {
            local += d;
        }
    }
    let mut jump = keys.just_pressed(KeyCode::Space);
    for pad in &pads {
        let s = pad.left_stick();
        if s.length() > 0.2 {
            local = s;
            run |= s.length() > 0.9;
        }
        jump |= pad.just_pressed(GamepadButton::South);
    }
    if options.screenshot.is_some() {
        // Ahead, then right (the camera's right) from halfway.
        local = if frame.0 < options.frames / 2 {
            Vec2::Y
        } else {
            Vec2::X
        };
    }
    // Camera frame: forward is where the camera looks (yaw about +Y, 0 = +Z), right is −X
    // turned by the yaw (Bevy's right-handed frame, viewed from behind).
    let forward = Vec3::new(yaw.sin(), 0.0, yaw.cos());
    let right = Vec3::new(-yaw.cos(), 0.0, yaw.sin());
    let dir = forward * local.y + right * local.x;
    let wanted = if local.length() > 0.1 {
        MovementInput::new(dir, if run { RUN } else { WALK })
    } else {
        MovementInput::new(Vec3::ZERO, 0.0)
    };
    // Written only on change, so change detection means a new stick.
    input.set_if_neq(wanted);
    if jump {
        commands.entity(entity).insert(RequestAction::Jump);
    }
}

/// The camera follows behind the player, turned by `Q`/`E` or the right stick.
fn follow(
    time: Res<Time>,
    keys: Res<ButtonInput<KeyCode>>,
    pads: Query<&Gamepad>,
    player: Query<&GlobalTransform, With<Player>>,
    mut camera: Query<(&mut Transform, &mut FollowCamera)>,
) {
    let (Ok(target), Ok((mut t, mut cam))) = (player.single(), camera.single_mut()) else {
        return;
    };
    let dt = time.delta_secs();
    let mut turn = 0.0;
    if keys.pressed(KeyCode::KeyQ) {
        turn += 1.0;
    }
    if keys.pressed(KeyCode::KeyE) {
        turn -= 1.0;
    }
    for pad in &pads {
        turn -= pad.right_stick().x;
    }
    cam.yaw += turn * 1.8 * dt;
    let focus = target.translation() + Vec3::Y * 1.0;
    let back = Vec3::new(cam.yaw.sin(), 0.0, cam.yaw.cos()) * -cam.distance;
    let want = focus + back + Vec3::Y * cam.height;
    // Smoothed, so the camera does not shake with every step.
    let k = 1.0 - (-6.0 * dt).exp();
    t.translation = t.translation.lerp(want, k);
    t.look_at(focus, Vec3::Y);
}

/// The mannequin, once the player is bound.
fn dress(
    mut commands: Commands,
    mut mannequins: ResMut<body::Mannequins>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut bindposes: ResMut<Assets<bevy::mesh::skinning::SkinnedMeshInverseBindposes>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    new: Query<(Entity, &CharacterMotion), Added<CharacterMotion>>,
) {
    for (character, m) in &new {
        let material = materials.add(StandardMaterial {
            base_color: Color::srgb(0.95, 0.45, 0.2),
            perceptual_roughness: 0.6,
            ..Default::default()
        });
        body::dress(
            &mut commands,
            &mut mannequins,
            &mut meshes,
            &mut bindposes,
            (character, &m.graph().database.skeleton, m.joints()),
            material,
        );
    }
}

fn take_screenshot(
    mut commands: Commands,
    options: Res<Options>,
    frames: Res<bevy::diagnostic::FrameCount>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(path) = &options.screenshot else {
        return;
    };
    if frames.0 == options.frames {
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(path.clone()));
    }
    if frames.0 > options.frames && path.exists() {
        exit.write(AppExit::Success);
    }
    if frames.0 > options.frames + 600 {
        eprintln!("screenshot was not written");
        exit.write(AppExit::error());
    }
}
