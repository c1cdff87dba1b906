//! How well motion answered a stick, from the root's ground track alone (what a file holds):
//! time to a new heading or pace, the share of time going where the stick points, and how fast
//! the direction of travel turns. Issue 25's measures:
//!
//! - a heading change of 90° or more while moving is answered from the first frame from which,
//!   for 0.5 s, the root's velocity over the last 0.25 s points within 20° of the stick and is
//!   faster than 0.3 m/s (an instant answer scores about 0.17 s);
//! - a pace change of more than 0.5 m/s is answered from the first frame from which, for
//!   0.5 s, the ground speed over the last 0.5 s is within 25 % of the stick's (below 0.3 m/s
//!   for a stop; an instant answer scores 0.27 s from 1.3 to 3.0 m/s, 0.45 s for a stop
//!   from 3.0);
//! - an answer must come before the next command, or the command is missed.

use super::stick::Stick;
use crate::ground::wrap_angle;
use crate::stats::quantile;
use serde::Serialize;

/// Answer times and what was missed.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct StickResponse {
    /// Seconds to each answered heading change.
    pub heading_times: Vec<f64>,
    /// Heading changes asked (answered or not).
    pub heading_asked: usize,
    /// Seconds to each answered pace change.
    pub pace_times: Vec<f64>,
    /// Pace changes asked.
    pub pace_asked: usize,
    /// The pace before and the pace asked (m/s) of each pace change missed: which changes
    /// the data cannot make in time.
    pub paces_missed: Vec<[f64; 2]>,
    /// Share of the frames with a heading asked at a pace above 0 whose 0.25 s velocity is
    /// within 30° of it.
    pub on_heading: f64,
    /// 99.9th percentile of the 0.25 s velocity's turning rate (rad/s), over frames faster
    /// than 0.5 m/s.
    pub turn_rate_p999: f64,
}

impl StickResponse {
    /// Heading changes missed.
    pub fn heading_missed(&self) -> usize {
        self.heading_asked - self.heading_times.len()
    }

    /// Pace changes missed.
    pub fn pace_missed(&self) -> usize {
        self.pace_asked - self.pace_times.len()
    }

    /// Adds another run's answers (times and counts; the on-heading shares are summed, the
    /// turning rates' larger kept).
    pub fn add(&mut self, other: &StickResponse) {
        self.heading_times.extend(&other.heading_times);
        self.heading_asked += other.heading_asked;
        self.pace_times.extend(&other.pace_times);
        self.pace_asked += other.pace_asked;
        self.paces_missed.extend(&other.paces_missed);
        self.on_heading += other.on_heading;
        self.turn_rate_p999 = self.turn_rate_p999.max(other.turn_rate_p999);
    }
}

/// The root's ground track (x, z per pose): what [`stick_response`] scores.
pub fn ground_track(poses: &[crate::skeleton::Pose]) -> Vec<[f64; 2]> {
    poses
        .iter()
        .map(|p| [p.root_translation.x as f64, p.root_translation.z as f64])
        .collect()
}

/// A percentile of answer times (`None` when none was answered).
pub fn percentile(times: &[f64], q: f64) -> Option<f64> {
    let mut v = times.to_vec();
    quantile(&mut v, q)
}

/// Frames in `s` seconds at `fps` (at least 1).
fn frames(s: f64, fps: f64) -> usize {
    ((s * fps).round() as usize).max(1)
}

/// The velocity over the last 0.25 s at each frame (m/s; zero before 0.25 s have passed).
fn velocities(track: &[[f64; 2]], fps: f64) -> Vec<[f64; 2]> {
    let k = frames(0.25, fps);
    (0..track.len())
        .map(|i| {
            if i < k {
                [0.0, 0.0]
            } else {
                let s = fps / k as f64;
                [
                    (track[i][0] - track[i - k][0]) * s,
                    (track[i][1] - track[i - k][1]) * s,
                ]
            }
        })
        .collect()
}

/// The ground speed over the last 0.5 s (path length over time) at each frame.
fn speeds(track: &[[f64; 2]], fps: f64) -> Vec<f64> {
    let k = frames(0.5, fps);
    let mut walked = vec![0.0; track.len()];
    for i in 1..track.len() {
        let d = (track[i][0] - track[i - 1][0]).hypot(track[i][1] - track[i - 1][1]);
        walked[i] = walked[i - 1] + d;
    }
    (0..track.len())
        .map(|i| {
            if i < k {
                walked[i] / (i.max(1) as f64 / fps)
            } else {
                (walked[i] - walked[i - k]) * fps / k as f64
            }
        })
        .collect()
}

/// The turning rate of the 0.25 s velocity (rad/s) at each frame where it is faster than
/// 0.5 m/s (and was the frame before).
pub fn turn_rates(track: &[[f64; 2]], fps: f64) -> Vec<f64> {
    let v = velocities(track, fps);
    let fast = |w: [f64; 2]| w[0].hypot(w[1]) > 0.5;
    v.windows(2)
        .filter(|w| fast(w[0]) && fast(w[1]))
        .map(|w| wrap_angle(w[1][0].atan2(w[1][1]) - w[0][0].atan2(w[0][1])).abs() * fps)
        .collect()
}

/// The first frame in `from..until` from which `ok` holds for `hold` frames, all before
/// `until`.
fn first_held(from: usize, until: usize, hold: usize, ok: impl Fn(usize) -> bool) -> Option<usize> {
    let mut run = 0;
    for i in from..until {
        if ok(i) {
            run += 1;
            if run > hold {
                return Some(i - hold);
            }
        } else {
            run = 0;
        }
    }
    None
}

