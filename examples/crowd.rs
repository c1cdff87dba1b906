//! The example scene: a crowd of skinned mannequins walking a motion graph.
//!
//! `cargo run --release --example crowd --features viewer [-- --mocap DIR --characters N]`
//!
//! Data: `assets/mocap/cmu/16` when present (see `scripts/fetch-cmu.sh`), else the bundled
//! `assets/mocap/sample`; `--mocap DIR` chooses any folder with one `.asf` and its `.amc` clips,
//! or of `.bvh` files with one hierarchy (e.g. `../shared/mocap/bandai/locomotion-normal`).
//! `--screenshot FILE --frames N` saves a screenshot after N frames and exits; `--speed M/S`
//! starts every character at that ground speed (`DesiredSpeed`); `--character FILE.glb` dresses
//! every character in that glTF scene, driven through a joint map (`crowd_character/`);
//! `--db FILE.glb` takes a game character's own file as both: its clips the database, its
//! scene the body (e.g. `tests/fixtures/cmu16_character.glb`); `--terrain` puts the crowd on a
//! hill and a flight of 15 cm steps (a `Ground`: feet locked on it, bodies following it;
//! `crowd_terrain/`).
//!
//! Controls: left-drag orbits, right- or middle-drag pans (`F` follows the crowd again), the
//! wheel zooms; click the ground to
//! send the selected character there; Tab selects the next character; `+`/`-` add or remove
//! characters; `0`–`3` make the selected character stand, walk, jog or run (`` ` `` frees
//! the pace), Space makes it jump, Shift-click sends a group running to the point
//! (`crowd_pace/`); `W`/`S` window (blend) length ±10 frames, `L`/`K` segment length ±20 frames,
//! `T`/`G` threshold quantile ×/÷ 1.5, `M` switches transition points / segments, `R`
//! rebuilds with these parameters.

use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use bevy::window::PrimaryWindow;
use bevy_motion_graph::graph::{GraphMode, GraphParams, Threshold};
use bevy_motion_graph::plugin::{
    CharacterMotion, CharacterRig, DesiredSpeed, GraphStatus, MotionCharacter, MotionDatabase,
    MotionGraphDebugPlugin, MotionGraphPlugin, MotionGraphs, RequestAction, SteerTarget,
    TransitionTaken,
};
use std::path::PathBuf;

#[path = "crowd_body/mod.rs"]
mod body;
#[path = "crowd_character/mod.rs"]
mod character;
#[path = "common/daylight.rs"]
mod daylight;
#[path = "crowd_pace/mod.rs"]
mod pace;
#[path = "crowd_terrain/mod.rs"]
mod terrain;

struct Args {
    mocap: PathBuf,
    characters: usize,
    screenshot: Option<PathBuf>,
    frames: u32,
    /// A ground speed every character starts with (`DesiredSpeed`).
    speed: Option<f32>,
    /// A glTF scene every character wears instead of the mannequin.
    character: Option<PathBuf>,
    /// A hill and steps instead of the flat floor.
    terrain: bool,
}

fn parse_args() -> Args {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap");
    let mut a = Args {
        mocap: if root.join("cmu/16").is_dir() {
            root.join("cmu/16")
        } else {
            root.join("sample")
        },
        characters: 8,
        screenshot: None,
        frames: 300,
        speed: None,
        character: None,
        terrain: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next().unwrap_or_else(|| {
                eprintln!("{flag} needs a value");
                std::process::exit(2)
            })
        };
        match flag.as_str() {
            "--mocap" => a.mocap = PathBuf::from(value()),
            "--characters" => a.characters = value().parse().unwrap_or(8),
            "--screenshot" => a.screenshot = Some(PathBuf::from(value())),
            "--frames" => a.frames = value().parse().unwrap_or(300),
            "--speed" => a.speed = value().parse().ok(),
            "--character" => a.character = Some(PathBuf::from(value())),
            "--terrain" => a.terrain = true,
            "--db" => {
                // A game character's own file: its clips are the database, its scene the body.
                let file = PathBuf::from(value());
                a.mocap = file.clone();
                a.character = Some(file);
            }
            other => {
                eprintln!("unknown argument {other}");
                std::process::exit(2)
            }
        }
    }
    a.mocap = real_path(&a.mocap);
    a.character = a.character.as_ref().map(real_path);
    a
}

