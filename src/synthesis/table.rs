//! Every frame of a database as ready poses (rotations as quaternions, root in metres), with the
//! root's ground track and foot contacts: what playback reads each frame instead of converting
//! Euler channels again.

use crate::database::Database;
use crate::graph::FrameRef;
use crate::motion::detect_contacts_of;
use crate::skeleton::{Foot, JointTransforms, Pose, forward_kinematics};
use crate::stats::quantile;
use glam::{Quat, Vec3};

/// Every frame of a database, decoded once.
#[derive(Debug, Clone)]
pub struct PoseTable {
    /// Joints per pose.
    pub joints: usize,
    /// Frame rate (Hz), the database's.
    pub fps: f64,
    /// First row of each clip.
    pub clip_start: Vec<usize>,
    /// Frames of each clip.
    pub clip_len: Vec<usize>,
    /// `rotations[row * joints + j]`, as [`Pose::rotations`].
    pub rotations: Vec<Quat>,
    /// Root position of each row (m).
    pub roots: Vec<Vec3>,
    /// Per-bone offsets of each row (`row * bones + i`), only for skeletons with bone
    /// translation dofs.
    pub offsets: Vec<Vec3>,
    /// The feet whose contacts are detected ([`Foot::find`] unless named).
    pub feet: Vec<Foot>,
    /// Whether each foot is planted at each row (`row * feet.len() + foot`).
    pub contacts: Vec<bool>,
    /// The way each foot's knee bends ([`super::knee_side::knee_sides`]).
    pub(crate) knee_sides: Vec<f32>,
    /// Each foot's floor: the height its toe end stands at when planted, low (the 1st
    /// percentile over the planted frames of every clip; [`TOE_FLOOR_QUANTILE`]). `synthesize`'s
    /// cleanup keeps every toe end, planted or not, from sinking below it.
    pub(crate) toe_floors: Vec<f32>,
}

/// Which quantile of the planted toe heights is a foot's floor: low, so the capture's own
/// lowest stances are left as they are, but not the lowest (one glitched frame).
const TOE_FLOOR_QUANTILE: f64 = 0.01;

impl PoseTable {
    /// Decodes every frame of `db` and detects each clip's foot contacts
    /// ([`crate::motion::detect_contacts`]) on the feet [`Foot::find`] finds.
    pub fn new(db: &Database) -> Self {
        Self::with_feet(db, Foot::find(&db.skeleton))
    }

    /// [`PoseTable::new`] with the feet named; no feet turns the
    /// contacts, and so the foot-skate cleanup, off.
    pub(crate) fn with_feet(db: &Database, feet: Vec<Foot>) -> Self {
        let sk = &db.skeleton;
        let joints = sk.joint_count();
        let bones = sk.bone_count();
        let with_offsets = sk.has_bone_translation();
        let total = db.frame_count();
        let mut t = PoseTable {
            joints,
            fps: db.fps(),
            clip_start: Vec::with_capacity(db.clips.len()),
            clip_len: Vec::with_capacity(db.clips.len()),
            rotations: Vec::with_capacity(total * joints),
            roots: Vec::with_capacity(total),
            offsets: Vec::new(),
            feet,
            contacts: Vec::new(),
            knee_sides: Vec::new(),
            toe_floors: Vec::new(),
        };
        let mut pose = Pose::rest(sk);
        let mut fk = JointTransforms::default();
        let nf = t.feet.len();
        let mut toes: Vec<Vec3> = Vec::new();
        let mut planted_heights: Vec<Vec<f32>> = vec![Vec::new(); nf];
        for clip in &db.clips {
            t.clip_start.push(t.roots.len());
            t.clip_len.push(clip.frame_count());
            toes.clear();
            for i in 0..clip.frame_count() {
                clip.pose_into(i, &mut pose);
                t.rotations.extend_from_slice(&pose.rotations);
                t.roots.push(pose.root_translation);
                if with_offsets {
                    if pose.offsets.len() == bones {
                        t.offsets.extend_from_slice(&pose.offsets);
                    } else {
                        t.offsets.extend((0..bones).map(|b| sk.bone_offset(b)));
                    }
                }
                if nf > 0 {
                    forward_kinematics(sk, &pose, &mut fk);
                    toes.extend(t.feet.iter().map(|f| fk.positions[f.toes + 1]));
                }
            }
            let planted = detect_contacts_of(sk, &toes, nf, t.fps as f32);
            for (i, (&p, toe)) in planted.iter().zip(&toes).enumerate() {
                if p {
                    planted_heights[i % nf].push(toe.y);
                }
            }
            t.contacts.extend(planted);
        }
        t.toe_floors = planted_heights
            .iter_mut()
            .map(|h| quantile(h, TOE_FLOOR_QUANTILE).unwrap_or(f32::NEG_INFINITY))
            .collect();
        t.knee_sides = super::knee_side::knee_sides(sk, &t.feet, &t.rotations, joints);
        t
    }

    /// The row of a clip frame (clamped into the clip).
    pub fn row(&self, clip: u32, frame: i64) -> usize {
        let c = clip as usize;
        let last = self.clip_len[c].saturating_sub(1) as i64;
        self.clip_start[c] + frame.clamp(0, last) as usize
    }

    /// The row of a frame reference.
    pub(crate) fn row_of(&self, f: FrameRef) -> usize {
        self.row(f.clip, f.frame as i64)
    }

    /// Whether `foot` is planted at `row`.
    pub fn contact(&self, row: usize, foot: usize) -> bool {
        self.contacts[row * self.feet.len() + foot]
    }

    /// Whether each foot is planted at a row, into `out` (cleared first).
    pub(crate) fn contacts_into(&self, row: usize, out: &mut Vec<bool>) {
        out.clear();
        out.extend((0..self.feet.len()).map(|f| self.contact(row, f)));
    }

    /// Asks for the memory [`PoseTable::contacts_into`] will read for `row`
    /// ([`super::prefetch`]).
    pub(crate) fn prefetch_contacts(&self, row: usize) {
        if let Some(c) = self.contacts.get(row * self.feet.len()) {
            super::prefetch::prefetch(c);
        }
    }

    /// The rotations of a row.
    pub fn rotations(&self, row: usize) -> &[Quat] {
        &self.rotations[row * self.joints..(row + 1) * self.joints]
    }

    /// Writes the pose of `row` into `pose`.
    pub(crate) fn pose_into(&self, row: usize, pose: &mut Pose) {
        pose.root_translation = self.roots[row];
        pose.rotations.clear();
        pose.rotations.extend_from_slice(self.rotations(row));
        let bones = self.joints - 1;
        pose.offsets.clear();
        if !self.offsets.is_empty() {
            pose.offsets
                .extend_from_slice(&self.offsets[row * bones..(row + 1) * bones]);
        }
    }
}
