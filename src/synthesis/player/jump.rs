//! What motion matching does to a player: the pose shown and the root's state read without
//! advancing, a jump to any frame with inertialization, and the orientation adjustment.

use super::{Player, Segment};
use crate::graph::MotionGraph;
use crate::ground::{Alignment, facing_angle, wrap_angle};
use crate::skeleton::Pose;
use crate::synthesis::matching::RootState;
use crate::synthesis::{Controller, PoseTable};

/// A pose with nothing in it yet.
fn empty() -> Pose {
    Pose {
        root_translation: glam::Vec3::ZERO,
        rotations: Vec::new(),
        offsets: Vec::new(),
    }
}

impl Player {
    /// The root of the pose shown `extra` frames from now (offsets included), in world
    /// coordinates: its translation and its rotation as `out.rotations[0]`, nothing else.
    fn root_shown_at(&self, table: &PoseTable, extra: f64, out: &mut Pose, scratch: &mut Pose) {
        self.sample_segment::<true>(table, self.segment, self.u + extra, out, scratch);
        self.inertia.apply(out, extra);
    }

    /// Where the root is, how it moves and turns now (from the root shown now and one frame
    /// on): what a predicted trajectory starts from.
    pub(crate) fn root_state(&self, table: &PoseTable) -> RootState {
        let (mut a, mut b, mut scratch) = (empty(), empty(), empty());
        self.root_shown_at(table, 0.0, &mut a, &mut scratch);
        self.root_shown_at(table, 1.0, &mut b, &mut scratch);
        let fps = table.fps;
        let (fa, fb) = (facing_angle(a.rotations[0]), facing_angle(b.rotations[0]));
        let (pa, pb) = (a.root_translation, b.root_translation);
        RootState {
            position: [pa.x as f64, pa.z as f64],
            velocity: [(pb.x - pa.x) as f64 * fps, (pb.z - pa.z) as f64 * fps],
            facing: fa,
            turning: wrap_angle(fb - fa) * fps,
        }
    }

    /// The clip, first frame and placement of what is played now (the target's during a
    /// blend).
    fn playing(&self) -> (u32, i64, Alignment) {
        match self.segment {
            Segment::Play {
                clip,
                first,
                placement,
                ..
            } => (clip, first, placement),
            Segment::Blend { b, b_first, to, .. } => (b, b_first, to),
        }
    }

    /// The root's ground point and facing angle now (the frame being played, the target's
    /// during a blend, placed; no offsets): a cheaper reading than [`Self::root_state`] (no
    /// pose is sampled).
    pub(crate) fn placed_root(&self, table: &PoseTable) -> ([f64; 2], f64) {
        let (clip, first, placement) = self.playing();
        let row = table.row(clip, first + self.u as i64);
        let p = placement.apply(table.roots[row]);
        let facing = wrap_angle(facing_angle(table.rotations(row)[0]) + placement.angle);
        ([p.x as f64, p.z as f64], facing)
    }

    /// Turns everything being played and queued by `delta` radians about the ground point
    /// `center` (the root): an orientation adjustment toward what the controls ask, a little
    /// each frame (its foot sliding is what the cleanup and the measures see).
    pub(crate) fn turn_about(&mut self, delta: f64, center: [f64; 2]) {
        let (s, c) = delta.sin_cos();
        let [x, z] = center;
        let r = Alignment {
            angle: delta,
            translation: [x - (c * x + s * z), z - (-s * x + c * z)],
        };
        let turn = |seg: &mut Segment| match seg {
            Segment::Play { placement, .. } => *placement = placement.then(&r),
            Segment::Blend { from, to, .. } => {
                *from = from.then(&r);
                *to = to.then(&r);
            }
        };
        turn(&mut self.segment);
        if let Some((queued, _)) = &mut self.after_blend {
            turn(queued);
        }
        self.next.2 = self.next.2.then(&r);
    }

    /// Frames played since the last call (0 on the first).
    pub(crate) fn take_adjust_frames(&mut self) -> f64 {
        let d = if self.adjusted_at.is_finite() {
            self.clock - self.adjusted_at
        } else {
            0.0
        };
        self.adjusted_at = self.clock;
        d
    }

    /// Frames since the last motion-matching jump (∞ before the first).
    pub(crate) fn since_jump(&self) -> f64 {
        self.clock - self.jumped_at
    }

    /// Frames since the last motion-matching search (∞ before the first).
    pub(crate) fn since_search(&self) -> f64 {
        self.clock - self.searched_at
    }

    /// Marks a motion-matching search now.
    pub(crate) fn searched(&mut self) {
        self.searched_at = self.clock;
    }

    /// Jumps to clip frame `entry` of `node` now (a motion-matching jump): the new clip is
    /// placed where the root is, facing where it faces, and the difference between the pose
    /// shown and the new one decays by inertialization.
    pub(crate) fn jump(
        &mut self,
        graph: &MotionGraph,
        table: &PoseTable,
        controller: &mut Controller,
        node: usize,
        entry: i64,
    ) {
        let node = node.min(graph.nodes.len() - 1);
        let clip = graph.nodes[node].clip;
        let state = self.root_state(table);
        let origin = Alignment {
            angle: state.facing,
            translation: state.position,
        };
        let placement = Self::placement_at(table, table.row(clip, entry), origin);
        let new = Segment::Play {
            clip,
            first: entry,
            frames: 2,
            placement,
        };
        let (old, old_u) = (self.segment, self.u);
        self.start_inertia(table, old, old_u, 0.0, new);
        self.after_blend = None;
        self.u = 0.0;
        self.jumped_at = self.clock;
        self.enter(graph, table, controller, node, entry, placement);
    }

    /// Starts inertialization from `old` at `old_u` (shown with the offsets `extra` frames
    /// from now, so a jump while an earlier one decays stays smooth) to `new` from its start.
    pub(super) fn start_inertia(
        &mut self,
        table: &PoseTable,
        old: Segment,
        old_u: f64,
        extra: f64,
        new: Segment,
    ) {
        let halflife = self.config.inertia_halflife * table.fps;
        let mut scratch = empty();
        let mut at = |seg: Segment, u: f64, inertia: Option<f64>| {
            let mut p = empty();
            self.sample_segment::<false>(table, seg, u, &mut p, &mut scratch);
            if let Some(x) = inertia {
                self.inertia.apply(&mut p, x);
            }
            p
        };
        let [s0, s1, d0, d1] = [
            at(old, old_u, Some(extra)),
            at(old, old_u + 1.0, Some(extra + 1.0)),
            at(new, 0.0, None),
            at(new, 1.0, None),
        ];
        let mut inertia = std::mem::take(&mut self.inertia);
        let root = self
            .config
            .root_inertia_halflife
            .unwrap_or(self.config.inertia_halflife);
        inertia.start([&s0, &s1], [&d0, &d1], halflife, root * table.fps);
        self.inertia = inertia;
    }
}
