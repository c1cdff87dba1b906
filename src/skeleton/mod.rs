//! The Acclaim skeleton (what an `.asf` file describes), its poses, and forward kinematics.
//!
//! Plain Rust on `glam`: nothing here needs a Bevy `App`.

mod compare;
mod euler;
mod fk;
mod foot;
mod pose;

pub use compare::SkeletonDifference;
pub use euler::closest_euler;
pub(crate) use euler::quat_to_euler;
pub use fk::{JointTransforms, forward_kinematics};
pub use foot::Foot;
pub(crate) use foot::is_thigh;
pub use pose::{Pose, pose_from_channels};

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Axis {
    /// The X axis.
    X,
    /// The Y axis (up, in Acclaim files and in Bevy).
    Y,
    /// The Z axis.
    Z,
}

impl Axis {
    /// The unit vector along this axis.
    pub fn unit(self) -> Vec3 {
        match self {
            Axis::X => Vec3::X,
            Axis::Y => Vec3::Y,
            Axis::Z => Vec3::Z,
        }
    }

    fn letter(self) -> char {
        match self {
            Axis::X => 'X',
            Axis::Y => 'Y',
            Axis::Z => 'Z',
        }
    }
}

/// An Euler rotation order, as the order tokens of the ASF spell it (`XYZ`, `ZYX`, …).
///
/// The first letter is the rotation applied first: `XYZ` means the matrix `Rz · Ry · Rx` acting
/// on column vectors, which is how the Acclaim format (and the CMU viewer) reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct RotationOrder(pub [Axis; 3]);

impl RotationOrder {
    /// `XYZ`, the order every bone of the CMU database uses.
    pub const XYZ: RotationOrder = RotationOrder([Axis::X, Axis::Y, Axis::Z]);

    /// Parses a three-letter permutation of `XYZ` (case-insensitive).
    pub fn parse(token: &str) -> Option<Self> {
        let mut axes = [Axis::X; 3];
        let bytes = token.as_bytes();
        if bytes.len() != 3 {
            return None;
        }
        for (slot, b) in axes.iter_mut().zip(bytes) {
            *slot = match b.to_ascii_uppercase() {
                b'X' => Axis::X,
                b'Y' => Axis::Y,
                b'Z' => Axis::Z,
                _ => return None,
            };
        }
        let distinct = axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
        distinct.then_some(RotationOrder(axes))
    }

    /// The quaternion of angles (radians, indexed by axis: `[x, y, z]`) applied in this order.
    pub(crate) fn to_quat(self, angles: [f64; 3]) -> Quat {
        let mut q = Quat::IDENTITY;
        for axis in self.0 {
            let a = angles[axis as usize];
            if a != 0.0 {
                q = axis_quat(axis, a) * q;
            }
        }
        q
    }
}

impl std::fmt::Display for RotationOrder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for a in self.0 {
            write!(f, "{}", a.letter())?;
        }
        Ok(())
    }
}

/// A rotation of `angle` radians about `axis`, computed in f64 for accuracy.
pub(crate) fn axis_quat(axis: Axis, angle: f64) -> Quat {
    let (s, c) = (angle * 0.5).sin_cos();
    let (s, c) = (s as f32, c as f32);
    match axis {
        Axis::X => Quat::from_xyzw(s, 0.0, 0.0, c),
        Axis::Y => Quat::from_xyzw(0.0, s, 0.0, c),
        Axis::Z => Quat::from_xyzw(0.0, 0.0, s, c),
    }
}

/// One degree of freedom of a bone or of the root: a channel of the AMC file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dof {
    /// Rotation about X.
    Rx,
    /// Rotation about Y.
    Ry,
    /// Rotation about Z.
    Rz,
    /// Translation along X.
    Tx,
    /// Translation along Y.
    Ty,
    /// Translation along Z.
    Tz,
    /// Change of the bone's length (translation along its direction).
    L,
}

impl Dof {
    /// Parses a dof token (`rx`, `TX`, `l`, …; case-insensitive).
    pub fn parse(token: &str) -> Option<Self> {
        Some(match token.to_ascii_lowercase().as_str() {
            "rx" => Dof::Rx,
            "ry" => Dof::Ry,
            "rz" => Dof::Rz,
            "tx" => Dof::Tx,
            "ty" => Dof::Ty,
            "tz" => Dof::Tz,
            "l" => Dof::L,
            _ => return None,
        })
    }

