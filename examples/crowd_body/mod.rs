//! The crowd's bodies: the skinned mannequin of the database's skeleton
//! ([`bevy_motion_graph::mannequin::mannequin`]) as a Bevy mesh, skinned to the joint
//! entities the runtime drives.

use bevy::asset::RenderAssetUsages;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::mesh::skinning::{SkinnedMesh, SkinnedMeshInverseBindposes};
use bevy::mesh::{Indices, PrimitiveTopology, VertexAttributeValues};
use bevy::prelude::*;
use bevy_motion_graph::mannequin::mannequin;
use bevy_motion_graph::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};

/// One skeleton's mannequin: the mesh and its inverse bind poses, made once and shared.
#[derive(Resource, Default)]
pub struct Mannequins(Vec<(Skeleton, Handle<Mesh>, Handle<SkinnedMeshInverseBindposes>)>);

/// The mesh of `skeleton`'s mannequin and the inverse bind poses of the runtime's joint
/// entities (joint 0 the root; joint `1 + i` at the end of bone `i`, turned by its rotation).
fn build(skeleton: &Skeleton) -> (Mesh, SkinnedMeshInverseBindposes) {
    let m = mannequin(skeleton);
    let mut mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    );
    mesh.insert_attribute(Mesh::ATTRIBUTE_POSITION, m.positions);
    mesh.insert_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals);
    mesh.insert_attribute(
        Mesh::ATTRIBUTE_JOINT_INDEX,
        VertexAttributeValues::Uint16x4(m.joints),
    );
    mesh.insert_attribute(Mesh::ATTRIBUTE_JOINT_WEIGHT, m.weights);
    mesh.insert_indices(Indices::U32(m.indices));
    let mut fk = JointTransforms::default();
    forward_kinematics(skeleton, &Pose::rest(skeleton), &mut fk);
    let inverse: Vec<Mat4> = (0..skeleton.joint_count())
        .map(|j| Mat4::from_rotation_translation(fk.rotations[j], fk.positions[j]).inverse())
        .collect();
    (mesh, inverse.into())
}

/// Spawns the mannequin of `skeleton` under `character`, skinned to `joints`, in `material`;
/// returns the mesh entity.
pub fn dress(
    commands: &mut Commands,
    mannequins: &mut Mannequins,
    meshes: &mut Assets<Mesh>,
    bindposes: &mut Assets<SkinnedMeshInverseBindposes>,
    (character, skeleton, joints): (Entity, &Skeleton, &[Entity]),
    material: Handle<StandardMaterial>,
) -> Entity {
    let (mesh, inverse) = match mannequins.0.iter().find(|(s, _, _)| s == skeleton) {
        Some((_, m, i)) => (m.clone(), i.clone()),
        None => {
            let (mesh, inverse) = build(skeleton);
            let handles = (meshes.add(mesh), bindposes.add(inverse));
            mannequins
                .0
                .push((skeleton.clone(), handles.0.clone(), handles.1.clone()));
            handles
        }
    };
    commands
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(material),
            SkinnedMesh {
                inverse_bindposes: inverse,
                joints: joints.to_vec(),
            },
            // The mesh's own bounds are its rest pose at the origin, not where it walks.
            NoFrustumCulling,
            Transform::default(),
            ChildOf(character),
        ))
        .id()
}
