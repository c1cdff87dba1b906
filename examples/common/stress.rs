//! Shared by `examples/stress.rs` and `benches/runtime.rs`: many characters driven by
//! `MotionGraphPlugin`, and the same hierarchies driven by bevy_animation's `AnimationPlayer`,
//! both headless on one thread.

#![allow(dead_code)]

use bevy::animation::{
    AnimatedBy, AnimationClip, AnimationPlayer, AnimationPlugin, AnimationTargetId, animated_field,
    graph::{AnimationGraph, AnimationGraphHandle},
    prelude::{AnimatableCurve, AnimatableKeyframeCurve},
};
use bevy::app::{TaskPoolOptions, TaskPoolPlugin};
use bevy::asset::{AssetPlugin, UnapprovedPathMode};
use bevy::prelude::*;

use bevy::time::TimeUpdateStrategy;
use bevy::transform::TransformSystems;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::plugin::spawn_skeleton_rig;
use bevy_motion_graph::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// CMU subject 16 when present (`$MOCAP_DIR/16`, default `../shared/mocap/cmu/16`), else the
/// bundled sample: (absolute folder, label).
pub fn default_mocap() -> (PathBuf, &'static str) {
    let root = std::env::var_os("MOCAP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu"));
    if root.join("16").is_dir() {
        (root.join("16"), "CMU 16")
    } else {
        (
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample"),
            "sample",
        )
    }
}

/// What the JSON line calls a capture folder: `CMU 16` for CMU's folder 16 (a folder `16`
/// under one named `cmu`), else the folder's own name.
pub fn data_label(folder: &Path) -> String {
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
    match (name(folder), folder.parent().and_then(name)) {
        (Some(n), Some(up)) if up.eq_ignore_ascii_case("cmu") => format!("CMU {n}"),
        (Some(n), _) => n,
        (None, _) => folder.display().to_string(),
    }
}

fn base_app(assets: &Path) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins.set(TaskPoolPlugin {
            task_pool_options: TaskPoolOptions::with_num_threads(1),
        }),
        AssetPlugin {
            file_path: assets.to_string_lossy().into_owned(),
            unapproved_path_mode: UnapprovedPathMode::Allow,
            ..Default::default()
        },
        TransformPlugin,
    ));
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    app
}

/// An app with `characters` motion-graph characters on the database in `folder`, warmed up.
pub fn motion_graph_app(folder: &Path, characters: usize) -> App {
    motion_graph_app_with(folder, characters, MotionGraphPlugin::default())
}

/// [`motion_graph_app`] with a plugin configuration.
pub fn motion_graph_app_with(folder: &Path, characters: usize, plugin: MotionGraphPlugin) -> App {
    characters_app(folder, characters, plugin, false)
}

/// [`motion_graph_app_with`], each character driving its own rig ([`CharacterRig`]): the
/// database's skeleton spawned as a glTF-shaped hierarchy ([`spawn_skeleton_rig`]), so the
/// retargeted path is timed on as many joints as the plain one.
pub fn retargeted_app(folder: &Path, characters: usize, plugin: MotionGraphPlugin) -> App {
    characters_app(folder, characters, plugin, true)
}

fn characters_app(
    folder: &Path,
    characters: usize,
    plugin: MotionGraphPlugin,
    rigged: bool,
) -> App {
    let mut app = base_app(folder.parent().unwrap());
    app.add_plugins(plugin);
    app.finish();
    app.cleanup();
    let name = folder.file_name().unwrap().to_string_lossy().into_owned();
    let db = app.world_mut().spawn(MotionDatabase::new("db", name)).id();
    for _ in 0..100_000 {
        app.update();
        match app.world().get::<GraphStatus>(db).unwrap() {
            GraphStatus::Ready { .. } => break,
            GraphStatus::Failed(e) => panic!("{e}"),
            _ => std::thread::sleep(Duration::from_millis(1)),
        }
    }
    let side = (characters as f32).sqrt().ceil() as usize;
    for i in 0..characters {
        let (x, z) = ((i % side) as f32 * 3.0, (i / side) as f32 * 3.0);
        let c = app
            .world_mut()
            .spawn((
                MotionCharacter::new("db").with_seed(i as u64),
                Transform::from_xyz(x, 0.0, z),
            ))
            .id();
        if rigged {
            let skeleton = Database::load_dir(folder, None, 120.0).unwrap().skeleton;
            let world = app.world_mut();
            world.entity_mut(c).insert(CharacterRig::default());
            spawn_skeleton_rig(&mut world.commands(), c, &skeleton);
            world.flush();
        }
    }
    for _ in 0..60 {
        app.update();
    }
    app
}

