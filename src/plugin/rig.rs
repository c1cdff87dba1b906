//! Characters with their own rig: a glTF scene (or any hierarchy of named entities) under the
//! character entity, driven through a joint map instead of joints spawned on the database's
//! skeleton ([`crate::retarget`]).
//!
//! At binding, the rig's joints are read off the hierarchy: the hips are the deepest entity
//! above both thighs, and every entity under them is a joint, its rest pose the `Transform`s it
//! was spawned with. They become a skeleton (one bone per joint, from the joint to its first
//! child, in the character's frame; further children hang from link bones, as BVH joints do),
//! which the database's skeleton is retargeted onto. Each frame the sampled pose's world
//! rotations are carried across and written to the rig's entities as local `Transform`s; the
//! root's travel is scaled by the leg-length ratio about where the character was bound, and
//! the goals a game gives (speeds, targets, paths) are in the character's own metres.

use super::rig_legs::{RigLeg, ankle_goal, rig_legs, solve_rig_leg};
use crate::retarget::{JointMap, Retarget, reference_pose};
use crate::skeleton::{Foot, Pose, Skeleton, is_thigh, skeleton_of_nodes};
use crate::synthesis::PoseFrame;
use bevy::prelude::*;
use glam::{Affine3A, Quat, Vec3};

/// Put on a [`super::MotionCharacter`] whose descendants are its own rig (a glTF scene), or
/// naming a skeleton asset (an `.asf`) to spawn as its rig: the runtime drives those
/// joints through a joint map instead of spawning the database's. It binds once the hierarchy
/// holds two thighs (a scene spawns a few frames after the entity).
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct CharacterRig {
    /// `(database bone, rig joint)` name pairs over those found by body part (an empty
    /// database bone leaves the rig joint at rest).
    pub pairs: Vec<(String, String)>,
    /// A skeleton to spawn under the character as its rig
    /// ([`super::rig_spawn::spawn_skeleton_rig`]); `None`: the character's descendants are.
    pub skeleton: Option<Handle<super::SkeletonAsset>>,
}

impl CharacterRig {
    /// The rig a skeleton asset makes.
    pub fn skeleton(handle: Handle<super::SkeletonAsset>) -> Self {
        Self {
            pairs: Vec::new(),
            skeleton: Some(handle),
        }
    }

    /// With a `(database bone, rig joint)` pair.
    pub fn with_pair(mut self, source: impl Into<String>, target: impl Into<String>) -> Self {
        self.pairs.push((source.into(), target.into()));
        self
    }
}

/// On a character whose [`CharacterRig`] has not bound, why: the rig's hierarchy has spawned
/// but holds no two thighs a name rule knows (`LeftUpLeg`, `UpperLeg_L`, `lfemur`,
/// `mixamorig:LeftUpLeg`, …), or its joints could not be mapped. Removed when it binds; binding
/// tries again whenever the `CharacterRig` or the number of entities under the character
/// changes. Before its scene spawns a character has no descendants and waits, without this,
/// for ten seconds; then this says its scene has not spawned (one that failed to load never
/// will: take the `CharacterRig` off and the character moves on the database's skeleton).
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
pub struct RigUnbound(pub String);

/// How a rig is driven (made at binding; shared by every character whose rig has the same
/// names and rest transforms on the same graph, so a crowd of one model reads one copy).
#[derive(Debug)]
pub(crate) struct RigBinding {
    /// The database skeleton onto the rig's skeleton.
    pub(crate) retarget: Retarget,
    /// For each of the rig's entities (hips first, parents before children, as
    /// [`RigNodes::entities`]): its parent's index (`None` for the hips), the target
    /// joint that carries its rotation, its rest world rotation (character frame) and its rest
    /// local translation.
    pub(crate) parent: Vec<Option<usize>>,
    pub(crate) joint: Vec<usize>,
    pub(crate) rest_world: Vec<Quat>,
    pub(crate) rest_translation: Vec<Vec3>,
    /// Each entity's scale (uniform: its `Transform`'s x), times the armature's for the hips.
    pub(crate) scale: Vec<f32>,
    /// The rest transform from the character entity to the hips' parent (scene and armature
    /// nodes), inverted: its rotation, translation and (uniform) scale.
    pub(crate) above_hips_inverse: (Quat, Vec3, f32),
    /// How many rig joints hang under each entity, then under the character entity (the
    /// runtime's attachment bookkeeping: other children are propagated).
    pub(crate) children: Vec<u16>,
    /// The rig's legs, solved onto the database's placed feet ([`super::rig_legs`]), and the
    /// entities whose world positions their solve reads.
    pub(crate) legs: Vec<RigLeg>,
    pub(crate) leg_path: Vec<usize>,
}

