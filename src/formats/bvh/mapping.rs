//! BVH motion as the core's skeleton and clips, and as the Acclaim files it converts to and
//! from: how graphs and synthesis run on BVH data, how `mograph convert` writes `X.bvh` as
//! ASF/AMC, and how motion played on a BVH database is written back in the file's own
//! hierarchy, units and channel order. How the joints become bones: [`super::bones`].
//!
//! Channels constant in every frame of every file are remembered and written back unchanged
//! by [`BvhMapping::to_bvh`].

use super::acclaim::acclaim_skeleton;
use super::bones::{Layout, hierarchy_difference};
use super::fk::local_transform;
pub use super::mapping_error::BvhMappingError;
use super::skeleton::core_skeleton;
use super::{Bvh, BvhJoint};
use crate::Clip;
use crate::formats::Amc;
use crate::formats::asf::{AngleUnit, Asf, Dof, axis_quat};
use crate::skeleton::{Pose, Skeleton};
use glam::{DQuat, DVec3, Quat, Vec3};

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

/// How a BVH hierarchy maps onto the skeleton [`BvhMapping::new`] makes of it, and onto the
/// Acclaim skeleton it converts to: what it takes to turn clips between them.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhMapping {
    /// The BVH hierarchy (the first file's), written back by [`BvhMapping::to_bvh`].
    pub joints: Vec<BvhJoint>,
    /// The BVH joint the skeleton's root stands for.
    pub motion_root: usize,
    /// How the length unit was chosen, for logs and `inspect` (set by the database loader).
    pub unit: String,
    /// Metres per file unit.
    scale: f64,
    /// The still joints' transform above the motion root (file units); its rotation is the
    /// skeleton's rest orientation.
    above: (DVec3, DQuat),
    /// The motion root's rotation channels, and each bone's (application order), with the
    /// BVH channel each reads.
    root_dofs: Vec<(Dof, usize)>,
    bone_dofs: Vec<Vec<(Dof, usize)>>,
    /// The Acclaim skeleton the hierarchy converts to.
    acclaim: Asf,
    /// Where each BVH channel's value comes from when a clip is written back.
    sources: Vec<Source>,
    /// Channels per frame of the Acclaim skeleton.
    width: usize,
    /// For each Acclaim channel after the root's three translations, the BVH channel it copies.
    copies: Vec<(usize, usize)>,
}

impl BvhMapping {
    /// The skeleton of `files` (clip name and motion, at least one, all with the first one's
    /// hierarchy) in metres, `scale` metres per file unit, and the mapping between the two.
    pub fn new(files: &[(&str, &Bvh)], scale: f64) -> Result<(Skeleton, Self), BvhMappingError> {
        let layout = Layout::new(files)?;
        let skeleton = core_skeleton(&layout, scale)?;
        let acclaim = acclaim_skeleton(&layout, scale)?;
        // The Acclaim channel of each BVH rotation channel, in Acclaim channel order: the
        // root's three translations, its rotations, then each bone's.
        let mut copies = Vec::new();
        let mut at = 3;
        for dofs in std::iter::once(&layout.root_dofs).chain(layout.bones.iter().map(|b| &b.dofs)) {
            copies.extend(dofs.iter().enumerate().map(|(k, &(_, bvh))| (at + k, bvh)));
            at += dofs.len();
        }
        let constant = &layout.constant;
        let mut sources: Vec<Source> = constant
            .iter()
            .map(|c| Source::Constant(c.unwrap_or(0.0)))
            .collect();
        for &(acclaim, bvh) in &copies {
            if constant[bvh].is_none() {
                sources[bvh] = Source::Channel(acclaim);
            }
        }
        let r = &layout.joints[layout.motion_root];
        for (k, c) in r.channels.iter().enumerate() {
            let (axis, rotation) = c.axis();
            if !rotation && constant[r.first_channel + k].is_none() {
                sources[r.first_channel + k] = Source::RootPosition(axis);
            }
        }
        let mapping = Self {
            width: acclaim.channel_count(),
            bone_dofs: layout.bones.iter().map(|b| b.dofs.clone()).collect(),
            root_dofs: layout.root_dofs,
            above: layout.above,
            motion_root: layout.motion_root,
            joints: layout.joints,
            unit: format!("{scale} m per unit"),
            scale,
            acclaim,
            sources,
            copies,
        };
        Ok((skeleton, mapping))
    }

