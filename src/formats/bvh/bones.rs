//! How a BVH hierarchy becomes bones ([`super::BvhMapping`]).
//!
//! A bone rotates *its own* vector: `p_end = p_start + M_i · offset_i`, and the joint named
//! after the bone is its end (`lfemur` ends at the knee, as in CMU's Acclaim files). A BVH joint
//! rotates its *children's* offsets. So BVH joint `P` becomes the bone `P` that carries `P`'s
//! rotation channels and ends at `P`'s first child (or its `End Site`): BVH's `UpperLeg_L`
//! becomes a thigh that ends at the knee. Further children hang from link bones without
//! channels, named `P>K`, whose vector is `K`'s offset minus the first child's (constant in
//! `P`'s frame), so they end exactly at `K` (links from the root are `K`'s offset; a zero link
//! is left out, as CMU's BVH has at the hips). World joint positions are then those of BVH
//! forward kinematics ([`super::fk`]) in every frame.
//!
//! The root is the *motion root*: the first joint from the BVH root down that moves, skipping
//! still joints with one child (Bandai's `joint_Root` above `Hips`). The still joints'
//! transform becomes the root's rest orientation and is folded into its translation, so the
//! root trajectory is the one the moving joint carries. Position channels that move on any
//! other joint cannot be held by fixed bone vectors and are refused.

use super::fk::local_transform;
use super::mapping_error::BvhMappingError;
use super::{Bvh, BvhChannel, BvhJoint};
use crate::formats::asf::Dof;
use glam::{DQuat, DVec3};

/// One bone made of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LaidBone {
    pub(super) name: String,
    /// The parent bone (`None`: the root).
    pub(super) parent: Option<usize>,
    /// The bone's vector (file units).
    pub(super) vector: DVec3,
    /// Its rotation channels, in application order (innermost first), with the BVH channel
    /// each reads.
    pub(super) dofs: Vec<(Dof, usize)>,
}

/// The bones a hierarchy makes, and what the root stands for.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Layout {
    /// The hierarchy (the first file's).
    pub(super) joints: Vec<BvhJoint>,
    /// Each channel's value where it is the same in every frame of every file.
    pub(super) constant: Vec<Option<f64>>,
    /// The BVH joint the root stands for.
    pub(super) motion_root: usize,
    /// The still joints' transform above the motion root (file units).
    pub(super) above: (DVec3, DQuat),
    /// The motion root's rotation channels (application order) with their BVH channels.
    pub(super) root_dofs: Vec<(Dof, usize)>,
    pub(super) bones: Vec<LaidBone>,
}

impl Layout {
    /// The bones of `files` (clip name and motion, at least one, all with the first one's
    /// hierarchy).
    pub(super) fn new(files: &[(&str, &Bvh)]) -> Result<Self, BvhMappingError> {
        let Some(&(first_name, first)) = files.first() else {
            return Err(BvhMappingError::Empty("no BVH clips".into()));
        };
        for &(name, b) in files {
            if b.frame_count() == 0 {
                return Err(BvhMappingError::Empty(format!(
                    "clip `{name}` has no frames"
                )));
            }
            if let Some(difference) = hierarchy_difference(&first.joints, &b.joints) {
                return Err(BvhMappingError::Hierarchy {
                    first: first_name.into(),
                    clip: name.into(),
                    difference,
                });
            }
        }
        let joints = first.joints.clone();
        let constant = constant_channels(files);
        let kids = children(&joints);
        let moves = |j: usize| {
            let c = &joints[j];
            (0..c.channels.len()).any(|k| constant[c.first_channel + k].is_none())
        };
        let mut motion_root = 0;
        while !moves(motion_root) && kids[motion_root].len() == 1 {
            motion_root = kids[motion_root][0];
        }
        let row0 = first.frame(0);
        let mut above = (DVec3::ZERO, DQuat::IDENTITY);
        let mut chain = Vec::new();
        let mut j = joints[motion_root].parent;
        while let Some(p) = j {
            chain.push(p);
            j = joints[p].parent;
        }
        for &p in chain.iter().rev() {
            let (t, r) = local_transform(first, p, row0);
            above = (above.0 + above.1 * t, above.1 * r);
        }
        for (j, joint) in joints.iter().enumerate() {
            let below = j != motion_root && !chain.contains(&j);
            let moving_position = joint
                .channels
                .iter()
                .enumerate()
                .any(|(k, c)| !c.axis().1 && constant[joint.first_channel + k].is_none());
            if below && moving_position {
                return Err(BvhMappingError::MovingJoint(joint.name.clone()));
            }
        }

        let mut build = Builder {
            joints: &joints,
            row0,
            bones: Vec::new(),
        };
        let root_dofs = rotation_dofs(&joints[motion_root]);
        let mut stack: Vec<(usize, Option<usize>)> = Vec::new();
        build.attach_children(motion_root, None, &kids, &mut stack);
        while let Some((j, parent)) = stack.pop() {
            let bone = build.bones.len();
            let dofs = rotation_dofs(&joints[j]);
            let first_target = kids[j]
                .first()
                .map(|&k| build.translation(k))
                .or(joints[j].end_site.map(DVec3::from_array))
                .unwrap_or(DVec3::ZERO);
            build.push(&joints[j].name, first_target, dofs, parent);
            build.attach_children(j, Some(bone), &kids, &mut stack);
        }
        let bones = build.bones;
        Ok(Layout {
            joints,
            constant,
            motion_root,
            above,
            root_dofs,
            bones,
        })
    }
}

