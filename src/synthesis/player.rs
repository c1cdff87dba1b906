//! Incremental playback of a graph walk: what a character does every frame.
//!
//! A [`Player`] plays the node it is in, asks its [`Controller`] for the next edge when it enters
//! a node, aligns the next clip by the edge's alignment, blends over the transition's window with
//! ease-in/ease-out SLERP, and samples poses at any (fractional) time, interpolating between
//! mocap frames when the caller's rate is not the capture rate. Offline synthesis
//! ([`super::synthesize`]) and the Bevy runtime both drive it.

use super::blend::{BlendCurve, align_pose_in_place, blend_frames, blend_into, blend_weight_at};
use super::controller::Controller;
use super::inertia::Inertia;
use super::matching::Ask;
use super::plan::PlanStart;
use super::table::PoseTable;
use crate::graph::{EdgeKind, FrameRef, MotionGraph};
use crate::ground::{Alignment, facing_angle, ground_distance};
use crate::skeleton::Pose;
use glam::Quat;

mod jump;

/// Playback settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlayerConfig {
    /// Blend weight shape.
    pub curve: BlendCurve,
    /// Blend length in frames (the graph's window when `None`).
    pub blend: Option<usize>,
    /// How the graph's own transitions are played.
    pub transitions: TransitionStyle,
    /// Half-life (s) of the offsets inertialization decays ([`TransitionStyle::Inertialize`]
    /// and every motion-matching jump): Bollo's talk keeps transitions within 0.1–0.2 s.
    pub inertia_halflife: f64,
    /// The root position's own half-life (s; `None`: [`Self::inertia_halflife`]).
    pub root_inertia_halflife: Option<f64>,
}

impl Default for PlayerConfig {
    fn default() -> Self {
        Self {
            curve: BlendCurve::default(),
            blend: None,
            transitions: TransitionStyle::default(),
            inertia_halflife: 0.1,
            root_inertia_halflife: None,
        }
    }
}

/// How a transition of the graph goes from one clip to the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TransitionStyle {
    /// SLERP blending over the transition's window (Kovar et al. 2002 §3.1).
    #[default]
    Blend,
    /// The source plays to the window's middle, the target from its middle on, and the
    /// difference decays by inertialization ([`PlayerConfig::inertia_halflife`]).
    Inertialize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Segment {
    /// Clip frames `first..first + frames` under `placement`.
    Play {
        clip: u32,
        first: i64,
        frames: u32,
        placement: Alignment,
    },
    /// `frames` frames blending clip `a` from `a_first` with clip `b` from `b_first`.
    Blend {
        edge: u32,
        a: u32,
        a_first: i64,
        b: u32,
        b_first: i64,
        frames: u32,
        from: Alignment,
        to: Alignment,
    },
}

impl Segment {
    fn frames(&self) -> f64 {
        match *self {
            Segment::Play { frames, .. } | Segment::Blend { frames, .. } => frames as f64,
        }
    }
}

/// A transition taken by a player.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TakenEdge {
    /// Edge index.
    pub edge: usize,
    /// Node left.
    pub from: usize,
    /// Node entered.
    pub to: usize,
    /// Where the blend starts in the source clip.
    pub source: FrameRef,
    /// Where the blend ends in the target clip.
    pub target: FrameRef,
    /// The edge's cost.
    pub cost: f64,
}

/// Plays a graph walk incrementally; see the module documentation.
#[derive(Debug, Clone)]
pub struct Player {
    /// Playback settings.
    pub config: PlayerConfig,
    node: usize,
    segment: Segment,
    /// The transition's segment queued after the current one (a blend, or with
    /// [`TransitionStyle::Inertialize`] the target played on), and the edge it belongs to.
    after_blend: Option<(Segment, u32)>,
    next: (usize, i64, Alignment),
    /// Frames into the current segment.
    u: f64,
    /// Root ground position at the last decision, for arc length.
    last_decision: [f64; 2],
    /// Frames played in total.
    clock: f64,
    /// The offsets of the last inertialized jump.
    inertia: Inertia,
    /// What matching was last asked for.
    pub(crate) asked: Option<Ask>,
    /// Whether the last search found playing on best (and nothing new was asked since).
    pub(crate) settled: bool,
    /// The clock at the last motion-matching search, jump and orientation adjustment
    /// (−∞ before the first).
    searched_at: f64,
    jumped_at: f64,
    adjusted_at: f64,
}

