//! Joint maps: which source joint drives each target bone.
//!
//! A map is found from the two rigs' [`BodyParts`] (so CMU ASF, CMU BVH, Bandai BVH and
//! Mixamo names all pair up without a table per pair), then a user's pairs by name override it.
//! Chains of different lengths (CMU's three spine bones against Bandai's two) pair by position
//! along the chain, ends to ends, so the chest follows the chest and the head the head.

use super::parts::{BodyParts, Side};
use crate::skeleton::Skeleton;

/// Why two rigs do not map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// A pair names a bone a rig does not have.
    #[error("the {rig} skeleton has no bone `{name}`")]
    NoBone {
        /// `source` or `target`.
        rig: &'static str,
        /// The name asked for.
        name: String,
    },
    /// Nothing but the root pairs up.
    #[error(
        "no bone of the target maps to the source (legs, arms, spine by name and hierarchy); pair them by name (--map SOURCE=TARGET)"
    )]
    Nothing,
}

/// For each joint of the target (0 = root, `1 + i` = bone `i`), the source joint whose motion it
/// takes, or `None` (the bone keeps its rest rotation relative to its parent). The roots always
/// pair.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JointMap {
    /// `source_of[target joint]`.
    pub source_of: Vec<Option<usize>>,
}

/// Pairs chain `t` of the target with chain `s` of the source by position along them.
fn pair_chains(source: &[usize], target: &[usize], out: &mut [Option<usize>]) {
    if source.is_empty() {
        return;
    }
    let (ns, nt) = (source.len(), target.len());
    for (k, &t) in target.iter().enumerate() {
        let s = if nt == 1 {
            ns - 1
        } else {
            (k * (ns - 1) + (nt - 1) / 2) / (nt - 1)
        };
        out[t + 1] = Some(source[s] + 1);
    }
}

impl JointMap {
    /// The map found from both rigs' parts: legs to legs, arms to arms (side by side), spine to
    /// spine and neck to neck by position along the chain; target bones without rotation
    /// channels stay unmapped.
    pub(crate) fn by_parts(source: &Skeleton, target: &Skeleton) -> JointMap {
        let (s, t) = (BodyParts::find(source), BodyParts::find(target));
        let mut source_of = vec![None; target.joint_count()];
        source_of[0] = Some(0);
        let mut pair = |s: Option<usize>, t: Option<usize>| {
            if let (Some(s), Some(t)) = (s, t) {
                source_of[t + 1] = Some(s + 1);
            }
        };
        for side in [Side::Left, Side::Right] {
            let i = side as usize;
            if let (Some(a), Some(b)) = (s.legs[i], t.legs[i]) {
                pair(a.hip, b.hip);
                for (x, y) in [(a.thigh, b.thigh), (a.shin, b.shin), (a.foot, b.foot)] {
                    pair(Some(x), Some(y));
                }
                pair(Some(a.toes), Some(b.toes));
            }
            if let (Some(a), Some(b)) = (s.arms[i], t.arms[i]) {
                pair(a.clavicle, b.clavicle);
                pair(Some(a.upper), Some(b.upper));
                pair(Some(a.forearm), Some(b.forearm));
                pair(a.hand, b.hand);
            }
        }
        pair_chains(&s.spine, &t.spine, &mut source_of);
        pair_chains(&s.neck, &t.neck, &mut source_of);
        // A target bone without rotation channels (a BVH link, CMU's `lhipjoint`) cannot take
        // a rotation: whatever it is given, a file written for the rig loses.
        for (b, bone) in target.bones().iter().enumerate() {
            if !bone.rotates {
                source_of[b + 1] = None;
            }
        }
        JointMap { source_of }
    }

    /// The bones paired by body part (target bones without rotation channels left out), then
    /// each `(source bone, target bone)` name pair replaces what the target bone had (`root`
    /// names the root). An empty source name leaves the target bone
    /// unmapped. Errors on a name a rig lacks, or when only the roots pair.
    pub fn new(
        source: &Skeleton,
        target: &Skeleton,
        pairs: &[(String, String)],
    ) -> Result<JointMap, MapError> {
        let mut map = JointMap::by_parts(source, target);
        let joint = |rig: &'static str, s: &Skeleton, name: &str| {
            if name == "root" {
                return Ok(0);
            }
            s.bone_index(name).map(|b| b + 1).ok_or(MapError::NoBone {
                rig,
                name: name.to_string(),
            })
        };
        for (from, to) in pairs {
            let t = joint("target", target, to)?;
            map.source_of[t] = if from.is_empty() {
                None
            } else {
                Some(joint("source", source, from)?)
            };
        }
        if map.mapped() == 0 {
            return Err(MapError::Nothing);
        }
        Ok(map)
    }

    /// How many target bones (not counting the root) take a source joint's motion.
    pub fn mapped(&self) -> usize {
        self.source_of.iter().skip(1).flatten().count()
    }

    /// The pairs as names, `(source joint, target joint)`, in target order.
    pub fn named_pairs<'a>(
        &self,
        source: &'a Skeleton,
        target: &'a Skeleton,
    ) -> Vec<(&'a str, &'a str)> {
        self.source_of
            .iter()
            .enumerate()
            .filter_map(|(t, s)| Some((source.joint_name((*s)?), target.joint_name(t))))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_pair_ends_to_ends() {
        let mut out = vec![None; 5];
        pair_chains(&[0, 1, 2], &[0, 1], &mut out);
        assert_eq!(&out[1..3], &[Some(1), Some(3)]);
        let mut out = vec![None; 5];
        pair_chains(&[0, 1], &[0, 1, 2], &mut out);
        assert_eq!(&out[1..4], &[Some(1), Some(2), Some(2)]);
        let mut out = vec![None; 5];
        pair_chains(&[5, 6, 7], &[3], &mut out);
        assert_eq!(out[4], Some(8));
    }
}
