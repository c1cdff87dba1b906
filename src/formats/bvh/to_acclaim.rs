//! BVH motion as an Acclaim skeleton and clips, and back: how graphs and synthesis (which work
//! on Acclaim skeletons) run on BVH data, and how `mograph convert` writes `X.bvh` as ASF/AMC.
//!
//! An Acclaim bone rotates *its own* vector: `p_end = p_start + M_i · offset_i`, and the joint
//! named after the bone is its end (`lfemur` ends at the knee). A BVH joint rotates its
//! *children's* offsets. So BVH joint `P` becomes the Acclaim bone `P` that carries `P`'s
//! rotation channels and ends at `P`'s first child (or its `End Site`): BVH's `UpperLeg_L`
//! becomes a thigh that ends at the knee, as CMU's `lfemur` does. Further children hang from
//! link bones without channels, named `P>K`, whose vector is `K`'s offset minus the first
//! child's (constant in `P`'s frame), so they end exactly at `K` (links from the root are
//! `K`'s offset; a zero link is left out, as CMU's BVH has at the hips). World joint positions
//! are then those of BVH forward kinematics ([`super::fk`]) in every frame.
//!
//! The Acclaim root is the *motion root*: the first joint from the BVH root down that moves,
//! skipping still joints with one child (Bandai's `joint_Root` above `Hips`). The still joints'
//! transform becomes the root's rest orientation and is folded into its translation, so the
//! root trajectory is the one the moving joint carries. Channels constant in every frame of
//! every file are remembered and written back unchanged by [`BvhMapping::to_bvh`]. Position
//! channels that move on any other joint cannot be held by fixed bone vectors and are refused.

use super::fk::local_transform;
use super::{Bvh, BvhChannel, BvhJoint};
use crate::formats::Amc;
use crate::formats::asf::{
    AngleUnit, Asf, AsfBone, AsfRoot, Axis, Dof, RotationOrder, Units, quat_to_euler,
};
use glam::{DQuat, DVec3};

/// Why BVH files do not make one Acclaim skeleton.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToAcclaimError {
    /// No file, or a file without frames.
    #[error("{0}")]
    Empty(String),
    /// A file's hierarchy is not the first file's.
    #[error("clip `{clip}` has another hierarchy than `{first}`: {difference}")]
    Hierarchy {
        /// The first file's clip name.
        first: String,
        /// The clip that differs.
        clip: String,
        /// The first difference found.
        difference: String,
    },
    /// A joint below the motion root whose position channels change.
    #[error(
        "joint `{0}` has position channels that change from frame to frame; only the moving root may translate"
    )]
    MovingJoint(String),
    /// Names the Acclaim skeleton cannot hold (`root`, duplicates with the link names).
    #[error("the hierarchy does not make an Acclaim skeleton: {0}")]
    Skeleton(#[from] crate::skeleton::InvalidSkeleton),
    /// A clip does not have this skeleton's channels.
    #[error("the clip has {clip} channels per frame, the skeleton {skeleton}")]
    Mismatch {
        /// The clip's width.
        clip: usize,
        /// The skeleton's.
        skeleton: usize,
    },
}

/// Where one BVH channel's value comes from when a clip is written back.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// The same value in every frame of every file.
    Constant(f64),
    /// An Acclaim channel, copied (rotations, in degrees).
    Channel(usize),
    /// A position channel of the motion root: axis `0..3` of its local translation, recovered
    /// from the Acclaim root's world translation.
    RootPosition(usize),
}

/// How a BVH hierarchy maps onto the Acclaim skeleton [`BvhMapping::new`] makes of it: what
/// it takes to turn clips between the two (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct BvhMapping {
    /// The BVH hierarchy (the first file's), written back by [`BvhMapping::to_bvh`].
    pub joints: Vec<BvhJoint>,
    /// The BVH joint the Acclaim root stands for.
    pub motion_root: usize,
    /// How the length unit was chosen, for logs and `inspect` (set by the database loader).
    pub unit: String,
    sources: Vec<Source>,
    /// Channels per frame of the Acclaim skeleton.
    width: usize,
    /// For each Acclaim channel after the root's three translations, the BVH channel it copies.
    copies: Vec<(usize, usize)>,
    /// The still joints' transform above the motion root (file units).
    above: (DVec3, DQuat),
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

