//! Which way a knee bends: the leg IK of the runtime's foot placement
//! ([`super::foot_lock`]) bends a knee the pose has straight the way the capture bends it,
//! never backwards.

use crate::skeleton::{Foot, Skeleton};
use glam::{Quat, Vec3};

/// The way each knee of `feet` bends (+1 or −1: the sign of its angle about its hinge,
/// [`crate::skeleton::Bone::hinge`]), as the capture bends it most: the sign of the knee's
/// mean hinge angle over every row of `rotations` (`joints` rotations a row, as
/// [`super::PoseTable::rotations`]). +1 where the capture never bends it.
pub(crate) fn knee_sides(
    sk: &Skeleton,
    feet: &[Foot],
    rotations: &[Quat],
    joints: usize,
) -> Vec<f32> {
    feet.iter()
        .map(|f| {
            let axis = sk.bones()[f.tibia].hinge.normalize_or_zero();
            let sum: f64 = rotations
                .chunks_exact(joints.max(1))
                .map(|row| hinge_angle(row[f.tibia + 1], axis) as f64)
                .sum();
            if sum < 0.0 { -1.0 } else { 1.0 }
        })
        .collect()
}

/// The signed angle (radians, in `[-π, π]`) of `q`'s turn about unit `axis` (its twist).
fn hinge_angle(q: Quat, axis: Vec3) -> f32 {
    crate::ground::wrap_angle_f32(2.0 * Vec3::new(q.x, q.y, q.z).dot(axis).atan2(q.w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hinge_angle_is_signed_about_its_axis() {
        let q = Quat::from_axis_angle(Vec3::X, 0.7);
        assert!((hinge_angle(q, Vec3::X) - 0.7).abs() < 1e-5);
        assert!((hinge_angle(q, Vec3::NEG_X) + 0.7).abs() < 1e-5);
        // The other quaternion of the same turn.
        assert!((hinge_angle(-q, Vec3::X) - 0.7).abs() < 1e-5);
    }

    #[test]
    fn the_sample_knees_bend_one_way() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = crate::database::Database::load_dir(&dir, None, 120.0).unwrap();
        let table = super::super::PoseTable::new(&db);
        assert_eq!(table.knee_sides.len(), 2);
        // Both knees the same way, the way their hinge angles mostly go.
        assert_eq!(table.knee_sides[0], table.knee_sides[1]);
        let f = table.feet[0];
        let axis = db.skeleton.bones()[f.tibia].hinge.normalize();
        let bent = (0..table.roots.len())
            .filter(|&r| {
                hinge_angle(table.rotations(r)[f.tibia + 1], axis) * table.knee_sides[0] > 0.1
            })
            .count();
        assert!(
            bent * 2 > table.roots.len(),
            "{bent} of {}",
            table.roots.len()
        );
    }
}
