//! The runtime's feet, measured as issue 28 measures them: the joint entities' `GlobalTransform`s
//! of an app of eight characters (one sent to a point with `SteerTarget`, one at
//! `DesiredSpeed(3.0)`, the rest walking at random), and the same toe measure on the source
//! clips.

use super::app::wait_ready;
use bevy::prelude::*;
use bevy_motion_graph::prelude::*;
use bevy_motion_graph::skeleton::{Foot, JointTransforms, forward_kinematics};
use bevy_motion_graph::surface::GroundPoint;
use std::path::Path;

/// A toe counts as planted within this height (m) of the lowest it gets …
pub const PLANT_BAND: f32 = 0.015;
/// … for at least this long (s).
pub const PLANT_SECONDS: f32 = 0.15;

/// The runs `[start, end)` of frames `track` (one toe at `fps`) is planted by the measure:
/// within [`PLANT_BAND`] of its lowest height for [`PLANT_SECONDS`] or longer.
pub fn planted_runs(track: &[Vec3], fps: f32) -> Vec<(usize, usize)> {
    let low = track.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    planted_runs_above(track, fps, low)
}

/// The `q` quantile of `track`'s heights (the lowest below it, for a band's bottom).
fn height_quantile(track: &[Vec3], q: f64) -> f32 {
    let mut ys: Vec<f32> = track.iter().map(|p| p.y).collect();
    ys.sort_by(|a, b| a.total_cmp(b));
    ys[((ys.len() - 1) as f64 * q) as usize]
}

/// [`planted_runs`] with the band's bottom at `low` instead of the track's lowest (a low
/// percentile is not moved by a few sunk frames).
pub fn planted_runs_above(track: &[Vec3], fps: f32, low: f32) -> Vec<(usize, usize)> {
    let min_frames = (PLANT_SECONDS * fps).ceil() as usize;
    let mut runs = Vec::new();
    let mut i = 0;
    while i < track.len() {
        if track[i].y > low + PLANT_BAND {
            i += 1;
            continue;
        }
        let s = i;
        while i < track.len() && track[i].y <= low + PLANT_BAND {
            i += 1;
        }
        if i - s >= min_frames {
            runs.push((s, i));
        }
    }
    runs
}

/// Horizontal travel (m) and time (s) of `points` (at `fps`) over `runs`.
pub fn travel_over(points: &[Vec3], runs: &[(usize, usize)], fps: f32) -> (f64, f64) {
    let (mut dist, mut time) = (0.0, 0.0);
    for &(s, e) in runs {
        for w in points[s..e].windows(2) {
            dist += (w[1] - w[0]).with_y(0.0).length() as f64;
            time += 1.0 / fps as f64;
        }
    }
    (dist, time)
}

/// The source's ankle speed (m/s) while its toe is planted by the measure, every clip.
pub fn source_ankle_speed(db: &Database) -> f64 {
    let feet = Foot::find(&db.skeleton);
    let (mut dist, mut time) = (0.0, 0.0);
    let mut fk = JointTransforms::default();
    for clip in &db.clips {
        for f in &feet {
            let (mut toe, mut ankle) = (Vec::new(), Vec::new());
            for i in 0..clip.frame_count() {
                forward_kinematics(&db.skeleton, &clip.pose(i), &mut fk);
                toe.push(fk.positions[f.toes + 1]);
                ankle.push(fk.positions[f.tibia + 1]);
            }
            let fps = clip.fps as f32;
            let (d, t) = travel_over(&ankle, &planted_runs(&toe, fps), fps);
            dist += d;
            time += t;
        }
    }
    dist / time
}

/// Horizontal toe travel (m) and time (s) while planted by the measure: the frames a toe is
/// within [`PLANT_BAND`] of its lowest height in `track` for [`PLANT_SECONDS`] or longer; the
/// travel between consecutive frames of such a run. `track` is one toe's positions at `fps`.
pub fn planted_travel(track: &[Vec3], fps: f32) -> (f64, f64) {
    travel_over(track, &planted_runs(track, fps), fps)
}

