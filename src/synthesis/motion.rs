//! Endless motion from a graph walk: play each node, and at a transition align the next clip
//! and blend over the transition's window (Kovar et al. 2002 §4: alignment, then blending).

use super::blend::BlendCurve;
use super::cleanup::clean_foot_skate_raised;
use super::controller::{Control, Controller};
use super::matching::{
    MatchConfig, MatchFeatures, MatchIndex, Steered, adjust_orientation, steer, travel_minus_facing,
};
use super::plan::{GroundPath, PlanConfig, PlanStart, plan_path};
use super::player::{Player, PlayerConfig, TransitionStyle};
use super::stick::Stick;
use super::table::PoseTable;
use crate::database::Database;
use crate::graph::MotionGraph;
use crate::ground::Alignment;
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
    /// A bridge ([`crate::graph::Edge::bridge`]).
    pub bridge: bool,
    /// A motion-matching jump (its cost the feature distance), not one of the graph's edges.
    pub matched: bool,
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
    /// The graph nodes played, in order (consecutive repeats collapsed).
    pub nodes: Vec<u32>,
    /// Motion-matching jumps taken.
    pub jumps: usize,
}

/// What to synthesize.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthesisOptions {
    /// Most frames to make (a path may end sooner).
    pub frames: usize,
    /// Random seed (OS entropy when `None`).
    pub seed: Option<u64>,
    /// Blend weight shape.
    pub curve: BlendCurve,
    /// Blend length in frames (the graph's window when `None`).
    pub blend: Option<usize>,
    /// A ground path to follow instead of a random walk; synthesis stops at its end.
    pub path: Option<GroundPath>,
    /// Path-search settings.
    pub plan: PlanConfig,
    /// Foot-skate cleanup ([`super::clean_foot_skate`]; toes also kept above the floor the
    /// database's planted toes stand on).
    pub cleanup: bool,
    /// A ground speed (m/s) to keep all along ([`Controller::speed`]; 0 stands still).
    pub speed: Option<f64>,
    /// A player's stick over time: each command's heading steers ([`Control::Stick`] with
    /// matching, [`Control::Heading`] without) and its speed sets the pace; a heading at pace
    /// 0, or none, is a random walk at that pace.
    pub stick: Option<Stick>,
    /// Motion matching toward what the controls ask, and its orientation adjustment for a
    /// path (`None`: the graph's transitions alone).
    pub matching: Option<MatchConfig>,
    /// How the graph's transitions are played.
    pub transitions: TransitionStyle,
    /// Inertialization half-life (s).
    pub inertia_halflife: f64,
    /// The root position's own inertialization half-life (s; `None`: the same).
    pub root_inertia_halflife: Option<f64>,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        Self {
            frames: 0,
            seed: None,
            curve: BlendCurve::Sine,
            blend: None,
            path: None,
            plan: PlanConfig::default(),
            cleanup: true,
            speed: None,
            stick: None,
            matching: Some(MatchConfig::default()),
            transitions: TransitionStyle::Blend,
            inertia_halflife: PlayerConfig::default().inertia_halflife,
            root_inertia_halflife: None,
        }
    }
}

