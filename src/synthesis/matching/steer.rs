//! When a character searches and jumps: what the controller asks for becomes a desired ground
//! velocity and facing; every [`MatchConfig::interval`] (or at once when that changes much)
//! the search runs, and the jump is taken only when it beats playing on by a margin, so a
//! clip that already does what is asked keeps playing.

use super::features::TRAJECTORY_DIMS;
use super::orientation::{adjust_orientation, asked_heading};
use super::search::MatchIndex;
use super::trajectory::{DesiredMotion, RootState, predicted_trajectory};
use crate::graph::MotionGraph;
use crate::synthesis::{Control, Controller, Player, PoseTable};

/// Motion-matching settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchConfig {
    /// Seconds between searches while the input holds (Holden's controller: 0.1 s).
    pub interval: f64,
    /// Seconds between searches once one found playing on best, until a jump or a new
    /// request (which searches at once): a clip doing what is asked is searched against
    /// three times a second, not ten (on CMU 16 under a random stick the turns are answered
    /// as soon, and the stick characters' play phase costs 0.4 µs less per frame;
    /// docs/measurements.md, "Spin, searches and the past trajectory").
    pub settled_interval: f64,
    /// A jump is taken only when its cost is below `1 − margin` times playing on's.
    pub margin: f32,
    /// Half-life (s) of the springs that predict the asked-for trajectory: 0.2 s asks for a
    /// sharper change than Holden's 0.25 s and, with the 3 rad/s adjustment, answers turns and
    /// paces sooner at the same joint acceleration (docs/measurements.md, "A player's stick").
    pub halflife: f64,
    /// The half-life used instead while the asked pace differs from the root's by more than
    /// [`Self::urgent_change`]: a new pace asked sharply is found sooner, while turns at a
    /// held pace keep [`Self::halflife`] (a sharper turn asked is a rougher one; on CMU 16
    /// 0.08 s answers paces in 0.75 s (p50) instead of 0.95 s at the same joint acceleration,
    /// docs/measurements.md, "A sharper pace").
    pub pace_halflife: f64,
    /// While the asked pace is more than [`Self::urgent_change`] from the root's, and the root
    /// already travels within 30° of the asked direction, the query asks for the pace overshot by
    /// this fraction of the difference (1.7 m/s with 2.5 asked: 2.7). A walk nearest in pose
    /// otherwise keeps winning over a jog nearest in pace: on CMU 16, a turn asked at 2.5 m/s
    /// from a walk ended in a 1.7 m/s walk held until the next command in 85 of 1,191 pace
    /// changes; with 0.25, 1 (docs/measurements.md, "A pace asked harder"). 0 (or a value
    /// that is not a finite number) turns it off.
    pub pace_overshoot: f64,
    /// A best frame within this many seconds of the one playing, in the same clip, is playing
    /// on: no jump.
    pub near: f64,
    /// A change of the asked pace larger than this (m/s) searches at once (as does a heading
    /// turned by more than 20°, a target moved by more than a metre).
    pub urgent_change: f64,
    /// The pace (m/s) asked when a heading comes without one and the character stands.
    pub default_pace: f64,
    /// Feature weights (read when the index is made).
    pub weights: super::MatchWeights,
    /// Seconds after a jump before the next may be taken: each jump's inertialization gets
    /// time to settle, and the graph's own transitions a chance.
    pub min_between_jumps: f64,
    /// The most the root's facing is turned toward the asked direction of travel on top of the
    /// motion's own turning (rad/s; 0 turns it off): Holden's controller's "adjustment",
    /// Unreal's orientation warping, capped so feet slide little. It serves a stick, and a
    /// path, a target or a heading the graph's planner plays too: a pack of idle, walk and run
    /// holds no turn, and its character could not leave a straight line.
    pub adjust_rate: f64,
    /// Half-life (s) of that adjustment below its cap.
    pub adjust_halflife: f64,
}