/// The source's planted toe speed (m/s) by the same measure: every clip's toe ends, per clip.
pub fn source_planted_speed(db: &Database) -> f64 {
    let feet = Foot::find(&db.skeleton);
    let (mut dist, mut time) = (0.0, 0.0);
    let mut fk = JointTransforms::default();
    for clip in &db.clips {
        let mut tracks = vec![Vec::new(); feet.len()];
        for i in 0..clip.frame_count() {
            forward_kinematics(&db.skeleton, &clip.pose(i), &mut fk);
            for (t, f) in tracks.iter_mut().zip(&feet) {
                t.push(fk.positions[f.toes + 1]);
            }
        }
        for t in &tracks {
            let (d, s) = planted_travel(t, clip.fps as f32);
            dist += d;
            time += s;
        }
    }
    dist / time
}

/// The largest frame-to-frame step (m) of any joint over the source clips at the 99.9th
/// percentile, and the frame rate it was measured at.
pub fn source_step_p999(db: &Database) -> (f32, f64) {
    let mut steps = Vec::new();
    let (mut fk, mut last) = (JointTransforms::default(), JointTransforms::default());
    for clip in &db.clips {
        for i in 0..clip.frame_count() {
            forward_kinematics(&db.skeleton, &clip.pose(i), &mut fk);
            if i > 0 {
                let worst = fk
                    .positions
                    .iter()
                    .zip(&last.positions)
                    .map(|(a, b)| (*a - *b).length())
                    .fold(0.0, f32::max);
                steps.push(worst);
            }
            std::mem::swap(&mut fk, &mut last);
        }
    }
    steps.sort_by(f32::total_cmp);
    (steps[steps.len() * 999 / 1000], db.clips[0].fps)
}

/// The lowest any toe end ([`Foot::find`]'s feet) gets in `poses` (m).
pub fn lowest_toe(skeleton: &Skeleton, poses: &[Pose]) -> f32 {
    let toes: Vec<usize> = Foot::find(skeleton).iter().map(|f| f.toes + 1).collect();
    let mut fk = JointTransforms::default();
    let mut lowest = f32::INFINITY;
    for pose in poses {
        forward_kinematics(skeleton, pose, &mut fk);
        for &t in &toes {
            lowest = lowest.min(fk.positions[t].y);
        }
    }
    lowest
}

/// What one run of the measuring app saw.
pub struct FeetRun {
    /// Each character's joints' world positions, per update (`[character][update][joint]`).
    pub joints: Vec<Vec<Vec<Vec3>>>,
    /// Each character's pose per update (the database skeleton's, world).
    pub poses: Vec<Vec<Pose>>,
    /// Each character's feet planted by the source at each update (`[character][update][foot]`).
    pub planted: Vec<Vec<Vec<bool>>>,
    /// The joint indices of the toes' entities named `ltoes`/`rtoes`, of the feet's bones.
    pub feet: Vec<Foot>,
    /// The database skeleton.
    pub skeleton: Option<Skeleton>,
}

impl FeetRun {
    /// Planted toe speed (m/s) by the measure, over every character's `ltoes` and `rtoes`.
    pub fn planted_speed(&self) -> f64 {
        let (mut dist, mut time) = (0.0, 0.0);
        for c in &self.joints {
            for f in &self.feet {
                let track: Vec<Vec3> = c.iter().map(|j| j[f.toes + 1]).collect();
                let (d, t) = planted_travel(&track, 60.0);
                dist += d;
                time += t;
            }
        }
        dist / time
    }

    /// [`FeetRun::planted_speed`] with each toe's band starting at its `q` quantile of heights
    /// rather than at its lowest.
    pub fn planted_speed_above_quantile(&self, q: f64) -> f64 {
        self.speed_while_banded(|f| f.toes + 1, q)
    }

    /// The ankles' ground speed (m/s, the `ltibia`/`rtibia` entities) while their toes are
    /// planted by the measure.
    pub fn ankle_speed_while_planted(&self) -> f64 {
        self.speed_while_banded(|f| f.tibia + 1, 0.0)
    }

