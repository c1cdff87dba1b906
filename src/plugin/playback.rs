//! Playing characters every frame: the clock, the walk through the graph (control goals,
//! transitions), and the sampled pose (Kovar et al. 2002 §3.1 blending inside transitions).

use super::components::{
    ActionStarted, CharacterArrived, DesiredSpeed, FollowPath, MotionCharacter, MovementInput,
    Paused, RequestAction, SteerHeading, SteerTarget, TransitionTaken,
};
use super::feet::{Ground, NoFootLock};
use super::motion::{CharacterMotion, CharacterPose, JointOut, RECENT_TRANSITIONS};
use super::resources::{PlaybackConfig, TransformWrites};
use super::rig::RigFeet;
use crate::ground::facing_angle;
use crate::skeleton::Pose;
use crate::surface::{FlatGround, GroundSurface};
use crate::synthesis::matching::{adjust_orientation, steer};
use crate::synthesis::{Action, ActionOutcome, Control, GroundPath};
use crate::synthesis::{FeetStep, FootLock, GroundInput, Legs, PoseFrame, place_feet, toe_ends};
use bevy::ecs::query::QueryData;
use bevy::prelude::*;
use glam::{Quat, Vec3};

/// **Clock**: adds the frame's time × speed × capture rate to the mocap frames each character
/// has yet to play.
pub(crate) fn accumulate_time(
    time: Res<Time>,
    mut chars: Query<(&MotionCharacter, &mut CharacterMotion), Without<Paused>>,
) {
    let dt = time.delta_secs_f64();
    chars.par_iter_mut().for_each(|(c, mut m)| {
        let fps = m.graph.table.fps;
        m.pending += dt * fps * c.playback_rate.max(0.0) as f64;
    });
}

/// A character's control components, as change-detecting references.
#[derive(QueryData)]
pub(crate) struct ControlGoals {
    target: Option<Ref<'static, SteerTarget>>,
    heading: Option<Ref<'static, SteerHeading>>,
    path: Option<Ref<'static, FollowPath>>,
    speed: Option<&'static DesiredSpeed>,
    action: Option<&'static RequestAction>,
    input: Option<&'static MovementInput>,
}