/// `p` made absolute, or exit saying why not.
fn real_path(p: &PathBuf) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|e| {
        eprintln!("{}: {e}", p.display());
        std::process::exit(1)
    })
}

#[derive(Resource)]
struct Scene {
    data: String,
    database: Entity,
    selected: usize,
    next_seed: u64,
    screenshot: Option<PathBuf>,
    frames: u32,
    /// Parameters the next rebuild uses.
    pending: bevy_motion_graph::graph::GraphParams,
    log: Vec<String>,
}

#[derive(Component)]
struct Panel;

#[derive(Component)]
struct OrbitCamera {
    /// Whether the focus follows the crowd (until the user pans; `F` resumes).
    follow: bool,
    focus: Vec3,
    yaw: f32,
    pitch: f32,
    distance: f32,
}

#[derive(Resource)]
struct Meshes {
    body: Handle<StandardMaterial>,
    selected: Handle<StandardMaterial>,
}

fn main() {
    let args = parse_args();
    let asset_root = args.mocap.parent().unwrap().to_path_buf();
    let folder = args
        .mocap
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let shot = args.screenshot.is_some();
    if let Some(path) = &args.screenshot {
        // The app exits once the file exists: start without it.
        let _ = std::fs::remove_file(path);
    }
    let mut app = App::new();
    if let Some(file) = &args.character {
        character::register_source(&mut app, file);
    }
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: "bevy_motion_graph".into(),
                    resolution: (1280, 720).into(),
                    ..Default::default()
                }),
                ..Default::default()
            })
            .set(AssetPlugin {
                file_path: asset_root.to_string_lossy().into_owned(),
                unapproved_path_mode: bevy::asset::UnapprovedPathMode::Allow,
                ..Default::default()
            }),
    )
    .add_plugins((
        MotionGraphPlugin::default(),
        MotionGraphDebugPlugin::default(),
    ))
    .insert_resource(ClearColor(Color::srgb(0.55, 0.72, 0.92)));
    if args.terrain {
        app.insert_resource(terrain::ground());
    }
    app.insert_resource(Initial {
        data: args.mocap.display().to_string(),
        folder,
        characters: args.characters,
        screenshot: args.screenshot,
        frames: args.frames,
        speed: args.speed,
        terrain: args.terrain,
    })
    .insert_resource(if shot {
        // Screenshots: a fixed 60 Hz clock, so N frames are N/60 s of motion however slow
        // the renderer is.
        bevy::time::TimeUpdateStrategy::ManualDuration(std::time::Duration::from_secs_f64(
            1.0 / 60.0,
        ))
    } else {
        bevy::time::TimeUpdateStrategy::Automatic
    })
    .add_plugins(pace::plugin)
    .init_resource::<body::Mannequins>()
    .init_resource::<character::Model>()
    .add_systems(Startup, setup)
    .add_systems(
        Update,
        (
            camera_control,
            keys,
            track_selection,
            click_to_steer,
            dress_characters,
            log_transitions,
            panel,
            screenshot,
            character::report,
        ),
    );
    if let Some(file) = &args.character {
        character::load(&mut app, file);
    }
    app.run();
}

#[derive(Resource)]
struct Initial {
    data: String,
    folder: String,
    characters: usize,
    screenshot: Option<PathBuf>,
    frames: u32,
    speed: Option<f32>,
    terrain: bool,
}

