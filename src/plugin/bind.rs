//! Binding characters to their graph: one entity per joint (spawned, or found among the
//! character's descendants by name), and a player started where the character stands.

use super::components::{Joint, MotionCharacter, MotionDatabase};
use super::motion::{CharacterMotion, CharacterPose, JointOut};
use super::playback::{SampleBuffers, sample_into};
use super::resources::{MotionGraphs, PlaybackConfig, ReadyGraph};
use super::resume::{nearest_in, resume_in};
use super::rig::{CharacterRig, RigBinding, RigUnbound, read_rig};
use crate::ground::{Alignment, facing_angle};
use crate::skeleton::Pose;
use crate::synthesis::{Controller, Player, PlayerConfig};
use bevy::ecs::query::QueryData;
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use glam::Affine3A;
use std::collections::{HashMap, HashSet, VecDeque};
use std::sync::Arc;

/// The hierarchy queries that find a character's existing joints by name.
#[derive(SystemParam)]
pub(crate) struct RigQueries<'w, 's> {
    children: Query<'w, 's, &'static Children>,
    names: Query<'w, 's, &'static Name>,
    parents: Query<'w, 's, &'static ChildOf>,
    transforms: Query<'w, 's, &'static Transform>,
}

/// A character as binding sees it: its request, where it stands, and its playback if bound.
#[derive(QueryData)]
#[query_data(mutable)]
pub(crate) struct Bindable {
    entity: Entity,
    character: Ref<'static, MotionCharacter>,
    transform: &'static Transform,
    motion: Option<(&'static mut CharacterMotion, &'static CharacterPose)>,
    own_rig: Option<Ref<'static, CharacterRig>>,
}

/// Binds new characters (and characters whose graph was rebuilt) to their graph: spawns or
/// finds the joint entities and starts a player where the character stands.
pub(crate) fn bind_characters(
    mut commands: Commands,
    graphs: Res<MotionGraphs>,
    mut chars: Query<Bindable>,
    rig: RigQueries,
    config: Res<PlaybackConfig>,
    databases: Query<&MotionDatabase>,
    mut memory: Local<BindMemory>,
) {
    let BindMemory {
        warned,
        shapes,
        tried,
    } = &mut *memory;
    // Bound characters need a look only when a graph was (re)published or they changed.
    let republished = graphs.is_changed();
    for BindableItem {
        entity,
        character,
        transform,
        motion,
        own_rig,
    } in &mut chars
    {
        let rig_changed = own_rig.as_ref().is_some_and(|r| r.is_changed());
        if motion.is_some() && !republished && !character.is_changed() && !rig_changed {
            continue;
        }
        let Some(graph) = graphs.get(&character.database) else {
            // Waiting for its graph is normal; naming one no database provides is a mistake.
            if !databases.iter().any(|d| d.name == character.database) && warned.insert(entity) {
                let known: Vec<&str> = databases.iter().map(|d| d.name.as_str()).collect();
                warn!(
                    "{entity}: MotionCharacter names database `{}`, but no MotionDatabase has that name (known: {known:?})",
                    character.database
                );
            }
            continue;
        };
        let old = match motion {
            Some((m, _)) if Arc::ptr_eq(&m.graph, graph) && !rig_changed => continue,
            Some((mut m, pose)) if !rig_changed && rebuilt_same_rig(&m.graph, graph) => {
                // The graph was rebuilt: carry on from where the root is now.
                let root = pose.root_translation;
                let origin = Alignment {
                    angle: facing_angle(pose.root_rotation),
                    translation: [root.x as f64, root.z as f64],
                };
                let mut controller = Controller::new(character.seed.map(|s| s ^ graph.generation));
                controller.pace_cache = Some(graph.paces.clone());
                controller.set(m.controller.control.clone());
                let config = m.player.config;
                // Where the same clip frame is still in the graph, go on from it; else from
                // the frame nearest the pose shown now, fading into it.
                let (player, fade) = match resume_in(&m.graph, graph, &m.player, &mut controller) {
                    Some(p) => (p, None),
                    None => nearest_in(&m.graph, graph, &m.player, &mut controller, origin)
                        .map(|(p, f)| (p, Some(f)))
                        .unwrap_or_else(|| {
                            let p = Player::new(
                                &graph.graph,
                                &graph.table,
                                &mut controller,
                                None,
                                origin,
                                config,
                            );
                            (p, None)
                        }),
                };
                m.player = player;
                m.fade = fade;
                m.controller = controller;
                m.graph = graph.clone();
                continue;
            }
            // Another database, or a skeleton that changed: bound afresh on the new
            // skeleton's joints (the old joints and buffers would be indexed by the new one).
            Some((m, _)) => Some((m.joints.clone(), m.spawned.clone())),
            None => None,
        };
        let start = Start {
            entity,
            character: &character,
            transform,
            graph,
            config: &config,
        };
        if let Some(own) = &own_rig {
            // A rig of the character's own: bound once its scene has spawned.
            let count = descendant_count(entity, &rig);
            // A hierarchy that failed to bind is read again only once it has changed; the
            // warning waits a while, as other children may come before the scene's.
            if let Some(t) = tried
                .get_mut(&entity)
                .filter(|t| t.count == count && !rig_changed)
            {
                t.frames += 1;
                // A scene may take a while to load; one that never spawns has likely failed.
                let after = if count == 0 {
                    EMPTY_AFTER_FRAMES
                } else {
                    WARN_AFTER_FRAMES
                };
                if t.frames == after && warned.insert(entity) {
                    warn!("{entity}: CharacterRig not bound: {}", t.reason);
                    if count == 0 {
                        commands.entity(entity).insert(RigUnbound(t.reason.clone()));
                    }
                }
                continue;
            }
            if count == 0 {
                let reason = format!(
                    "nothing under it after {} s: its scene has not spawned (a scene that failed \
                     to load, e.g. a glTF whose Draco-compressed mesh Bevy's loader cannot \
                     decode, never will); without a CharacterRig the character moves on the \
                     database's own skeleton",
                    EMPTY_AFTER_FRAMES / 60
                );
                tried.insert(
                    entity,
                    Tried {
                        count,
                        frames: 0,
                        reason,
                    },
                );
                continue;
            }
            let descendants = rig_descendants(entity, &rig);
            match bind_rig(own, graph, (entity, &descendants), shapes) {
                Ok(binding) => {
                    warned.remove(&entity);
                    tried.remove(&entity);
                    commands.entity(entity).remove::<RigUnbound>();
                    start_on_rig(&mut commands, start, binding, old);
                }
                Err(reason) => {
                    commands.entity(entity).insert(RigUnbound(reason.clone()));
                    let failed = Tried {
                        count,
                        frames: 0,
                        reason,
                    };
                    tried.insert(entity, failed);
                }
            }
            continue;
        }
        if own_rig.is_none() && tried.remove(&entity).is_some() {
            // Its rig was taken off (one that never bound): the reason is gone with it.
            warned.remove(&entity);
            commands.entity(entity).remove::<RigUnbound>();
        }
        bind_afresh(&mut commands, start, &rig, old);
    }
    // Characters despawned (or no longer characters) are forgotten.
    if !tried.is_empty() {
        tried.retain(|e, _| chars.contains(*e));
    }
    if !warned.is_empty() {
        warned.retain(|e| chars.contains(*e));
    }
}