/// **Play**: applies control components, plays the pending frames (choosing the next edge at
/// each node's end: random walk, path following or steering) and reports transitions and
/// arrivals.
pub(crate) fn play(
    mut commands: Commands,
    config: Res<PlaybackConfig>,
    mut chars: Query<(Entity, &mut CharacterMotion, ControlGoals)>,
    mut taken: MessageWriter<TransitionTaken>,
    mut arrived: MessageWriter<CharacterArrived>,
    mut actions: MessageWriter<ActionStarted>,
) {
    for (entity, mut m, goals) in &mut chars {
        let ControlGoalsItem {
            target,
            heading,
            path,
            speed,
            action,
            input,
        } = goals;
        // A character on its own rig travels `k` times the database's metres: its goals are
        // in its own, so they are taken back to the database's about where it was bound.
        let (k, origin) = m
            .rig
            .as_ref()
            .map_or((1.0, Vec3::ZERO), |(r, o)| (r.retarget.scale, *o));
        let to_source = |p: Vec3| origin + (p - origin) / k;
        let speed = speed
            .map(|s| s.0)
            .filter(|v| v.is_finite() && *v >= 0.0)
            .map(|v| v / k);
        m.controller.speed = speed.map(f64::from);
        // The component is the request: removing it cancels one not yet started.
        m.controller.action = action.map(|a| match a {
            RequestAction::Jump => Action::Jump,
        });
        // The control components are read again only when one changed or another one (or
        // none) now decides: a path is not rebuilt every frame.
        let present = match (&path, &target, &heading) {
            (Some(_), _, _) => 1,
            (None, Some(_), _) => 2,
            (None, None, Some(_)) => 3,
            _ => 0,
        };
        let current = match m.controller.control {
            Control::Random => 0,
            Control::Path(_) => 1,
            Control::Toward(_) => 2,
            Control::Heading(_) => 3,
            Control::Stick(_) => 4,
        };
        let changed = path.as_ref().is_some_and(|p| p.is_changed())
            || target.as_ref().is_some_and(|t| t.is_changed())
            || heading.as_ref().is_some_and(|h| h.is_changed());
        if let Some(input) = input {
            // The stick decides: its pace, and its direction (none when standing).
            let d = input.direction;
            let v = input.speed;
            let moving = v.is_finite() && v > 0.0 && d.is_finite() && d.x.hypot(d.z) > 1e-4;
            m.controller.speed = Some(if moving { (v / k) as f64 } else { 0.0 });
            m.controller.set(if moving {
                Control::Stick(d.x.atan2(d.z) as f64)
            } else {
                Control::Random
            });
        } else if changed || present != current {
            let wanted = match (&path, &target, &heading) {
                (Some(p), _, _) => {
                    let pts: Vec<[f64; 2]> =
                        p.0.iter()
                            .map(|&v| to_source(v))
                            .map(|v| [v.x as f64, v.z as f64])
                            .collect();
                    match GroundPath::new(&pts) {
                        Ok(g) => Control::Path(g),
                        Err(e) => {
                            warn!("{entity}: FollowPath ignored: {e}");
                            commands.entity(entity).remove::<FollowPath>();
                            Control::Random
                        }
                    }
                }
                (None, Some(t), _) if t.0.is_finite() => {
                    let t = to_source(t.0);
                    Control::Toward([t.x as f64, t.z as f64])
                }
                (None, Some(t), _) => {
                    warn!("{entity}: SteerTarget {} ignored: not finite", t.0);
                    commands.entity(entity).remove::<SteerTarget>();
                    Control::Random
                }
                (None, None, Some(h)) if h.0.is_finite() => Control::Heading(h.0 as f64),
                (None, None, Some(h)) => {
                    warn!("{entity}: SteerHeading {} ignored: not finite", h.0);
                    commands.entity(entity).remove::<SteerHeading>();
                    Control::Random
                }
                _ => Control::Random,
            };
            m.controller.set(wanted);
        }
        let m = &mut *m;
        let frames = std::mem::take(&mut m.pending);
        if frames <= 0.0 {
            continue;
        }
        if input.is_some() {
            steer(
                &mut m.player,
                &m.graph.graph,
                &m.graph.table,
                &mut m.controller,
                m.graph.match_index(config.matching.weights),
                &config.matching,
            );
        } else if !matches!(m.controller.control, Control::Random) {
            // A path, a target or a heading plays the graph's planned walk, its facing turned
            // toward the goal within the adjustment's cap.
            adjust_orientation(
                &mut m.player,
                &m.graph.graph,
                &m.graph.table,
                &m.controller,
                m.graph
                    .match_index(config.matching.weights)
                    .features
                    .facing_offset,
                (config.matching.adjust_rate, config.matching.adjust_halflife),
            );
        }
        let recent = &mut m.recent;
        m.player.advance(
            &m.graph.graph,
            &m.graph.table,
            &mut m.controller,
            frames,
            |t| {
                if recent.len() == RECENT_TRANSITIONS {
                    recent.pop_front();
                }
                recent.push_back(t);
                taken.write(TransitionTaken {
                    character: entity,
                    edge: t,
                });
            },
        );
        if m.fade.as_mut().is_some_and(|f| !f.advance(frames)) {
            m.fade = None;
        }
        if let Some(outcome) = m.controller.take_action() {
            let (action, available) = match outcome {
                ActionOutcome::Started(Action::Jump) => (RequestAction::Jump, true),
                ActionOutcome::Unavailable(Action::Jump) => (RequestAction::Jump, false),
            };
            actions.write(ActionStarted {
                character: entity,
                action,
                available,
            });
            commands.entity(entity).remove::<RequestAction>();
        }
        if m.controller.take_arrived() {
            arrived.write(CharacterArrived { character: entity });
            commands
                .entity(entity)
                .remove::<(SteerTarget, FollowPath)>();
        }
    }
}