/// Runs every schedule of `app` on the calling thread (Bevy's `SingleThreadedExecutor`)
/// instead of handing each system to the task pool's thread.
pub fn single_threaded(app: &mut App) {
    use bevy::ecs::schedule::{Schedules, SingleThreadedExecutor};
    let mut schedules = app.world_mut().resource_mut::<Schedules>();
    for (_, s) in schedules.iter_mut() {
        s.set_executor(SingleThreadedExecutor::new());
    }
}

/// Where a frame's time goes, measured by timestamp systems between the plugin's sets.
#[derive(Resource, Default, Debug, Clone, Copy)]
pub struct Breakdown {
    stamp: Option<Instant>,
    /// Seconds, summed over the timed frames: start of the frame to `Bind`, `Bind` + `Advance`,
    /// `Play`, `Sample`, `Write`, transform propagation, the rest of the frame.
    pub phases: [f64; 7],
}

/// The phase names of [`Breakdown::phases`].
pub const PHASES: [&str; 7] = [
    "frame_start",
    "bind_advance",
    "transition",
    "blend",
    "apply_pose",
    "propagate",
    "frame_end",
];

fn stamp<const PHASE: usize>(mut b: ResMut<Breakdown>) {
    let now = Instant::now();
    if let Some(then) = b.stamp
        && PHASE > 0
    {
        b.phases[PHASE - 1] += (now - then).as_secs_f64();
    }
    b.stamp = Some(now);
}

/// Adds [`Breakdown`] timestamps around the plugin's sets and transform propagation.
pub fn add_breakdown(app: &mut App) {
    use bevy_motion_graph::plugin::MotionGraphSystems as S;
    app.init_resource::<Breakdown>()
        .add_systems(First, stamp::<0>)
        .add_systems(
            PostUpdate,
            (
                stamp::<1>.before(S::Bind),
                stamp::<2>.after(S::Clock).before(S::Play),
                stamp::<3>.after(S::Play).before(S::Sample),
                stamp::<4>.after(S::Sample).before(S::Write),
                stamp::<5>
                    .after(S::Write)
                    .before(TransformSystems::Propagate),
                stamp::<6>.after(TransformSystems::Propagate),
            ),
        )
        .add_systems(Last, stamp::<7>);
}

/// The same joint hierarchies (names, parents, offsets) animated by one `AnimationPlayer` each,
/// playing a clip of the database (its first 4 s, looped) with a rotation curve per joint and a
/// translation curve on the root.
pub fn animation_player_app(folder: &Path, characters: usize) -> App {
    let db = Database::load_dir(folder, None, 120.0).unwrap();
    let sk = &db.skeleton;
    let clip = &db.clips[0];
    let frames = clip.frame_count().min(480);
    let poses: Vec<_> = (0..frames).map(|f| clip.pose(f)).collect();
    let mut anim = AnimationClip::default();
    let names: Vec<Name> = (0..sk.joint_count())
        .map(|j| Name::new(sk.joint_name(j).to_string()))
        .collect();
    for (j, name) in names.iter().enumerate() {
        let id = AnimationTargetId::from_name(name);
        let keys = poses
            .iter()
            .enumerate()
            .map(|(f, p)| (f as f32 / 120.0, p.rotations[j]));
        anim.add_curve_to_target(
            id,
            AnimatableCurve::new(
                animated_field!(Transform::rotation),
                AnimatableKeyframeCurve::new(keys).unwrap(),
            ),
        );
        if j == 0 {
            let keys = poses
                .iter()
                .enumerate()
                .map(|(f, p)| (f as f32 / 120.0, p.root_translation));
            anim.add_curve_to_target(
                id,
                AnimatableCurve::new(
                    animated_field!(Transform::translation),
                    AnimatableKeyframeCurve::new(keys).unwrap(),
                ),
            );
        }
    }
    let mut app = base_app(folder);
    app.add_plugins(AnimationPlugin);
    app.finish();
    app.cleanup();
    let clip_handle = app
        .world_mut()
        .resource_mut::<Assets<AnimationClip>>()
        .add(anim);
    let (graph, node) = AnimationGraph::from_clip(clip_handle);
    let graph = app
        .world_mut()
        .resource_mut::<Assets<AnimationGraph>>()
        .add(graph);
    let side = (characters as f32).sqrt().ceil() as usize;
    for i in 0..characters {
        let mut player = AnimationPlayer::default();
        player.play(node).repeat();
        let body = app
            .world_mut()
            .spawn((
                player,
                AnimationGraphHandle(graph.clone()),
                Transform::from_xyz((i % side) as f32 * 3.0, 0.0, (i / side) as f32 * 3.0),
            ))
            .id();
        let mut joints: Vec<Entity> = Vec::with_capacity(names.len());
        for (j, name) in names.iter().enumerate() {
            let parent = sk.joint_parent(j).map_or(body, |p| joints[p]);
            let translation = if j == 0 {
                Vec3::ZERO
            } else {
                sk.bone_offset(j - 1)
            };
            let e = app
                .world_mut()
                .spawn((
                    name.clone(),
                    AnimationTargetId::from_name(name),
                    AnimatedBy(body),
                    Transform::from_translation(translation),
                    ChildOf(parent),
                ))
                .id();
            joints.push(e);
        }
    }
    for _ in 0..60 {
        app.update();
    }
    app
}

