//! `mograph synth`: motion from a graph (random walks or a path), written as AMC or BVH.

use crate::build::build_with_bar;
use crate::{CurveArg, Failure, GraphArgs, SynthArgs, TransitionsArg};
use bevy_motion_graph::graph::{CacheError, MotionGraph};
use bevy_motion_graph::synthesis::{
    Stick, StickCommand, StickResponse, ground_track, percentile, stick_response,
};
use std::path::Path;
use std::time::Instant;

/// The most frames one `synth` run writes: 2.3 hours at 120 fps, about 1 GB of poses in
/// memory; far beyond a one-hour take, and far below what would exhaust memory.
const MAX_FRAMES: usize = 1_000_000;

pub(crate) fn synth(args: &GraphArgs, opts: &SynthArgs) -> Result<String, Failure> {
    use bevy_motion_graph::synthesis::{
        BlendCurve, PoseTable, SynthesisOptions, TransitionStyle, matching::MatchConfig, synthesize,
    };
    let seconds = opts.seconds;
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(Failure(format!(
            "--seconds must be positive, got {}",
            crate::shown(seconds)
        )));
    }
    if let Some(v) = opts.speed
        && !(v.is_finite() && v >= 0.0)
    {
        return Err(Failure(format!(
            "--speed must be a ground speed in m/s (≥ 0), got {}",
            crate::shown(v)
        )));
    }
    if opts.blend == Some(0) {
        return Err(Failure("--blend must be at least 1 frame".into()));
    }
    crate::write::check_out(&opts.out)?;
    let pairs = crate::onto::parse_pairs(&opts.onto.map)?;
    let rig = match &opts.onto.onto {
        Some(file) => Some(crate::onto::read_rig(
            file,
            crate::checked_scale(opts.onto.onto_scale)?,
        )?),
        None => None,
    };
    let path = match &opts.path {
        Some(file) => Some(read_path(file)?),
        None => None,
    };
    let stick = match &opts.stick {
        Some(file) => Some(read_stick(file)?),
        None => None,
    };
    let h = opts.inertia_halflife;
    if !(h.is_finite() && (0.001..=10.0).contains(&h)) {
        return Err(Failure(format!(
            "--inertia-halflife must be between 0.001 and 10 seconds, got {}",
            crate::shown(h)
        )));
    }
    let t = Instant::now();
    let (db, graph, dir) = match &opts.graph_file {
        Some(file) => {
            let g = MotionGraph::load(file).map_err(|e| match e {
                // Already names the file.
                CacheError::Io { .. } => Failure(e.to_string()),
                _ => Failure(format!("{}: {e}", file.display())),
            })?;
            let dir = match (args.db.first(), &g.source) {
                (Some(d), _) => d.clone(),
                (None, Some(s)) => s.clone(),
                (None, None) => {
                    return Err(Failure(format!(
                        "{}: the graph does not record its database folder; pass --db DIR",
                        file.display()
                    )));
                }
            };
            let db = if args.db.is_empty() {
                args.load_from(&dir)?
            } else {
                args.load()?
            };
            if let Err(e) = g.check_database(&db) {
                return Err(Failure(format!(
                    "{}: the graph does not fit {}: {e}; rebuild it",
                    file.display(),
                    dir.display()
                )));
            }
            if g.database_hash != db.content_hash() {
                return Err(Failure(format!(
                    "{}: the graph was built from other data than {}; rebuild it",
                    file.display(),
                    dir.display()
                )));
            }
            (db, g, dir)
        }
        None => {
            let (db, g, _) = build_with_bar(args)?;
            (db, g, args.db()?.to_path_buf())
        }
    };
    let table = PoseTable::new(&db);
    let prepared = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let fps = db.fps();
    let frames = (seconds * fps).round().max(1.0);
    if frames > MAX_FRAMES as f64 {
        return Err(Failure(format!(
            "--seconds {} is {} frames at {fps} fps; one run writes at most {MAX_FRAMES} ({:.1} hours at this rate)",
            crate::shown(seconds),
            crate::shown(frames),
            MAX_FRAMES as f64 / fps / 3600.0
        )));
    }
    let options = SynthesisOptions {
        frames: frames as usize,
        seed: opts.seed,
        curve: match opts.curve {
            CurveArg::Sine => BlendCurve::Sine,
            CurveArg::Cubic => BlendCurve::KovarCubic,
        },
        blend: opts.blend,
        path,
        cleanup: !opts.no_cleanup,
        speed: opts.speed,
        stick: stick.clone(),
        matching: (!opts.no_matching).then(MatchConfig::default),
        transitions: match opts.transitions {
            TransitionsArg::Blend => TransitionStyle::Blend,
            TransitionsArg::Inertialize => TransitionStyle::Inertialize,
        },
        inertia_halflife: h,
        ..Default::default()
    };
    let motion = synthesize(&db, &graph, &table, &options);
    // Nothing non-finite is written (a file `inspect` would then refuse).
    if let Some(f) = motion
        .poses
        .iter()
        .position(|p| !p.root_translation.is_finite() || p.rotations.iter().any(|q| !q.is_finite()))
    {
        return Err(Failure(format!(
            "{}: synthesized frame {f} is not finite; nothing written",
            dir.display()
        )));
    }
    let name = opts
        .out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let comment = format!(" synthesized by bevy_motion_graph from {}", dir.display());
    let (written, onto) = match &rig {
        Some(rig) => {
            let (clip, said) = crate::onto::onto(
                &db.skeleton,
                &motion.poses,
                fps,
                rig,
                &pairs,
                opts.no_cleanup,
                &name,
            )?;
            (
                crate::onto::write_onto(rig, &clip, &[comment], &opts.out)?,
                format!(", {said}"),
            )
        }
        None => {
            let clip = bevy_motion_graph::Clip::from_poses(name, fps, &motion.poses);
            let w = crate::write::write_motion(&db, &clip, None, &[comment], &opts.out, Some(6))?;
            (w, String::new())
        }
    };
    if let Some(log) = &opts.log {
        let json = serde_json::to_string_pretty(&motion.transitions).unwrap_or_default();
        std::fs::write(log, json)
            .map_err(|e| Failure(format!("{}: cannot write: {e}", log.display())))?;
    }
    let answered = match &stick {
        Some(stick) => response_summary(
            &stick_response(&ground_track(&motion.poses), fps, stick),
            motion.jumps,
        ),
        None => String::new(),
    };
    Ok(format!(
        "wrote {} ({} frames, {:.1} s, {} transitions{onto}) in {:.3} s (graph ready in {:.3} s)\n{answered}",
        written,
        motion.poses.len(),
        motion.poses.len() as f64 / fps,
        motion.transitions.len(),
        t.elapsed().as_secs_f64(),
        prepared
    ))
}