fn setup(
    mut commands: Commands,
    init: Res<Initial>,
    model: Res<character::Model>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let database = commands
        .spawn(MotionDatabase::new("crowd", init.folder.clone()))
        .id();
    for i in 0..init.characters {
        let c = spawn_character(&mut commands, &model, i as u64, i);
        if let Some(v) = init.speed {
            commands.entity(c).insert(DesiredSpeed(v));
        }
    }
    commands.insert_resource(Scene {
        data: init.data.clone(),
        database,
        selected: 0,
        next_seed: init.characters as u64,
        screenshot: init.screenshot.clone(),
        frames: init.frames,
        pending: Default::default(),
        log: Vec::new(),
    });
    commands.insert_resource(Meshes {
        body: materials.add(StandardMaterial {
            base_color: Color::srgb(0.85, 0.82, 0.76),
            perceptual_roughness: 0.7,
            ..Default::default()
        }),
        selected: materials.add(StandardMaterial {
            base_color: Color::srgb(0.95, 0.45, 0.2),
            perceptual_roughness: 0.6,
            ..Default::default()
        }),
    });
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(200.0, 200.0))),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.35, 0.45, 0.32),
            perceptual_roughness: 0.95,
            ..Default::default()
        })),
        Ground,
    ));
    if init.terrain {
        terrain::spawn(&mut commands, &mut meshes, &mut materials);
    }
    daylight::spawn_daylight(&mut commands);
    let cam = if init.terrain {
        // Low and near the steps, to see the feet on them.
        OrbitCamera {
            follow: false,
            focus: Vec3::new(4.5, 0.6, 2.5),
            yaw: 1.9,
            pitch: 0.22,
            distance: 7.5,
        }
    } else {
        OrbitCamera {
            follow: true,
            focus: Vec3::new(3.0, 0.8, 3.0),
            yaw: 0.8,
            pitch: 0.42,
            distance: 11.0,
        }
    };
    commands.spawn((Camera3d::default(), orbit_transform(&cam), cam));
    commands.spawn((
        Text::new("loading…"),
        TextFont {
            font_size: FontSize::Px(13.0),
            ..Default::default()
        },
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(10.0),
            left: Val::Px(10.0),
            padding: UiRect::all(Val::Px(8.0)),
            ..Default::default()
        },
        BackgroundColor(Color::srgba(0.05, 0.05, 0.08, 0.75)),
        Panel,
    ));
}

#[derive(Component)]
struct Ground;

/// A character in slot `slot` of the grid: the mannequin is put on once it is bound
/// (`dress_characters`), or it wears the `--character` model.
fn spawn_character(
    commands: &mut Commands,
    model: &character::Model,
    seed: u64,
    slot: usize,
) -> Entity {
    let (x, z) = ((slot % 4) as f32 * 2.5, (slot / 4) as f32 * 2.5);
    let c = commands
        .spawn((
            MotionCharacter::new("crowd").with_seed(seed),
            Transform::from_xyz(x, 0.0, z),
            Visibility::default(),
        ))
        .id();
    character::wear(commands, model, c);
    c
}

fn orbit_transform(c: &OrbitCamera) -> Transform {
    let dir = Vec3::new(
        c.yaw.sin() * c.pitch.cos(),
        c.pitch.sin(),
        c.yaw.cos() * c.pitch.cos(),
    );
    Transform::from_translation(c.focus + dir * c.distance).looking_at(c.focus, Vec3::Y)
}

