//! glTF 2.0 out: a skeleton, its skinned mannequin and a motion as one binary `.glb`, which
//! opens in Blender, web viewers and Bevy's own glTF loader.
//!
//! One node per joint, named as the skeleton names it, metres, Y up: node 0 is the root (its
//! translation and rotation animated), node `1 + i` is bone `i`, placed at the bone's start
//! (its parent's end) and turned by the bone's rotation relative to its parent ([`Pose`]'s),
//! so its children sit at the bone's rest vector in its frame and every joint position of
//! [`forward_kinematics`] is a node's origin or a bone vector from one; a leaf bone's end is a
//! node of its own. Each animation (one per clip, [`write_glb_clips`]) has one key per motion
//! frame for every rotation (and the root's translation), linearly interpolated. The mesh (the
//! mannequin of [`crate::mannequin::mannequin`]) is skinned to those nodes with inverse bind
//! matrices of the rest pose.

mod buffer;
mod error;
mod joints;
mod read;
mod sampler;

pub use error::GltfError;
pub use read::{GltfMotion, GltfOptions, parse_gltf, read_gltf};
pub(crate) use read::{external_buffer_uris, parse_gltf_reading};

use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use buffer::{ARRAY_BUFFER, Buffer, ELEMENT_ARRAY_BUFFER, UNSIGNED_INT, UNSIGNED_SHORT, glb};
use glam::{Mat4, Quat, Vec3};
use serde_json::json;

/// Bone `i`'s rotation relative to its parent's node in `pose`.
fn local_rotation(pose: &Pose, i: usize) -> Quat {
    pose.rotations[i + 1].normalize()
}

/// Where bone `i`'s node sits in its parent's frame: the parent bone's vector (from the pose
/// when bones translate), or nothing for bones of the root.
fn node_translation(skeleton: &Skeleton, pose: &Pose, i: usize) -> Vec3 {
    match skeleton.bones()[i].parent {
        None => Vec3::ZERO,
        Some(p) if pose.offsets.is_empty() => skeleton.bone_offset(p),
        Some(p) => pose.offsets[p],
    }
}