    /// The Acclaim skeleton the hierarchy converts to (lengths in the file's units): what an
    /// `.amc` of this mapping's clips is written with, and the `.asf` written beside it.
    pub fn acclaim(&self) -> &Asf {
        &self.acclaim
    }

    /// `bvh` as a clip of this mapping's skeleton called `name`, at the file's rate; an error
    /// when its hierarchy is not this one's.
    pub fn clip(&self, bvh: &Bvh, name: &str) -> Result<Clip, BvhMappingError> {
        self.check(bvh, name)?;
        Ok(self.decode(bvh, name))
    }

    /// Every frame of `bvh` (of this mapping's hierarchy) as a pose of the mapping's skeleton,
    /// in a clip called `name` at the file's rate.
    fn decode(&self, bvh: &Bvh, name: &str) -> Clip {
        let joints = 1 + self.bone_dofs.len();
        let mut clip = Clip::new(name, bvh.fps(), joints);
        let mut pose = Pose {
            rotations: vec![Quat::IDENTITY; joints],
            ..Pose::default()
        };
        // The product of a joint's rotation channels (degrees), innermost first.
        let turn = |dofs: &[(Dof, usize)], values: &[f64]| {
            dofs.iter()
                .fold(Quat::IDENTITY, |q, &(dof, c)| match dof.rotation_axis() {
                    Some(axis) => axis_quat(axis, AngleUnit::Degrees.to_radians(values[c])) * q,
                    None => q,
                })
        };
        for f in 0..bvh.frame_count() {
            let values = bvh.frame(f);
            let (t, _) = local_transform(bvh, self.motion_root, values);
            let p = (self.above.0 + self.above.1 * t).to_array();
            pose.root_translation = Vec3::new(
                (p[0] * self.scale) as f32,
                (p[1] * self.scale) as f32,
                (p[2] * self.scale) as f32,
            );
            // The skeleton's rest orientation (`core_skeleton`'s) after the root's own turn.
            pose.rotations[0] = self.above.1.as_quat() * turn(&self.root_dofs, values);
            for (i, dofs) in self.bone_dofs.iter().enumerate() {
                pose.rotations[i + 1] = turn(dofs, values);
            }
            clip.push(&pose);
        }
        clip
    }

    /// An error where `bvh` (clip `name`) has another hierarchy than this one.
    fn check(&self, bvh: &Bvh, name: &str) -> Result<(), BvhMappingError> {
        match hierarchy_difference(&self.joints, &bvh.joints) {
            Some(difference) => Err(BvhMappingError::Hierarchy {
                first: self.joints[self.motion_root].name.clone(),
                clip: name.into(),
                difference,
            }),
            None => Ok(()),
        }
    }

    /// `bvh` as the channels of an Acclaim clip of [`BvhMapping::acclaim`] called `name`, at its
    /// own rate (the file's rotation values, exactly); an error when its hierarchy is not this
    /// one's.
    pub fn channels(&self, bvh: &Bvh, name: &str) -> Result<Amc, BvhMappingError> {
        self.check(bvh, name)?;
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
            .map_err(|_| BvhMappingError::Mismatch {
                clip: bvh.channel_count(),
                skeleton: width,
            })?;
        clip.first_frame = 0;
        Ok(clip)
    }

    /// An Acclaim clip of [`BvhMapping::acclaim`] (in degrees, as [`BvhMapping::channels`] and
    /// [`Amc::from_poses`] make them) as BVH in the source hierarchy and units:
    /// the root trajectory on the joint that carried it, constant channels as they were.
    pub fn to_bvh(&self, clip: &Amc) -> Result<Bvh, BvhMappingError> {
        let width = self.width;
        if clip.channels_per_frame() != width {
            return Err(BvhMappingError::Mismatch {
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