fn camera_control(
    buttons: Res<ButtonInput<MouseButton>>,
    keys: Res<ButtonInput<KeyCode>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    time: Res<Time>,
    bodies: Query<&Transform, (With<MotionCharacter>, Without<OrbitCamera>)>,
    mut cams: Query<(&mut OrbitCamera, &mut Transform)>,
) {
    let n = bodies.iter().count().max(1) as f32;
    let centre = bodies.iter().map(|t| t.translation).sum::<Vec3>() / n;
    for (mut c, mut t) in &mut cams {
        if keys.just_pressed(KeyCode::KeyF) {
            c.follow = true;
        }
        if c.follow {
            let target = centre.with_y(0.8);
            let k = 1.0 - (-2.0 * time.delta_secs()).exp();
            c.focus = c.focus.lerp(target, k);
        }
        let d = motion.delta;
        if buttons.pressed(MouseButton::Left) {
            c.yaw -= d.x * 0.005;
            c.pitch = (c.pitch + d.y * 0.005).clamp(0.05, 1.5);
        }
        if buttons.pressed(MouseButton::Right) || buttons.pressed(MouseButton::Middle) {
            let right = t.right().with_y(0.0).normalize_or_zero();
            let forward = t.forward().with_y(0.0).normalize_or_zero();
            let k = c.distance * 0.0015;
            c.focus += (-right * d.x + forward * d.y) * k;
            if d != Vec2::ZERO {
                c.follow = false;
            }
        }
        if scroll.delta.y != 0.0 {
            c.distance = (c.distance * (1.0 - scroll.delta.y * 0.1)).clamp(2.0, 150.0);
        }
        *t = orbit_transform(&c);
    }
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: each argument is a system parameter it reads or writes"
)]
fn keys(
    mut commands: Commands,
    input: Res<ButtonInput<KeyCode>>,
    mut scene: ResMut<Scene>,
    chars: Query<Entity, With<MotionCharacter>>,
    mut dbs: Query<&mut MotionDatabase>,
    model: Res<character::Model>,
) {
    let n = chars.iter().count();
    if input.just_pressed(KeyCode::Tab) && n > 0 {
        scene.selected = (scene.selected + 1) % n;
    }
    if input.just_pressed(KeyCode::Equal) || input.just_pressed(KeyCode::NumpadAdd) {
        let seed = scene.next_seed;
        scene.next_seed += 1;
        spawn_character(&mut commands, &model, seed, n);
    }
    if (input.just_pressed(KeyCode::Minus) || input.just_pressed(KeyCode::NumpadSubtract)) && n > 1
    {
        let mut all: Vec<Entity> = chars.iter().collect();
        all.sort();
        commands.entity(*all.last().unwrap()).despawn();
        scene.selected = scene.selected.min(n - 2);
    }
    let p = &mut scene.pending;
    if input.just_pressed(KeyCode::KeyW) {
        p.window += 10;
    }
    if input.just_pressed(KeyCode::KeyS) && p.window > 10 {
        p.window -= 10;
    }
    if input.just_pressed(KeyCode::KeyL) {
        p.segment += 20;
    }
    if input.just_pressed(KeyCode::KeyK) && p.segment > 40 {
        p.segment -= 20;
    }
    if let Threshold::Quantile(q) = &mut p.threshold {
        if input.just_pressed(KeyCode::KeyT) {
            *q = (*q * 1.5).min(0.5);
        }
        if input.just_pressed(KeyCode::KeyG) {
            *q = (*q / 1.5).max(0.001);
        }
    }
    if input.just_pressed(KeyCode::KeyM) {
        p.mode = match p.mode {
            GraphMode::Transitions => GraphMode::Segments,
            GraphMode::Segments => GraphMode::Transitions,
        };
    }
    if input.just_pressed(KeyCode::KeyR) {
        let mut params = scene.pending.clone();
        params.segment = params.segment.max(2 * params.window);
        if let Ok(mut db) = dbs.get_mut(scene.database) {
            db.params = params;
        }
    }
}

fn track_selection(
    scene: Res<Scene>,
    chars: Query<Entity, With<MotionCharacter>>,
    mut selected: ResMut<pace::Selected>,
) {
    selected.0 = selected_entity(&scene, &sorted(chars.iter()));
}

fn selected_entity(scene: &Scene, chars: &[Entity]) -> Option<Entity> {
    chars.get(scene.selected).copied()
}