impl Player {
    /// A player at the start of `node` (or a node the controller draws), placed so that its
    /// root starts at `origin`'s translation facing `origin`'s angle.
    pub fn new(
        graph: &MotionGraph,
        table: &PoseTable,
        controller: &mut Controller,
        node: Option<usize>,
        origin: Alignment,
        config: PlayerConfig,
    ) -> Self {
        let node = node
            .unwrap_or_else(|| controller.start_node(graph))
            .min(graph.nodes.len() - 1);
        let n = graph.nodes[node];
        let placement = Self::start_placement(graph, table, node, origin);
        let mut player = Player {
            config,
            node,
            segment: Segment::Play {
                clip: n.clip,
                first: n.start as i64,
                frames: 0,
                placement,
            },
            after_blend: None,
            next: (node, n.start as i64, placement),
            u: 0.0,
            last_decision: origin.translation,
            clock: 0.0,
            inertia: Inertia::default(),
            asked: None,
            settled: false,
            searched_at: f64::NEG_INFINITY,
            jumped_at: f64::NEG_INFINITY,
            adjusted_at: f64::NEG_INFINITY,
        };
        player.enter(graph, table, controller, node, n.start as i64, placement);
        player
    }

    /// A player that goes on from clip frame `at`, placed by `placement` (where a previous
    /// player had that clip): a character whose graph was rebuilt over the same clips carries
    /// on from the frame it was playing instead of jumping to a new start. `None` when no node
    /// of `graph` holds the frame (the rebuild pruned it).
    pub(crate) fn resume(
        graph: &MotionGraph,
        table: &PoseTable,
        controller: &mut Controller,
        at: FrameRef,
        placement: Alignment,
        config: PlayerConfig,
    ) -> Option<Self> {
        let node = graph.node_at(at)?;
        let entry = at.frame as i64;
        let here = placement.apply(table.roots[table.row(at.clip, entry)]);
        let mut player = Player {
            config,
            node,
            segment: Segment::Play {
                clip: at.clip,
                first: entry,
                frames: 0,
                placement,
            },
            after_blend: None,
            next: (node, entry, placement),
            u: 0.0,
            last_decision: [here.x as f64, here.z as f64],
            clock: 0.0,
            inertia: Inertia::default(),
            asked: None,
            settled: false,
            searched_at: f64::NEG_INFINITY,
            jumped_at: f64::NEG_INFINITY,
            adjusted_at: f64::NEG_INFINITY,
        };
        player.enter(graph, table, controller, node, entry, placement);
        Some(player)
    }

    /// The clip frame and placement a rebuilt graph should go on from ([`Player::resume`]):
    /// the frame being played, or during a blend the side that weighs more now (the source
    /// before the blend's middle, the target after), so the pose moves least.
    pub(crate) fn resume_point(&self) -> (FrameRef, Alignment) {
        let at = |clip: u32, first: i64| FrameRef {
            clip,
            frame: (first + self.u as i64).max(0) as u32,
        };
        match self.segment {
            Segment::Play {
                clip,
                first,
                placement,
                ..
            } => (at(clip, first), placement),
            Segment::Blend {
                a,
                a_first,
                b,
                b_first,
                frames,
                from,
                to,
                ..
            } => {
                if self.u * 2.0 < frames as f64 {
                    (at(a, a_first), from)
                } else {
                    (at(b, b_first), to)
                }
            }
        }
    }

    /// The placement that puts `node`'s first frame's root at `origin`'s translation, facing
    /// `origin`'s angle.
    pub(crate) fn start_placement(
        graph: &MotionGraph,
        table: &PoseTable,
        node: usize,
        origin: Alignment,
    ) -> Alignment {
        let n = graph.nodes[node];
        Self::placement_at(table, table.row(n.clip, n.start as i64), origin)
    }

    /// The placement that puts `row`'s root at `origin`'s translation, facing `origin`'s angle.
    pub(crate) fn placement_at(table: &PoseTable, row: usize, origin: Alignment) -> Alignment {
        let theta = facing_angle(table.rotations(row)[0]);
        let turn = Alignment {
            angle: -theta,
            translation: [0.0, 0.0],
        };
        let p = turn.apply(table.roots[row]);
        let local = Alignment {
            angle: -theta,
            translation: [-(p.x as f64), -(p.z as f64)],
        };
        local.then(&origin)
    }

