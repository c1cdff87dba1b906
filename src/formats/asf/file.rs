//! What an `.asf` file says, kept whole so that writing it back loses nothing, and the
//! [`Skeleton`] it describes.

use super::channels::{AngleUnit, Dof, RotationOrder};
use crate::skeleton::{Bone, InvalidSkeleton, Skeleton};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// The `:units` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Units {
    /// `mass` (carried, not used by kinematics).
    pub mass: f64,
    /// `length`: the file's length values are inches multiplied by this (CMU: 0.45).
    pub length: f64,
    /// `angle`: unit of `axis`, `orientation` and `limits` values.
    pub angle: AngleUnit,
}

impl Default for Units {
    fn default() -> Self {
        Self {
            mass: 1.0,
            length: 1.0,
            angle: AngleUnit::Degrees,
        }
    }
}

/// The `:root` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AsfRoot {
    /// `order`: the root's channels in AMC order (a permutation of TX TY TZ RX RY RZ). The order
    /// of the rotation channels is also the order the rotations are applied in.
    pub order: Vec<Dof>,
    /// `axis`: the rotation order of `orientation`.
    pub axis: RotationOrder,
    /// `position`: the rest translation, in file length units.
    pub position: [f64; 3],
    /// `orientation`: the rest rotation, in file angle units, applied in `axis` order.
    pub orientation: [f64; 3],
}

impl Default for AsfRoot {
    fn default() -> Self {
        Self {
            order: vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz],
            axis: RotationOrder::XYZ,
            position: [0.0; 3],
            orientation: [0.0; 3],
        }
    }
}

/// One `begin … end` block of `:bonedata`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AsfBone {
    /// `id` (optional in the spec).
    pub id: Option<i64>,
    /// `name`, as used by the hierarchy and the AMC lines.
    pub name: String,
    /// `direction`: unit vector of the bone in world coordinates at rest.
    pub direction: [f64; 3],
    /// `length`, in file length units.
    pub length: f64,
    /// `axis x y z`: the bone's local frame, in file angle units.
    pub axis: [f64; 3],
    /// The order token that ends the `axis` line.
    pub axis_order: RotationOrder,
    /// `dof`: the bone's channels, in AMC order; also the order rotations are applied in.
    pub dof: Vec<Dof>,
    /// `limits`: one `(min, max)` per dof, in file units (may be infinite); empty when absent.
    pub limits: Vec<(f64, f64)>,
    /// Index of the parent bone, or `None` when the parent is the root.
    pub parent: Option<usize>,
    /// Other lines of the block (`bodymass`, `cofmass`, …) as keyword and rest, kept verbatim so
    /// writing the skeleton back loses nothing.
    pub extra: Vec<(String, String)>,
}

/// A parsed `.asf` file: every section as the file gave it, and the [`Skeleton`] it describes
/// (which `Asf` dereferences to, so an `&Asf` goes wherever an `&Skeleton` does).
///
/// The skeleton's bones are the `:bonedata` blocks in file order; joint `1 + i` is the end of
/// bone `i`. Each bone's rest vector is `length · direction · scale` metres, and an AMC frame's
/// angles for a bone turn it in its `axis` frame C: relative to its parent, by `C · R · C⁻¹`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Asf {
    /// `:version`.
    pub version: String,
    /// `:name`.
    pub name: String,
    /// `:units`.
    pub units: Units,
    /// `:documentation` text, kept verbatim (lines joined with `\n`).
    pub documentation: String,
    /// `:root`.
    pub root: AsfRoot,
    /// `:bonedata`, in file order.
    pub bones: Vec<AsfBone>,
    /// `:hierarchy` lines in file order: a parent (`None` = root) and its children, in order.
    pub hierarchy: Vec<(Option<usize>, Vec<usize>)>,
    /// Metres per file length unit. Defaults to `0.0254 / units.length` (0.056444 for CMU,
    /// whose lengths are inches × 0.45); [`Asf::set_scale`] changes it.
    pub scale: f64,
    /// The rotation of each bone's `axis` frame.
    axes: Vec<Quat>,
    skeleton: Skeleton,
}

impl std::ops::Deref for Asf {
    type Target = Skeleton;
    fn deref(&self) -> &Skeleton {
        &self.skeleton
    }
}