/// A triangle mesh skinned to a skeleton's joints, in the rest pose, metres (what
/// [`crate::mannequin::mannequin`] makes).
#[derive(Debug, Clone, PartialEq)]
pub struct SkinnedMesh {
    /// Vertex positions (rest pose, world).
    pub positions: Vec<[f32; 3]>,
    /// Unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Up to four skin joints per vertex (0 = root, `1 + i` = bone `i`).
    pub joints: Vec<[u16; 4]>,
    /// Their weights, summing to 1.
    pub weights: Vec<[f32; 4]>,
    /// Triangles, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

/// `skeleton`, `mesh` skinned to its joints and `poses` (played at `fps`) as a GLB file; the
/// animation is called `name` (none when there are no poses).
pub fn write_glb(
    skeleton: &Skeleton,
    mesh: &SkinnedMesh,
    poses: &[Pose],
    fps: f64,
    name: &str,
) -> Vec<u8> {
    write_glb_clips(skeleton, mesh, &[(name, poses)], fps)
}

/// [`write_glb`] with one animation per clip `(name, poses)`, all at `fps`, as a game
/// character's file holds its idle, walk and run.
pub fn write_glb_clips(
    skeleton: &Skeleton,
    mesh: &SkinnedMesh,
    clips: &[(&str, &[Pose])],
    fps: f64,
) -> Vec<u8> {
    let n = skeleton.joint_count();
    let rest = Pose::rest(skeleton);
    let mut buffer = Buffer::default();

    // Nodes in the rest pose.
    let mut nodes: Vec<serde_json::Value> = (0..n)
        .map(|j| {
            let (t, r) = if j == 0 {
                (rest.root_translation, rest.rotations[0])
            } else {
                (
                    node_translation(skeleton, &rest, j - 1),
                    local_rotation(&rest, j - 1),
                )
            };
            let mut node = json!({
                "name": skeleton.joint_name(j),
                "translation": t.to_array(),
                "rotation": r.normalize().to_array(),
            });
            let children: Vec<usize> = (1..n)
                .filter(|&c| skeleton.joint_parent(c) == Some(j))
                .collect();
            if !children.is_empty() {
                node["children"] = json!(children);
            }
            node
        })
        .collect();

    // The mesh, skinned to the joint nodes.
    let flat = |v: &[[f32; 3]]| v.iter().flatten().copied().collect::<Vec<f32>>();
    let position = buffer.floats(&flat(&mesh.positions), 3, "VEC3", Some(ARRAY_BUFFER), true);
    let normal = buffer.floats(&flat(&mesh.normals), 3, "VEC3", Some(ARRAY_BUFFER), false);
    let joints: Vec<u8> = mesh
        .joints
        .iter()
        .flatten()
        .flat_map(|j| j.to_le_bytes())
        .collect();
    let joints = buffer.push(
        &joints,
        mesh.joints.len(),
        "VEC4",
        UNSIGNED_SHORT,
        Some(ARRAY_BUFFER),
        None,
    );
    let weights: Vec<f32> = mesh.weights.iter().flatten().copied().collect();
    let weights = buffer.floats(&weights, 4, "VEC4", Some(ARRAY_BUFFER), false);
    let indices: Vec<u8> = mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    let indices = buffer.push(
        &indices,
        mesh.indices.len(),
        "SCALAR",
        UNSIGNED_INT,
        Some(ELEMENT_ARRAY_BUFFER),
        None,
    );
    // Inverse bind matrices: each joint node's world transform at rest, inverted.
    let mut fk = JointTransforms::with_joints(n);
    forward_kinematics(skeleton, &rest, &mut fk);
    let start = |j: usize| {
        skeleton
            .joint_parent(j)
            .map_or(fk.positions[0], |p| fk.positions[p])
    };
    // Every leaf bone's end is a node too (as BVH's End Site): a reader that takes a node's
    // bone to end at its first child then finds the toe tips, the head top and the hands.
    let ends: Vec<usize> = (0..skeleton.bone_count())
        .filter(|&i| skeleton.first_child(i).is_none() && skeleton.bone_offset(i) != Vec3::ZERO)
        .collect();
    let mut inverse_bind: Vec<f32> = (0..n)
        .flat_map(|j| {
            Mat4::from_rotation_translation(fk.rotations[j], start(j))
                .inverse()
                .to_cols_array()
        })
        .collect();
    let mut skin_joints: Vec<usize> = (0..n).collect();
    for (k, &i) in ends.iter().enumerate() {
        // After the joints and the mesh's node; a leaf bone's node has no other child.
        let end = n + 1 + k;
        nodes[i + 1]["children"] = json!([end]);
        inverse_bind.extend(
            Mat4::from_rotation_translation(fk.rotations[i + 1], fk.positions[i + 1])
                .inverse()
                .to_cols_array(),
        );
        skin_joints.push(end);
    }
    let inverse_bind = buffer.floats(&inverse_bind, 16, "MAT4", None, false);

    // The motion: one animation per clip, one key per frame.
    let mut animations = Vec::new();
    for &(name, poses) in clips {
        if poses.is_empty() {
            continue;
        }
        let (samplers, channels) = animation(&mut buffer, skeleton, poses, fps);
        animations.push(json!({"name": name, "samplers": samplers, "channels": channels}));
    }

    nodes.push(json!({"name": "mannequin", "mesh": 0, "skin": 0}));
    for &i in &ends {
        nodes.push(json!({
            "name": format!("{}_end", skeleton.bones()[i].name),
            "translation": skeleton.bone_offset(i).to_array(),
        }));
    }
    let mut document = json!({
        "asset": {"version": "2.0", "generator": "bevy_motion_graph"},
        "scene": 0,
        "scenes": [{"name": skeleton.name, "nodes": [0, n]}],
        "nodes": nodes,
        "skins": [{"joints": skin_joints, "inverseBindMatrices": inverse_bind, "skeleton": 0}],
        "meshes": [{"name": "mannequin", "primitives": [{
            "attributes": {"POSITION": position, "NORMAL": normal, "JOINTS_0": joints, "WEIGHTS_0": weights},
            "indices": indices,
            "material": 0,
        }]}],
        "materials": [{"name": "mannequin", "pbrMetallicRoughness": {
            "baseColorFactor": [0.78, 0.74, 0.70, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8,
        }}],
        "buffers": [{"byteLength": buffer.bytes.len()}],
        "bufferViews": buffer.views,
        "accessors": buffer.accessors,
    });
    if !animations.is_empty() {
        document["animations"] = json!(animations);
    }
    glb(&document, &buffer.bytes)
}

/// The samplers and channels of one animation playing `poses` at `fps`: every bone's
/// rotation and the root's translation (and bone translations where bones translate).
fn animation(
    buffer: &mut Buffer,
    skeleton: &Skeleton,
    poses: &[Pose],
    fps: f64,
) -> (Vec<serde_json::Value>, Vec<serde_json::Value>) {
    let times: Vec<f32> = (0..poses.len()).map(|f| (f as f64 / fps) as f32).collect();
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let input = buffer.floats(&times, 1, "SCALAR", None, true);
    let mut channel = |buffer: &mut Buffer, node: usize, path: &str, values: Vec<f32>| {
        let (width, kind) = if path == "rotation" {
            (4, "VEC4")
        } else {
            (3, "VEC3")
        };
        let output = buffer.floats(&values, width, kind, None, false);
        samplers.push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
        channels.push(json!({
            "sampler": samplers.len() - 1,
            "target": {"node": node, "path": path},
        }));
    };
    let root_t = poses
        .iter()
        .flat_map(|p| p.root_translation.to_array())
        .collect();
    channel(buffer, 0, "translation", root_t);
    let mut previous = Quat::IDENTITY;
    let root_r = poses
        .iter()
        .flat_map(|p| continuous(&mut previous, p.rotations[0]).to_array())
        .collect();
    channel(buffer, 0, "rotation", root_r);
    for i in 0..skeleton.bone_count() {
        let mut previous = Quat::IDENTITY;
        let r = poses
            .iter()
            .flat_map(|p| continuous(&mut previous, local_rotation(p, i)).to_array())
            .collect();
        channel(buffer, i + 1, "rotation", r);
        if skeleton.has_bone_translation() && skeleton.bones()[i].parent.is_some() {
            let t = poses
                .iter()
                .flat_map(|p| node_translation(skeleton, p, i).to_array())
                .collect();
            channel(buffer, i + 1, "translation", t);
        }
    }
    (samplers, channels)
}

/// `q`, or `-q` where that is nearer the previous key (the same rotation; linear interpolation
/// between keys then takes the short way).
fn continuous(previous: &mut Quat, q: Quat) -> Quat {
    let q = q.normalize();
    let q = if previous.dot(q) < 0.0 { -q } else { q };
    *previous = q;
    q
}
