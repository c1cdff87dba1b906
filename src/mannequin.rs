//! A skinned mannequin for any skeleton: one smooth mesh, bound in the rest pose, that a
//! renderer deforms with the joints (what the crowd example shows and `mograph synth --out
//! X.glb` writes, so motion can be looked at on a body rather than on sticks).
//!
//! [`mannequin`] gives a [`SkinnedMesh`], which [`crate::formats::gltf::write_glb`] writes. Every
//! bone longer than a centimetre gets a body segment: an ellipsoid from the bone's start to its
//! end, as thick as the part it is (torso, head, thigh, forearm… from the body parts retargeting
//! finds). A segment's vertices near the bone's start are skinned partly to the parent joint, so
//! limbs and torso bend smoothly at the joints instead of breaking apart. Joint `j` of the skin is
//! node `j` of the skeleton's joints in the glTF and Bevy conventions: the root, then bone `i` at
//! `1 + i`, placed at the bone's start and turned by its world rotation.

use crate::formats::gltf::SkinnedMesh;
use crate::retarget::BodyParts;
use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
use glam::{Quat, Vec3};

/// Rings of a segment from end to end, and vertices around each ring.
const RINGS: usize = 10;
const SIDES: usize = 12;

/// How thick a bone's segment is (its radius across, metres), for a body whose legs are
/// `leg` metres (thigh plus shin).
fn radius(skeleton: &Skeleton, parts: &BodyParts, bone: usize, leg: f32) -> f32 {
    let length = skeleton.bone_offset(bone).length();
    let k = leg / 0.85;
    let is = |f: &dyn Fn(&crate::retarget::Leg) -> bool| parts.legs.iter().flatten().any(f);
    let arm = |f: &dyn Fn(&crate::retarget::Arm) -> bool| parts.arms.iter().flatten().any(f);
    let r = if parts.spine.contains(&bone) {
        0.12
    } else if parts.neck.last() == Some(&bone) {
        0.095
    } else if parts.neck.contains(&bone) {
        0.05
    } else if is(&|l| l.thigh == bone) {
        0.075
    } else if is(&|l| l.shin == bone) {
        0.055
    } else if is(&|l| l.foot == bone) {
        0.045
    } else if is(&|l| l.toes == bone || l.hip == Some(bone)) {
        0.04
    } else if arm(&|a| a.clavicle == Some(bone)) {
        0.05
    } else if arm(&|a| a.upper == bone) {
        0.047
    } else if arm(&|a| a.forearm == bone) {
        0.038
    } else {
        0.03
    };
    // Nothing fatter than half its length (short bones stay round).
    (r * k).min(length * 0.5).max(0.01)
}

/// The mannequin of `skeleton` (see the module documentation).
pub fn mannequin(skeleton: &Skeleton) -> SkinnedMesh {
    let parts = BodyParts::find(skeleton);
    let leg = crate::database::leg_length(skeleton) as f32;
    let mut rest = JointTransforms::with_joints(skeleton.joint_count());
    forward_kinematics(skeleton, &Pose::rest(skeleton), &mut rest);
    let mut mesh = SkinnedMesh {
        positions: Vec::new(),
        normals: Vec::new(),
        joints: Vec::new(),
        weights: Vec::new(),
        indices: Vec::new(),
    };
    for (b, bone) in skeleton.bones().iter().enumerate() {
        let parent = bone.parent.map_or(0, |p| p + 1);
        let (start, end) = (rest.positions[parent], rest.positions[b + 1]);
        let axis = end - start;
        if axis.length() < 0.01 {
            continue;
        }
        let r = radius(skeleton, &parts, b, leg);
        segment(&mut mesh, start, axis, r, (b + 1) as u16, parent as u16);
    }
    mesh
}

/// Adds an ellipsoid from `start` along `axis` (its length the long diameter), radius `r`,
/// skinned to `joint` and, near its start, partly to `parent`.
fn segment(mesh: &mut SkinnedMesh, start: Vec3, axis: Vec3, r: f32, joint: u16, parent: u16) {
    let base = mesh.positions.len() as u32;
    let length = axis.length();
    let dir = axis / length;
    let turn = Quat::from_rotation_arc(Vec3::Y, dir);
    // The segment reaches a little past both joints, so neighbours overlap.
    let (a, half) = (length * 0.5, length * 0.5 + r * 0.6);
    let centre = start + dir * a;
    for ring in 0..=RINGS {
        let phi = std::f32::consts::PI * ring as f32 / RINGS as f32;
        let (s, c) = phi.sin_cos();
        for side in 0..SIDES {
            let theta = std::f32::consts::TAU * side as f32 / SIDES as f32;
            let (st, ct) = theta.sin_cos();
            // Ellipsoid: radius r across, `half` along the bone (y from the end, -y start).
            let local = Vec3::new(r * s * ct, -half * c, r * s * st);
            let normal = Vec3::new(s * ct / r, -c / half, s * st / r).normalize_or_zero();
            let p = centre + turn * local;
            mesh.positions.push(p.to_array());
            mesh.normals.push((turn * normal).to_array());
            // Along the bone from its start (0) to its end (1).
            let t = ((p - start).dot(dir) / length).clamp(0.0, 1.0);
            let blend = if joint == parent {
                0.0
            } else {
                0.5 * (1.0 - t / 0.3).max(0.0).powi(2)
            };
            // A joint without weight is named 0, as glTF validators expect.
            mesh.joints
                .push([joint, if blend > 0.0 { parent } else { 0 }, 0, 0]);
            mesh.weights.push([1.0 - blend, blend, 0.0, 0.0]);
        }
    }
    for ring in 0..RINGS as u32 {
        for side in 0..SIDES as u32 {
            let next = (side + 1) % SIDES as u32;
            let (a, b) = (base + ring * SIDES as u32, base + (ring + 1) * SIDES as u32);
            mesh.indices
                .extend([a + side, b + side, a + next, a + next, b + side, b + next]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_long_bone_gets_a_closed_weighted_segment() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = crate::database::Database::load_dir(&dir, None, 120.0).unwrap();
        let m = mannequin(&db.skeleton);
        let long = (0..db.skeleton.bone_count())
            .filter(|&b| db.skeleton.bone_offset(b).length() >= 0.01)
            .count();
        assert_eq!(m.positions.len(), long * (RINGS + 1) * SIDES);
        assert_eq!(m.indices.len(), long * RINGS * SIDES * 6);
        assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
        for (w, j) in m.weights.iter().zip(&m.joints) {
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            assert!(j.iter().all(|&j| (j as usize) < db.skeleton.joint_count()));
        }
        for n in &m.normals {
            assert!((Vec3::from_array(*n).length() - 1.0).abs() < 1e-4);
        }
        // The mannequin stands as tall as the skeleton (the head's segment reaches past it).
        let top = m.positions.iter().map(|p| p[1]).fold(f32::MIN, f32::max);
        let bottom = m.positions.iter().map(|p| p[1]).fold(f32::MAX, f32::min);
        assert!((1.2..2.4).contains(&(top - bottom)), "{top} {bottom}");
    }
}
