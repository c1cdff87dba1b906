//! A player's stick over time, as a file can hold it: commands, each held until the next, each
//! asking a direction of travel and/or a ground pace (or neither). What `mograph synth
//! --stick` plays, and what the responsiveness measures ([`super::stick_response`]) score.

use serde::{Deserialize, Serialize};

/// The fastest pace a command may ask (m/s): beyond a sprint, surely a unit mistake.
pub(crate) const MAX_STICK_SPEED: f64 = 15.0;

/// One command: from `t` on, travel along `heading` at `speed` (either `None`: no wish).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StickCommand {
    /// When it starts (s from the start).
    pub t: f64,
    /// Direction of travel (radians about +Y, 0 = +Z).
    #[serde(default)]
    pub heading: Option<f64>,
    /// Ground pace (m/s; 0 stands).
    #[serde(default)]
    pub speed: Option<f64>,
}

/// Commands in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct Stick {
    commands: Vec<StickCommand>,
}

/// Why a stick was refused: the entry (from 0) and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("stick entry {entry}: {reason}")]
pub struct StickError {
    /// The entry's index.
    pub entry: usize,
    /// What is wrong.
    pub reason: String,
}

impl Stick {
    /// Checks every command: times finite, from 0, not decreasing; headings finite; speeds
    /// finite, between 0 and 15 m/s. At least one command.
    pub fn new(commands: Vec<StickCommand>) -> Result<Self, StickError> {
        let bad = |entry: usize, reason: String| Err(StickError { entry, reason });
        if commands.is_empty() {
            return bad(0, "the stick holds no command".into());
        }
        let mut last = 0.0;
        for (i, c) in commands.iter().enumerate() {
            if !(c.t.is_finite() && c.t >= 0.0) {
                return bad(i, format!("t must be a time ≥ 0 in seconds, got {}", c.t));
            }
            if c.t < last {
                return bad(
                    i,
                    format!("t {} is before the previous entry's {last}", c.t),
                );
            }
            last = c.t;
            if let Some(h) = c.heading
                && !h.is_finite()
            {
                return bad(i, format!("heading must be finite radians, got {h}"));
            }
            if let Some(v) = c.speed
                && !(v.is_finite() && (0.0..=MAX_STICK_SPEED).contains(&v))
            {
                return bad(
                    i,
                    format!("speed must be between 0 and {MAX_STICK_SPEED} m/s, got {v}"),
                );
            }
        }
        Ok(Stick { commands })
    }

    /// The commands.
    pub fn commands(&self) -> &[StickCommand] {
        &self.commands
    }

    /// The command in force at `t` (the first before the first command's time).
    pub(crate) fn at(&self, t: f64) -> StickCommand {
        let i = self.commands.partition_point(|c| c.t <= t);
        self.commands[i.saturating_sub(1)]
    }
}

/// What a random stick ([`Stick::random`]) asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct StickMix {
    /// Seconds between commands, drawn uniformly in this range.
    pub interval: (f64, f64),
    /// Share of commands that turn (by 90–180° either way), at a pace of [`Self::turn_paces`].
    pub turns: f64,
    /// Paces a turn is asked at.
    pub turn_paces: Vec<f64>,
    /// Share of commands that change pace (to another of [`Self::paces`]); the rest stop.
    pub pace_changes: f64,
    /// Paces a pace change picks among.
    pub paces: Vec<f64>,
    /// Paces after a stop (a capture starts runs only from walks).
    pub after_stop: Vec<f64>,
    /// Smallest and largest turn (radians).
    pub turn_range: (f64, f64),
}

impl StickMix {
    /// The mix of issue 25's measure on data that stands and jogs (CMU): a command every
    /// 2.5–4.5 s, 55 % turns of 90–180° at 1.3, 1.5 or 2.5 m/s, 30 % pace changes among 0, 1.2
    /// and 3.0 m/s, 15 % stops, a walk (1.2 or 1.5 m/s) after a stop.
    pub fn standing_and_running() -> Self {
        StickMix {
            interval: (2.5, 4.5),
            turns: 0.55,
            turn_paces: vec![1.3, 1.5, 2.5],
            pace_changes: 0.30,
            paces: vec![0.0, 1.2, 3.0],
            after_stop: vec![1.2, 1.5],
            turn_range: (std::f64::consts::FRAC_PI_2, std::f64::consts::PI),
        }
    }

