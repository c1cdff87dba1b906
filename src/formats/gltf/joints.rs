//! Which of a skin's joints carry the body. A game character's skin often lists every bone of
//! its rig, and a Blender control rig adds bones that never deform the mesh: controls
//! (`Ctrl_Hand_L`), IK chains and their targets and poles (`Leg_IK_L`, `Knee_Pole_L`), roll
//! cursors under the feet, Rigify's `MCH-`/`ORG-`/`WGT-` bones. They move, but they are not
//! the motion: a graph that compared them would weigh a pole's swing like a hand's.
//!
//! Where the mesh's vertex weights can be read they decide: a joint is kept when it, or a
//! joint below it, weights a vertex, and a joint that weights none is kept only as a bone's
//! end: a chain of weightless joints with no helper's name hanging from a weighted joint
//! (`HeadTop_End`, a toe's tip, a thumb of zero length and its end), where it is that
//! joint's only child or not its first (a weightless first child among others, a pivot,
//! would decide where the weighted joint's bone ends). Where they cannot (no mesh on the skin, or a compressed mesh
//! the reader does not decode) a bone's name decides: a joint whose name says it is a helper
//! is dropped with every joint below it. A skin's `inverseBindMatrices` list helpers too, so
//! they decide nothing. A dropped joint is passed through: the joints kept below it hang from
//! the kept joint above, at their own places.

use crate::skeleton::is_helper_name;
use gltf::mesh::Semantic;

/// Which nodes (of `children`'s hierarchy) weight a vertex of a mesh skinned by `skin`, or
/// `None` when no mesh uses the skin or some primitive's weights cannot be read (a
/// `KHR_draco_mesh_compression` primitive keeps them in its compressed stream).
pub(super) fn deforming_nodes(
    doc: &gltf::Document,
    skin: &gltf::Skin,
    buffers: &[Vec<u8>],
) -> Option<Vec<bool>> {
    let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
    let mut deforms = vec![false; doc.nodes().count()];
    let mut seen = false;
    for node in doc.nodes() {
        let (Some(mesh), Some(s)) = (node.mesh(), node.skin()) else {
            continue;
        };
        if s.index() != skin.index() {
            continue;
        }
        for primitive in mesh.primitives() {
            let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
            let mut set = 0;
            while primitive.get(&Semantic::Joints(set)).is_some() {
                let joint_sets = reader.read_joints(set)?.into_u16();
                let weight_sets = reader.read_weights(set)?.into_f32();
                for (j, w) in joint_sets.zip(weight_sets) {
                    for (&j, &w) in j.iter().zip(&w) {
                        if w > 1e-4 {
                            *deforms.get_mut(*joints.get(usize::from(j))?)? = true;
                        }
                    }
                }
                seen = true;
                set += 1;
            }
        }
    }
    seen.then_some(deforms)
}