/// What binding remembers from frame to frame: characters warned about, the rig bindings
/// characters share (by rig shape and graph), and how many entities each unbound rig had
/// when it last failed.
#[derive(Default)]
pub(crate) struct BindMemory {
    warned: HashSet<Entity>,
    shapes: Vec<(u64, Arc<RigBinding>)>,
    tried: HashMap<Entity, Tried>,
}

/// An unbound rig: how many entities its hierarchy had when binding failed, for how many
/// frames since, and why.
struct Tried {
    count: usize,
    frames: u32,
    reason: String,
}

/// How many frames a rig stays unbound, its hierarchy unchanged, before the log says so (two
/// seconds at 60 Hz; [`RigUnbound`] says so at once).
const WARN_AFTER_FRAMES: u32 = 120;

/// How many frames a rig with nothing under it (its scene not spawned) waits before the log
/// and [`RigUnbound`] say so (ten seconds at 60 Hz: a large scene may load for seconds).
const EMPTY_AFTER_FRAMES: u32 = 600;

/// A rig's binding and its entities, hips first.
type BoundRig = (Arc<RigBinding>, Vec<Entity>);

/// Whether `new` is `old`'s database rebuilt on the same joints (names and parents), so a
/// character carries on with its joints and buffers.
fn rebuilt_same_rig(old: &ReadyGraph, new: &ReadyGraph) -> bool {
    let (a, b) = (&old.database.skeleton, &new.database.skeleton);
    old.name == new.name && a.hierarchy_difference(b).is_none()
}

