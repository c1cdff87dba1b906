//! The crowd in a browser: the bundled sample's graph built in the page, a crowd of skinned
//! mannequins walking it (one steered by a turning stick, one sent to a point, the rest at
//! random), rendered with WebGL2.
//!
//! `bash scripts/web.sh` builds it for wasm32 and lays out the page (`web/index.html`, the
//! `.wasm`, the sample's files) in `target/web`; `node scripts/web-test.mjs` serves that on
//! localhost, opens it in headless Chromium and checks it. It also runs natively:
//! `cargo run --release --example web_crowd --features web`.
//!
//! The page logs lines the browser test reads: `status: graph ready …`, `status: N characters
//! moving`, and `timing: …`, the motion systems' time per frame (the plugin's `PostUpdate`
//! sets, `Bind` to `Write`). `?characters=N` in the page's address (or `--characters N`
//! natively) sets the crowd's size (8 by default); `bodies=0` (`--bodies=0`) leaves the
//! mannequins off, so a software renderer's slow frames do not stretch a timing run (the
//! motion systems do the same work either way: skinning is the renderer's).
//!
//! The files are named ([`MotionDatabase::with_files`]): the web's asset reader fetches each
//! over HTTP and cannot list a folder.

use bevy::asset::AssetMetaCheck;
use bevy::platform::time::Instant;
use bevy::prelude::*;
use bevy::transform::TransformSystems;
use bevy_motion_graph::plugin::{
    CharacterMotion, GraphStatus, MotionCharacter, MotionDatabase, MotionGraphPlugin,
    MotionGraphSystems, MovementInput, SteerTarget,
};

#[path = "crowd_body/mod.rs"]
mod body;
#[path = "common/daylight.rs"]
mod daylight;

/// The bundled sample's files (`assets/mocap/sample`).
const SAMPLE_FILES: [&str; 11] = [
    "sample.asf",
    "sample_jog_01.amc",
    "sample_jog_02.amc",
    "sample_jog_to_walk_01.amc",
    "sample_stop_and_go_01.amc",
    "sample_turn_left_01.amc",
    "sample_turn_right_01.amc",
    "sample_veer_left_01.amc",
    "sample_walk_01.amc",
    "sample_walk_02.amc",
    "sample_walk_stop_01.amc",
];

/// Frames the motion systems are timed over once every character moves.
const TIMED_FRAMES: u32 = 120;

fn main() {
    let characters = asked("characters")
        .filter(|n| (1..=2_000).contains(n))
        .unwrap_or(8);
    let bodies = asked("bodies") != Some(0);
    App::new()
        .add_plugins(
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: Some(Window {
                        title: "bevy_motion_graph".into(),
                        resolution: (1280, 720).into(),
                        // The page's <canvas id="bevy">, sized by the page.
                        canvas: Some("#bevy".into()),
                        fit_canvas_to_parent: true,
                        ..Default::default()
                    }),
                    ..Default::default()
                })
                .set(AssetPlugin {
                    // No `.meta` files: asking for them would log a 404 per file in a browser.
                    meta_check: AssetMetaCheck::Never,
                    ..Default::default()
                }),
        )
        .add_plugins(MotionGraphPlugin::default())
        .insert_resource(ClearColor(Color::srgb(0.55, 0.72, 0.92)))
        .insert_resource(Crowd {
            size: characters,
            bodies,
            ..Default::default()
        })
        .init_resource::<body::Mannequins>()
        .init_resource::<MotionClock>()
        .add_systems(Startup, setup)
        .add_systems(Update, (report, turn_the_stick, follow_the_crowd))
        .add_systems(PostUpdate, dress.after(MotionGraphSystems::Bind))
        .add_systems(PostUpdate, clock_start.before(MotionGraphSystems::Bind))
        .add_systems(
            PostUpdate,
            clock_stop
                .after(MotionGraphSystems::Write)
                .before(TransformSystems::Propagate),
        )
        .run();
}

/// A number asked for by `name`: `?name=N` in the page's address on the web, `--name N` or
/// `--name=N` natively.
fn asked(name: &str) -> Option<usize> {
    #[cfg(target_arch = "wasm32")]
    let given = web_sys::window()?.location().search().ok()?;
    #[cfg(not(target_arch = "wasm32"))]
    let given = std::env::args().collect::<Vec<_>>().join("=");
    let (_, rest) = given.split_once(&format!("{name}="))?;
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

/// What the page has reported and where the crowd stands.
#[derive(Resource, Default)]
struct Crowd {
    size: usize,
    /// Whether the characters wear mannequins.
    bodies: bool,
    database: Option<Entity>,
    /// Where each character started, once bound.
    starts: Vec<(Entity, Vec3)>,
    ready_reported: bool,
    moving_reported: bool,
    material: Handle<StandardMaterial>,
    stick_character: Option<Entity>,
}

/// The motion systems' time this frame and summed over the timed frames, and when the first
/// timed frame began (for the page's frame rate).
#[derive(Resource, Default)]
struct MotionClock {
    started: Option<Instant>,
    seconds: f64,
    frames: u32,
    first: Option<Instant>,
    done: bool,
}

fn setup(
    mut commands: Commands,
    mut crowd: ResMut<Crowd>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    crowd.database = Some(
        commands
            .spawn(MotionDatabase::new("crowd", "mocap/sample").with_files(SAMPLE_FILES))
            .id(),
    );
    let side = (crowd.size as f32).sqrt().ceil() as usize;
    for i in 0..crowd.size {
        let (x, z) = ((i % side) as f32 * 2.5, (i / side) as f32 * 2.5);
        let mut c = commands.spawn((
            MotionCharacter::new("crowd").with_seed(i as u64),
            Transform::from_xyz(x, 0.0, z),
            Visibility::default(),
        ));
        match i {
            0 => {
                c.insert(MovementInput::new(Vec3::X, 1.5));
                crowd.stick_character = Some(c.id());
            }
            1 => {
                c.insert(SteerTarget(Vec3::new(-12.0, 0.0, 12.0)));
            }
            _ => {}
        }
    }
    crowd.material = materials.add(StandardMaterial {
        base_color: Color::srgb(0.85, 0.82, 0.76),
        perceptual_roughness: 0.7,
        ..Default::default()
    });
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(200.0, 200.0))),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.35, 0.45, 0.32),
            perceptual_roughness: 0.95,
            ..Default::default()
        })),
    ));
    daylight::spawn_daylight(&mut commands);
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(12.0, 7.0, 14.0).looking_at(Vec3::new(3.0, 0.8, 3.0), Vec3::Y),
    ));
}