/// Which joints from `hips` down are kept (see the module documentation): `children` are each
/// node's children, `is_joint` the skin's joints, `deforms` what the mesh weights say when
/// they could be read; `keep_all` keeps every joint.
pub(super) fn kept_joints(
    children: &[Vec<usize>],
    names: &[String],
    is_joint: &[bool],
    hips: usize,
    deforms: Option<&[bool]>,
    keep_all: bool,
) -> Vec<bool> {
    let n = children.len();
    // Whether a node or one below it weights a vertex (a node met twice, which glTF forbids,
    // is left to the caller's walk to report).
    let mut below = vec![false; n];
    if let Some(d) = deforms {
        let mut order = vec![hips];
        let mut at = 0;
        let mut seen = vec![false; n];
        while at < order.len() {
            for &c in &children[order[at]] {
                if !std::mem::replace(&mut seen[c], true) {
                    order.push(c);
                }
            }
            at += 1;
        }
        for &k in order.iter().rev() {
            below[k] = (is_joint[k] && d[k]) || children[k].iter().any(|&c| below[c]);
        }
    }
    let mut keep = vec![false; n];
    keep[hips] = true;
    // (node, its parent node, whether a helper is above it)
    // Whether a node's subtree is one chain of joints that are no helpers (a finger's tip, a
    // thumb of zero length and its end).
    let chain = |mut k: usize| {
        for _ in 0..n {
            if !is_joint[k] || is_helper_name(&names[k]) {
                return false;
            }
            match children[k][..] {
                [] => return true,
                [c] => k = c,
                _ => return false,
            }
        }
        false
    };
    // (node, its parent node, whether a helper is above it, whether it ends a kept bone)
    let mut stack: Vec<(usize, usize, bool, bool)> = children[hips]
        .iter()
        .map(|&c| (c, hips, false, false))
        .collect();
    let mut steps = 0;
    while let Some((k, parent, under_helper, in_end)) = stack.pop() {
        steps += 1;
        if steps > n {
            break;
        }
        let helper = is_joint[k] && is_helper_name(&names[k]);
        // A bone's end: a chain of weightless joints hanging from a weighted one, where it
        // does not decide where that joint's bone ends (its only child, or not its first) —
        // a weightless first child among others would move the bone's end onto a pivot.
        let ends = |d: &[bool]| {
            d[parent] && chain(k) && (children[parent].len() == 1 || children[parent][0] != k)
        };
        let (kept, end) = match deforms {
            _ if keep_all => (true, false),
            Some(d) => {
                let end = in_end || ends(d);
                (d[k] || (!helper && below[k]) || (!helper && end), end)
            }
            None => (!helper && !under_helper, false),
        };
        keep[k] = is_joint[k] && kept;
        stack.extend(
            children[k]
                .iter()
                .map(|&c| (c, k, under_helper || helper, end && keep[k])),
        );
    }
    keep
}

#[cfg(test)]
mod tests {
    use super::*;

    /// hips(0) → spine(1) → head(2) → head_end(3); hips → thigh(4) → ik_pole(5);
    /// hips → ctrl(6) → ctrl_child(7).
    fn rig() -> (Vec<Vec<usize>>, Vec<String>) {
        let children = vec![
            vec![1, 4, 6],
            vec![2],
            vec![3],
            vec![],
            vec![5],
            vec![],
            vec![7],
            vec![],
        ];
        let names = [
            "hips",
            "spine",
            "head",
            "head_end",
            "thigh",
            "knee_pole",
            "Ctrl_X",
            "child",
        ];
        (children, names.map(String::from).to_vec())
    }

    #[test]
    fn names_drop_helpers_and_what_hangs_from_them() {
        let (children, names) = rig();
        let joints = vec![true; 8];
        let keep = kept_joints(&children, &names, &joints, 0, None, false);
        assert_eq!(keep, [true, true, true, true, true, false, false, false]);
        let all = kept_joints(&children, &names, &joints, 0, None, true);
        assert!(all.iter().all(|&k| k));
    }

    #[test]
    fn weights_keep_what_deforms_and_the_end_of_a_bone() {
        let (children, names) = rig();
        let joints = vec![true; 8];
        // The helper's child weights vertices (kept, hanging from the hips); the pole and the
        // helper weight none; head_end is the head's one child.
        let deforms = [true, true, true, false, true, false, false, true];
        let keep = kept_joints(&children, &names, &joints, 0, Some(&deforms), false);
        assert_eq!(keep, [true, true, true, true, true, false, false, true]);
    }

    /// wrist(1) → hand(2), wrist → thumb(3) → thumb_end(4); wrist's first child `pivot(5)`
    /// in another rig. A weightless thumb after the hand ends a bone and is kept; a
    /// weightless first child among others is not.
    #[test]
    fn a_weightless_thumb_is_kept_and_a_weightless_first_child_is_not() {
        let names = ["hips", "wrist", "hand", "thumb", "thumb_end", "pivot"]
            .map(String::from)
            .to_vec();
        let joints = vec![true; 6];
        let deforms = [true, true, true, false, false, false];
        let thumb = vec![vec![1], vec![2, 3], vec![], vec![4], vec![], vec![]];
        let keep = kept_joints(&thumb, &names, &joints, 0, Some(&deforms), false);
        assert_eq!(keep, [true, true, true, true, true, false]);
        let pivot = vec![vec![1], vec![5, 2], vec![], vec![], vec![], vec![]];
        let keep = kept_joints(&pivot, &names, &joints, 0, Some(&deforms), false);
        assert_eq!(keep, [true, true, true, false, false, false]);
    }
}