impl Asf {
    /// An `.asf` file from its sections, checking the hierarchy (every bone reachable from the
    /// root exactly once) and deriving the skeleton. `bones[i].parent` is filled in from
    /// `hierarchy`.
    pub fn new(
        version: String,
        name: String,
        units: Units,
        documentation: String,
        root: AsfRoot,
        mut bones: Vec<AsfBone>,
        hierarchy: Vec<(Option<usize>, Vec<usize>)>,
    ) -> Result<Self, InvalidSkeleton> {
        let n = bones.len();
        let mut parent: Vec<Option<Option<usize>>> = vec![None; n];
        for (p, children) in &hierarchy {
            for &c in children {
                if c >= n || p.is_some_and(|p| p >= n) {
                    return Err(InvalidSkeleton(
                        "hierarchy names a bone index out of range".into(),
                    ));
                }
                if parent[c].is_some() {
                    return Err(InvalidSkeleton(format!(
                        "bone `{}` has two parents",
                        bones[c].name
                    )));
                }
                if *p == Some(c) {
                    return Err(InvalidSkeleton(format!(
                        "bone `{}` is its own parent",
                        bones[c].name
                    )));
                }
                parent[c] = Some(*p);
            }
        }
        for (i, p) in parent.iter().enumerate() {
            match p {
                Some(p) => bones[i].parent = *p,
                None => {
                    return Err(InvalidSkeleton(format!(
                        "bone `{}` is not attached anywhere in :hierarchy",
                        bones[i].name
                    )));
                }
            }
        }
        let scale = 0.0254 / units.length;
        let skeleton = describe(&name, &units, &root, &bones, scale)?;
        let axes = bones.iter().map(|b| bone_axis(b, &units)).collect();
        Ok(Self {
            version,
            name,
            units,
            documentation,
            root,
            bones,
            hierarchy,
            scale,
            axes,
            skeleton,
        })
    }

    /// Sets metres per file length unit (see [`Asf::scale`]) and rescales the skeleton.
    pub fn set_scale(&mut self, scale: f64) {
        self.scale = scale;
        let described = describe(&self.name, &self.units, &self.root, &self.bones, scale);
        if let Ok(skeleton) = described {
            self.skeleton = skeleton;
        }
    }

    /// The skeleton the file describes.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The rotation of bone `i`'s `axis` frame C, in which its AMC channels' rotation R turns
    /// it: relative to its parent the bone turns by `C · R · C⁻¹`.
    pub(crate) fn bone_axis_rotation(&self, i: usize) -> Quat {
        self.axes[i]
    }

    /// Total number of AMC channels in one frame (root channels plus every bone's dof).
    pub fn channel_count(&self) -> usize {
        self.root.order.len() + self.bones.iter().map(|b| b.dof.len()).sum::<usize>()
    }

    /// Where each bone's channels start in a frame's channel vector (root channels come first).
    pub(crate) fn channel_offsets(&self) -> Vec<usize> {
        let mut at = self.root.order.len();
        self.bones
            .iter()
            .map(|b| {
                let o = at;
                at += b.dof.len();
                o
            })
            .collect()
    }
}

/// The skeleton that sections of an `.asf` file describe, lengths scaled by `scale`.
fn describe(
    name: &str,
    units: &Units,
    root: &AsfRoot,
    bones: &[AsfBone],
    scale: f64,
) -> Result<Skeleton, InvalidSkeleton> {
    let to_rad = |a: [f64; 3]| a.map(|v| units.angle.to_radians(v));
    let described = bones
        .iter()
        .map(|b| {
            let d = b.direction.map(|v| v * b.length * scale);
            let c = bone_axis(b, units);
            Bone {
                name: b.name.clone(),
                parent: b.parent,
                offset: Vec3::new(d[0] as f32, d[1] as f32, d[2] as f32),
                rotates: b.dof.iter().any(|d| d.rotation_axis().is_some()),
                hinge: c * b
                    .dof
                    .iter()
                    .find_map(|d| d.rotation_axis())
                    .map_or(Vec3::X, |a| a.unit()),
            }
        })
        .collect();
    let p = root.position.map(|v| (v * scale) as f32);
    let translates = bones
        .iter()
        .any(|b| b.dof.iter().any(|d| d.rotation_axis().is_none()));
    Ok(Skeleton::new(
        name.to_string(),
        described,
        Vec3::from_array(p),
        root.axis.to_quat(to_rad(root.orientation)),
    )?
    .with_bone_translation(translates))
}

/// The rotation of a bone's `axis` frame.
fn bone_axis(bone: &AsfBone, units: &Units) -> Quat {
    let to_rad = |a: [f64; 3]| a.map(|v| units.angle.to_radians(v));
    bone.axis_order.to_quat(to_rad(bone.axis))
}
