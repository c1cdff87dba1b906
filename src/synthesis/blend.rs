//! Ease-in/ease-out blend weights, and blending of aligned poses.

use crate::graph::MotionGraph;
use crate::ground::Alignment;
use crate::skeleton::Pose;
use serde::{Deserialize, Serialize};

/// The shape of the blend weight over a window of `n` frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum BlendCurve {
    /// An ease-in/ease-out sine, `W[f] = (1 + sin(π·f/(n−1) − π/2)) / 2`: 0 at the first frame,
    /// 1 at the last, with zero slope at both ends.
    #[default]
    Sine,
    /// Kovar et al. 2002 §4's C¹ cubic, `α(p) = 2((p+1)/n)³ − 3((p+1)/n)² + 1`, here returned as
    /// the weight of the second motion, `1 − α`.
    KovarCubic,
}

/// The weight of the second motion at frame `f` of an `n`-frame blend window: 0 at the start,
/// 1 at the end (for [`BlendCurve::KovarCubic`], `1 − α(f)`, which reaches 1 at `f = n − 1`),
/// monotone in between.
#[cfg(test)]
pub(crate) fn blend_weight(curve: BlendCurve, f: usize, n: usize) -> f32 {
    blend_weight_at(curve, f.min(n.saturating_sub(1)) as f32, n)
}

/// [`blend_weight`] at a fractional frame `f` in `[0, n − 1]` (clamped), for playback between
/// mocap frames.
pub(crate) fn blend_weight_at(curve: BlendCurve, f: f32, n: usize) -> f32 {
    if n <= 1 {
        return 1.0;
    }
    let n = n as f64;
    let f = (f as f64).clamp(0.0, n - 1.0);
    let w = match curve {
        BlendCurve::Sine => {
            (1.0 + (std::f64::consts::PI * f / (n - 1.0) - std::f64::consts::FRAC_PI_2).sin()) / 2.0
        }
        BlendCurve::KovarCubic => {
            let p = (f + 1.0) / n;
            1.0 - (2.0 * p * p * p - 3.0 * p * p + 1.0)
        }
    };
    w.clamp(0.0, 1.0) as f32
}

/// Moves a pose rigidly in the ground plane: its root rotation is turned by the alignment's
/// angle about Y and its root position carried by the alignment.
#[cfg(test)]
pub(crate) fn align_pose(pose: &Pose, alignment: &Alignment) -> Pose {
    let mut out = pose.clone();
    align_pose_in_place(&mut out, alignment);
    out
}

/// [`align_pose`] without a copy.
pub(crate) fn align_pose_in_place(pose: &mut Pose, alignment: &Alignment) {
    pose.root_translation = alignment.apply(pose.root_translation);
    pose.rotations[0] = (alignment.rotation() * pose.rotations[0]).normalize();
}

/// Blends two poses of one skeleton: root position by lerp, every joint rotation by SLERP on
/// the shortest arc, bone offsets (when present) by lerp. `w` is the weight of `b`.
#[cfg(test)]
pub(crate) fn blend_poses(a: &Pose, b: &Pose, w: f32) -> Pose {
    let mut out = a.clone();
    blend_into(&mut out, b, w);
    out
}

/// [`blend_poses`] in place: `a` becomes the blend of `a` and `b`.
pub(crate) fn blend_into(a: &mut Pose, b: &Pose, w: f32) {
    a.root_translation = a.root_translation.lerp(b.root_translation, w);
    for (qa, qb) in a.rotations.iter_mut().zip(&b.rotations) {
        // glam's slerp takes the shortest arc (it flips `qb` when the dot product is negative).
        *qa = qa.slerp(*qb, w).normalize();
    }
    for (pa, pb) in a.offsets.iter_mut().zip(&b.offsets) {
        *pa = pa.lerp(*pb, w);
    }
}

