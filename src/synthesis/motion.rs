//! Endless motion from a graph walk: play each node, and at a transition align the next clip
//! and blend over the transition's window (the assignment's steps (a)–(d)).

use super::blend::{BlendCurve, align_pose, blend_poses, blend_weight};
use super::walk::RandomWalk;
use crate::database::Database;
use crate::graph::{Alignment, EdgeKind, FrameRef, MotionGraph};
use crate::skeleton::Pose;
use serde::Serialize;

/// A transition taken during synthesis.
#[derive(Debug, Clone, Serialize)]
pub struct TransitionLog {
    /// When the blend starts, seconds from the start of the synthesized motion.
    pub time_s: f64,
    /// Clip name and frame the blend starts at.
    pub from: LoggedFrame,
    /// Clip name and frame the blend ends at.
    pub to: LoggedFrame,
    /// The transition's distance.
    pub cost: f64,
}

/// A clip frame, by clip name.
#[derive(Debug, Clone, Serialize)]
pub struct LoggedFrame {
    /// Clip name.
    pub clip: String,
    /// Frame within the clip, from 0.
    pub frame: u32,
}

/// Synthesized motion: one pose per output frame at the database rate.
#[derive(Debug, Clone)]
pub struct Synthesized {
    /// The poses, in world coordinates.
    pub poses: Vec<Pose>,
    /// The transitions taken, in order.
    pub transitions: Vec<TransitionLog>,
}

/// `outer ∘ inner`: apply `inner`, then `outer`.
pub fn compose(outer: &Alignment, inner: &Alignment) -> Alignment {
    let (s, c) = outer.angle.sin_cos();
    let [x, z] = inner.translation;
    Alignment {
        angle: outer.angle + inner.angle,
        translation: [
            c * x + s * z + outer.translation[0],
            -s * x + c * z + outer.translation[1],
        ],
    }
}

/// Walks `graph` at random (seeded, or from OS entropy) until `frames` poses are made.
///
/// Each node is played from where the walk entered it; a continuation plays on; a transition
/// blends the source's frames `source…source+k−1` with the target's `target−k+1…target`
/// (aligned by the edge's alignment, composed with the alignment so far) using `curve`, then
/// plays the target from `target + 1`. The blend length is the graph's window.
pub fn synthesize_random(
    db: &Database,
    graph: &MotionGraph,
    frames: usize,
    seed: Option<u64>,
    curve: BlendCurve,
) -> Synthesized {
    let k = graph.params.window;
    let mut walk = RandomWalk::new(graph, seed);
    let mut out = Vec::with_capacity(frames);
    let mut log = Vec::new();
    let mut placement = Alignment::IDENTITY;
    let start = graph.nodes[walk.node()];
    let mut cursor = FrameRef {
        clip: start.clip,
        frame: start.start,
    };
    let fps = db.clips[0].fps;
    let pose_at = |f: FrameRef, a: &Alignment| {
        let p = db.clips[f.clip as usize].pose(&db.skeleton, f.frame as usize);
        align_pose(&p, a)
    };
    while out.len() < frames {
        let node = graph.nodes[walk.node()];
        let step = walk.step();
        let edge = graph.edges[step.edge];
        let last = match edge.kind {
            EdgeKind::Continuation => node.end,
            EdgeKind::Transition => edge.source.frame.saturating_sub(1),
        };
        let mut f = cursor.frame;
        while f <= last && out.len() < frames {
            out.push(pose_at(
                FrameRef {
                    clip: node.clip,
                    frame: f,
                },
                &placement,
            ));
            f += 1;
        }
        match edge.kind {
            EdgeKind::Continuation => {
                cursor = edge.target;
            }
            EdgeKind::Transition => {
                let next = compose(&placement, &edge.alignment);
                log.push(TransitionLog {
                    time_s: out.len() as f64 / fps,
                    from: LoggedFrame {
                        clip: db.clips[edge.source.clip as usize].name.clone(),
                        frame: edge.source.frame,
                    },
                    to: LoggedFrame {
                        clip: db.clips[edge.target.clip as usize].name.clone(),
                        frame: edge.target.frame,
                    },
                    cost: edge.cost,
                });
                for b in 0..k {
                    if out.len() >= frames {
                        break;
                    }
                    let a = pose_at(
                        FrameRef {
                            clip: edge.source.clip,
                            frame: edge.source.frame + b as u32,
                        },
                        &placement,
                    );
                    let t = pose_at(
                        FrameRef {
                            clip: edge.target.clip,
                            frame: edge.target.frame + 1 + b as u32 - k as u32,
                        },
                        &next,
                    );
                    out.push(blend_poses(&a, &t, blend_weight(curve, b, k)));
                }
                placement = next;
                cursor = FrameRef {
                    clip: edge.target.clip,
                    frame: edge.target.frame + 1,
                };
            }
        }
    }
    Synthesized {
        poses: out,
        transitions: log,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{GraphParams, build_graph};

    #[test]
    fn a_minute_of_motion_is_continuous_and_reproducible() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
        let db = Database::load_dir(&dir, None, 120.0).unwrap();
        let g = build_graph(&db, &GraphParams::default()).unwrap();
        let m = synthesize_random(&db, &g, 7200, Some(3), BlendCurve::Sine);
        assert_eq!(m.poses.len(), 7200);
        assert!(
            m.transitions.len() >= 10,
            "{} transitions",
            m.transitions.len()
        );
        // The source's horizontal root steps, and the synthesized ones.
        let step = |a: &Pose, b: &Pose| {
            let d = b.root_translation - a.root_translation;
            (d.x * d.x + d.z * d.z).sqrt()
        };
        let mut source: Vec<f32> = Vec::new();
        for c in &db.clips {
            let p = c.poses(&db.skeleton);
            source.extend(p.windows(2).map(|w| step(&w[0], &w[1])));
        }
        source.sort_by(f32::total_cmp);
        let p999 = source[(source.len() - 1) * 999 / 1000];
        let worst = m
            .poses
            .windows(2)
            .map(|w| step(&w[0], &w[1]))
            .fold(0.0, f32::max);
        assert!(
            worst <= 1.5 * p999,
            "root step {worst} m vs source p99.9 {p999} m"
        );
        assert!(m.poses.iter().all(|p| p.root_translation.is_finite()));
        let again = synthesize_random(&db, &g, 7200, Some(3), BlendCurve::Sine);
        assert_eq!(again.transitions.len(), m.transitions.len());
        assert!(again.poses[7199] == m.poses[7199]);
    }
}