    /// On data that never stands or jogs (Bandai's locomotion): turns at 1.3, 1.5 or 3.0 m/s,
    /// paces 1.2 and 3.0, no stops.
    pub fn walking_and_running() -> Self {
        StickMix {
            turns: 0.55,
            turn_paces: vec![1.3, 1.5, 3.0],
            pace_changes: 0.45,
            paces: vec![1.2, 3.0],
            ..Self::standing_and_running()
        }
    }

    /// A player looking around: a new heading every 1.5–3 s, turns of 30–180° either way at
    /// a walk.
    pub fn looking_around() -> Self {
        StickMix {
            interval: (1.5, 3.0),
            turns: 1.0,
            turn_paces: vec![1.3, 1.5],
            pace_changes: 0.0,
            turn_range: (std::f64::consts::FRAC_PI_6, std::f64::consts::PI),
            ..Self::standing_and_running()
        }
    }
}

impl Stick {
    /// A random stick of `seconds` drawn from `mix` (reproducible from `seed`), starting with
    /// a walk along +Z.
    pub fn random(seed: u64, seconds: f64, mix: &StickMix) -> Stick {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let pick = |rng: &mut rand_chacha::ChaCha8Rng, v: &[f64]| v[rng.random_range(0..v.len())];
        let (mut heading, mut speed) = (0.0f64, 1.3f64);
        let mut commands = vec![StickCommand {
            t: 0.0,
            heading: Some(heading),
            speed: Some(speed),
        }];
        let mut t = 0.0;
        loop {
            t += rng.random_range(mix.interval.0..=mix.interval.1);
            if t >= seconds {
                break;
            }
            let r = rng.random::<f64>();
            if speed == 0.0 {
                speed = pick(&mut rng, &mix.after_stop);
            } else if r < mix.turns {
                let turn = rng.random_range(mix.turn_range.0..=mix.turn_range.1);
                let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
                heading = crate::ground::wrap_angle(heading + side * turn);
                speed = pick(&mut rng, &mix.turn_paces);
            } else if r < mix.turns + mix.pace_changes {
                let others: Vec<f64> = mix.paces.iter().copied().filter(|&p| p != speed).collect();
                if !others.is_empty() {
                    speed = pick(&mut rng, &others);
                }
            } else {
                speed = 0.0;
            }
            commands.push(StickCommand {
                t,
                heading: Some(heading),
                speed: Some(speed),
            });
        }
        Stick { commands }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(t: f64, heading: Option<f64>, speed: Option<f64>) -> StickCommand {
        StickCommand { t, heading, speed }
    }

    #[test]
    fn commands_hold_until_the_next_and_bad_entries_are_named() {
        let s = Stick::new(vec![c(0.0, Some(0.0), Some(1.3)), c(2.0, None, Some(0.0))]).unwrap();
        assert_eq!(s.at(1.99).speed, Some(1.3));
        assert_eq!(s.at(2.0).speed, Some(0.0));
        assert_eq!(s.at(1e9).heading, None);
        let e = Stick::new(vec![c(0.0, None, None), c(-1.0, None, None)]).unwrap_err();
        assert_eq!(e.entry, 1);
        let e = Stick::new(vec![c(1.0, None, None), c(0.5, None, None)]).unwrap_err();
        assert!(
            e.to_string().starts_with("stick entry 1: t 0.5 is before"),
            "{e}"
        );
        assert_eq!(
            Stick::new(vec![c(0.0, Some(f64::NAN), None)])
                .unwrap_err()
                .entry,
            0
        );
        assert_eq!(
            Stick::new(vec![c(0.0, None, None), c(1.0, None, Some(40.0))])
                .unwrap_err()
                .entry,
            1
        );
        assert!(Stick::new(Vec::new()).is_err());
    }
}