/// **Sample**: samples each character's pose (blending inside a transition's window) and turns
/// it into joint-local transforms and root motion.
pub(crate) fn sample(
    config: Res<PlaybackConfig>,
    time: Res<Time>,
    surface: Option<Res<Ground>>,
    mut chars: Query<SampledCharacter, Without<Paused>>,
) {
    // When Bevy propagates, the body-relative transforms are not needed.
    let relative = config.transform_writes == TransformWrites::Direct;
    let surface = surface.as_ref().map(|g| &*g.0);
    let step = config.feet.step(time.delta_secs());
    // The sampled poses go through one pair of buffers per task, which stays in cache.
    chars.par_iter_mut().for_each_init(
        SampleBuffers::default,
        |buffers, (entity, t, m, mut pose, unlocked)| {
            let feet = FeetFrame {
                config: &config.feet,
                surface,
                lock: config.feet.enabled && !unlocked,
                step,
            };
            let ground = t.translation.y;
            if sample_into(m, &mut pose, ground, relative, buffers, Some(feet)) {
                warn!(
                    "{entity}: the Ground gave a height or normal that is not finite or not \
                     upward; ignored (the last good answer, or the character's own height, is \
                     used), and said once"
                );
            }
        },
    );
}

/// What [`sample`] reads and writes of a character.
type SampledCharacter = (
    Entity,
    &'static Transform,
    &'static CharacterMotion,
    &'static mut CharacterPose,
    Has<NoFootLock>,
);

/// What placing the feet needs this frame ([`crate::synthesis::FootLock`]).
pub(crate) struct FeetFrame<'a> {
    pub(crate) config: &'a FootLock,
    /// The game's ground; `None` is flat at the character's height.
    pub(crate) surface: Option<&'a dyn GroundSurface>,
    /// Whether this character's planted feet are held.
    pub(crate) lock: bool,
    /// The time since the last frame.
    pub(crate) step: FeetStep,
}

/// What [`sample_into`] reuses from character to character: the pose, a blend's second pose,
/// and a rig's scratch.
pub(crate) struct SampleBuffers {
    pub(crate) pose: Pose,
    pub(crate) scratch: Pose,
    pub(crate) rig: super::rig::RigScratch,
    pub(crate) contacts: Vec<bool>,
    /// The database's balls and toe ends after its feet were placed (a rig's legs stand on
    /// them).
    pub(crate) toes: Vec<[Vec3; 2]>,
}

impl Default for SampleBuffers {
    fn default() -> Self {
        let empty = || Pose {
            root_translation: Vec3::ZERO,
            rotations: Vec::new(),
            offsets: Vec::new(),
        };
        SampleBuffers {
            pose: empty(),
            scratch: empty(),
            rig: Default::default(),
            contacts: Vec::new(),
            toes: Vec::new(),
        }
    }
}