/// Scores the root ground track `track` (x, z per frame at `fps`) against `stick`.
pub fn stick_response(track: &[[f64; 2]], fps: f64, stick: &Stick) -> StickResponse {
    let vel = velocities(track, fps);
    let spd = speeds(track, fps);
    let hold = frames(0.5, fps);
    let n = track.len();
    let commands = stick.commands();
    let mut r = StickResponse::default();
    let angle_to = |v: [f64; 2], h: f64| wrap_angle(v[0].atan2(v[1]) - h).abs();
    let (mut on, mut asked_frames) = (0usize, 0usize);
    for (k, c) in commands.iter().enumerate() {
        let start = ((c.t * fps).round() as usize).min(n);
        let end = commands
            .get(k + 1)
            .map_or(n, |d| ((d.t * fps).round() as usize).min(n));
        if start >= end {
            continue;
        }
        let moving = c.speed.is_none_or(|v| v > 0.0);
        if let Some(h) = c.heading
            && moving
        {
            for &v in &vel[start..end] {
                asked_frames += 1;
                if v[0].hypot(v[1]) > 0.3 && angle_to(v, h) <= 30f64.to_radians() {
                    on += 1;
                }
            }
            // The heading before: the previous command's, else the direction of travel.
            let before = k
                .checked_sub(1)
                .and_then(|p| commands[p].heading)
                .unwrap_or_else(|| {
                    let v = vel[start.min(n - 1)];
                    v[0].atan2(v[1])
                });
            if k > 0 && wrap_angle(h - before).abs() >= std::f64::consts::FRAC_PI_2 - 1e-9 {
                r.heading_asked += 1;
                let ok = |i: usize| {
                    let v = vel[i];
                    v[0].hypot(v[1]) > 0.3 && angle_to(v, h) <= 20f64.to_radians()
                };
                if let Some(i) = first_held(start, end, hold, ok) {
                    r.heading_times.push((i - start) as f64 / fps);
                }
            }
        }
        if let Some(v) = c.speed {
            let before = k
                .checked_sub(1)
                .and_then(|p| commands[p].speed)
                .unwrap_or(spd[start.min(n - 1)]);
            if k > 0 && (v - before).abs() > 0.5 {
                r.pace_asked += 1;
                let ok = |i: usize| {
                    if v < 0.3 {
                        spd[i] < 0.3
                    } else {
                        (spd[i] - v).abs() <= 0.25 * v
                    }
                };
                match first_held(start, end, hold, ok) {
                    Some(i) => r.pace_times.push((i - start) as f64 / fps),
                    None => r.paces_missed.push([before, v]),
                }
            }
        }
    }
    r.on_heading = if asked_frames > 0 {
        on as f64 / asked_frames as f64
    } else {
        0.0
    };
    let mut rates = turn_rates(track, fps);
    r.turn_rate_p999 = quantile(&mut rates, 0.999).unwrap_or(0.0);
    r
}

#[cfg(test)]
mod tests {
    use super::super::stick::StickCommand;
    use super::*;

    /// A track that does exactly what the stick says from the frame it says it.
    fn obedient(stick: &Stick, seconds: f64, fps: f64) -> Vec<[f64; 2]> {
        let mut p = [0.0, 0.0];
        (0..(seconds * fps) as usize)
            .map(|i| {
                let c = stick.at(i as f64 / fps);
                let (h, v) = (c.heading.unwrap_or(0.0), c.speed.unwrap_or(1.0));
                p = [p[0] + v * h.sin() / fps, p[1] + v * h.cos() / fps];
                p
            })
            .collect()
    }

    #[test]
    fn an_instant_answer_scores_the_windows_own_delay_and_a_deaf_one_misses() {
        let c = |t, h, v| StickCommand {
            t,
            heading: Some(h),
            speed: Some(v),
        };
        let stick = Stick::new(vec![
            c(0.0, 0.0, 1.3),
            c(3.0, std::f64::consts::FRAC_PI_2, 1.3),
            c(6.0, std::f64::consts::FRAC_PI_2, 3.0),
            c(9.0, std::f64::consts::FRAC_PI_2, 0.0),
        ])
        .unwrap();
        let fps = 30.0;
        let r = stick_response(&obedient(&stick, 12.0, fps), fps, &stick);
        assert_eq!((r.heading_asked, r.pace_asked), (1, 2));
        assert!((r.heading_times[0] - 0.17).abs() < 0.04, "{r:?}");
        // 1.3 → 3.0 m/s is within 25 % after 0.27 s of 0.5; 3.0 → 0 below 0.3 after 0.45.
        assert!((r.pace_times[0] - 0.27).abs() < 0.04, "{r:?}");
        assert!((r.pace_times[1] - 0.45).abs() < 0.04, "{r:?}");
        assert!(r.on_heading > 0.9, "{r:?}");
        assert!(r.paces_missed.is_empty());
        // A walker that never turns or changes pace misses all three.
        let deaf: Vec<[f64; 2]> = (0..360).map(|i| [0.0, 1.3 * i as f64 / fps]).collect();
        let r = stick_response(&deaf, fps, &stick);
        assert_eq!((r.heading_missed(), r.pace_missed()), (1, 2));
        assert_eq!(r.paces_missed, vec![[1.3, 3.0], [3.0, 0.0]]);
        assert!(r.turn_rate_p999 < 1e-9);
    }
}
