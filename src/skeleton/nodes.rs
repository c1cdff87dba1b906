//! A hierarchy of nodes, as glTF files and Bevy scenes hold one (each node's transform places
//! its children), as a [`Skeleton`] and its poses (where each bone turns its own vector).
//!
//! Node `k` becomes the bone `k` that carries its rotation and ends at its first child (a
//! leaf's bone has no length); a further child that does not start where that bone ends hangs
//! from a link bone without rotation, named `P>K`, whose vector is the gap (constant in the
//! parent node's frame, so it turns with the parent). Rest rotations are the identity and
//! vectors are world vectors at rest: a bone's rotation in a pose is its node's world rotation
//! times its rest world rotation's inverse.

use super::{Bone, Pose, Skeleton};
use glam::{Quat, Vec3};

/// The skeleton of nodes `0..n` (node 0 the root, every parent before its children), named
/// `names`, at rest at `world` positions (metres); and for each node the joint that carries
/// its rotation.
pub(crate) fn skeleton_of_nodes(
    names: &[String],
    parent: &[Option<usize>],
    world: &[Vec3],
) -> Result<(Skeleton, Vec<usize>), String> {
    let n = names.len();
    let first_child = |k: usize| (0..n).find(|&c| parent[c] == Some(k));
    let mut bones: Vec<Bone> = Vec::new();
    let mut bone_of = vec![usize::MAX; n];
    let bone = |name: String, offset: Vec3, parent: Option<usize>, rotates: bool| Bone {
        name,
        parent,
        offset,
        rotates,
        hinge: Vec3::X,
    };
    for k in 1..n {
        let p = parent[k].unwrap_or(0);
        if p >= k {
            return Err(format!("joint `{}` comes before its parent", names[k]));
        }
        // Where the parent's bone ends: its first child.
        let p_end = if p == 0 {
            world[0]
        } else {
            first_child(p).map_or(world[p], |c| world[c])
        };
        let mut hang = if p == 0 { None } else { Some(bone_of[p]) };
        let gap = world[k] - p_end;
        if gap.length() > 1e-6 {
            let link = format!("{}>{}", names[p], names[k]);
            bones.push(bone(link, gap, hang, false));
            hang = Some(bones.len() - 1);
        }
        let v = first_child(k).map_or(Vec3::ZERO, |c| world[c] - world[k]);
        if !v.is_finite() || !gap.is_finite() {
            return Err(format!("joint `{}` is not at a finite place", names[k]));
        }
        bones.push(bone(names[k].clone(), v, hang, true));
        bone_of[k] = bones.len() - 1;
    }
    if !world[0].is_finite() {
        return Err(format!("joint `{}` is not at a finite place", names[0]));
    }
    let skeleton = Skeleton::new(names[0].clone(), bones, world[0], Quat::IDENTITY)
        .map_err(|e| e.to_string())?;
    let joint = (0..n)
        .map(|k| if k == 0 { 0 } else { bone_of[k] + 1 })
        .collect();
    Ok((skeleton, joint))
}

/// The pose of a [`skeleton_of_nodes`] skeleton (`joint` its node-to-joint map) whose nodes
/// have world rotations `world` (and rest world rotations `rest`), the root node at `root`.
pub(crate) fn pose_of_nodes(
    skeleton: &Skeleton,
    joint: &[usize],
    rest: &[Quat],
    world: &[Quat],
    root: Vec3,
    pose: &mut Pose,
) {
    let joints = skeleton.joint_count();
    // Each joint's world rotation relative to its rest: a node's own, or (for a link bone)
    // its parent's.
    let mut m = vec![None; joints];
    for (k, &j) in joint.iter().enumerate() {
        m[j] = Some((world[k] * rest[k].inverse()).normalize());
    }
    let mut turned = vec![Quat::IDENTITY; joints];
    turned[0] = m[0].unwrap_or(Quat::IDENTITY);
    pose.root_translation = root;
    pose.rotations.clear();
    pose.rotations.resize(joints, Quat::IDENTITY);
    pose.offsets.clear();
    pose.rotations[0] = turned[0];
    for &i in skeleton.topological_order() {
        let parent = skeleton.joint_parent(i + 1).unwrap_or(0);
        turned[i + 1] = m[i + 1].unwrap_or(turned[parent]);
        pose.rotations[i + 1] = (turned[parent].inverse() * turned[i + 1]).normalize();
    }
}