/// Samples the pose (into `buffers`, the pose and a blend's second pose), places its feet
/// (`feet`), and writes the character's root motion and [`super::motion::JointOut`]s (their
/// body-relative part only when `relative`). Returns whether the ground answered badly for the
/// first time for this character.
pub(crate) fn sample_into(
    m: &CharacterMotion,
    p: &mut CharacterPose,
    ground: f32,
    relative: bool,
    buffers: &mut SampleBuffers,
    feet: Option<FeetFrame>,
) -> bool {
    let CharacterMotion { graph, player, .. } = m;
    let CharacterPose {
        out,
        body,
        posed,
        root_translation,
        root_rotation,
        rig_source,
        feet: feet_state,
        ..
    } = p;
    *posed = true;
    let SampleBuffers {
        pose,
        scratch,
        rig: rig_scratch,
        contacts,
        toes,
    } = buffers;
    // What the feet read after the sampling: asked for now, it arrives while the sampling runs.
    let table = &graph.table;
    let feet = feet.filter(|f| (f.lock || f.surface.is_some()) && !table.feet.is_empty());
    let contact_row = feet.as_ref().map(|_| {
        feet_state.prefetch(table.feet.len());
        let row = player.contact_row(table);
        table.prefetch_contacts(row);
        row
    });
    // The joint outputs are written after the sampling, a character's apart from the last's.
    crate::synthesis::prefetch_slice(out);
    player.sample(table, pose, scratch);
    if let Some(fade) = &m.fade {
        fade.apply(player.config.curve, pose);
    }
    let mut ground = ground;
    let mut bad_ground = false;
    // Whether the feet were placed, and how far the pelvis may drop then.
    let mut placed_drop = None;
    if let (Some(f), Some(row)) = (feet, contact_row) {
        table.contacts_into(row, contacts);
        let flat = FlatGround(ground);
        let frame = m.rig.as_ref().map_or(PoseFrame::WORLD, |(r, o)| PoseFrame {
            origin: *o,
            scale: r.retarget.scale,
        });
        let input = GroundInput {
            surface: f.surface.unwrap_or(&flat),
            fallback: ground,
            smooth_body: f.surface.is_some(),
        };
        let config = FootLock {
            enabled: f.lock,
            ..*f.config
        };
        (ground, bad_ground) = place_feet(
            &graph.database.skeleton,
            Legs {
                feet: &table.feet,
                knee_sides: &table.knee_sides,
                toe_floors: &table.toe_floors,
            },
            pose,
            contacts,
            feet_state,
            &config,
            &input,
            frame,
            &f.step,
        );
        placed_drop = Some(config.max_pelvis_drop);
    }
    *root_translation = pose.root_translation;
    *root_rotation = pose.rotations[0];
    if let Some((rig, origin)) = &m.rig {
        // The rig's legs stand where the database's placed toes are.
        let feet = placed_drop.map(|max_drop| {
            toe_ends(&graph.database.skeleton, &table.feet, pose, toes);
            RigFeet {
                toes: toes.as_slice(),
                max_drop,
            }
        });
        rig.pose_into(pose, feet, *origin, ground, rig_scratch, body, out);
        // The joints are the rig's: keep the database skeleton's pose for CharacterPose::pose.
        rig_source.clone_from(pose);
        return bad_ground;
    }
    let sk = &graph.database.skeleton;
    // Root motion: the character entity follows the root on the ground, turned to its facing.
    let root = pose.root_translation;
    let yaw = Quat::from_rotation_y(facing_angle(pose.rotations[0]) as f32);
    body.translation = Vec3::new(root.x, ground, root.z);
    body.rotation = yaw;
    let inv = yaw.conjugate();
    let (rotation, translation) = (
        (inv * pose.rotations[0]).normalize(),
        inv * Vec3::new(0.0, root.y, 0.0),
    );
    out[0] = JointOut {
        rotation,
        rel_rotation: rotation,
        translation,
        rel_translation: translation,
        rel_scale: 1.0,
    };
    // Each joint in its parent's frame, and (for `apply_pose`) relative to the character
    // entity, parents first.
    for &i in sk.topological_order() {
        let local = pose.rotations[i + 1];
        let offset = if pose.offsets.is_empty() {
            sk.bone_offset(i)
        } else {
            pose.offsets[i]
        };
        let translation = local * offset;
        let o = &mut out[i + 1];
        (o.rotation, o.translation) = (local, translation);
        if relative {
            let parent = out[sk.bones()[i].parent.map_or(0, |p| p + 1)];
            out[i + 1].rel_rotation = parent.rel_rotation * local;
            out[i + 1].rel_translation = parent.rel_translation + parent.rel_rotation * translation;
        }
    }
    bad_ground
}