    /// The token as bone `dof` lines write it (lower case).
    pub fn token(self) -> &'static str {
        match self {
            Dof::Rx => "rx",
            Dof::Ry => "ry",
            Dof::Rz => "rz",
            Dof::Tx => "tx",
            Dof::Ty => "ty",
            Dof::Tz => "tz",
            Dof::L => "l",
        }
    }

    /// The rotation axis, for `rx`/`ry`/`rz`.
    pub fn rotation_axis(self) -> Option<Axis> {
        match self {
            Dof::Rx => Some(Axis::X),
            Dof::Ry => Some(Axis::Y),
            Dof::Rz => Some(Axis::Z),
            _ => None,
        }
    }

    /// The translation axis, for `tx`/`ty`/`tz`.
    pub(crate) fn translation_axis(self) -> Option<Axis> {
        match self {
            Dof::Tx => Some(Axis::X),
            Dof::Ty => Some(Axis::Y),
            Dof::Tz => Some(Axis::Z),
            _ => None,
        }
    }
}

/// The unit angles are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AngleUnit {
    /// Degrees (`deg` in the ASF, `:DEGREES` in the AMC); the CMU database uses these.
    #[default]
    Degrees,
    /// Radians (`rad`, `:RADIANS`).
    Radians,
}

impl AngleUnit {
    /// Converts a value in this unit to radians.
    #[inline]
    pub fn to_radians(self, v: f64) -> f64 {
        match self {
            AngleUnit::Degrees => v.to_radians(),
            AngleUnit::Radians => v,
        }
    }
}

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
pub struct Root {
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

impl Default for Root {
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
pub struct Bone {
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

/// A parsed `.asf` skeleton with the derived data forward kinematics needs.
///
/// Joints are numbered 0 for the root and `1 + i` for bone `i` (in `:bonedata` order); the
/// position of joint `1 + i` is the end of bone `i`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// `:version`.
    pub version: String,
    /// `:name`.
    pub name: String,
    /// `:units`.
    pub units: Units,
    /// `:documentation` text, kept verbatim (lines joined with `\n`).
    pub documentation: String,
    /// `:root`.
    pub root: Root,
    /// `:bonedata`, in file order.
    pub bones: Vec<Bone>,
    /// `:hierarchy` lines in file order: a parent (`None` = root) and its children, in order.
    pub hierarchy: Vec<(Option<usize>, Vec<usize>)>,
    /// Metres per file length unit used by [`pose_from_channels`] and FK. Defaults to
    /// `0.0254 / units.length` (0.056444 for CMU, whose lengths are inches × 0.45).
    pub scale: f64,
    derived: Derived,
}

/// Data computed once from the parsed fields.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
struct Derived {
    /// Bone indices with every parent before its children.
    order: Vec<usize>,
    /// The rotation of each bone's `axis`: the frame C its AMC angles turn it in (`L = C · R ·
    /// C⁻¹`).
    c: Vec<Quat>,
    /// Rest offset of each bone's end from its start, in metres (`length · direction · scale`).
    offset: Vec<Vec3>,
    /// The root's rest orientation.
    root_orientation: Quat,
    /// Name to bone index.
    index: HashMap<String, usize>,
    /// Whether any bone has a translation or length dof.
    has_bone_translation: bool,
}

/// Why [`Skeleton::new`] refused its parts: the first problem with the hierarchy, in words
/// ("bone `lfemur` has two parents").
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidSkeleton(String);

impl Skeleton {
    /// Builds a skeleton from its parts, checking the hierarchy (every bone reachable from the
    /// root exactly once) and computing the derived FK data. `bones[i].parent` is filled in from
    /// `hierarchy`.
    pub fn new(
        version: String,
        name: String,
        units: Units,
        documentation: String,
        root: Root,
        bones: Vec<Bone>,
        hierarchy: Vec<(Option<usize>, Vec<usize>)>,
    ) -> Result<Self, InvalidSkeleton> {
        Self::checked(version, name, units, documentation, root, bones, hierarchy)
            .map_err(InvalidSkeleton)
    }