/// Plays a walk of `graph` (random, or following `options.path`) into world poses, one per
/// frame at the database rate, logging every transition, and cleans up foot skate.
///
/// Each node is played from where the walk entered it; a continuation plays on; a transition
/// blends the source's frames with the target's (aligned by the edge's alignment composed with
/// the placement so far) and plays the target on after the blend ([`Player`]).
pub fn synthesize(
    db: &Database,
    graph: &MotionGraph,
    table: &PoseTable,
    options: &SynthesisOptions,
) -> Synthesized {
    let mut controller = Controller::new(options.seed);
    controller.plan = options.plan;
    controller.speed = options.speed;
    let following = options.path.is_some();
    let mut origin = Alignment::IDENTITY;
    if let Some(path) = &options.path {
        let p = path.points();
        origin = Alignment {
            angle: (p[1][0] - p[0][0]).atan2(p[1][1] - p[0][1]),
            translation: p[0],
        };
        controller.set(Control::Path(path.clone()));
    }
    let config = PlayerConfig {
        curve: options.curve,
        blend: options.blend,
        transitions: options.transitions,
        inertia_halflife: options.inertia_halflife,
        root_inertia_halflife: options.root_inertia_halflife,
    };
    // Matching serves a stick (a path or a speed alone plays the graph, as before).
    let index = match (&options.stick, options.matching) {
        (Some(_), Some(m)) => Some(MatchIndex::new(
            MatchFeatures::new(&db.skeleton, table, m.weights),
            graph,
            table,
        )),
        _ => None,
    };
    // A path plays the graph's planned walk, its facing turned toward the path within the
    // adjustment's cap (none without matching settings: the graph's transitions alone).
    let path_adjust = match (&options.path, &options.stick, options.matching) {
        (Some(_), None, Some(m)) => Some((m, travel_minus_facing(table, table.fps))),
        _ => None,
    };
    let mut jumps = 0;
    // A path starts from the node whose walk follows it best.
    let start = options.path.as_ref().map(|path| {
        let quick = PlanConfig {
            max_expansions: options.plan.max_expansions / 16 + 1,
            ..options.plan
        };
        (0..graph.nodes.len())
            .map(|node| {
                let placement = Player::start_placement(graph, table, node, origin);
                let start = PlanStart {
                    node,
                    entry: graph.nodes[node].start as i64,
                    placement,
                    arc: 0.0,
                    position: origin.translation,
                };
                (
                    plan_path(graph, table, path, start, &quick, options.blend).cost,
                    node,
                )
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(0, |(_, n)| n)
    });
    let mut player = Player::new(graph, table, &mut controller, start, origin, config);
    let mut out = Vec::with_capacity(options.frames);
    let mut contacts = Vec::with_capacity(options.frames * table.feet.len());
    let mut log = Vec::new();
    let (mut pose, mut scratch) = (Pose::rest(&db.skeleton), Pose::rest(&db.skeleton));
    let mut flags = Vec::new();
    let mut nodes = vec![player.node() as u32];
    let fps = table.fps;
    let frame_name = |f: crate::graph::FrameRef| LoggedFrame {
        clip: db.clips[f.clip as usize].name.clone(),
        frame: f.frame,
    };
    while out.len() < options.frames {
        let now = out.len() as f64 / fps;
        if let Some(stick) = &options.stick {
            let c = stick.at(now);
            controller.speed = c.speed;
            match c.heading {
                // With matching the graph keeps the pace and matching the heading; alone,
                // the graph plans toward the heading at every node.
                Some(h) if c.speed != Some(0.0) => controller.set(if index.is_some() {
                    Control::Stick(h)
                } else {
                    Control::Heading(h)
                }),
                _ => controller.set(Control::Random),
            }
            if let (Some(index), Some(m)) = (&index, &options.matching) {
                let from = player.frame();
                if let Steered::Jumped { cost, .. } =
                    steer(&mut player, graph, table, &mut controller, index, m)
                {
                    jumps += 1;
                    log.push(TransitionLog {
                        time_s: now,
                        from: frame_name(from),
                        to: frame_name(player.frame()),
                        cost: cost as f64,
                        bridge: false,
                        matched: true,
                    });
                }
            }
        }
        if let Some((m, facing_offset)) = &path_adjust {
            let adjust = (m.adjust_rate, m.adjust_halflife);
            adjust_orientation(
                &mut player,
                graph,
                table,
                &controller,
                *facing_offset,
                adjust,
            );
        }
        player.sample(table, &mut pose, &mut scratch);
        player.contacts(table, &mut flags);
        contacts.extend_from_slice(&flags);
        out.push(pose.clone());
        let now = out.len() as f64 / fps;
        player.advance(graph, table, &mut controller, 1.0, |t| {
            log.push(TransitionLog {
                time_s: now,
                from: LoggedFrame {
                    clip: db.clips[t.source.clip as usize].name.clone(),
                    frame: t.source.frame,
                },
                to: LoggedFrame {
                    clip: db.clips[t.target.clip as usize].name.clone(),
                    frame: t.target.frame,
                },
                cost: t.cost,
                bridge: graph.edges[t.edge].bridge,
                matched: false,
            })
        });
        if player.node() as u32 != *nodes.last().unwrap() {
            nodes.push(player.node() as u32);
        }
        if following && controller.take_arrived() {
            break;
        }
    }
    if options.cleanup {
        clean_foot_skate_raised(
            &db.skeleton,
            &table.feet,
            &mut out,
            &contacts,
            &vec![0.0; table.feet.len()],
            Some((&table.toe_floors, table.fps)),
        );
    }
    Synthesized {
        poses: out,
        transitions: log,
        nodes,
        jumps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{GraphParams, build_graph};

    /// A seeded (or, without a seed, OS-entropy) random walk of `frames` frames with the graph's
    /// blend window and foot-skate cleanup: [`synthesize`] with default options.
    fn synthesize_random(
        db: &Database,
        graph: &MotionGraph,
        frames: usize,
        seed: Option<u64>,
        curve: BlendCurve,
    ) -> Synthesized {
        let table = PoseTable::new(db);
        synthesize(
            db,
            graph,
            &table,
            &SynthesisOptions {
                frames,
                seed,
                curve,
                ..Default::default()
            },
        )
    }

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
            let p = c.poses();
            source.extend(p.windows(2).map(|w| step(&w[0], &w[1])));
        }
        let p999 = crate::stats::quantile(&mut source, 0.999).unwrap();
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