/// How a transition is played: the source frame its blend starts at, the target frame the blend
/// starts at, and the blend length. `blend` is the requested length (the graph's window `k` when
/// `None`). A shorter blend sits in the middle of the edge's window. A longer one grows the
/// window on both sides, but never back past `entry` (the frame the source node was entered
/// at) nor past the end of the target node, so it may come out shorter than asked.
pub(crate) fn blend_frames(
    graph: &MotionGraph,
    edge: usize,
    entry: i64,
    blend: Option<usize>,
) -> (i64, i64, usize) {
    let e = graph.edges[edge];
    let k = graph.params.window as i64;
    let b = blend.unwrap_or(graph.params.window).max(1) as i64;
    let source = e.source.frame as i64;
    let target = e.target.frame as i64;
    if b <= k {
        let o = (k - b) / 2;
        let mut a_first = source + o;
        let mut b_first = target - k + 1 + o;
        if a_first < entry {
            b_first += entry - a_first;
            a_first = entry;
        }
        return (a_first, b_first, b as usize);
    }
    let extra = b - k;
    let to_end = graph.nodes[e.to as usize].end as i64;
    let before = (extra / 2).min(source - entry).max(0);
    let after = (extra - extra / 2).min(to_end - target - 1).max(0);
    (
        source - before,
        target - k + 1 - before,
        (k + before + after) as usize,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    #[test]
    fn weights_run_from_zero_to_one_and_are_monotone() {
        for curve in [BlendCurve::Sine, BlendCurve::KovarCubic] {
            for n in [2, 3, 10, 40] {
                let w: Vec<f32> = (0..n).map(|f| blend_weight(curve, f, n)).collect();
                assert!(w.windows(2).all(|p| p[1] >= p[0]), "{curve:?} {n}: {w:?}");
                assert!(
                    (w[n - 1] - 1.0).abs() < 1e-6,
                    "{curve:?} {n}: ends at {}",
                    w[n - 1]
                );
                assert!(w.iter().all(|v| (0.0..=1.0).contains(v)));
            }
            let w0 = blend_weight(curve, 0, 40);
            assert!(w0 < 0.01, "{curve:?} starts at {w0}");
        }
        assert_eq!(blend_weight(BlendCurve::Sine, 0, 40), 0.0);
        assert!((blend_weight(BlendCurve::Sine, 20, 41) - 0.5).abs() < 1e-6);
    }

    fn pose(angle: f32, x: f32) -> Pose {
        Pose {
            root_translation: Vec3::new(x, 1.0, 0.0),
            rotations: vec![
                Quat::from_rotation_y(angle),
                Quat::from_rotation_x(angle * 0.5),
            ],
            offsets: Vec::new(),
        }
    }

    #[test]
    fn blending_a_pose_with_itself_is_the_pose() {
        let p = pose(0.7, 2.0);
        for w in [0.0, 0.3, 1.0] {
            let b = blend_poses(&p, &p, w);
            assert!((b.root_translation - p.root_translation).length() < 1e-6);
            for (q, r) in b.rotations.iter().zip(&p.rotations) {
                assert!(q.angle_between(*r) < 1e-3);
            }
        }
    }

    #[test]
    fn slerp_takes_the_shortest_arc_and_alignment_moves_the_root() {
        let a = pose(0.0, 0.0);
        let mut b = pose(0.2, 1.0);
        b.rotations[0] = -b.rotations[0]; // the same rotation, opposite hemisphere
        let m = blend_poses(&a, &b, 0.5);
        assert!(m.rotations[0].angle_between(Quat::from_rotation_y(0.1)) < 1e-4);
        assert!((m.root_translation.x - 0.5).abs() < 1e-6);
        let al = Alignment {
            angle: std::f64::consts::FRAC_PI_2,
            translation: [1.0, 2.0],
        };
        let moved = align_pose(&pose(0.0, 1.0), &al);
        // R_y(90°) carries +X to −Z.
        assert!((moved.root_translation - Vec3::new(1.0, 1.0, 1.0)).length() < 1e-5);
        assert!(
            moved.rotations[0].angle_between(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2))
                < 1e-5
        );
    }
}