/// A rig read off the hierarchy: each entity with its name, parent (index) and rest local
/// transform, hips first.
#[derive(Debug)]
pub(crate) struct RigNodes {
    pub(crate) entities: Vec<Entity>,
    pub(crate) names: Vec<String>,
    pub(crate) parent: Vec<Option<usize>>,
    pub(crate) local: Vec<Transform>,
    /// Rest transform from the character entity to the hips' parent.
    pub(crate) above_hips: Affine3A,
    /// Whether the hips hang right under the character entity (no scene or armature node).
    pub(crate) hips_under_character: bool,
}

/// The rig under `character`: descendants as `(entity, name, parent entity, transform)`.
/// `None` until two thighs are among them.
pub(crate) fn read_rig(
    character: Entity,
    descendants: &[(Entity, String, Entity, Transform)],
) -> Option<RigNodes> {
    // Binding looks again every frame until the scene has spawned: lookups by entity, not scans.
    let at: std::collections::HashMap<Entity, usize> = descendants
        .iter()
        .enumerate()
        .map(|(i, d)| (d.0, i))
        .collect();
    let find = |e: Entity| at.get(&e).map(|&i| &descendants[i]);
    let parent_of = |e: Entity| find(e).map(|d| d.2);
    let chain = |mut e: Entity| {
        let mut up = vec![e];
        while let Some(p) = parent_of(e) {
            up.push(p);
            e = p;
        }
        up
    };
    let thighs: Vec<Entity> = descendants
        .iter()
        .filter(|d| is_thigh(&d.1))
        .map(|d| d.0)
        .collect();
    let [a, b, ..] = thighs.as_slice() else {
        return None;
    };
    // The deepest entity above both thighs.
    let (ca, cb) = (chain(*a), chain(*b));
    let hips = *ca.iter().skip(1).find(|e| cb.contains(e))?;
    if hips == character {
        return None;
    }
    let mut entities = vec![hips];
    let mut parent = vec![None];
    let mut at = 0;
    while at < entities.len() {
        let e = entities[at];
        for d in descendants.iter().filter(|d| d.2 == e) {
            entities.push(d.0);
            parent.push(Some(at));
        }
        at += 1;
    }
    let names = entities
        .iter()
        .map(|&e| find(e).map(|d| d.1.clone()).unwrap_or_default())
        .collect();
    let local = entities
        .iter()
        .map(|&e| find(e).map(|d| d.3).unwrap_or_default())
        .collect();
    let mut above_hips = Affine3A::IDENTITY;
    for e in chain(hips).iter().skip(1).rev() {
        if *e != character
            && let Some(d) = find(*e)
        {
            above_hips *= d.3.compute_affine();
        }
    }
    Some(RigNodes {
        entities,
        names,
        parent,
        local,
        above_hips,
        hips_under_character: parent_of(hips) == Some(character),
    })
}

/// The skeleton of a rig (see the module documentation), in metres of the character's frame,
/// and for each node the joint that carries its rotation.
fn rig_skeleton(nodes: &RigNodes) -> Result<(Skeleton, Vec<usize>), String> {
    let n = nodes.entities.len();
    // Rest world position, rotation and (uniform) scale of each node, in the character's frame.
    let mut world = vec![(Vec3::ZERO, Quat::IDENTITY, 1.0f32); n];
    for k in 0..n {
        let l = &nodes.local[k];
        world[k] = match nodes.parent[k] {
            None => {
                let (scale, rot, pos) =
                    (nodes.above_hips * l.compute_affine()).to_scale_rotation_translation();
                (pos, rot, scale.x)
            }
            Some(p) => {
                let (pp, pr, ps) = world[p];
                (
                    pp + pr * (l.translation * ps),
                    pr * l.rotation,
                    ps * l.scale.x,
                )
            }
        };
    }
    let positions: Vec<Vec3> = world.iter().map(|w| w.0).collect();
    skeleton_of_nodes(&nodes.names, &nodes.parent, &positions)
}