/// Binds `entity` to `graph`: finds its joints among its descendants by name or spawns them,
/// and starts a player where it stands. `old` holds the joints of a previous binding and which
/// the plugin spawned: those the new skeleton names again are reused (re-parented), the rest
/// despawned; the character's own joints lose their `Joint` marker.
fn bind_afresh(
    commands: &mut Commands,
    start: Start,
    rig: &RigQueries,
    old: Option<(Vec<Entity>, Vec<bool>)>,
) {
    let entity = start.entity;
    let sk = &start.graph.database.skeleton;
    let n = sk.joint_count();
    let (old_joints, old_spawned) = old.unwrap_or_default();
    let ours: HashSet<Entity> = old_joints
        .iter()
        .zip(&old_spawned)
        .filter(|(_, s)| **s)
        .map(|(e, _)| *e)
        .collect();
    // Joints the character already has, by name.
    let mut found: HashMap<String, Entity> = HashMap::new();
    let mut stack = vec![entity];
    while let Some(e) = stack.pop() {
        if let Ok(kids) = rig.children.get(e) {
            for &k in kids {
                if let Ok(name) = rig.names.get(k) {
                    found.insert(name.as_str().to_string(), k);
                }
                stack.push(k);
            }
        }
    }
    let mut joints: Vec<Entity> = Vec::with_capacity(n);
    let mut spawned: Vec<bool> = Vec::with_capacity(n);
    let mut direct = true;
    for j in 0..n {
        let name = sk.joint_name(j).to_string();
        let parent = sk.joint_parent(j).map_or(entity, |p| joints[p]);
        let (e, own) = match found.get(&name) {
            Some(&e) if ours.contains(&e) => {
                // One of the plugin's from the last binding: it follows the new hierarchy.
                commands.entity(e).insert(ChildOf(parent));
                (e, true)
            }
            Some(&e) => {
                // A rig of the user's may put other nodes between joints.
                direct &= rig.parents.get(e).is_ok_and(|c| c.parent() == parent);
                (e, false)
            }
            None => (
                commands
                    .spawn((Name::new(name), Transform::default(), ChildOf(parent)))
                    .id(),
                true,
            ),
        };
        commands.entity(e).insert(Joint {
            character: entity,
            index: j as u16,
        });
        joints.push(e);
        spawned.push(own);
    }
    // Last, so the joints reused above have been moved out from under them.
    for (&e, &own) in old_joints.iter().zip(&old_spawned) {
        if joints.contains(&e) {
            continue;
        }
        if own {
            commands.entity(e).despawn();
        } else {
            commands.entity(e).remove::<Joint>();
        }
    }
    let mut joint_children = vec![0u16; n + 1];
    for j in 0..n {
        joint_children[sk.joint_parent(j).unwrap_or(n)] += 1;
    }
    let bound = Bound {
        joints,
        spawned,
        direct,
        joint_children,
        rig: None,
    };
    start_playing(commands, start, bound);
}

/// A character's joints as binding found or spawned them.
struct Bound {
    joints: Vec<Entity>,
    /// Which of them the plugin spawned.
    spawned: Vec<bool>,
    /// Whether each joint's parent is its parent joint, the root's the character.
    direct: bool,
    /// How many joints hang under each joint, then under the character.
    joint_children: Vec<u16>,
    /// The character's own rig and where it was bound.
    rig: Option<(Arc<RigBinding>, Vec3)>,
}

/// Starts a player where `start.entity` stands, on `bound` joints, and samples its first pose.
fn start_playing(commands: &mut Commands, start: Start, bound: Bound) {
    let Start {
        entity,
        character,
        transform,
        graph,
        config,
    } = start;
    let origin = Alignment {
        angle: facing_angle(transform.rotation),
        translation: [
            transform.translation.x as f64,
            transform.translation.z as f64,
        ],
    };
    let mut controller = Controller::new(character.seed);
    controller.pace_cache = Some(graph.paces.clone());
    let player = Player::new(
        &graph.graph,
        &graph.table,
        &mut controller,
        None,
        origin,
        PlayerConfig {
            curve: config.curve,
            blend: config.blend,
            transitions: config.transitions,
            ..Default::default()
        },
    );
    let n = bound.joints.len();
    let m = CharacterMotion {
        graph: graph.clone(),
        player,
        controller,
        pending: 0.0,
        joints: bound.joints,
        spawned: bound.spawned,
        recent: VecDeque::new(),
        fade: None,
        rig: bound.rig,
    };
    let rest = Pose::rest(&graph.database.skeleton);
    let mut pose = CharacterPose {
        root_translation: rest.root_translation,
        root_rotation: rest.rotations[0],
        out: vec![JointOut::default(); n],
        bone_offsets: graph.database.skeleton.has_bone_translation(),
        rig_source: Pose::default(),
        body: *transform,
        posed: false,
        body_global: Affine3A::IDENTITY,
        direct: bound.direct,
        joint_children: bound.joint_children,
        plain: true,
        attachments: None,
        propagate_attachments: false,
        feet: Default::default(),
    };
    let ground = transform.translation.y;
    sample_into(
        &m,
        &mut pose,
        ground,
        true,
        &mut SampleBuffers::default(),
        None,
    );
    commands.entity(entity).insert((m, pose));
}

