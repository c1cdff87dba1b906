//! The crowd example's pace and action controls: make the selected character stand, walk, jog,
//! run or jump, and send a group running to a clicked point; the panel line with the requested
//! and the measured speed. The plugin does the work ([`DesiredSpeed`], [`RequestAction`]):
//! characters change pace through the graph, never by playing faster.

use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_motion_graph::plugin::{
    ActionStarted, CharacterArrived, DesiredSpeed, MotionCharacter, RequestAction, SteerTarget,
};

/// The character the panel and the keys act on (the example keeps it up to date).
#[derive(Resource, Default)]
pub struct Selected(pub Option<Entity>);

/// The speeds the number keys ask for (m/s): stand, walk, jog, run.
const PACES: [(KeyCode, f32, &str); 4] = [
    (KeyCode::Digit0, 0.0, "stand"),
    (KeyCode::Digit1, 1.2, "walk"),
    (KeyCode::Digit2, 2.2, "jog"),
    (KeyCode::Digit3, 3.2, "run"),
];
/// How many characters a Shift-click sends running.
const GROUP: usize = 5;
/// The speed a sent group runs at (m/s).
const GROUP_SPEED: f32 = 3.2;

/// Ground speed measured from the character's motion (m/s, smoothed over about half a second).
#[derive(Component, Default)]
pub struct MeasuredSpeed {
    last: Option<Vec3>,
    speed: f32,
}

/// Marks a character running to a point for a group send: its pace is given back on arrival.
#[derive(Component)]
pub struct RunningThere;

/// The last action answer, for the panel.
#[derive(Resource, Default)]
pub struct LastAction(pub String);

pub fn plugin(app: &mut App) {
    app.init_resource::<Selected>()
        .init_resource::<LastAction>()
        .add_systems(Update, (pace_keys, send_group, arrive, measure, answers));
}

/// `0`–`3` stand, walk, jog, run; `` ` `` frees the pace; Space jumps.
fn pace_keys(mut commands: Commands, input: Res<ButtonInput<KeyCode>>, selected: Res<Selected>) {
    let Some(e) = selected.0 else {
        return;
    };
    for (key, speed, _) in PACES {
        if input.just_pressed(key) {
            commands.entity(e).insert(DesiredSpeed(speed));
        }
    }
    if input.just_pressed(KeyCode::Backquote) {
        commands.entity(e).remove::<DesiredSpeed>();
    }
    if input.just_pressed(KeyCode::Space) {
        commands.entity(e).insert(RequestAction::Jump);
    }
}

/// Shift-click on the ground: the selected character and the next ones run there.
#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: each argument is a system parameter it reads or writes"
)]
fn send_group(
    mut commands: Commands,
    buttons: Res<ButtonInput<MouseButton>>,
    keys: Res<ButtonInput<KeyCode>>,
    windows: Query<&Window, With<PrimaryWindow>>,
    cams: Query<(&Camera, &GlobalTransform)>,
    selected: Res<Selected>,
    chars: Query<Entity, With<MotionCharacter>>,
    ground: Option<Res<bevy_motion_graph::plugin::Ground>>,
) {
    let shift = keys.pressed(KeyCode::ShiftLeft) || keys.pressed(KeyCode::ShiftRight);
    if !(shift && buttons.just_released(MouseButton::Left)) {
        return;
    }
    let (Ok(window), Ok((camera, cam_t))) = (windows.single(), cams.single()) else {
        return;
    };
    let Some(ray) = window
        .cursor_position()
        .and_then(|c| camera.viewport_to_world(cam_t, c).ok())
    else {
        return;
    };
    let Some(point) = crate::terrain::pick(ray, ground.as_deref()) else {
        return;
    };
    let mut all: Vec<Entity> = chars.iter().collect();
    all.sort();
    let first = selected
        .0
        .and_then(|s| all.iter().position(|&e| e == s))
        .unwrap_or(0);
    for (i, e) in all
        .iter()
        .cycle()
        .skip(first)
        .take(GROUP.min(all.len()))
        .enumerate()
    {
        // Spread the targets so the group does not aim at one spot.
        let offset = Vec3::new((i % 3) as f32 - 1.0, 0.0, (i / 3) as f32) * 1.2;
        commands.entity(*e).insert((
            SteerTarget(point + offset),
            DesiredSpeed(GROUP_SPEED),
            RunningThere,
        ));
    }
}

/// A group member that arrived walks at its own pace again.
fn arrive(
    mut commands: Commands,
    mut arrived: MessageReader<CharacterArrived>,
    running: Query<(), With<RunningThere>>,
) {
    for a in arrived.read() {
        if running.contains(a.character) {
            commands
                .entity(a.character)
                .remove::<(DesiredSpeed, RunningThere)>();
        }
    }
}

fn measure(
    mut commands: Commands,
    time: Res<Time>,
    mut chars: Query<(Entity, &Transform, Option<&mut MeasuredSpeed>), With<MotionCharacter>>,
) {
    let dt = time.delta_secs();
    for (e, t, m) in &mut chars {
        let Some(mut m) = m else {
            commands.entity(e).insert(MeasuredSpeed::default());
            continue;
        };
        let p = t.translation;
        if let Some(last) = m.last
            && dt > 0.0
        {
            let v = Vec2::new(p.x - last.x, p.z - last.z).length() / dt;
            let a = (dt / 0.5).min(1.0);
            m.speed += a * (v - m.speed);
        }
        m.last = Some(p);
    }
}

fn answers(mut started: MessageReader<ActionStarted>, mut last: ResMut<LastAction>) {
    for a in started.read() {
        last.0 = if a.available {
            format!("{:?} started", a.action)
        } else {
            format!("{:?}: the data holds none", a.action)
        };
    }
}

/// The panel's pace line for a character.
pub fn panel_line(
    speed: Option<&DesiredSpeed>,
    measured: Option<&MeasuredSpeed>,
    action: Option<&RequestAction>,
    last: &LastAction,
) -> String {
    let requested = match speed {
        Some(s) => {
            let name = PACES
                .iter()
                .find(|p| (p.1 - s.0).abs() < 1e-3)
                .map_or("", |p| p.2);
            format!("{:.1} m/s {name}", s.0)
        }
        None => "free".into(),
    };
    format!(
        "pace: requested {requested} [0 stand, 1 walk, 2 jog, 3 run, ` free], now {:.1} m/s; jump [Space]{}; Shift-click sends {GROUP} running\n{}",
        measured.map_or(0.0, |m| m.speed),
        if action.is_some() {
            " (on its way)"
        } else {
            ""
        },
        if last.0.is_empty() {
            String::new()
        } else {
            format!("  last action: {}\n", last.0)
        }
    )
}
