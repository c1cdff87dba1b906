//! The skeleton every stage above the file formats works with: named bones, each hanging from
//! its parent with a rest vector in metres, whatever file described them; its poses; and
//! forward kinematics.
//!
//! What a file format adds (the Acclaim file's dof lists, axis frames, units and limits; BVH's
//! channel orders and End Sites) lives in that format's types under [`crate::formats`], which
//! read into and write from this one. Plain Rust on `glam`: nothing here needs a Bevy `App`.

mod fk;
mod foot;
mod helper;
mod nodes;
mod pose;

pub use fk::{JointTransforms, forward_kinematics};
pub use foot::Foot;
pub(crate) use foot::{body_size, is_thigh, legs_length};
pub(crate) use helper::is_helper_name;
pub(crate) use nodes::{pose_of_nodes, skeleton_of_nodes};
pub use pose::Pose;

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// One bone: a segment from its parent's end (the root, for a bone without a parent) to its
/// own end, where joint `1 + i` of bone `i` sits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bone {
    /// The bone's name, unique in its skeleton (and never `root`).
    pub name: String,
    /// Index of the parent bone, or `None` when the bone hangs from the root.
    pub parent: Option<usize>,
    /// The vector from the bone's start to its end at rest, in metres, in the skeleton's rest
    /// frame (every bone unrotated, the root turned by [`Skeleton::rest_orientation`]).
    pub offset: Vec3,
    /// Whether the bone ever turns relative to its parent. A fixed bone (an Acclaim bone with
    /// no rotation dof, such as CMU's `lhipjoint`) only carries its children; retargeting and
    /// rig binding skip it.
    pub rotates: bool,
    /// The axis the bone bends about first, in its parent's frame: for a shin, the knee's
    /// hinge, which the foot-skate cleanup's leg IK turns about. Files that write one-axis
    /// knees state it (Acclaim: the bone's first rotation dof, in its `axis` frame); unit X
    /// where nothing says.
    pub hinge: Vec3,
}

/// A skeleton: a root joint and bones hanging from it (see [`Bone`]).
///
/// Joints are numbered 0 for the root and `1 + i` for the end of bone `i`; a [`Pose`] holds one
/// rotation per joint in that numbering.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// The skeleton's name (an Acclaim `:name`; may be empty).
    pub name: String,
    bones: Vec<Bone>,
    /// The root's rest position, in metres.
    rest_translation: Vec3,
    /// The root's rest rotation.
    rest_orientation: Quat,
    /// Bone indices with every parent before its children.
    order: Vec<usize>,
    /// Name to bone index.
    index: HashMap<String, usize>,
    /// Whether poses carry per-bone offsets (bones that translate or stretch).
    translates: bool,
}

/// Why [`Skeleton::new`] refused its parts: the first problem with the hierarchy, in words
/// ("bone `lfemur` is defined twice").
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidSkeleton(pub(crate) String);

impl Skeleton {
    /// A skeleton of `bones` under a root at rest at `rest_translation` turned by
    /// `rest_orientation`; every bone's parent must exist and every bone must be reachable
    /// from the root, with names unique and none called `root`.
    pub fn new(
        name: String,
        bones: Vec<Bone>,
        rest_translation: Vec3,
        rest_orientation: Quat,
    ) -> Result<Self, InvalidSkeleton> {
        let n = bones.len();
        if let Some(b) = bones.iter().find(|b| b.parent.is_some_and(|p| p >= n)) {
            return Err(InvalidSkeleton(format!(
                "bone `{}` hangs from a bone index out of range",
                b.name
            )));
        }
        // Breadth-first from the root, children in bone order: anything not reached sits on a
        // cycle.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n + 1];
        for (i, b) in bones.iter().enumerate() {
            children[b.parent.map_or(0, |p| p + 1)].push(i);
        }
        let mut order = Vec::with_capacity(n);
        let mut queue = std::collections::VecDeque::from(children[0].clone());
        while let Some(b) = queue.pop_front() {
            order.push(b);
            queue.extend(children[b + 1].iter().copied());
        }
        if order.len() != n {
            let stuck = (0..n).find(|i| !order.contains(i)).unwrap_or(0);
            return Err(InvalidSkeleton(format!(
                "hierarchy has a cycle: bone `{}` cannot be reached from root",
                bones[stuck].name
            )));
        }
        let mut index = HashMap::with_capacity(n);
        for (i, b) in bones.iter().enumerate() {
            if index.insert(b.name.clone(), i).is_some() || b.name == "root" {
                return Err(InvalidSkeleton(format!(
                    "bone `{}` is defined twice",
                    b.name
                )));
            }
        }
        Ok(Self {
            name,
            bones,
            rest_translation,
            rest_orientation,
            order,
            index,
            translates: false,
        })
    }

    /// The same skeleton, its poses carrying per-bone offsets ([`Pose::offsets`]) when
    /// `translates`: for files whose bones translate or stretch (Acclaim `tx`/`l` dofs).
    pub(crate) fn with_bone_translation(mut self, translates: bool) -> Self {
        self.translates = translates;
        self
    }

    /// The bones, in their numbering.
    pub fn bones(&self) -> &[Bone] {
        &self.bones
    }

    /// Number of bones (one fewer than the joints).
    pub fn bone_count(&self) -> usize {
        self.bones.len()
    }

    /// Number of joints: the root plus one per bone.
    pub fn joint_count(&self) -> usize {
        self.bones.len() + 1
    }

    /// The name of joint `j` (`root` for 0, else its bone's name).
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
        self.index.get(name).copied()
    }

    /// The first child of bone `i`, in bone order.
    pub(crate) fn first_child(&self, i: usize) -> Option<usize> {
        self.bones.iter().position(|c| c.parent == Some(i))
    }

    /// Bone indices ordered so that every parent comes before its children.
    pub fn topological_order(&self) -> &[usize] {
        &self.order
    }

    /// The rest vector of bone `i`, from its start to its end, in metres.
    pub fn bone_offset(&self, i: usize) -> Vec3 {
        self.bones[i].offset
    }

    /// The root's rest position, in metres.
    pub fn rest_translation(&self) -> Vec3 {
        self.rest_translation
    }

    /// The root's rest rotation.
    pub fn rest_orientation(&self) -> Quat {
        self.rest_orientation
    }

    /// Whether poses carry per-bone offsets (see [`Pose::offsets`]).
    pub(crate) fn has_bone_translation(&self) -> bool {
        self.translates
    }

    /// How `self`'s joints differ from `other`'s (another count, a joint named otherwise, or
    /// hanging from another parent), in words said of `self`; `None` for the same joints.
    /// What a file says beyond the joints (the Acclaim file's channels and proportions) is
    /// compared by [`crate::formats::Asf::difference`], which reports this first.
    pub(crate) fn hierarchy_difference(&self, other: &Skeleton) -> Option<String> {
        if self.joint_count() != other.joint_count() {
            return Some(format!(
                "it has {} joints, not {}",
                self.joint_count(),
                other.joint_count()
            ));
        }
        (1..self.joint_count()).find_map(|j| {
            let (a, b) = (self.joint_name(j), other.joint_name(j));
            if a != b {
                Some(format!("its bone {j} is `{a}`, not `{b}`"))
            } else {
                (self.joint_parent(j) != other.joint_parent(j))
                    .then(|| format!("its bone `{a}` hangs from another parent"))
            }
        })
    }
}
