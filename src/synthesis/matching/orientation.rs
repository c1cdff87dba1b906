//! The orientation adjustment: a moving character's facing turned a little each frame toward
//! the direction its controls ask, on top of the motion's own turning, capped at
//! [`super::MatchConfig::adjust_rate`] (Holden's motion-matching controller's "adjustment";
//! Unreal's orientation warping). It serves a player's stick with matching, and paths, targets and
//! headings planned through the graph: a game's pack of idle, walk and run holds no turn, and
//! without it a character on such a pack cannot leave a straight line.

use crate::graph::MotionGraph;
use crate::ground::{ground_distance, wrap_angle};
use crate::synthesis::{Control, Controller, Player, PoseTable};

/// The direction of travel (radians about +Y, 0 = +Z) the controller's mode asks from the
/// ground `position`: a heading as it is, the way to a target, the way to the path's point a
/// metre past the progress made along it; `None` for a random walk (or at the target).
pub(crate) fn asked_heading(controller: &Controller, position: [f64; 2]) -> Option<f64> {
    let toward = |p: [f64; 2]| {
        let d = [p[0] - position[0], p[1] - position[1]];
        (d[0].hypot(d[1]) > 1e-6).then(|| d[0].atan2(d[1]))
    };
    match &controller.control {
        Control::Heading(h) | Control::Stick(h) => Some(*h),
        Control::Toward(t) => toward(*t),
        Control::Path(path) => {
            let s = controller.path_progress();
            toward(path.at((s + 1.0).min(path.length())))
        }
        Control::Random => None,
    }
}

/// Turns the character's facing toward [`asked_heading`] by at most `rate` (rad/s) on top of
/// its own motion, closing the error with a `halflife` (s) below that cap
/// ([`super::MatchConfig::adjust_rate`] and `adjust_halflife`), while it moves, by the frames
/// played since the last call (a call per frame adjusts per frame). `facing_offset` is the
/// data's direction of travel minus its facing ([`super::MatchFeatures::facing_offset`]).
pub(crate) fn adjust_orientation(
    player: &mut Player,
    graph: &MotionGraph,
    table: &PoseTable,
    controller: &Controller,
    facing_offset: f64,
    (rate, halflife): (f64, f64),
) {
    let dt = player.take_adjust_frames();
    // A rate that is no number turns it off (`clamp` would panic on it).
    if rate.is_nan() || rate <= 0.0 || dt <= 0.0 || controller.speed == Some(0.0) {
        return;
    }
    // Only where the motion itself travels: a standing body turned would slide its feet.
    if !graph
        .motion
        .get(player.node())
        .is_some_and(|m| m.speed > 0.5)
    {
        return;
    }
    let (now, facing) = player.placed_root(table);
    // Within a metre of a target or a path's end the way to it swings round as the root
    // passes: the planner (and arrival) finish there.
    let near_end = match &controller.control {
        Control::Toward(t) => ground_distance(now, *t) < 1.0,
        Control::Path(p) => ground_distance(now, *p.points().last().unwrap()) < 1.0,
        _ => false,
    };
    let Some(h) = asked_heading(controller, now).filter(|_| !near_end) else {
        return;
    };
    let error = wrap_angle(h - facing_offset - facing);
    let seconds = dt / table.fps;
    let k = 1.0 - (-std::f64::consts::LN_2 * seconds / halflife.max(1e-3)).exp();
    let cap = rate * seconds;
    player.turn_about((error * k).clamp(-cap, cap), now);
}