fn sorted(chars: impl Iterator<Item = Entity>) -> Vec<Entity> {
    let mut v: Vec<Entity> = chars.collect();
    v.sort();
    v
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: each argument is a system parameter it reads or writes"
)]
fn click_to_steer(
    mut commands: Commands,
    buttons: Res<ButtonInput<MouseButton>>,
    keys: Res<ButtonInput<KeyCode>>,
    motion: Res<AccumulatedMouseMotion>,
    windows: Query<&Window, With<PrimaryWindow>>,
    cams: Query<(&Camera, &GlobalTransform)>,
    scene: Res<Scene>,
    chars: Query<Entity, With<MotionCharacter>>,
    ground: Option<Res<bevy_motion_graph::plugin::Ground>>,
    mut dragged: Local<f32>,
) {
    if buttons.just_pressed(MouseButton::Left) {
        *dragged = 0.0;
    }
    if buttons.pressed(MouseButton::Left) {
        *dragged += motion.delta.length();
    }
    // A click (not a drag) on the ground; Shift-clicks send a group (`crowd_pace/`).
    let shift = keys.pressed(KeyCode::ShiftLeft) || keys.pressed(KeyCode::ShiftRight);
    if !buttons.just_released(MouseButton::Left) || *dragged > 4.0 || shift {
        return;
    }
    let (Ok(window), Ok((camera, cam_t))) = (windows.single(), cams.single()) else {
        return;
    };
    let Some(cursor) = window.cursor_position() else {
        return;
    };
    let Ok(ray) = camera.viewport_to_world(cam_t, cursor) else {
        return;
    };
    let Some(point) = terrain::pick(ray, ground.as_deref()) else {
        return;
    };
    if let Some(e) = selected_entity(&scene, &sorted(chars.iter())) {
        commands.entity(e).insert(SteerTarget(point));
    }
}

/// Gives each newly bound character its skinned mannequin (`crowd_body/`), in the selected
/// colour or the crowd's.
/// Characters bound this frame on joints the runtime spawned (a `--character` model is
/// already dressed).
type JustBoundOnOwnJoints = (Added<CharacterMotion>, Without<CharacterRig>);

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: each argument is a system parameter it reads or writes"
)]
fn dress_characters(
    mut commands: Commands,
    meshes: Res<Meshes>,
    mut assets: (
        ResMut<body::Mannequins>,
        ResMut<Assets<Mesh>>,
        ResMut<Assets<bevy::mesh::skinning::SkinnedMeshInverseBindposes>>,
    ),
    new: Query<(Entity, &CharacterMotion), JustBoundOnOwnJoints>,
    scene: Res<Scene>,
    chars: Query<Entity, With<MotionCharacter>>,
    mut materials: Query<(&ChildOf, &mut MeshMaterial3d<StandardMaterial>), With<BonePart>>,
    mut coloured: Local<Option<Option<Entity>>>,
) {
    let selected = selected_entity(&scene, &sorted(chars.iter()));
    let (mannequins, mesh_assets, bindposes) = &mut assets;
    for (character, m) in &new {
        let material = if Some(character) == selected {
            meshes.selected.clone()
        } else {
            meshes.body.clone()
        };
        let sk = &m.graph().database.skeleton;
        let body = body::dress(
            &mut commands,
            mannequins,
            mesh_assets,
            bindposes,
            (character, sk, m.joints()),
            material,
        );
        commands.entity(body).insert(BonePart);
    }
    // New characters are dressed in their colour; recolour when the selection changes.
    if *coloured == Some(selected) {
        return;
    }
    *coloured = Some(selected);
    for (parent, mut mat) in &mut materials {
        let want = if Some(parent.parent()) == selected {
            &meshes.selected
        } else {
            &meshes.body
        };
        if mat.0 != *want {
            mat.0 = want.clone();
        }
    }
}

#[derive(Component)]
struct BonePart;