    /// The node being played (the target once a blend starts).
    pub(crate) fn node(&self) -> usize {
        self.node
    }

    /// Frames played since the start.
    pub(crate) fn clock(&self) -> f64 {
        self.clock
    }

    /// Whether a transition is being blended now.
    pub(crate) fn blending(&self) -> bool {
        matches!(self.segment, Segment::Blend { .. })
    }

    /// The clip frame being played (the target's during a blend).
    pub(crate) fn frame(&self) -> FrameRef {
        match self.segment {
            Segment::Play { clip, first, .. } => FrameRef {
                clip,
                frame: (first + self.u as i64).max(0) as u32,
            },
            Segment::Blend { b, b_first, .. } => FrameRef {
                clip: b,
                frame: (b_first + self.u as i64).max(0) as u32,
            },
        }
    }

    fn enter(
        &mut self,
        graph: &MotionGraph,
        table: &PoseTable,
        controller: &mut Controller,
        node: usize,
        entry: i64,
        placement: Alignment,
    ) {
        self.node = node;
        let n = graph.nodes[node];
        let here = placement.apply(table.roots[table.row(n.clip, entry)]);
        let position = [here.x as f64, here.z as f64];
        let moved = ground_distance(self.last_decision, position);
        self.last_decision = position;
        let start = PlanStart {
            node,
            entry,
            placement,
            arc: 0.0,
            position,
        };
        let e = controller.choose(graph, table, start, moved, self.config.blend);
        let edge = graph.edges[e];
        let to = edge.to as usize;
        match edge.kind {
            EdgeKind::Continuation => {
                let last = n.end as i64;
                self.segment = Segment::Play {
                    clip: n.clip,
                    first: entry,
                    frames: (last - entry + 1).max(0) as u32,
                    placement,
                };
                self.after_blend = None;
                self.next = (to, edge.target.frame as i64, placement);
            }
            EdgeKind::Transition => {
                let (a_first, b_first, b) = blend_frames(graph, e, entry, self.config.blend);
                let next = edge.alignment.then(&placement);
                // Inertialized, the jump is at the window's middle, where a blend weighs both
                // sides equally.
                let (played, queued) = match self.config.transitions {
                    TransitionStyle::Blend => (
                        a_first - entry,
                        Segment::Blend {
                            edge: e as u32,
                            a: n.clip,
                            a_first,
                            b: edge.target.clip,
                            b_first,
                            frames: b as u32,
                            from: placement,
                            to: next,
                        },
                    ),
                    TransitionStyle::Inertialize => {
                        let half = (b / 2) as i64;
                        (
                            a_first + half - entry,
                            Segment::Play {
                                clip: edge.target.clip,
                                first: b_first + half,
                                frames: (b as i64 - half) as u32,
                                placement: next,
                            },
                        )
                    }
                };
                self.segment = Segment::Play {
                    clip: n.clip,
                    first: entry,
                    frames: played.max(0) as u32,
                    placement,
                };
                self.after_blend = Some((queued, e as u32));
                self.next = (to, b_first + b as i64, next);
            }
        }
    }

    /// Advances by `frames` mocap frames (seconds × capture rate × speed), calling `taken` for
    /// every transition whose blend starts.
    pub fn advance(
        &mut self,
        graph: &MotionGraph,
        table: &PoseTable,
        controller: &mut Controller,
        frames: f64,
        mut taken: impl FnMut(TakenEdge),
    ) {
        if !(frames.is_finite() && frames > 0.0) {
            return;
        }
        self.u += frames;
        self.clock += frames;
        self.inertia.advance(frames);
        // Each pass ends a segment; a node has at least one frame, so this terminates.
        let mut guard = 0;
        while self.u >= self.segment.frames() && guard < 10_000 {
            guard += 1;
            let ended = self.segment.frames();
            self.u -= ended;
            if let Some((queued, edge)) = self.after_blend.take() {
                let e = graph.edges[edge as usize];
                taken(TakenEdge {
                    edge: edge as usize,
                    from: e.from as usize,
                    to: e.to as usize,
                    source: e.source,
                    target: e.target,
                    cost: e.cost,
                });
                self.node = e.to as usize;
                if matches!(queued, Segment::Play { .. }) {
                    // Inertialized: from the source's pose where its segment ended (`u`
                    // frames ago) to the target's, aged by the frames played past the jump.
                    let old = self.segment;
                    self.start_inertia(table, old, ended, -self.u, queued);
                    self.inertia.advance(self.u);
                }
                self.segment = queued;
            } else {
                let (node, entry, placement) = self.next;
                self.enter(graph, table, controller, node, entry, placement);
            }
        }
    }