impl Default for MatchConfig {
    fn default() -> Self {
        Self {
            interval: 0.1,
            settled_interval: 0.3,
            margin: 0.1,
            halflife: 0.2,
            pace_halflife: 0.08,
            pace_overshoot: 0.25,
            near: 0.2,
            urgent_change: 0.5,
            default_pace: 1.3,
            weights: super::MatchWeights::default(),
            min_between_jumps: 0.3,
            adjust_rate: 3.0,
            adjust_halflife: 0.3,
        }
    }
}

/// How far (radians) the root's direction of travel may be from the asked one for a pace to be
/// overshot ([`MatchConfig::pace_overshoot`]). Through a turn the pace is asked as it is: the
/// capture turns at a walk, and a jog reached mid-turn turned as CMU 16 never does (faster).
const PACE_OVERSHOOT_ANGLE: f64 = std::f64::consts::FRAC_PI_6;

/// What one call of [`steer`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Steered {
    /// Nothing is asked that matching serves (a random walk at its own pace).
    Idle,
    /// Not time to search yet.
    Waiting,
    /// Searched; playing on is as good.
    PlayedOn,
    /// Jumped to this table row, at this feature distance.
    Jumped {
        /// The row.
        row: usize,
        /// Its squared feature distance to the query.
        cost: f32,
    },
}

/// The ground velocity and facing the controller's mode and speed ask for, from `now`; `None`
/// for a random walk at its own pace. A heading (or a target's, a path's direction ahead)
/// without a speed keeps the current pace, or [`MatchConfig::default_pace`] from standing; a
/// speed without a direction keeps the current direction of travel (the facing when still).
pub(crate) fn desired_motion(
    controller: &Controller,
    now: RootState,
    config: &MatchConfig,
) -> Option<DesiredMotion> {
    let speed = controller.speed.filter(|v| v.is_finite() && *v >= 0.0);
    let current = now.velocity[0].hypot(now.velocity[1]);
    let pace = || {
        speed.unwrap_or(if current > 0.5 {
            current
        } else {
            config.default_pace
        })
    };
    let (heading, pace) = match &controller.control {
        Control::Heading(_) | Control::Stick(_) | Control::Toward(_) => {
            (asked_heading(controller, now.position), pace())
        }
        Control::Path(path) => {
            let v = path.speed_at(controller.path_progress()).or(speed);
            (
                asked_heading(controller, now.position),
                v.unwrap_or_else(pace),
            )
        }
        Control::Random => {
            let v = speed?;
            let heading = if current > 0.3 {
                now.velocity[0].atan2(now.velocity[1])
            } else {
                now.facing
            };
            (Some(heading), v)
        }
    };
    let heading = heading?;
    Some(DesiredMotion {
        velocity: [pace * heading.sin(), pace * heading.cos()],
        facing: None,
    })
}

/// What the controller asks, for telling a new request from the one searched for last:
/// a heading (radians), a target or a path point (x, z), and the pace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ask {
    heading: Option<f64>,
    point: Option<[f64; 2]>,
    speed: Option<f64>,
}

impl Ask {
    /// `None` for a random walk at its own pace (nothing matching serves).
    fn of(controller: &Controller) -> Option<Ask> {
        let speed = controller.speed.filter(|v| v.is_finite() && *v >= 0.0);
        let (heading, point) = match &controller.control {
            Control::Heading(h) | Control::Stick(h) => (Some(*h), None),
            Control::Toward(t) => (None, Some(*t)),
            Control::Path(p) => (None, Some(p.at(controller.path_progress()))),
            Control::Random => {
                speed?;
                (None, None)
            }
        };
        Some(Ask {
            heading,
            point,
            speed,
        })
    }