    /// [`FeetRun::ankle_speed_while_planted`] with each toe's band starting at its `q` quantile
    /// of heights rather than at its lowest.
    pub fn ankle_speed_above_quantile(&self, q: f64) -> f64 {
        self.speed_while_banded(|f| f.tibia + 1, q)
    }

    /// The ground speed (m/s) of each foot's joint `joint(foot)` while its toe is planted by
    /// the measure, its band starting at the toe's `q` quantile of heights (0: its lowest).
    fn speed_while_banded(&self, joint: impl Fn(&Foot) -> usize, q: f64) -> f64 {
        let (mut dist, mut time) = (0.0, 0.0);
        for c in &self.joints {
            for f in &self.feet {
                let toe: Vec<Vec3> = c.iter().map(|j| j[f.toes + 1]).collect();
                let point: Vec<Vec3> = c.iter().map(|j| j[joint(f)]).collect();
                let low = height_quantile(&toe, q);
                let (d, t) = travel_over(&point, &planted_runs_above(&toe, 60.0, low), 60.0);
                dist += d;
                time += t;
            }
        }
        dist / time
    }

    /// The largest step (m) any joint made from one update to the next, skipping the first
    /// `from` updates.
    pub fn largest_step(&self, from: usize) -> f32 {
        self.largest_step_at(from).0
    }

    /// [`FeetRun::largest_step`], with where it was: character, update, joint.
    pub fn largest_step_at(&self, from: usize) -> (f32, usize, usize, usize) {
        let mut worst = (0.0f32, 0, 0, 0);
        for (c, track) in self.joints.iter().enumerate() {
            for (u, w) in track[from..].windows(2).enumerate() {
                for (j, (a, b)) in w[0].iter().zip(&w[1]).enumerate() {
                    let d = (*a - *b).length();
                    if d > worst.0 {
                        worst = (d, c, u + from + 1, j);
                    }
                }
            }
        }
        worst
    }
}

/// Runs the measuring app: `characters` characters (the first sent to a point 12 m away, the
/// second at `DesiredSpeed(3.0)`, the rest at random) on the graph of `folder` (an asset path
/// under `assets`), `updates` updates at 60 Hz, on `ground` if given, with the `feet` setting.
pub fn run(
    assets: &Path,
    folder: &str,
    characters: usize,
    updates: usize,
    ground: Option<Ground>,
    feet: bevy_motion_graph::synthesis::FootLock,
) -> FeetRun {
    let (mut app, db) = measuring_app(assets, folder, ground, feet);
    wait_ready(&mut app, db);
    let chars = spawn_characters(&mut app, characters);
    record(&mut app, &chars, updates, |_, _| {})
}

/// [`run`] with every character on a player's stick (`MovementInput`) that changes every 2 s
/// (120 updates): a turn of 90-180° either way at 1.3, 1.5 or 2.5 m/s, or (with `stops`) a
/// stop, by a seeded random stick of its own, on `ground` if given.
pub fn run_stick(
    assets: &Path,
    folder: &str,
    characters: usize,
    updates: usize,
    feet: bevy_motion_graph::synthesis::FootLock,
    stops: bool,
    ground: Option<Ground>,
) -> FeetRun {
    use rand::{Rng, SeedableRng};
    let (mut app, db) = measuring_app(assets, folder, ground, feet);
    wait_ready(&mut app, db);
    let chars = spawn_characters(&mut app, characters);
    let mut rngs: Vec<(rand_chacha::ChaCha8Rng, f32)> = (0..characters)
        .map(|i| (rand_chacha::ChaCha8Rng::seed_from_u64(100 + i as u64), 0.0))
        .collect();
    for &c in &chars {
        app.world_mut()
            .entity_mut(c)
            .remove::<(SteerTarget, DesiredSpeed)>()
            .insert(MovementInput::new(Vec3::Z, 1.3));
    }
    record(&mut app, &chars.clone(), updates, move |app, update| {
        if update % 120 != 119 {
            return;
        }
        for (&c, (rng, heading)) in chars.iter().zip(&mut rngs) {
            let turn = rng.random_range(90f32..180.0).to_radians();
            *heading += if rng.random_bool(0.5) { turn } else { -turn };
            let paces = if stops { 4 } else { 3 };
            let speed = [1.3, 1.5, 2.5, 0.0][rng.random_range(0..paces)];
            let dir = Vec3::new(heading.sin(), 0.0, heading.cos());
            app.world_mut()
                .entity_mut(c)
                .insert(MovementInput::new(dir, speed));
        }
    })
}

