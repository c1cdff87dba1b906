//! Poses back to AMC channels, so synthesized (or carried) motion can be written as a standard
//! `.amc`.

use super::Amc;
use crate::formats::asf::{AngleUnit, Asf, Axis, Dof, RotationOrder, closest_euler, quat_to_euler};
use crate::skeleton::Pose;

/// The rotation order of a dof list: its rotation axes in order, the missing ones after.
fn order_of(dofs: &[Dof]) -> RotationOrder {
    let mut axes: Vec<Axis> = dofs.iter().filter_map(|d| d.rotation_axis()).collect();
    for a in [Axis::X, Axis::Y, Axis::Z] {
        if !axes.contains(&a) {
            axes.push(a);
        }
    }
    RotationOrder([axes[0], axes[1], axes[2]])
}

impl Amc {
    /// The clip of AMC channels (degrees) that plays `poses` of `skeleton`. Rotations are
    /// decomposed in each bone's dof order (the root's `order`); a bone with fewer than three
    /// rotation dofs keeps the angles of its own axes (exact for poses that came from such
    /// channels, and for blends of them up to the small out-of-plane part a SLERP adds). Bone
    /// offsets are not exported (the CMU skeleton has no translation dofs on bones).
    pub fn from_poses(skeleton: &Asf, poses: &[Pose], fps: f64, name: &str) -> Amc {
        let mut clip = Amc::new(name, skeleton, fps, AngleUnit::Degrees);
        let mut channels = vec![0.0f64; skeleton.channel_count()];
        let root_order = order_of(&skeleton.root.order);
        let orders: Vec<RotationOrder> = skeleton.bones.iter().map(|b| order_of(&b.dof)).collect();
        let mut previous: Vec<Option<[f64; 3]>> = vec![None; skeleton.joint_count()];
        for pose in poses {
            let mut at = 0;
            let root_rot = skeleton.rest_orientation().inverse() * pose.rotations[0];
            let angles =
                closest_euler(quat_to_euler(root_rot, root_order), root_order, previous[0]);
            previous[0] = Some(angles);
            let t = pose.root_translation.as_dvec3() / skeleton.scale;
            for &dof in &skeleton.root.order {
                channels[at] = match (dof.rotation_axis(), dof.translation_axis()) {
                    (Some(a), _) => angles[a as usize].to_degrees(),
                    (_, Some(a)) => t[a as usize],
                    _ => 0.0,
                };
                at += 1;
            }
            for (i, bone) in skeleton.bones.iter().enumerate() {
                // The channels turn the bone in its `axis` frame C: R = C⁻¹ · L · C.
                let c = skeleton.bone_axis_rotation(i);
                let r = c.conjugate() * pose.rotations[i + 1] * c;
                let angles = if bone
                    .dof
                    .iter()
                    .filter(|d| d.rotation_axis().is_some())
                    .count()
                    == 3
                {
                    let a = quat_to_euler(r, orders[i]);
                    closest_euler(a, orders[i], previous[i + 1])
                } else {
                    // Fewer axes: no second solution within them; unwrap by whole turns only.
                    let a = quat_to_euler(r, orders[i]);
                    match previous[i + 1] {
                        Some(p) => {
                            let t = std::f64::consts::TAU;
                            [0, 1, 2].map(|j| a[j] + ((p[j] - a[j]) / t).round() * t)
                        }
                        None => a,
                    }
                };
                previous[i + 1] = Some(angles);
                for &dof in &bone.dof {
                    channels[at] = dof
                        .rotation_axis()
                        .map_or(0.0, |a| angles[a as usize].to_degrees());
                    at += 1;
                }
            }
            clip.push_frame(&channels);
        }
        clip
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_decomposition_inverts_every_rotation_order() {
        use Axis::{X, Y, Z};
        let orders = [
            [X, Y, Z],
            [X, Z, Y],
            [Y, X, Z],
            [Y, Z, X],
            [Z, X, Y],
            [Z, Y, X],
        ];
        for o in orders {
            let order = RotationOrder(o);
            let angles = [0.3, -0.7, 1.1];
            let q = order.to_quat(angles);
            let back = quat_to_euler(q, order);
            let again = order.to_quat(back);
            assert!(q.dot(again).abs() > 1.0 - 1e-6, "{order}: {back:?}");
            for (a, b) in angles.iter().zip(back) {
                assert!((a - b).abs() < 1e-5, "{order}: {angles:?} vs {back:?}");
            }
        }
    }

    #[test]
    fn clip_to_poses_to_clip_keeps_every_rotation_and_stays_continuous() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let s = crate::formats::read_asf(dir.join("sample.asf")).unwrap();
        for name in ["sample_jog_01.amc", "sample_turn_left_01.amc"] {
            let c = crate::formats::read_amc(dir.join(name), &s, 120.0).unwrap();
            let poses = c.to_clip(&s).poses();
            let back = Amc::from_poses(&s, &poses, 120.0, "back");
            let decoded = back.to_clip(&s);
            for (f, original) in poses.iter().enumerate() {
                let p = decoded.pose(f);
                assert!((p.root_translation - original.root_translation).length() < 1e-5);
                for (q, r) in p.rotations.iter().zip(&original.rotations) {
                    assert!(q.dot(*r).abs() > 1.0 - 1e-6, "{name} frame {f}");
                }
                if f > 0 {
                    for (a, b) in back.frame(f).iter().zip(back.frame(f - 1)).skip(3) {
                        assert!(
                            (a - b).abs() < 20.0,
                            "{name} frame {f}: channel jumps {b} -> {a}"
                        );
                    }
                }
            }
        }
    }
}
