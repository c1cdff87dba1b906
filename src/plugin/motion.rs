//! A bound character's state, in two components: [`CharacterMotion`], its public playback state
//! (graph, player, controller, joints), and [`CharacterPose`], the pose sampled this frame and
//! what the transform writes need, which only the runtime's systems change.

pub(crate) use super::joint_out::JointOut;
use super::resources::ReadyGraph;
use crate::graph::FrameRef;
use crate::skeleton::Pose;
use crate::synthesis::{Controller, Player, TakenEdge};
use bevy::prelude::*;
use glam::{Affine3A, Quat, Vec3};
use std::collections::VecDeque;
use std::sync::Arc;

/// How many of the last transitions [`CharacterMotion::recent_transitions`] keeps.
pub(crate) const RECENT_TRANSITIONS: usize = 8;

/// A bound character's playback state (added by the runtime when the character's graph is
/// ready).
#[derive(Component)]
pub struct CharacterMotion {
    pub(crate) graph: Arc<ReadyGraph>,
    pub(crate) player: Player,
    pub(crate) controller: Controller,
    /// Mocap frames to play at the next play step.
    pub(crate) pending: f64,
    /// The joint entities.
    pub(crate) joints: Vec<Entity>,
    /// Which of them the plugin spawned (the others were the character's own, found by name).
    pub(crate) spawned: Vec<bool>,
    /// The last transitions taken, newest last (at most [`RECENT_TRANSITIONS`]).
    pub(crate) recent: VecDeque<TakenEdge>,
    /// Fading from the pose shown when the graph was rebuilt under the character.
    pub(crate) fade: Option<super::resume::Fade>,
    /// The character's own rig ([`super::CharacterRig`]) and where it was bound (its travel is
    /// scaled about there).
    pub(crate) rig: Option<(Arc<super::rig::RigBinding>, Vec3)>,
}

impl CharacterMotion {
    /// The graph being played.
    pub fn graph(&self) -> &Arc<ReadyGraph> {
        &self.graph
    }

    /// The node being played.
    pub fn node(&self) -> usize {
        self.player.node()
    }

    /// The clip frame being played.
    pub fn frame(&self) -> FrameRef {
        self.player.frame()
    }

    /// Whether a transition is being blended.
    pub fn blending(&self) -> bool {
        self.player.blending()
    }

    /// The last transitions taken, newest last.
    pub fn recent_transitions(&self) -> impl Iterator<Item = &TakenEdge> {
        self.recent.iter()
    }

    /// The joint entities (index as [`super::Joint::index`]): the database skeleton's, or a
    /// [`super::CharacterRig`]'s, hips first.
    pub fn joints(&self) -> &[Entity] {
        &self.joints
    }

    /// Mocap frames played since the character was bound.
    pub fn clock(&self) -> f64 {
        self.player.clock()
    }

    /// What decides the character's next moves now: its [`Controller::control`] (the control
    /// component that won, by the precedence [`super::MovementInput`], [`super::FollowPath`],
    /// [`super::SteerTarget`], [`super::SteerHeading`], else a random walk) and
    /// [`Controller::speed`] (from [`super::DesiredSpeed`] or the stick's pace), in the
    /// database's metres, as the last play step set them.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
}

/// A bound character's sampled pose and the bookkeeping of its transform writes. Read it for
/// the pose ([`CharacterPose::pose`]); the runtime alone writes it.
#[derive(Component, Default)]
pub struct CharacterPose {
    /// The pose's root position and rotation (world).
    pub(crate) root_translation: Vec3,
    pub(crate) root_rotation: Quat,
    /// What the joint writes put on each joint (index as [`super::Joint::index`]), one cache
    /// line each.
    pub(crate) out: Vec<JointOut>,
    /// Whether the database skeleton's bones translate (its poses carry bone offsets).
    pub(crate) bone_offsets: bool,
    /// For a character on its own rig, the sampled pose of the database skeleton (what `out`,
    /// the rig's joints, no longer holds); empty otherwise.
    pub(crate) rig_source: Pose,
    /// The character entity's own transform (root motion).
    pub(crate) body: Transform,
    /// Sampled since the pose was last written to the entities.
    pub(crate) posed: bool,
    /// The character entity's world transform, as last written.
    pub(crate) body_global: Affine3A,
    /// Whether the joint entities form the skeleton's hierarchy directly under the character
    /// entity (each joint's parent is its parent joint), so their `GlobalTransform`s can be
    /// written from [`JointOut`]'s relative transforms.
    pub(crate) direct: bool,
    /// How many joints hang under each joint (index as [`super::Joint::index`]); the character
    /// entity's own count is at the end.
    pub(crate) joint_children: Vec<u16>,
    /// Whether this frame's pose was left to Bevy's propagation.
    pub(crate) plain: bool,
    /// Whether some joint has children that are not joints (meshes, props); `None` when a
    /// child was attached to or detached from a joint since it was last found out.
    pub(crate) attachments: Option<bool>,
    /// Whether this frame's writes must also propagate to what hangs under the joints or
    /// beside them.
    pub(crate) propagate_attachments: bool,
    /// Its feet's locks and the ground under it, from frame to frame.
    pub(crate) feet: crate::synthesis::FeetState,
}

impl CharacterPose {
    /// The character's current pose on its graph's skeleton (the database's), in world
    /// coordinates, as `forward_kinematics` takes it with that skeleton. For a character on its
    /// own rig ([`super::CharacterRig`]) too: the motion as sampled, before it is carried onto
    /// the rig (whose joints are the character's entities).
    pub fn pose(&self) -> Pose {
        if !self.rig_source.rotations.is_empty() {
            return self.rig_source.clone();
        }
        let mut rotations = vec![self.root_rotation];
        rotations.extend(self.out.iter().skip(1).map(|o| o.rotation));
        let offsets = if self.bone_offsets {
            self.out
                .iter()
                .skip(1)
                .map(|o| o.rotation.conjugate() * o.translation)
                .collect()
        } else {
            Vec::new()
        };
        Pose {
            root_translation: self.root_translation,
            rotations,
            offsets,
        }
    }
}