impl RigBinding {
    /// Binds `nodes` to a database skeleton `source` whose first clip is `first` (for its
    /// reference pose) and whose feet (the pose table's) are `source_feet`, with the user's
    /// name `pairs`.
    pub(crate) fn new(
        source: &Skeleton,
        source_feet: &[Foot],
        first: &[Pose],
        nodes: &RigNodes,
        pairs: &[(String, String)],
    ) -> Result<RigBinding, String> {
        let (target, joint) = rig_skeleton(nodes)?;
        let map = JointMap::new(source, &target, pairs).map_err(|e| e.to_string())?;
        let retarget = Retarget::with_references(
            source,
            &reference_pose(source, first),
            &target,
            &Pose::rest(&target),
            map,
        );
        let n = nodes.entities.len();
        let mut rest_world = vec![Quat::IDENTITY; n];
        for k in 0..n {
            let r = nodes.local[k].rotation;
            rest_world[k] = match nodes.parent[k] {
                None => nodes.above_hips.to_scale_rotation_translation().1 * r,
                Some(p) => rest_world[p] * r,
            };
        }
        let above_scale = nodes.above_hips.to_scale_rotation_translation().0.x;
        let scale = (0..n)
            .map(|k| nodes.local[k].scale.x * if k == 0 { above_scale } else { 1.0 })
            .collect();
        let mut children: Vec<u16> = (0..n)
            .map(|k| nodes.parent.iter().filter(|p| **p == Some(k)).count() as u16)
            .collect();
        children.push(u16::from(nodes.hips_under_character));
        let (legs, leg_path) = rig_legs(
            &retarget.target,
            &joint,
            &nodes.parent,
            &retarget.map.source_of,
            source_feet,
        );
        Ok(RigBinding {
            retarget,
            parent: nodes.parent.clone(),
            joint,
            rest_world,
            rest_translation: nodes.local.iter().map(|t| t.translation).collect(),
            scale,
            above_hips_inverse: {
                let (scale, rotation, translation) =
                    nodes.above_hips.inverse().to_scale_rotation_translation();
                (rotation, translation, scale.x)
            },
            children,
            legs,
            leg_path,
        })
    }
}

/// Storage [`RigBinding::pose_into`] reuses.
#[derive(Default)]
pub(crate) struct RigScratch {
    source: Vec<Quat>,
    target: Vec<Quat>,
    world: Vec<Quat>,
    /// The world position and scale of each entity a leg's solve reads.
    at: Vec<Vec3>,
    scale: Vec<f32>,
}