    /// The pose now, in world coordinates, written into `out` (`scratch` holds the second
    /// pose of a blend).
    pub fn sample(&self, table: &PoseTable, out: &mut Pose, scratch: &mut Pose) {
        self.sample_segment::<false>(table, self.segment, self.u, out, scratch);
        self.inertia.apply(out, 0.0);
    }

    /// The pose of `segment` at `u` frames into it (no offsets); with `ROOT_ONLY`, the root's
    /// translation and rotation alone (where the body is going; a copy of the code, not a
    /// branch, so the whole pose's sampling is as fast as it was).
    fn sample_segment<const ROOT_ONLY: bool>(
        &self,
        table: &PoseTable,
        segment: Segment,
        u: f64,
        out: &mut Pose,
        scratch: &mut Pose,
    ) {
        match segment {
            Segment::Play {
                clip,
                first,
                placement,
                ..
            } => {
                clip_pose::<ROOT_ONLY>(table, clip, first as f64 + u, out);
                align_pose_in_place(out, &placement);
            }
            Segment::Blend {
                a,
                a_first,
                b,
                b_first,
                frames,
                from,
                to,
                ..
            } => {
                clip_pose::<ROOT_ONLY>(table, a, a_first as f64 + u, out);
                align_pose_in_place(out, &from);
                clip_pose::<ROOT_ONLY>(table, b, b_first as f64 + u, scratch);
                align_pose_in_place(scratch, &to);
                let w = blend_weight_at(self.config.curve, u as f32, frames as usize);
                blend_into(out, scratch, w);
            }
        }
    }

    /// Whether each foot of the table is planted in the source at the frame being played (by
    /// the heavier side of a blend).
    pub fn contacts(&self, table: &PoseTable, out: &mut Vec<bool>) {
        table.contacts_into(self.contact_row(table), out);
    }

    /// The table row whose contacts are the frame's ([`Player::contacts`]).
    pub(crate) fn contact_row(&self, table: &PoseTable) -> usize {
        let at = |clip: u32, first: i64| table.row(clip, first + self.u.round() as i64);
        match self.segment {
            Segment::Play { clip, first, .. } => at(clip, first),
            Segment::Blend {
                a,
                a_first,
                b,
                b_first,
                frames,
                ..
            } => {
                if blend_weight_at(self.config.curve, self.u as f32, frames as usize) < 0.5 {
                    at(a, a_first)
                } else {
                    at(b, b_first)
                }
            }
        }
    }
}

fn nlerp(a: Quat, b: Quat, t: f32) -> Quat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    (a * (1.0 - t) + b * t).normalize()
}

/// The clip's pose at fractional frame `x` (clamped to the clip); with `ROOT_ONLY`, the root's
/// translation and rotation alone (no bone offsets).
fn clip_pose<const ROOT_ONLY: bool>(table: &PoseTable, clip: u32, x: f64, out: &mut Pose) {
    let f = x.floor();
    let t = (x - f) as f32;
    let r0 = table.row(clip, f as i64);
    let r1 = table.row(clip, f as i64 + 1);
    out.root_translation = table.roots[r0].lerp(table.roots[r1], t);
    let n = if ROOT_ONLY { 1 } else { table.joints };
    out.rotations.resize(n, Quat::IDENTITY);
    let (j, rotations) = (table.joints, &table.rotations);
    let (qa, qb) = (
        &rotations[r0 * j..r0 * j + n],
        &rotations[r1 * j..r1 * j + n],
    );
    if t == 0.0 || r0 == r1 {
        out.rotations.copy_from_slice(qa);
    } else {
        for ((o, &a), &b) in out.rotations.iter_mut().zip(qa).zip(qb) {
            *o = nlerp(a, b, t);
        }
    }
    out.offsets.clear();
    if !table.offsets.is_empty() && !ROOT_ONLY {
        let bones = table.joints - 1;
        out.offsets.extend(
            (0..bones)
                .map(|i| table.offsets[r0 * bones + i].lerp(table.offsets[r1 * bones + i], t)),
        );
    }
}
