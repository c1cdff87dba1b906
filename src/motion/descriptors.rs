//! Motion descriptors of every frame, from the poses (no labels): how fast the root moves over
//! the ground and turns, how high it is above standing, whether both feet are off the ground,
//! whether the body stands still. The graph keeps them per node so a controller can ask for a
//! kind of motion (Kovar et al. 2002 §5: the search takes any goal) — a speed, standing, a jump.

use super::contact::CONTACT_HEIGHT;
use crate::database::Database;
use crate::ground::{facing_angle, wrap_angle};
use crate::skeleton::{Foot, Pose};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Ground speed (m/s) under which a frame counts as standing still.
pub(crate) const STILL_SPEED: f32 = 0.3;
/// The span (s) ground speed and turn rate are measured over: half a second, about a step each
/// side, so a gait's sway within a step does not count as speed.
pub(crate) const SPEED_SPAN_S: f64 = 0.5;
/// The longest airborne stretch (s) that a node must hold to count as a jump: longer than the
/// flight phases of running (about 0.1 s at 4 m/s on CMU subject 16).
pub(crate) const JUMP_FLIGHT_S: f32 = 0.2;

/// What one frame of the database does.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FrameMotion {
    /// Root ground speed (m/s), over 0.5 s centred on the frame.
    pub speed: f32,
    /// Turn rate of the facing direction (rad/s, positive turning left, about +Y), over the
    /// same span.
    pub turn: f32,
    /// Root height above its standing height (m): the median root height of the database's
    /// still frames (of all frames when none is still).
    pub height: f32,
    /// Both feet off the ground: every foot's ankle and toe above the lowest they get in the
    /// clip by more than 6 cm.
    pub airborne: bool,
    /// Standing still: slower than 0.3 m/s and not airborne.
    pub still: bool,
}

/// What one node (a range of frames of one clip) does.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NodeMotion {
    /// Mean ground speed (m/s).
    pub speed: f32,
    /// Mean turn rate (rad/s).
    pub turn: f32,
    /// Highest root height above standing (m).
    pub height: f32,
    /// The longest airborne stretch (s).
    pub flight: f32,
    /// Share of frames standing still (0–1).
    pub still: f32,
}

impl NodeMotion {
    /// The summary of `frames` (one clip's frames, in order) played at `fps`.
    pub(crate) fn of(frames: &[FrameMotion], fps: f64) -> Self {
        if frames.is_empty() {
            return Self::default();
        }
        let n = frames.len() as f32;
        let (mut run, mut longest) = (0usize, 0usize);
        for f in frames {
            run = if f.airborne { run + 1 } else { 0 };
            longest = longest.max(run);
        }
        Self {
            speed: frames.iter().map(|f| f.speed).sum::<f32>() / n,
            turn: frames.iter().map(|f| f.turn).sum::<f32>() / n,
            height: frames.iter().map(|f| f.height).fold(f32::MIN, f32::max),
            flight: (longest as f64 / fps) as f32,
            still: frames.iter().filter(|f| f.still).count() as f32 / n,
        }
    }

    /// Holds a jump: an airborne stretch of at least 0.2 s.
    pub fn is_jump(&self) -> bool {
        self.flight >= JUMP_FLIGHT_S
    }
}

/// The descriptors of every frame of `db`, clip after clip (global frame order).
pub fn frame_motion(db: &Database) -> Vec<FrameMotion> {
    let mut motion = FrameMotionBuilder::new(db);
    db.for_each_clip_pose(|_, poses, positions| motion.push_clip(poses, positions));
    motion.finish()
}

/// [`frame_motion`] one clip at a time ([`Database::for_each_clip_pose`]), so a pass over a
/// large database need not hold every frame's pose. Speed, turn and airborne are per clip; the
/// standing height (a median over the whole database) is applied by [`Self::finish`].
pub(crate) struct FrameMotionBuilder {
    fps: f64,
    joints: usize,
    feet: Vec<Foot>,
    half: usize,
    out: Vec<FrameMotion>,
    heights: Vec<f32>,
}

