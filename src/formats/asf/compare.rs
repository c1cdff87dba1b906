//! Whether two `.asf` skeletons are the same, and if not, how far apart: the one comparison the
//! CLI's database, the runtime's database and the runtime's rebinding all decide by (issue 26).

use super::Asf;
use std::fmt;

/// How two skeletons differ: the coarsest difference found, with what it is.
///
/// Coarsest first: other joints ([`Self::Hierarchy`]) say more than other channels on the same
/// joints ([`Self::Channels`]), which say more than other proportions on the same channels
/// ([`Self::Proportions`]). What kinematics never reads (names of the file and skeleton,
/// documentation, limits, ids, masses, a bone's extra lines) is no difference.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SkeletonDifference {
    /// Other joints: another count, a joint named otherwise, or hanging from another parent.
    /// Nothing of one plays on the other.
    Hierarchy(String),
    /// The same joints, other channels (the root's channel order or a bone's dofs): a clip's
    /// numbers mean other rotations.
    Channels(String),
    /// The same joints and channels, other bone lengths, directions, axes, rest root or units:
    /// another subject of the same rig, whose clips play after
    /// [`crate::database::carry_clip`].
    Proportions(String),
}

impl SkeletonDifference {
    /// Whether the two are the same rig (only their proportions differ), so one's clips can be
    /// carried onto the other.
    pub(crate) fn same_rig(&self) -> bool {
        matches!(self, Self::Proportions(_))
    }
}

impl fmt::Display for SkeletonDifference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Hierarchy(what) | Self::Channels(what) | Self::Proportions(what) => {
                f.write_str(what)
            }
        }
    }
}

impl Asf {
    /// How `self` differs from `other` (`None`: the same skeleton, whose clips play on the
    /// other as they are). The first difference of the coarsest kind is the one reported,
    /// said of `self` ("its bone 3 is `lhipjoint`, not `lfemur`").
    pub(crate) fn difference(&self, other: &Asf) -> Option<SkeletonDifference> {
        self.skeleton()
            .hierarchy_difference(other)
            .map(SkeletonDifference::Hierarchy)
            .or_else(|| {
                self.channel_difference(other)
                    .map(SkeletonDifference::Channels)
            })
            .or_else(|| {
                self.proportion_difference(other)
                    .map(SkeletonDifference::Proportions)
            })
    }

    fn channel_difference(&self, other: &Asf) -> Option<String> {
        if self.root.order != other.root.order {
            return Some("its root channels differ".into());
        }
        self.bones
            .iter()
            .zip(&other.bones)
            .find(|(a, b)| a.dof != b.dof)
            .map(|(a, _)| format!("its bone `{}` has other dofs", a.name))
    }

    fn proportion_difference(&self, other: &Asf) -> Option<String> {
        let (a, b) = (&self.root, &other.root);
        if a.axis != b.axis || a.position != b.position || a.orientation != b.orientation {
            return Some("its root's rest differs".into());
        }
        if self.units.length != other.units.length
            || self.units.angle != other.units.angle
            || self.scale != other.scale
        {
            return Some("its units differ".into());
        }
        self.bones
            .iter()
            .zip(&other.bones)
            .find(|(a, b)| {
                a.direction != b.direction
                    || a.length != b.length
                    || a.axis != b.axis
                    || a.axis_order != b.axis_order
            })
            .map(|(a, _)| {
                format!(
                    "its bone `{}` has another length, direction or axis",
                    a.name
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample;

    /// The sample's skeleton against altered copies: each alteration is found at its kind, a
    /// coarser one wins over a finer, and what kinematics never reads is no difference.
    #[test]
    fn each_difference_is_found_at_its_kind() {
        let skeleton = sample::sample_skeleton();
        assert_eq!(skeleton.difference(&skeleton.clone()), None);

        let mut docs = skeleton.clone();
        docs.documentation = "another file's words".into();
        docs.name = "another".into();
        docs.bones[0].limits.clear();
        assert_eq!(skeleton.difference(&docs), None);

        let mut longer = skeleton.clone();
        longer.bones[2].length *= 1.1;
        let d = longer.difference(&skeleton).unwrap();
        assert!(d.same_rig(), "{d}");
        assert!(d.to_string().contains(&skeleton.bones[2].name), "{d}");

        let mut dofs = longer.clone();
        dofs.bones[1].dof.pop();
        let d = dofs.difference(&skeleton).unwrap();
        assert!(matches!(d, SkeletonDifference::Channels(_)), "{d}");
        assert!(!d.same_rig());

        // The skeleton is derived from the sections when the file is made: a renamed bone is
        // another file.
        let mut bones = dofs.bones.clone();
        bones[3].name = "elsewhere".into();
        let renamed = Asf::new(
            dofs.version.clone(),
            dofs.name.clone(),
            dofs.units.clone(),
            dofs.documentation.clone(),
            dofs.root.clone(),
            bones,
            dofs.hierarchy.clone(),
        )
        .unwrap();
        let d = renamed.difference(&skeleton).unwrap();
        assert_eq!(
            d,
            SkeletonDifference::Hierarchy(format!(
                "its bone 4 is `elsewhere`, not `{}`",
                skeleton.bones[3].name
            ))
        );
    }
}