/// The first difference between two hierarchies (names, parents, channels, offsets), if any.
pub(crate) fn hierarchy_difference(a: &[BvhJoint], b: &[BvhJoint]) -> Option<String> {
    if a.len() != b.len() {
        return Some(format!("{} joints, not {}", b.len(), a.len()));
    }
    for (x, y) in a.iter().zip(b) {
        if x.name != y.name {
            return Some(format!("joint `{}` where `{}` was", y.name, x.name));
        }
        if x.parent != y.parent {
            return Some(format!("joint `{}` has another parent", y.name));
        }
        if x.channels != y.channels {
            return Some(format!("joint `{}` has other channels", y.name));
        }
        let differs = |p: [f64; 3], q: [f64; 3]| {
            p.iter()
                .zip(q)
                .any(|(u, v)| (u - v).abs() > 1e-6 * u.abs().max(v.abs()).max(1.0))
        };
        if differs(x.offset, y.offset) || x.end_site.is_some() != y.end_site.is_some() {
            return Some(format!("joint `{}` has another offset", y.name));
        }
        if let (Some(p), Some(q)) = (x.end_site, y.end_site)
            && differs(p, q)
        {
            return Some(format!("joint `{}` has another End Site", y.name));
        }
    }
    None
}

/// Each channel's value where it is the same in every frame of every file.
fn constant_channels(files: &[(&str, &Bvh)]) -> Vec<Option<f64>> {
    let first = files[0].1.frame(0);
    let mut constant: Vec<Option<f64>> = first.iter().map(|&v| Some(v)).collect();
    for &(_, b) in files {
        for f in 0..b.frame_count() {
            for (c, &v) in constant.iter_mut().zip(b.frame(f)) {
                if c.is_some_and(|k| k != v) {
                    *c = None;
                }
            }
        }
    }
    constant
}

fn children(joints: &[BvhJoint]) -> Vec<Vec<usize>> {
    let mut kids = vec![Vec::new(); joints.len()];
    for (j, joint) in joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            kids[p].push(j);
        }
    }
    kids
}

/// A joint's rotation channels as Acclaim dofs (application order: BVH lists the outermost
/// rotation first, Acclaim the innermost) with the BVH channel index of each.
fn rotation_dofs(joint: &BvhJoint) -> Vec<(Dof, usize)> {
    let mut dofs: Vec<(Dof, usize)> = joint
        .channels
        .iter()
        .enumerate()
        .filter_map(|(k, c)| {
            let dof = match c {
                BvhChannel::Xrotation => Dof::Rx,
                BvhChannel::Yrotation => Dof::Ry,
                BvhChannel::Zrotation => Dof::Rz,
                _ => return None,
            };
            Some((dof, joint.first_channel + k))
        })
        .collect();
    dofs.reverse();
    dofs
}

/// The bones being made.
struct Builder<'a> {
    joints: &'a [BvhJoint],
    row0: &'a [f64],
    bones: Vec<LaidBone>,
}

impl Builder<'_> {
    /// Joint `k`'s translation in its parent's frame: its offset, position channels (constant
    /// below the motion root) replacing their components.
    fn translation(&self, k: usize) -> DVec3 {
        let j = &self.joints[k];
        let mut t = j.offset;
        for (i, c) in j.channels.iter().enumerate() {
            if let (axis, false) = c.axis() {
                t[axis] = self.row0[j.first_channel + i];
            }
        }
        DVec3::from_array(t)
    }

    fn push(&mut self, name: &str, vector: DVec3, dofs: Vec<(Dof, usize)>, parent: Option<usize>) {
        self.bones.push(LaidBone {
            name: name.to_string(),
            parent,
            vector,
            dofs,
        });
    }

    /// Queues joint `j`'s children to become bones, adding the link bones that carry them from
    /// where bone `j` (or the root, `None`) ends to their own positions.
    fn attach_children(
        &mut self,
        j: usize,
        bone: Option<usize>,
        kids: &[Vec<usize>],
        stack: &mut Vec<(usize, Option<usize>)>,
    ) {
        let list = &kids[j];
        // Bone `j` ends at its first child; the root ends where it is.
        let end = match bone {
            Some(_) => list.first().map_or(DVec3::ZERO, |&k| self.translation(k)),
            None => DVec3::ZERO,
        };
        let mut queued = Vec::with_capacity(list.len());
        for (i, &k) in list.iter().enumerate() {
            let link = self.translation(k) - end;
            let parent = if (bone.is_some() && i == 0) || link == DVec3::ZERO {
                bone
            } else {
                let name = format!("{}>{}", self.joints[j].name, self.joints[k].name);
                self.push(&name, link, Vec::new(), bone);
                Some(self.bones.len() - 1)
            };
            queued.push((k, parent));
        }
        // Depth first in file order.
        stack.extend(queued.into_iter().rev());
    }
}