/// How many entities are under `entity` (what an unbound rig is watched by, without reading
/// their names every frame).
fn descendant_count(entity: Entity, rig: &RigQueries) -> usize {
    let (mut n, mut stack) = (0, vec![entity]);
    while let Some(e) = stack.pop() {
        if let Ok(kids) = rig.children.get(e) {
            n += kids.len();
            stack.extend(kids.iter());
        }
    }
    n
}

/// Every entity under `entity` as `(entity, name, parent, transform)`.
fn rig_descendants(entity: Entity, rig: &RigQueries) -> Vec<(Entity, String, Entity, Transform)> {
    let mut descendants = Vec::new();
    let mut stack = vec![entity];
    while let Some(e) = stack.pop() {
        if let Ok(kids) = rig.children.get(e) {
            for &k in kids {
                let name = rig
                    .names
                    .get(k)
                    .map_or(String::new(), |n| n.as_str().to_string());
                let t = rig.transforms.get(k).copied().unwrap_or_default();
                descendants.push((k, name, e, t));
                stack.push(k);
            }
        }
    }
    descendants
}

/// The rig under the character (its `descendants`) bound to `graph`'s skeleton, with its
/// entities; why not, in one line. A rig shaped as one bound before on the same graph shares
/// that binding (`shapes`).
fn bind_rig(
    own: &CharacterRig,
    graph: &Arc<ReadyGraph>,
    (entity, descendants): (Entity, &[(Entity, String, Entity, Transform)]),
    shapes: &mut Vec<(u64, Arc<RigBinding>)>,
) -> Result<BoundRig, String> {
    let Some(nodes) = read_rig(entity, descendants) else {
        return Err(format!(
            "its {} descendants hold no two thighs under a common hips joint (thighs are \
             named with femur, UpLeg, UpperLeg or Thigh)",
            descendants.len()
        ));
    };
    let key = nodes.shape_key(&own.pairs) ^ (Arc::as_ptr(graph) as usize as u64).rotate_left(17);
    // Bindings no character holds any more are let go.
    shapes.retain(|(_, b)| Arc::strong_count(b) > 1);
    if let Some((_, b)) = shapes.iter().find(|(k, _)| *k == key) {
        return Ok((b.clone(), nodes.entities));
    }
    let db = &graph.database;
    let first: Vec<Pose> = db.clips.first().map_or(Vec::new(), |c| c.poses());
    let binding = Arc::new(RigBinding::new(
        &db.skeleton,
        &graph.table.feet,
        &first,
        &nodes,
        &own.pairs,
    )?);
    shapes.push((key, binding.clone()));
    Ok((binding, nodes.entities))
}

/// What starting a character's playback needs.
struct Start<'a> {
    entity: Entity,
    character: &'a MotionCharacter,
    transform: &'a Transform,
    graph: &'a Arc<ReadyGraph>,
    config: &'a PlaybackConfig,
}

/// Starts `start.entity` on its own rig: the rig's entities are its joints; joints the
/// runtime spawned for an earlier binding are despawned.
fn start_on_rig(
    commands: &mut Commands,
    start: Start,
    (binding, entities): BoundRig,
    old: Option<(Vec<Entity>, Vec<bool>)>,
) {
    let entity = start.entity;
    let (old_joints, old_spawned) = old.unwrap_or_default();
    for (&e, &own) in old_joints.iter().zip(&old_spawned) {
        if own {
            commands.entity(e).despawn();
        } else if !entities.contains(&e) {
            commands.entity(e).remove::<Joint>();
        }
    }
    for (k, &e) in entities.iter().enumerate() {
        commands.entity(e).insert(Joint {
            character: entity,
            index: k as u16,
        });
    }
    // Joint globals are written from the rig's body-relative transforms; the scene and
    // armature nodes above the hips are propagated as attachments.
    let bound = Bound {
        spawned: vec![false; entities.len()],
        joints: entities,
        direct: true,
        joint_children: binding.children.clone(),
        rig: Some((binding, start.transform.translation)),
    };
    start_playing(commands, start, bound);
}