    /// Whether `self` differs from `before` enough to search at once: another kind of
    /// request, a heading turned by more than 20°, a point moved by more than a metre, a pace
    /// changed by more than [`MatchConfig::urgent_change`].
    fn is_new(&self, before: &Ask, config: &MatchConfig) -> bool {
        let heading = match (self.heading, before.heading) {
            (Some(a), Some(b)) => crate::ground::wrap_angle(a - b).abs() > 20f64.to_radians(),
            (None, None) => false,
            _ => true,
        };
        let point = match (self.point, before.point) {
            (Some(a), Some(b)) => crate::ground::ground_distance(a, b) > 1.0,
            (None, None) => false,
            _ => true,
        };
        let speed = match (self.speed, before.speed) {
            (Some(a), Some(b)) => (a - b).abs() > config.urgent_change,
            (None, None) => false,
            _ => true,
        };
        heading || point || speed
    }
}

/// Searches when it is time (or at once when the controller asks something new) and jumps
/// when the best frame beats playing on by [`MatchConfig::margin`]. Between searches it costs
/// a comparison of the request with the last one.
pub(crate) fn steer(
    player: &mut Player,
    graph: &MotionGraph,
    table: &PoseTable,
    controller: &mut Controller,
    index: &MatchIndex,
    config: &MatchConfig,
) -> Steered {
    let Some(ask) = Ask::of(controller) else {
        player.asked = None;
        return Steered::Idle;
    };
    adjust_orientation(
        player,
        graph,
        table,
        controller,
        index.features.facing_offset,
        (config.adjust_rate, config.adjust_halflife),
    );
    let urgent = player
        .asked
        .is_none_or(|before| ask.is_new(&before, config));
    if player.since_jump() < config.min_between_jumps * table.fps {
        return Steered::Waiting;
    }
    let interval = if player.settled {
        config.settled_interval
    } else {
        config.interval
    };
    if !urgent && player.since_search() < interval * table.fps {
        return Steered::Waiting;
    }
    player.settled = false;
    let now = player.root_state(table);
    let Some(desired) = desired_motion(controller, now, config) else {
        player.asked = None;
        return Steered::Idle;
    };
    player.asked = Some(ask);
    player.searched();
    let row = table.row_of(player.frame());
    let features = &index.features;
    // The pose, the feet and the past ⅓ s are the playing frame's own: after a jump that past
    // is the new clip's, not what was shown, but the jump matched it, and no history is kept.
    let mut query = features.row(row).to_vec();
    let halflife = if pace_is_urgent(desired, now, config) {
        config.pace_halflife
    } else {
        config.halflife
    };
    let trajectory: [f32; TRAJECTORY_DIMS] = predicted_trajectory(
        now,
        overshoot_pace(desired, now, config),
        halflife,
        features.facing_offset,
    );
    features.normalise_trajectory(&trajectory, &mut query);
    // Only a frame cheaper than playing on by the margin is jumped to: the search looks for
    // nothing else (and proves most often that there is none).
    let Some(best) = index.search_beating(&query, row, 1.0 - config.margin) else {
        player.settled = true;
        return Steered::PlayedOn;
    };
    let clip = |r: usize| table.clip_start.partition_point(|&s| s <= r) - 1;
    let near = clip(best.row) == clip(row)
        && (best.row as f64 - row as f64).abs() <= config.near * table.fps;
    if near {
        return Steered::PlayedOn;
    }
    let Some(node) = index.node_of(best.row) else {
        return Steered::PlayedOn;
    };
    let frame = best.row - table.clip_start[clip(best.row)];
    player.jump(graph, table, controller, node, frame as i64);
    Steered::Jumped {
        row: best.row,
        cost: best.cost,
    }
}

/// Whether the asked pace differs from the root's by more than [`MatchConfig::urgent_change`]
/// (the springs then take [`MatchConfig::pace_halflife`], the pace may be overshot).
fn pace_is_urgent(desired: DesiredMotion, now: RootState, config: &MatchConfig) -> bool {
    let speed = |v: [f64; 2]| v[0].hypot(v[1]);
    (speed(desired.velocity) - speed(now.velocity)).abs() > config.urgent_change
}