/// Microseconds per character-frame over `frames` updates (everything `App::update` does:
/// advance, transitions, blends, pose writes, transform propagation).
pub fn time_frames(app: &mut App, characters: usize, frames: usize) -> f64 {
    let t = Instant::now();
    for _ in 0..frames {
        app.update();
    }
    t.elapsed().as_secs_f64() * 1e6 / (characters * frames) as f64
}

/// A stick per character, changed every 2.5–4.5 s (at 60 Hz: 150–270 frames, staggered by
/// character): a new direction, walk or run, sometimes a stop, as [`StickMix`] draws them.
#[derive(Component)]
pub struct RandomStick {
    stick: bevy_motion_graph::synthesis::Stick,
    frame: usize,
    next: usize,
}

/// Gives every character a [`MovementInput`] driven by its own random stick.
pub fn add_sticks(app: &mut App) {
    use bevy_motion_graph::synthesis::{Stick, StickMix};
    let chars: Vec<Entity> = app
        .world_mut()
        .query_filtered::<Entity, With<MotionCharacter>>()
        .iter(app.world())
        .collect();
    for (i, c) in chars.into_iter().enumerate() {
        let stick = Stick::random(i as u64 + 1, 3600.0, &StickMix::standing_and_running());
        app.world_mut().entity_mut(c).insert((
            MovementInput::default(),
            RandomStick {
                stick,
                frame: 0,
                next: 0,
            },
        ));
    }
    app.add_systems(Update, drive_sticks);
}

fn drive_sticks(mut chars: Query<(&mut RandomStick, &mut MovementInput)>) {
    for (mut s, mut input) in &mut chars {
        s.frame += 1;
        // The next command, by index (the harness should cost next to nothing).
        let t = s.frame as f64 / 60.0;
        let commands = s.stick.commands();
        let mut next = s.next;
        while next < commands.len() && commands[next].t <= t {
            next += 1;
        }
        // A command is set when it starts (and on the first frame), as a game sets a
        // stick's input when it moves.
        if next == s.next && s.frame > 1 {
            continue;
        }
        let c = commands[next.saturating_sub(1)];
        s.next = next;
        let h = c.heading.unwrap_or(0.0) as f32;
        input.set_if_neq(MovementInput::new(
            Vec3::new(h.sin(), 0.0, h.cos()),
            c.speed.unwrap_or(1.3) as f32,
        ));
    }
}

/// Foot locking off: a plain character, its feet as the motion has them.
pub fn feet_off() -> bevy_motion_graph::synthesis::FootLock {
    bevy_motion_graph::synthesis::FootLock {
        enabled: false,
        ..Default::default()
    }
}

/// Gentle hills (±0.3 m, a few metres across) as a height field 1 m apart over 400 m × 400 m
/// about the origin: the ground of `--feet`'s timing.
pub fn hills() -> bevy_motion_graph::plugin::Ground {
    let field = bevy_motion_graph::surface::HeightField::from_fn(
        [-200.0, -200.0],
        1.0,
        401,
        401,
        |x, z| 0.3 * (x / 4.0).sin() * (z / 5.0).cos(),
    )
    .expect("a valid grid");
    bevy_motion_graph::plugin::Ground::new(field)
}