impl FrameMotionBuilder {
    pub(crate) fn new(db: &Database) -> Self {
        let fps = db.fps();
        let n = db.frame_count();
        Self {
            fps,
            joints: db.skeleton.joint_count(),
            feet: Foot::find(&db.skeleton),
            half: ((SPEED_SPAN_S * fps / 2.0).round() as usize).max(1),
            out: Vec::with_capacity(n),
            heights: Vec::with_capacity(n),
        }
    }

    /// Appends the descriptors of one clip (its poses, and its world joint positions,
    /// frame-major).
    pub(crate) fn push_clip(&mut self, poses: &[Pose], positions: &[Vec3]) {
        let (jc, fps, half, feet) = (self.joints, self.fps, self.half, &self.feet);
        let n = poses.len();
        let joint = |i: usize, j: usize| positions[i * jc + j];
        let root: Vec<Vec3> = (0..n).map(|i| joint(i, 0)).collect();
        let facing: Vec<f64> = (0..n)
            .map(|i| facing_angle(poses[i].rotations[0]))
            .collect();
        // Per frame and foot: ankle and toe heights.
        let low: Vec<[f32; 2]> = (0..n)
            .flat_map(|i| {
                feet.iter()
                    .map(move |f| [joint(i, f.tibia + 1).y, joint(i, f.toes + 1).y])
            })
            .collect();
        let nf = feet.len();
        let ground: Vec<[f32; 2]> = (0..nf)
            .map(|f| {
                let m = |k: usize| {
                    (0..n)
                        .map(|i| low[i * nf + f][k])
                        .fold(f32::INFINITY, f32::min)
                };
                [m(0), m(1)]
            })
            .collect();
        for i in 0..n {
            let (a, b) = (i.saturating_sub(half), (i + half).min(n.saturating_sub(1)));
            let dt = ((b - a).max(1) as f64 / fps) as f32;
            let d = root[b] - root[a];
            let speed = if b > a {
                (d.x * d.x + d.z * d.z).sqrt() / dt
            } else {
                0.0
            };
            let turn = if b > a {
                wrap_angle(facing[b] - facing[a]) as f32 / dt
            } else {
                0.0
            };
            let airborne = nf > 0
                && (0..nf).all(|f| {
                    let [ankle, toe] = low[i * nf + f];
                    ankle - ground[f][0] > CONTACT_HEIGHT && toe - ground[f][1] > CONTACT_HEIGHT
                });
            self.heights.push(root[i].y);
            self.out.push(FrameMotion {
                speed,
                turn,
                height: 0.0,
                airborne,
                still: speed < STILL_SPEED && !airborne,
            });
        }
    }

    /// Every pushed frame's descriptors, heights taken from the standing height.
    pub(crate) fn finish(self) -> Vec<FrameMotion> {
        let (mut out, heights) = (self.out, self.heights);
        // Standing height: the median root height of the still frames.
        let mut still: Vec<f32> = out
            .iter()
            .zip(&heights)
            .filter(|(m, _)| m.still)
            .map(|(_, h)| *h)
            .collect();
        if still.is_empty() {
            still = heights.clone();
        }
        let standing = crate::stats::quantile(&mut still, 0.5).unwrap_or(0.0);
        for (m, h) in out.iter_mut().zip(heights) {
            m.height = h - standing;
        }
        out
    }
}

/// Shares of `speeds` (m/s) in each bin of `edges` (ascending bin edges; a first bin below
/// the first edge and a last one above the last).
pub fn speed_histogram(speeds: &[f32], edges: &[f32]) -> Vec<f64> {
    let mut bins = vec![0usize; edges.len() + 1];
    for &s in speeds {
        bins[edges.partition_point(|&e| e <= s)] += 1;
    }
    let total = speeds.len().max(1) as f64;
    bins.into_iter().map(|b| b as f64 / total).collect()
}