fn log_transitions(
    mut taken: MessageReader<TransitionTaken>,
    mut scene: ResMut<Scene>,
    chars: Query<Entity, With<MotionCharacter>>,
    graphs: Res<MotionGraphs>,
) {
    let selected = selected_entity(&scene, &sorted(chars.iter()));
    let Some(g) = graphs.get("crowd") else {
        return;
    };
    for t in taken.read() {
        if Some(t.character) != selected {
            continue;
        }
        let clip =
            |f: bevy_motion_graph::graph::FrameRef| g.database.clips[f.clip as usize].name.clone();
        let line = format!(
            "{} {} -> {} {} (cost {:.4})",
            clip(t.edge.source),
            t.edge.source.frame,
            clip(t.edge.target),
            t.edge.target.frame,
            t.edge.cost
        );
        scene.log.push(line);
        if scene.log.len() > 5 {
            scene.log.remove(0);
        }
    }
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: each argument is a system parameter it reads or writes"
)]
fn panel(
    mut last: Local<Option<std::time::Instant>>,
    mut fps: Local<f64>,
    scene: Res<Scene>,
    dbs: Query<(&MotionDatabase, &GraphStatus)>,
    chars: Query<(Entity, Option<&CharacterMotion>), With<MotionCharacter>>,
    paces: Query<(
        Option<&DesiredSpeed>,
        Option<&pace::MeasuredSpeed>,
        Option<&RequestAction>,
    )>,
    last_action: Res<pace::LastAction>,
    mut text: Query<&mut Text, With<Panel>>,
) {
    // Frames per second of wall-clock time (smoothed; `Time` may run on a fixed clock).
    let now = std::time::Instant::now();
    let dt = last.map_or(0.0, |l| (now - l).as_secs_f64());
    *last = Some(now);
    if dt > 0.0 {
        *fps = if *fps == 0.0 {
            1.0 / dt
        } else {
            *fps * 0.95 + 0.05 / dt
        };
    }
    let mut s = format!("bevy_motion_graph   {:.1} FPS\n", *fps);
    if let Ok((db, status)) = dbs.get(scene.database) {
        s += &format!("data: {}\n", scene.data);
        s += &match status {
            GraphStatus::Loading => "loading clips…\n".to_string(),
            GraphStatus::Building { progress } => {
                let done = (progress * 20.0) as usize;
                format!(
                    "building [{}{}] {:.0} %\n",
                    "#".repeat(done),
                    ".".repeat(20 - done.min(20)),
                    progress * 100.0
                )
            }
            GraphStatus::Ready {
                nodes,
                edges,
                transitions,
                build_seconds,
            } => format!(
                "graph: {nodes} nodes, {edges} edges ({transitions} transitions), built in {build_seconds:.2} s\n"
            ),
            GraphStatus::Failed(e) => format!("failed: {e}\n"),
        };
        let p = &db.params;
        s += &format!(
            "built with: {:?}, window {}, segment {}{}, threshold {:?}\n",
            p.mode,
            p.window,
            p.segment,
            counted_at(p),
            p.threshold
        );
    }
    let p = &scene.pending;
    s += &format!(
        "next build: {:?}, window {} [W/S], segment {} [L/K]{}, threshold {:?} [T/G], mode [M], rebuild [R]\n",
        p.mode,
        p.window,
        p.segment,
        counted_at(p),
        p.threshold
    );
    let list = sorted(chars.iter().map(|(e, _)| e));
    s += &format!(
        "characters: {} [+/-], selected #{} [Tab], click the ground to send it\n",
        list.len(),
        scene.selected
    );
    if let Some(sel) = selected_entity(&scene, &list)
        && let Ok((_, Some(m))) = chars.get(sel)
    {
        let f = m.frame();
        let clip = &m.graph().database.clips[f.clip as usize].name;
        s += &format!(
            "selected: node {} clip {clip} frame {}{}\n",
            m.node(),
            f.frame,
            if m.blending() { " (blending)" } else { "" }
        );
        if let Ok((speed, measured, action)) = paces.get(sel) {
            s += &pace::panel_line(speed, measured, action, &last_action);
        }
        for l in &scene.log {
            s += &format!("  {l}\n");
        }
    }
    for mut t in &mut text {
        if t.0 != s {
            t.0 = s.clone();
        }
    }
}

fn screenshot(
    mut commands: Commands,
    scene: Res<Scene>,
    frames: Res<bevy::diagnostic::FrameCount>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(path) = &scene.screenshot else {
        return;
    };
    let f = frames.0;
    if f == scene.frames {
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(path.clone()));
    }
    if f > scene.frames && path.exists() {
        exit.write(AppExit::Success);
    }
    if f > scene.frames + 600 {
        eprintln!("screenshot was not written");
        exit.write(AppExit::error());
    }
}

/// The rate window and segment are counted at, when it is not the database's own: the
/// defaults are durations, scaled to the database's rate at build time.
fn counted_at(p: &GraphParams) -> String {
    p.frame_rate
        .map(|r| format!(" frames at {r} fps"))
        .unwrap_or_default()
}