impl RigBinding {
    /// The rig's local transforms for a sampled `pose` of the database skeleton (its rotations
    /// local, as the player samples them; the root in the world), written into `out` (one per
    /// entity); `body` receives the character entity's transform (on the ground at `ground`,
    /// turned to the pose's facing). The root's travel is scaled about `origin`. With `feet`
    /// (the database's feet as placed), the rig's legs are solved to put its toes there.
    #[allow(
        clippy::too_many_arguments,
        reason = "the pose and its placed toes, where it travels from and stands, the outputs"
    )]
    pub(crate) fn pose_into(
        &self,
        pose: &Pose,
        feet: Option<RigFeet>,
        origin: Vec3,
        ground: f32,
        scratch: &mut RigScratch,
        body: &mut Transform,
        out: &mut [super::joint_out::JointOut],
    ) {
        let source = &self.retarget.source;
        let sw = &mut scratch.source;
        sw.resize(source.joint_count(), Quat::IDENTITY);
        sw[0] = pose.rotations[0];
        for &i in source.topological_order() {
            let parent = source.bones()[i].parent.map_or(0, |p| p + 1);
            sw[i + 1] = sw[parent] * pose.rotations[i + 1];
        }
        self.retarget.world_rotations(sw, &mut scratch.target);
        let frame = PoseFrame {
            origin,
            scale: self.retarget.scale,
        };
        let travel = frame.place(pose.root_translation, 0.0);
        let yaw = Quat::from_rotation_y(crate::ground::facing_angle(pose.rotations[0]) as f32);
        body.translation = Vec3::new(travel.x, ground, travel.z);
        body.rotation = yaw;
        let inv = yaw.conjugate();
        let n = self.parent.len();
        let world = &mut scratch.world;
        world.clear();
        world.extend((0..n).map(|e| scratch.target[self.joint[e]] * self.rest_world[e]));
        let mut travel = travel;
        if let Some(feet) = feet.filter(|_| !self.legs.is_empty()) {
            travel.y -= self.solve_legs(feet, frame, ground, travel, yaw * Vec3::Z, scratch);
        }
        let world = &scratch.world;
        for e in 0..n {
            let w = world[e];
            let o = match self.parent[e] {
                None => {
                    let (rel_rotation, rel_translation) = (inv * w, Vec3::new(0.0, travel.y, 0.0));
                    // Under the armature: its inverse applied to the body-relative transform.
                    let (ar, at, a_scale) = self.above_hips_inverse;
                    let (rotation, translation) =
                        (ar * rel_rotation, at + ar * (rel_translation * a_scale));
                    super::joint_out::JointOut {
                        rotation,
                        rel_rotation,
                        translation,
                        rel_translation,
                        rel_scale: self.scale[0],
                    }
                }
                Some(p) => {
                    let up = out[p];
                    let rotation = world[p].conjugate() * w;
                    let translation = self.rest_translation[e];
                    super::joint_out::JointOut {
                        rotation,
                        rel_rotation: up.rel_rotation * rotation,
                        translation,
                        rel_translation: up.rel_translation
                            + up.rel_rotation * (translation * up.rel_scale),
                        rel_scale: up.rel_scale * self.scale[e],
                    }
                }
            };
            out[e] = o;
        }
    }

    /// Turns `scratch.world` (the entities' world rotations) so each leg's toe end stands on
    /// the database's (`feet.toes[leg.source]`, placed by `frame`, the pose's floor at
    /// `ground`), the hips (at `travel` above `ground`) lowered as far as the leg that falls
    /// shortest needs, at most `feet.max_drop`: a rig whose hip joints sit higher on its hips
    /// than the database's, scaled, would otherwise stand on straight legs short of its toes.
    /// Returns how far the hips were lowered. The body faces `forward`.
    fn solve_legs(
        &self,
        feet: RigFeet,
        frame: PoseFrame,
        ground: f32,
        travel: Vec3,
        forward: Vec3,
        scratch: &mut RigScratch,
    ) -> f32 {
        let n = self.parent.len();
        let RigScratch {
            target,
            world,
            at,
            scale,
            ..
        } = scratch;
        // World positions of the legs' joints and what is above them, parents first (each
        // entity's scale carried down as `apply_pose` writes it).
        at.resize(n, Vec3::ZERO);
        scale.resize(n, 0.0);
        for &e in &self.leg_path {
            (at[e], scale[e]) = match self.parent[e] {
                None => (
                    Vec3::new(travel.x, ground + travel.y, travel.z),
                    self.scale[0],
                ),
                Some(p) => (
                    at[p] + world[p] * (self.rest_translation[e] * scale[p]),
                    scale[p] * self.scale[e],
                ),
            };
        }
        let mut goals = [None; 4];
        let mut drop: f32 = 0.0;
        for (leg, g) in self.legs.iter().zip(&mut goals) {
            let Some(&[ball, toe]) = feet.toes.get(leg.source) else {
                continue;
            };
            // Toe end on toe end; a rig whose toes end at their joint (no end node) has its
            // ball on the database's ball.
            let point = if leg.toe_end.length_squared() > 1e-12 {
                toe
            } else {
                ball
            };
            let (t, d) = ankle_goal(leg, at, target[leg.toes_joint], frame.place(point, ground));
            *g = Some(t);
            drop = drop.max(d);
        }
        let drop = drop.min(feet.max_drop.max(0.0));
        if drop > 0.0 {
            for &e in &self.leg_path {
                at[e].y -= drop;
            }
        }
        for (leg, g) in self.legs.iter().zip(goals) {
            let Some((hip, knee)) = g.and_then(|t| solve_rig_leg(leg, at, forward, t)) else {
                continue;
            };
            // What hangs from the thigh turns with it, from the shin with the shin; the foot
            // and below keep their world rotations.
            for (part, t) in [(&leg.thigh_part, hip), (&leg.shin_part, knee)] {
                for &e in part {
                    world[e] = (t * world[e]).normalize();
                }
            }
        }
        drop
    }
}

/// The database's feet as placed, for a rig's legs ([`RigBinding::pose_into`]).
#[derive(Clone, Copy)]
pub(crate) struct RigFeet<'a> {
    /// Each foot's ball and toe end (pose coordinates, one pair per foot of the pose table).
    pub(crate) toes: &'a [[Vec3; 2]],
    /// How far (m, the rig's) the hips may be lowered for the legs to reach.
    pub(crate) max_drop: f32,
}

impl RigNodes {
    /// What makes two rigs drive alike: names, parents and rest transforms (bit for bit).
    pub(crate) fn shape_key(&self, pairs: &[(String, String)]) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.names.hash(&mut h);
        self.parent.hash(&mut h);
        self.hips_under_character.hash(&mut h);
        pairs.hash(&mut h);
        let bits = |v: &[f32], h: &mut std::collections::hash_map::DefaultHasher| {
            v.iter().for_each(|x| x.to_bits().hash(h));
        };
        for t in &self.local {
            bits(&t.translation.to_array(), &mut h);
            bits(&t.rotation.to_array(), &mut h);
            bits(&t.scale.to_array(), &mut h);
        }
        bits(&self.above_hips.to_cols_array(), &mut h);
        h.finish()
    }
}