/// Puts a mannequin on each character once the runtime has spawned its joints (and notes
/// where it starts).
fn dress(
    mut commands: Commands,
    mut crowd: ResMut<Crowd>,
    mut assets: (
        ResMut<body::Mannequins>,
        ResMut<Assets<Mesh>>,
        ResMut<Assets<bevy::mesh::skinning::SkinnedMeshInverseBindposes>>,
    ),
    new: Query<(Entity, &CharacterMotion, &GlobalTransform), Added<CharacterMotion>>,
) {
    let (mannequins, meshes, bindposes) = &mut assets;
    for (character, m, at) in &new {
        crowd.starts.push((character, at.translation()));
        if !crowd.bodies {
            continue;
        }
        let skeleton = &m.graph().database.skeleton;
        body::dress(
            &mut commands,
            mannequins,
            meshes,
            bindposes,
            (character, skeleton, m.joints()),
            crowd.material.clone(),
        );
    }
}

/// Logs the status lines the browser test waits for.
fn report(
    mut crowd: ResMut<Crowd>,
    statuses: Query<&GraphStatus>,
    roots: Query<&GlobalTransform, With<MotionCharacter>>,
) {
    let Some(status) = crowd.database.and_then(|d| statuses.get(d).ok()) else {
        return;
    };
    match status {
        GraphStatus::Ready {
            nodes,
            transitions,
            build_seconds,
            ..
        } if !crowd.ready_reported => {
            info!(
                "status: graph ready: {nodes} nodes, {transitions} transitions, built in \
                 {build_seconds:.2} s"
            );
            crowd.ready_reported = true;
        }
        GraphStatus::Failed(e) => {
            error!("status: the graph failed: {e}");
            crowd.database = None;
        }
        _ => {}
    }
    if crowd.moving_reported || crowd.starts.len() < crowd.size {
        return;
    }
    // Moving: every character half a metre or more from where it started.
    let moving = crowd.starts.iter().all(|&(c, start)| {
        roots
            .get(c)
            .is_ok_and(|t| (t.translation() - start).with_y(0.0).length() > 0.5)
    });
    if moving {
        info!("status: {} characters moving", crowd.size);
        crowd.moving_reported = true;
    }
}

/// Turns the stick character's stick a quarter turn every three seconds.
fn turn_the_stick(time: Res<Time>, crowd: Res<Crowd>, mut sticks: Query<&mut MovementInput>) {
    let Some(mut stick) = crowd.stick_character.and_then(|c| sticks.get_mut(c).ok()) else {
        return;
    };
    let quarter = (time.elapsed_secs() / 3.0).floor();
    stick.direction = Quat::from_rotation_y(quarter * std::f32::consts::FRAC_PI_2) * Vec3::X;
}

/// Keeps the camera on the crowd's centre.
fn follow_the_crowd(
    time: Res<Time>,
    roots: Query<&Transform, (With<MotionCharacter>, Without<Camera3d>)>,
    mut cams: Query<&mut Transform, With<Camera3d>>,
) {
    let n = roots.iter().count().max(1) as f32;
    let centre = roots.iter().map(|t| t.translation).sum::<Vec3>() / n;
    for mut cam in &mut cams {
        let eye = centre + Vec3::new(9.0, 7.0, 11.0);
        let k = 1.0 - (-1.5 * time.delta_secs()).exp();
        cam.translation = cam.translation.lerp(eye, k);
        cam.look_at(centre.with_y(0.8), Vec3::Y);
    }
}

fn clock_start(mut clock: ResMut<MotionClock>) {
    clock.started = Some(Instant::now());
}

/// Sums the motion systems' time once the crowd moves and logs its mean once.
fn clock_stop(mut clock: ResMut<MotionClock>, crowd: Res<Crowd>) {
    let Some(started) = clock.started.take() else {
        return;
    };
    if !crowd.moving_reported || clock.done {
        return;
    }
    clock.seconds += started.elapsed().as_secs_f64();
    clock.frames += 1;
    let first = *clock.first.get_or_insert(started);
    if clock.frames == TIMED_FRAMES {
        let ms = clock.seconds * 1e3 / f64::from(TIMED_FRAMES);
        let frame_ms = first.elapsed().as_secs_f64() * 1e3 / f64::from(TIMED_FRAMES - 1);
        info!(
            "timing: motion systems {ms:.3} ms per frame for {} characters ({:.1} µs per \
             character; mean of {TIMED_FRAMES} frames; whole frames {frame_ms:.1} ms apart)",
            crowd.size,
            ms * 1e3 / crowd.size as f64
        );
        clock.done = true;
    }
}
