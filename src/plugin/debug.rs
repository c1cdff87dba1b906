//! Debug drawing with gizmos (feature `debug-gizmos`): skeleton lines, root trails, planned
//! paths and steering targets, and a ring marking each character's current node.

use super::components::{FollowPath, Joint, SteerTarget};
use super::motion::CharacterMotion;
use bevy::ecs::query::QueryData;
use bevy::prelude::*;
use std::collections::VecDeque;

/// Draws every character's skeleton (lines between joints), its root trail, its planned path or
/// steering target, and a ring under it coloured by its current node (the colour changes at
/// every node). Runs in `PostUpdate` after transform propagation.
#[derive(Debug, Clone, Copy)]
pub struct MotionGraphDebugPlugin {
    /// Root positions kept in each trail.
    pub trail: usize,
}

impl Default for MotionGraphDebugPlugin {
    fn default() -> Self {
        Self { trail: 240 }
    }
}

/// The gizmo config group [`MotionGraphDebugPlugin`] draws into: turn it off, or change its
/// line width or depth bias, through `GizmoConfigStore` without touching other gizmos.
#[derive(Default, Reflect, GizmoConfigGroup)]
#[reflect(Default)]
pub struct MotionGraphGizmos;

/// A character's recent root positions (added by [`MotionGraphDebugPlugin`]).
#[derive(Component, Debug, Clone, Default)]
pub(crate) struct RootTrail(pub(crate) VecDeque<Vec3>);

#[derive(Resource, Clone, Copy)]
struct TrailLength(usize);

impl Plugin for MotionGraphDebugPlugin {
    fn build(&self, app: &mut App) {
        app.init_gizmo_group::<MotionGraphGizmos>()
            .insert_resource(TrailLength(self.trail))
            .add_systems(
                PostUpdate,
                draw.after(bevy::transform::TransformSystems::Propagate),
            );
    }
}

/// What the debug drawing reads of a character.
#[derive(QueryData)]
#[query_data(mutable)]
struct Drawn {
    entity: Entity,
    motion: &'static CharacterMotion,
    global: &'static GlobalTransform,
    trail: Option<&'static mut RootTrail>,
    path: Option<&'static FollowPath>,
    target: Option<&'static SteerTarget>,
}

fn draw(
    mut commands: Commands,
    mut gizmos: Gizmos<MotionGraphGizmos>,
    len: Res<TrailLength>,
    mut chars: Query<Drawn>,
    joints: Query<&GlobalTransform, With<Joint>>,
) {
    for c in &mut chars {
        let DrawnItem {
            entity,
            motion: m,
            global: body,
            trail,
            path,
            target,
        } = c;
        let sk = &m.graph().database.skeleton;
        let js = m.joints();
        for j in 1..js.len() {
            // A rig's entities are its own hierarchy, not the database skeleton's joints.
            let parent = match &m.rig {
                Some((rig, _)) => rig.parent[j],
                None => sk.joint_parent(j),
            };
            let Some(parent) = parent else { continue };
            if let (Ok(a), Ok(b)) = (joints.get(js[parent]), joints.get(js[j])) {
                gizmos.line(a.translation(), b.translation(), Color::srgb(0.9, 0.9, 0.2));
            }
        }
        if joints.get(js[0]).is_err() {
            continue;
        }
        let ground = body.translation().with_y(body.translation().y + 0.01);
        match trail {
            Some(mut t) => {
                t.0.push_back(ground);
                while t.0.len() > len.0 {
                    t.0.pop_front();
                }
                gizmos.linestrip(t.0.iter().copied(), Color::srgb(0.2, 0.6, 1.0));
            }
            None => {
                commands
                    .entity(entity)
                    .insert(RootTrail(VecDeque::from([ground])));
            }
        }
        if let Some(p) = path {
            gizmos.linestrip(
                p.0.iter().map(|v| v.with_y(0.02)),
                Color::srgb(1.0, 0.4, 0.1),
            );
        }
        if let Some(t) = target {
            gizmos.line(ground, t.0.with_y(0.02), Color::srgb(1.0, 0.4, 0.1));
            gizmos.sphere(
                Isometry3d::from_translation(t.0.with_y(0.05)),
                0.1,
                Color::srgb(1.0, 0.4, 0.1),
            );
        }
        let hue = (m.node() as f32 * 137.5) % 360.0;
        gizmos.circle(
            Isometry3d::new(ground, Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
            0.3,
            Color::hsl(hue, 0.8, 0.5),
        );
    }
}