/// `desired` with its pace overshot by [`MatchConfig::pace_overshoot`] of its difference from
/// `now`'s, where the pace is urgent ([`pace_is_urgent`]) and `now` already travels within
/// [`PACE_OVERSHOOT_ANGLE`] of it (or stands); otherwise `desired` as it is.
fn overshoot_pace(desired: DesiredMotion, now: RootState, config: &MatchConfig) -> DesiredMotion {
    let [ax, az] = desired.velocity;
    let [nx, nz] = now.velocity;
    let (asked, going) = (ax.hypot(az), nx.hypot(nz));
    let along = going < 0.3 || ax * nx + az * nz >= asked * going * PACE_OVERSHOOT_ANGLE.cos();
    // A NaN setting would ask for a stop and an infinite one put infinities into the query:
    // neither is an overshoot.
    let overshoot = config.pace_overshoot;
    let overshoot_on = overshoot > 0.0 && overshoot.is_finite();
    if !overshoot_on || asked < 1e-6 || !along || !pace_is_urgent(desired, now, config) {
        return desired;
    }
    let pace = (asked + overshoot * (asked - going)).max(0.0);
    DesiredMotion {
        velocity: [ax * pace / asked, az * pace / asked],
        ..desired
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root(velocity: [f64; 2]) -> RootState {
        RootState {
            position: [0.0, 0.0],
            velocity,
            facing: 0.0,
            turning: 0.0,
        }
    }

    /// [`overshoot_pace`] with the default settings but `overshoot`.
    fn overshot(d: DesiredMotion, now: RootState, overshoot: f64) -> DesiredMotion {
        let config = MatchConfig {
            pace_overshoot: overshoot,
            ..MatchConfig::default()
        };
        overshoot_pace(d, now, &config)
    }

    fn asked(velocity: [f64; 2]) -> DesiredMotion {
        DesiredMotion {
            velocity,
            facing: None,
        }
    }

    #[test]
    fn a_pace_not_reached_is_asked_harder_once_the_turn_is_made() {
        // Walking 1.7 m/s along +Z, 2.5 asked the same way: 2.7 asked.
        let v = overshot(asked([0.0, 2.5]), root([0.0, 1.7]), 0.25).velocity;
        assert!(v[0].abs() < 1e-12 && (v[1] - 2.7).abs() < 1e-12, "{v:?}");
        // Slowing from 3.0 to 1.3: 0.875 asked, along the same direction.
        let v = overshot(asked([1.3, 0.0]), root([3.0, 0.0]), 0.25).velocity;
        assert!((v[0] - 0.875).abs() < 1e-12 && v[1].abs() < 1e-12, "{v:?}");
        // From standing: overshot too.
        let v = overshot(asked([0.0, 1.5]), root([0.0, 0.1]), 0.25).velocity;
        assert!((v[1] - (1.5 + 0.25 * 1.4)).abs() < 1e-12, "{v:?}");
    }

    #[test]
    fn a_turn_a_stop_or_a_near_pace_is_asked_as_it_is() {
        let same = |d: DesiredMotion, now: RootState| overshot(d, now, 0.25) == d;
        // 45° away from the asked direction: the turn first.
        let d = asked([2.5 * 0.5f64.sqrt(), 2.5 * 0.5f64.sqrt()]);
        assert!(same(d, root([0.0, 1.7])));
        // 25° away: overshot.
        let a = 25f64.to_radians();
        assert!(!same(
            asked([2.5 * a.sin(), 2.5 * a.cos()]),
            root([0.0, 1.7])
        ));
        // A stop stays a stop; a pace within the urgent change is not overshot.
        assert!(same(asked([0.0, 0.0]), root([0.0, 3.0])));
        assert!(same(asked([0.0, 2.5]), root([0.0, 2.2])));
        // Off, and a setting that is no number is off too.
        for off in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(
                overshot(asked([0.0, 2.5]), root([0.0, 1.7]), off),
                asked([0.0, 2.5])
            );
        }
    }
}
