//! The Acclaim skeleton a BVH hierarchy converts to ([`super::BvhMapping::acclaim`]): what
//! `mograph convert --motion X.bvh --out X.amc` writes beside the `.amc`, and what `.amc` out
//! of a BVH database is written with. Each bone of the [`Layout`] becomes an Acclaim bone with
//! the joint's rotation channels as its dofs and no `axis` frame; the root's rest orientation
//! is the still joints' rotation above the motion root.

use super::bones::Layout;
use crate::formats::asf::{
    AngleUnit, Asf, AsfBone, AsfRoot, Axis, Dof, RotationOrder, Units, quat_to_euler,
};
use crate::skeleton::InvalidSkeleton;
use glam::DVec3;

/// The Acclaim skeleton of `layout`, at `scale` metres per file unit (lengths stay in the
/// file's units).
pub(super) fn acclaim_skeleton(layout: &Layout, scale: f64) -> Result<Asf, InvalidSkeleton> {
    let bones: Vec<AsfBone> = layout
        .bones
        .iter()
        .enumerate()
        .map(|(i, b)| AsfBone {
            id: Some(i as i64 + 1),
            name: b.name.clone(),
            direction: direction(b.vector),
            length: b.vector.length(),
            axis: [0.0; 3],
            axis_order: RotationOrder([Axis::X, Axis::Y, Axis::Z]),
            limits: Vec::new(),
            dof: b.dofs.iter().map(|&(d, _)| d).collect(),
            parent: b.parent,
            extra: Vec::new(),
        })
        .collect();
    let mut hierarchy: Vec<(Option<usize>, Vec<usize>)> = Vec::new();
    for (i, b) in layout.bones.iter().enumerate() {
        match hierarchy.iter_mut().find(|(p, _)| *p == b.parent) {
            Some((_, list)) => list.push(i),
            None => hierarchy.push((b.parent, vec![i])),
        }
    }
    let mut order = vec![Dof::Tx, Dof::Ty, Dof::Tz];
    order.extend(layout.root_dofs.iter().map(|&(d, _)| d));
    let root = AsfRoot {
        order,
        axis: RotationOrder::XYZ,
        position: [0.0; 3],
        orientation: rest_orientation_degrees(layout),
    };
    let units = Units {
        mass: 1.0,
        length: 0.0254 / scale,
        angle: AngleUnit::Degrees,
    };
    let mut skeleton = Asf::new(
        "1.10".into(),
        layout.joints[layout.motion_root].name.clone(),
        units,
        "From BVH: each bone is a BVH joint's rotation and ends at its first child; `P>K` bones link further children".into(),
        root,
        bones,
        hierarchy,
    )?;
    skeleton.set_scale(scale);
    Ok(skeleton)
}

/// The unit direction of a bone's vector (up for a zero vector), as an `.asf` states it.
fn direction(v: DVec3) -> [f64; 3] {
    let length = v.length();
    if length > 0.0 {
        (v / length).to_array()
    } else {
        [0.0, 1.0, 0.0]
    }
}

/// The root's rest orientation as the `.asf` writes it: XYZ Euler angles in degrees of the
/// still joints' rotation above the motion root.
fn rest_orientation_degrees(layout: &Layout) -> [f64; 3] {
    quat_to_euler(layout.above.1.as_quat(), RotationOrder::XYZ).map(f64::to_degrees)
}