/// Runs `app` `updates` times, `steer` called after each with the update's number, recording
/// `chars`.
fn record(
    app: &mut App,
    chars: &[Entity],
    updates: usize,
    mut steer: impl FnMut(&mut App, usize),
) -> FeetRun {
    let characters = chars.len();
    let mut out = FeetRun {
        joints: vec![Vec::new(); characters],
        poses: vec![Vec::new(); characters],
        planted: vec![Vec::new(); characters],
        feet: Vec::new(),
        skeleton: None,
    };
    for u in 0..updates {
        app.update();
        for (k, &c) in chars.iter().enumerate() {
            let w = app.world();
            let m = w.get::<CharacterMotion>(c).expect("bound");
            let table = &m.graph().table;
            if out.feet.is_empty() {
                out.feet = table.feet.clone();
                out.skeleton = Some(m.graph().database.skeleton.clone());
            }
            let f = m.frame();
            let row = table.row(f.clip, f.frame as i64);
            out.planted[k].push(
                (0..table.feet.len())
                    .map(|i| table.contact(row, i))
                    .collect(),
            );
            out.joints[k].push(
                m.joints()
                    .iter()
                    .map(|&j| w.get::<GlobalTransform>(j).unwrap().translation())
                    .collect(),
            );
            out.poses[k].push(w.get::<CharacterPose>(c).unwrap().pose());
        }
        steer(app, u);
    }
    out
}

/// The measuring app: headless, the plugin's defaults but `feet`, on `ground` if given, the
/// database "db" of `folder` (an asset path under `assets`) spawned. Returns it and the
/// database's entity.
pub fn measuring_app(
    assets: &Path,
    folder: &str,
    ground: Option<Ground>,
    feet: bevy_motion_graph::synthesis::FootLock,
) -> (App, Entity) {
    let plugin = MotionGraphPlugin {
        feet,
        ..Default::default()
    };
    let mut app = super::app::headless_app(assets, plugin);
    if let Some(g) = ground {
        app.insert_resource(g);
    }
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("db", folder))
        .id();
    (app, db)
}

/// Spawns the measuring app's `characters` characters on the database "db": the first sent to
/// a point 12 m away with `SteerTarget`, the second at `DesiredSpeed(3.0)`, the rest walking at
/// random, 2.5 m apart along +x.
pub fn spawn_characters(app: &mut App, characters: usize) -> Vec<Entity> {
    (0..characters)
        .map(|i| {
            let mut e = app.world_mut().spawn((
                MotionCharacter::new("db").with_seed(i as u64 + 1),
                Transform::from_xyz(i as f32 * 2.5, 0.0, 0.0),
            ));
            match i {
                0 => {
                    e.insert(SteerTarget(Vec3::new(0.0, 0.0, 12.0)));
                }
                1 => {
                    e.insert(DesiredSpeed(3.0));
                }
                _ => {}
            }
            e.id()
        })
        .collect()
}

/// A plane rising `degrees` along +x through the origin.
pub fn slope(degrees: f32) -> Ground {
    let t = degrees.to_radians().tan();
    Ground::new(move |x: f32, _z: f32| {
        Some(GroundPoint {
            height: x * t,
            normal: Vec3::new(-t, 1.0, 0.0),
        })
    })
}

/// A flight of steps `rise` m high and `run` m deep, rising along +x from x = 0 (flat below).
pub fn steps(rise: f32, run: f32) -> Ground {
    Ground::new(move |x: f32, _z: f32| Some(GroundPoint::flat(step_height(x, rise, run))))
}

/// The height of [`steps`] at `x`.
pub fn step_height(x: f32, rise: f32, run: f32) -> f32 {
    (x / run).floor().max(0.0) * rise
}