/// How the motion answered the stick, in a few lines.
fn response_summary(r: &StickResponse, jumps: usize) -> String {
    let times = |v: &[f64]| match (percentile(v, 0.5), percentile(v, 0.95)) {
        (Some(a), Some(b)) => format!("p50 {a:.2} s, p95 {b:.2} s"),
        _ => "none answered".into(),
    };
    format!(
        "stick: heading changes {} ({} asked, {} missed); pace changes {} ({} asked, {} missed); \
         within 30° of the stick {:.0} % of the time; turning p99.9 {:.2} rad/s; {jumps} matching jumps\n",
        times(&r.heading_times),
        r.heading_asked,
        r.heading_missed(),
        times(&r.pace_times),
        r.pace_asked,
        r.pace_missed(),
        100.0 * r.on_heading,
        r.turn_rate_p999,
    )
}

/// Reads a stick file (see `--stick`): a one-line error names the entry at fault.
pub(crate) fn read_stick(file: &Path) -> Result<Stick, Failure> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| Failure(format!("{}: cannot read: {e}", file.display())))?;
    let entries: Vec<serde_json::Value> = serde_json::from_str(&text).map_err(|e| {
        Failure(format!(
            "{}:{}: not a stick (a JSON array of {{\"t\", \"heading\", \"speed\"}} entries): {e}",
            file.display(),
            e.line()
        ))
    })?;
    let commands = entries
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            serde_json::from_value::<StickCommand>(v)
                .map_err(|e| Failure(format!("{}: stick entry {i}: {e}", file.display())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Stick::new(commands).map_err(|e| Failure(format!("{}: {e}", file.display())))
}

/// Reads a ground path: a JSON array of `[x, z]` points in metres (or of `{"x":…, "z":…}`),
/// or of `[x, z, speed]` (`{"x":…, "z":…, "speed":…}`, m/s) to keep a speed along it.
pub(crate) fn read_path(file: &Path) -> Result<bevy_motion_graph::synthesis::GroundPath, Failure> {
    use bevy_motion_graph::synthesis::GroundPath;
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum Point {
        Pair([f64; 2]),
        Paced([f64; 3]),
        Named { x: f64, z: f64, speed: Option<f64> },
    }
    let text = std::fs::read_to_string(file)
        .map_err(|e| Failure(format!("{}: cannot read: {e}", file.display())))?;
    let points: Vec<Point> = serde_json::from_str(&text).map_err(|e| {
        Failure(format!(
            "{}:{}: not a path (a JSON array of [x, z] points): {e}",
            file.display(),
            e.line()
        ))
    })?;
    let (points, speeds): (Vec<[f64; 2]>, Vec<Option<f64>>) = points
        .into_iter()
        .map(|p| match p {
            Point::Pair(p) => (p, None),
            Point::Paced([x, z, v]) => ([x, z], Some(v)),
            Point::Named { x, z, speed } => ([x, z], speed),
        })
        .unzip();
    let path = match speeds.iter().filter(|v| v.is_some()).count() {
        0 => GroundPath::new(&points),
        n if n == speeds.len() => {
            let speeds: Vec<f64> = speeds.into_iter().flatten().collect();
            GroundPath::with_speeds(&points, &speeds)
        }
        _ => {
            let i = speeds.iter().position(|v| v.is_none()).unwrap_or(0);
            return Err(Failure(format!(
                "{}: point {i} has no speed: give every point a speed or none",
                file.display()
            )));
        }
    };
    path.map_err(|e| Failure(format!("{}: {e}", file.display())))
}
