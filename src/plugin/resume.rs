//! Carrying a character over into its database's rebuilt graph (new parameters, a hot
//! reload) without a jump: on from the clip frame it was playing where that frame is unchanged,
//! else from the frame of the new graph nearest the pose it shows, faded into over a blend
//! window.

use super::resources::ReadyGraph;
use crate::graph::FrameRef;
use crate::ground::{Alignment, facing_angle};
use crate::skeleton::Pose;
use crate::synthesis::{BlendCurve, Controller, Player, blend_weight_at};

/// A fade from the pose a character showed when its graph changed into what it plays now.
#[derive(Debug, Clone)]
pub(crate) struct Fade {
    /// The pose shown then (local rotations, root in the world).
    from: Pose,
    /// Mocap frames played since.
    done: f64,
    /// Mocap frames the fade lasts.
    frames: usize,
}

impl Fade {
    /// Advances by `frames` mocap frames; `false` once the fade is over.
    pub(crate) fn advance(&mut self, frames: f64) -> bool {
        self.done += frames;
        self.done < self.frames as f64
    }

    /// Blends `pose` (what the player samples now) from the pose shown when the graph changed.
    pub(crate) fn apply(&self, curve: BlendCurve, pose: &mut Pose) {
        let w = blend_weight_at(curve, self.done as f32, self.frames);
        pose.root_translation = self.from.root_translation.lerp(pose.root_translation, w);
        for (q, from) in pose.rotations.iter_mut().zip(&self.from.rotations) {
            let target = if from.dot(*q) < 0.0 { -*q } else { *q };
            *q = from.slerp(target, w).normalize();
        }
    }
}

/// A player on `new` that goes on from the clip frame `player` plays on `old`, placed where
/// it was: when a node of `new` holds the frame and the clip's data there is unchanged (same
/// name, same root and rotations), as when only the graph's parameters changed.
pub(crate) fn resume_in(
    old: &ReadyGraph,
    new: &ReadyGraph,
    player: &Player,
    controller: &mut Controller,
) -> Option<Player> {
    let (at, placement) = player.resume_point();
    let name = &old.graph.clips.get(at.clip as usize)?.name;
    let clip = new.graph.clips.iter().position(|c| &c.name == name)? as u32;
    let there = FrameRef {
        clip,
        frame: at.frame,
    };
    if at.frame >= new.graph.clips[clip as usize].frames {
        return None;
    }
    let (a, b) = (old.table.row_of(at), new.table.row_of(there));
    if old.table.roots[a] != new.table.roots[b] || old.table.rotations(a) != new.table.rotations(b)
    {
        return None;
    }
    Player::resume(
        &new.graph,
        &new.table,
        controller,
        there,
        placement,
        player.config,
    )
}

/// A player on `new` from the frame of its graph whose pose is nearest the one `player` shows
/// on `old` (joint rotations relative to their parents, and root height), placed so its root
/// stands at `origin` (where the character's is, facing its way); and the fade into it from
/// the pose shown. A scan of every frame in the graph's nodes, once per character per rebuild.
pub(crate) fn nearest_in(
    old: &ReadyGraph,
    new: &ReadyGraph,
    player: &Player,
    controller: &mut Controller,
    origin: Alignment,
) -> Option<(Player, Fade)> {
    let mut shown = Pose::rest(&old.database.skeleton);
    let mut scratch = shown.clone();
    player.sample(&old.table, &mut shown, &mut scratch);
    let table = &new.table;
    let joints = table.joints;
    if shown.rotations.len() != joints || table.rotations.len() < joints {
        return None;
    }
    let mut best: Option<(f32, FrameRef)> = None;
    for n in &new.graph.nodes {
        for frame in n.start..=n.end {
            let row = table.row(n.clip, frame as i64);
            let rotations = table.rotations(row);
            // 1 − |cos(half angle)| per joint; the root's own turn is the placement's.
            let mut d: f32 = rotations[1..]
                .iter()
                .zip(&shown.rotations[1..])
                .map(|(q, p)| 1.0 - q.dot(*p).abs())
                .sum();
            d += (table.roots[row].y - shown.root_translation.y).abs();
            if best.is_none_or(|(b, _)| d < b) {
                best = Some((
                    d,
                    FrameRef {
                        clip: n.clip,
                        frame,
                    },
                ));
            }
        }
    }
    let (_, at) = best?;
    let row = table.row_of(at);
    let theta = facing_angle(table.rotations(row)[0]);
    let turned = Alignment {
        angle: -theta,
        translation: [0.0, 0.0],
    }
    .apply(table.roots[row]);
    let placement = Alignment {
        angle: -theta,
        translation: [-(turned.x as f64), -(turned.z as f64)],
    }
    .then(&origin);
    let config = player.config;
    let next = Player::resume(&new.graph, table, controller, at, placement, config)?;
    let frames = config.blend.unwrap_or(new.graph.params.window).max(2);
    Some((
        next,
        Fade {
            from: shown,
            done: 0.0,
            frames,
        },
    ))
}