impl BvhMapping {
    /// The Acclaim skeleton of `files` (clip name and motion, at least one, all with the first
    /// one's hierarchy), at `scale` metres per file unit (lengths stay in the file's units), and
    /// the mapping between the two.
    pub fn new(files: &[(&str, &Bvh)], scale: f64) -> Result<(Asf, Self), ToAcclaimError> {
        let Some(&(first_name, first)) = files.first() else {
            return Err(ToAcclaimError::Empty("no BVH clips".into()));
        };
        for &(name, b) in files {
            if b.frame_count() == 0 {
                return Err(ToAcclaimError::Empty(format!(
                    "clip `{name}` has no frames"
                )));
            }
            if let Some(difference) = hierarchy_difference(&first.joints, &b.joints) {
                return Err(ToAcclaimError::Hierarchy {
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
                return Err(ToAcclaimError::MovingJoint(joint.name.clone()));
            }
        }

        let mut build = Builder {
            joints: &joints,
            row0,
            bones: Vec::new(),
            parents: Vec::new(),
        };
        let root_channels = rotation_dofs(&joints[motion_root]);
        let mut root_order = vec![Dof::Tx, Dof::Ty, Dof::Tz];
        root_order.extend(root_channels.iter().map(|&(d, _)| d));
        // The Acclaim channel of each BVH rotation channel, in Acclaim channel order.
        let mut copies: Vec<(usize, usize)> = root_channels
            .iter()
            .enumerate()
            .map(|(k, &(_, bvh))| (3 + k, bvh))
            .collect();
        let mut at = root_order.len();
        let mut stack: Vec<(usize, Option<usize>)> = Vec::new();
        build.attach_children(motion_root, None, &kids, &mut stack);
        while let Some((j, parent)) = stack.pop() {
            let bone = build.bones.len();
            let dofs = rotation_dofs(&joints[j]);
            for (k, &(_, bvh)) in dofs.iter().enumerate() {
                copies.push((at + k, bvh));
            }
            at += dofs.len();
            let first_target = kids[j]
                .first()
                .map(|&k| build.translation(k))
                .or(joints[j].end_site.map(DVec3::from_array))
                .unwrap_or(DVec3::ZERO);
            build.push(&joints[j].name, first_target, dofs, parent);
            build.attach_children(j, Some(bone), &kids, &mut stack);
        }
        let Builder { bones, parents, .. } = build;
        let mut hierarchy: Vec<(Option<usize>, Vec<usize>)> = Vec::new();
        for (b, parent) in parents.iter().enumerate() {
            match hierarchy.iter_mut().find(|(p, _)| p == parent) {
                Some((_, list)) => list.push(b),
                None => hierarchy.push((*parent, vec![b])),
            }
        }
        let e = quat_to_euler(above.1.as_quat(), RotationOrder::XYZ).map(f64::to_degrees);
        let root = AsfRoot {
            order: root_order,
            axis: RotationOrder::XYZ,
            position: [0.0; 3],
            orientation: e,
        };
        let units = Units {
            mass: 1.0,
            length: 0.0254 / scale,
            angle: AngleUnit::Degrees,
        };
        let mut skeleton = Asf::new(
            "1.10".into(),
            joints[motion_root].name.clone(),
            units,
            "From BVH: each bone is a BVH joint's rotation and ends at its first child; `P>K` bones link further children".into(),
            root,
            bones,
            hierarchy,
        )
?;
        skeleton.set_scale(scale);
        let mut sources: Vec<Source> = constant
            .iter()
            .map(|c| Source::Constant(c.unwrap_or(0.0)))
            .collect();
        for &(acclaim, bvh) in &copies {
            if constant[bvh].is_none() {
                sources[bvh] = Source::Channel(acclaim);
            }
        }
        let r = &joints[motion_root];
        for (k, c) in r.channels.iter().enumerate() {
            let (axis, rotation) = c.axis();
            if !rotation && constant[r.first_channel + k].is_none() {
                sources[r.first_channel + k] = Source::RootPosition(axis);
            }
        }
        let mapping = Self {
            joints,
            motion_root,
            unit: format!("{scale} m per unit"),
            sources,
            width: skeleton.channel_count(),
            copies,
            above,
        };
        Ok((skeleton, mapping))
    }

    /// `bvh` as the channels of an Acclaim clip called `name`, at its own rate; an error when
    /// its hierarchy is not this one's.
    pub fn clip(&self, bvh: &Bvh, name: &str) -> Result<Amc, ToAcclaimError> {
        if let Some(difference) = hierarchy_difference(&self.joints, &bvh.joints) {
            return Err(ToAcclaimError::Hierarchy {
                first: self.joints[self.motion_root].name.clone(),
                clip: name.into(),
                difference,
            });
        }
        let width = self.width;
        let mut data = Vec::with_capacity(width * bvh.frame_count());
        let mut row = vec![0.0; width];
        for f in 0..bvh.frame_count() {
            let frame = bvh.frame(f);
            let (t, _) = local_transform(bvh, self.motion_root, frame);
            let p = self.above.0 + self.above.1 * t;
            row[..3].copy_from_slice(&p.to_array());
            for &(acclaim, source) in &self.copies {
                row[acclaim] = frame[source];
            }
            data.extend_from_slice(&row);
        }
        let mut clip = Amc::from_channels(name, width, data, bvh.fps(), AngleUnit::Degrees)
            .map_err(|_| ToAcclaimError::Mismatch {
                clip: bvh.channel_count(),
                skeleton: width,
            })?;
        clip.first_frame = 0;
        Ok(clip)
    }

    /// An Acclaim clip of this skeleton (in degrees, as [`BvhMapping::clip`] and
    /// [`Amc::from_poses`] make them) as BVH in the source hierarchy and units:
    /// the root trajectory on the joint that carried it, constant channels as they were.
    pub fn to_bvh(&self, clip: &Amc) -> Result<Bvh, ToAcclaimError> {
        let width = self.width;
        if clip.channels_per_frame() != width {
            return Err(ToAcclaimError::Mismatch {
                clip: clip.channels_per_frame(),
                skeleton: width,
            });
        }
        let to_degrees = |v: f64| match clip.angle_unit {
            AngleUnit::Degrees => v,
            AngleUnit::Radians => v.to_degrees(),
        };
        let n = self.sources.len();
        let mut data = Vec::with_capacity(n * clip.frame_count());
        let inverse = self.above.1.inverse();
        for f in 0..clip.frame_count() {
            let frame = clip.frame(f);
            let p = DVec3::new(frame[0], frame[1], frame[2]);
            let t = inverse * (p - self.above.0);
            data.extend(self.sources.iter().map(|s| match *s {
                Source::Constant(v) => v,
                Source::Channel(c) => to_degrees(frame[c]),
                Source::RootPosition(axis) => t[axis],
            }));
        }
        Ok(Bvh {
            joints: self.joints.clone(),
            frame_time: 1.0 / clip.fps,
            data,
        })
    }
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

/// The bones being made, with their parents (`None`: the root).
struct Builder<'a> {
    joints: &'a [BvhJoint],
    row0: &'a [f64],
    bones: Vec<AsfBone>,
    parents: Vec<Option<usize>>,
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

    fn push(&mut self, name: &str, v: DVec3, dofs: Vec<(Dof, usize)>, parent: Option<usize>) {
        let length = v.length();
        let direction = if length > 0.0 {
            (v / length).to_array()
        } else {
            [0.0, 1.0, 0.0]
        };
        let dof: Vec<Dof> = dofs.into_iter().map(|(d, _)| d).collect();
        self.bones.push(AsfBone {
            id: Some(self.bones.len() as i64 + 1),
            name: name.to_string(),
            direction,
            length,
            axis: [0.0; 3],
            axis_order: RotationOrder([Axis::X, Axis::Y, Axis::Z]),
            limits: Vec::new(),
            dof,
            parent,
            extra: Vec::new(),
        });
        self.parents.push(parent);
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