    /// [`Self::new`], its error in words.
    fn checked(
        version: String,
        name: String,
        units: Units,
        documentation: String,
        root: Root,
        mut bones: Vec<Bone>,
        hierarchy: Vec<(Option<usize>, Vec<usize>)>,
    ) -> Result<Self, String> {
        let n = bones.len();
        let mut parent: Vec<Option<Option<usize>>> = vec![None; n];
        for (p, children) in &hierarchy {
            for &c in children {
                if c >= n || p.is_some_and(|p| p >= n) {
                    return Err("hierarchy names a bone index out of range".into());
                }
                if parent[c].is_some() {
                    return Err(format!("bone `{}` has two parents", bones[c].name));
                }
                if *p == Some(c) {
                    return Err(format!("bone `{}` is its own parent", bones[c].name));
                }
                parent[c] = Some(*p);
            }
        }
        for (i, p) in parent.iter().enumerate() {
            match p {
                Some(p) => bones[i].parent = *p,
                None => {
                    return Err(format!(
                        "bone `{}` is not attached anywhere in :hierarchy",
                        bones[i].name
                    ));
                }
            }
        }
        // Breadth-first from the root: anything not reached sits on a cycle.
        let mut order = Vec::with_capacity(n);
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n + 1];
        for (i, b) in bones.iter().enumerate() {
            children[b.parent.map_or(0, |p| p + 1)].push(i);
        }
        let mut queue = std::collections::VecDeque::from(children[0].clone());
        while let Some(b) = queue.pop_front() {
            order.push(b);
            queue.extend(children[b + 1].iter().copied());
        }
        if order.len() != n {
            let stuck = (0..n).find(|i| !order.contains(i)).unwrap_or(0);
            return Err(format!(
                "hierarchy has a cycle: bone `{}` cannot be reached from root",
                bones[stuck].name
            ));
        }
        let mut index = HashMap::with_capacity(n);
        for (i, b) in bones.iter().enumerate() {
            if index.insert(b.name.clone(), i).is_some() || b.name == "root" {
                return Err(format!("bone `{}` is defined twice", b.name));
            }
        }
        let scale = 0.0254 / units.length;
        let mut skeleton = Self {
            version,
            name,
            units,
            documentation,
            root,
            bones,
            hierarchy,
            scale,
            derived: Derived {
                order,
                index,
                ..Default::default()
            },
        };
        skeleton.rederive();
        Ok(skeleton)
    }

    /// Sets metres per file length unit (see [`Skeleton::scale`]) and recomputes the offsets.
    pub fn set_scale(&mut self, scale: f64) {
        self.scale = scale;
        self.rederive();
    }

    fn rederive(&mut self) {
        let angle = self.units.angle;
        let to_rad = |a: [f64; 3]| a.map(|v| angle.to_radians(v));
        self.derived.c = self
            .bones
            .iter()
            .map(|b| b.axis_order.to_quat(to_rad(b.axis)))
            .collect();
        self.derived.offset = self
            .bones
            .iter()
            .map(|b| {
                let d = b.direction.map(|v| v * b.length * self.scale);
                Vec3::new(d[0] as f32, d[1] as f32, d[2] as f32)
            })
            .collect();
        self.derived.root_orientation = self.root.axis.to_quat(to_rad(self.root.orientation));
        self.derived.has_bone_translation = self
            .bones
            .iter()
            .any(|b| b.dof.iter().any(|d| d.rotation_axis().is_none()));
    }

    /// Number of joints: the root plus one per bone.
    pub fn joint_count(&self) -> usize {
        self.bones.len() + 1
    }

    /// The name of joint `j` (`root` for 0, else the bone's name).
    pub fn joint_name(&self, j: usize) -> &str {
        if j == 0 {
            "root"
        } else {
            &self.bones[j - 1].name
        }
    }

    /// The parent joint of joint `j` (`None` for the root).
    pub fn joint_parent(&self, j: usize) -> Option<usize> {
        (j > 0).then(|| self.bones[j - 1].parent.map_or(0, |p| p + 1))
    }

    /// The index of the bone called `name`.
    pub fn bone_index(&self, name: &str) -> Option<usize> {
        self.derived.index.get(name).copied()
    }

    /// Bone indices ordered so that every parent comes before its children.
    pub fn topological_order(&self) -> &[usize] {
        &self.derived.order
    }

    /// The rotation of bone `i`'s `axis` frame C, in which its AMC channels' rotation R turns
    /// it: relative to its parent the bone turns by `C · R · C⁻¹`.
    pub(crate) fn bone_axis_rotation(&self, i: usize) -> Quat {
        self.derived.c[i]
    }

    /// The rest offset of bone `i`'s end from its start, in metres.
    pub fn bone_offset(&self, i: usize) -> Vec3 {
        self.derived.offset[i]
    }

    /// The root's rest orientation (its `orientation` in `axis` order).
    pub(crate) fn root_orientation(&self) -> Quat {
        self.derived.root_orientation
    }

    /// Whether any bone has a `tx`/`ty`/`tz`/`l` dof (poses then carry per-bone offsets).
    pub(crate) fn has_bone_translation(&self) -> bool {
        self.derived.has_bone_translation
    }

    /// Total number of AMC channels in one frame (root channels plus every bone's dof).
    pub fn channel_count(&self) -> usize {
        self.root.order.len() + self.bones.iter().map(|b| b.dof.len()).sum::<usize>()
    }

    /// Total number of degrees of freedom of the bones (excluding the root).
    pub fn bone_dof_count(&self) -> usize {
        self.bones.iter().map(|b| b.dof.len()).sum()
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
