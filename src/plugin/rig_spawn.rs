//! A skeleton spawned as a rig hierarchy, the shape a glTF scene has: a node at each moving
//! bone's start, turned by nothing at rest, its children at the bone's vector; an `_End` node
//! at the end of each bone without children. What [`super::CharacterRig::skeleton`] drives, and
//! what the stress example times the retargeted path on.

use super::loaders::SkeletonAsset;
use super::rig::CharacterRig;
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use bevy::prelude::*;

/// Spawns `skeleton` in its rest pose under `parent` as named nodes (see the module
/// documentation); returns the hips (the root, named `root` for an Acclaim skeleton).
pub fn spawn_skeleton_rig(commands: &mut Commands, parent: Entity, skeleton: &Skeleton) -> Entity {
    let mut fk = JointTransforms::default();
    forward_kinematics(skeleton, &Pose::rest(skeleton), &mut fk);
    let hips = commands
        .spawn((
            Name::new(skeleton.joint_name(0).to_string()),
            Transform::from_translation(fk.positions[0]),
            ChildOf(parent),
        ))
        .id();
    // Each bone's node (or, for a bone without rotation channels, its parent's) and where it
    // is.
    let mut node_of: Vec<(Entity, Vec3)> = vec![(hips, fk.positions[0]); skeleton.bone_count()];
    for &b in skeleton.topological_order() {
        let bone = &skeleton.bones()[b];
        let (up, up_at) = bone.parent.map_or((hips, fk.positions[0]), |p| node_of[p]);
        if !bone.rotates {
            node_of[b] = (up, up_at);
            continue;
        }
        let start = fk.positions[skeleton.joint_parent(b + 1).unwrap_or(0)];
        let node = commands
            .spawn((
                Name::new(bone.name.clone()),
                Transform::from_translation(start - up_at),
                ChildOf(up),
            ))
            .id();
        node_of[b] = (node, start);
        if !skeleton.bones().iter().any(|c| c.parent == Some(b)) {
            commands.spawn((
                Name::new(format!("{}_End", bone.name)),
                Transform::from_translation(fk.positions[b + 1] - start),
                ChildOf(node),
            ));
        }
    }
    hips
}

/// Marks a character whose [`CharacterRig::skeleton`] rig has been spawned.
#[derive(Component)]
pub(crate) struct SkeletonRigSpawned;

/// Spawns the rig of each character whose [`CharacterRig`] names a skeleton asset, once the
/// asset has loaded.
pub(crate) fn spawn_asset_rigs(
    mut commands: Commands,
    chars: Query<(Entity, &CharacterRig), Without<SkeletonRigSpawned>>,
    skeletons: Res<Assets<SkeletonAsset>>,
) {
    for (entity, rig) in &chars {
        let Some(skeleton) = rig.skeleton.as_ref().and_then(|h| skeletons.get(h)) else {
            continue;
        };
        spawn_skeleton_rig(&mut commands, entity, skeleton);
        commands.entity(entity).insert(SkeletonRigSpawned);
    }
}
