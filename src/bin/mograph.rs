//! `mograph`: offline work on Acclaim motion databases (inspect, forward kinematics, sample data).

use bevy_motion_graph::clip::DEFAULT_FPS;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::{ReadError, find_skeleton_for, read_amc, read_asf};
use bevy_motion_graph::graph::{
    GraphMode, GraphParams, HeatmapOptions, Metric, MotionGraph, Threshold,
    build_graph_with_progress, write_heatmap,
};
use bevy_motion_graph::skeleton::{JointTransforms, Skeleton, forward_kinematics};
use clap::{Parser, Subcommand};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "mograph",
    version,
    about = "Motion graphs over Acclaim ASF/AMC motion capture"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Summarise a skeleton (.asf) or a clip (.amc).
    Inspect {
        /// The .asf or .amc file.
        file: PathBuf,
        /// Skeleton for a clip (default: 16_01.amc -> 16.asf beside it, or the only .asf there).
        #[arg(long)]
        skeleton: Option<PathBuf>,
        /// Frames per second of a clip (AMC files do not say).
        #[arg(long, default_value_t = DEFAULT_FPS)]
        fps: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// World joint positions (metres, Y up) of one frame.
    Fk {
        /// The skeleton (.asf).
        #[arg(long)]
        skeleton: PathBuf,
        /// The clip (.amc).
        #[arg(long)]
        motion: PathBuf,
        /// Frame index, from 0 (the first frame in the file).
        #[arg(long)]
        frame: usize,
        /// Print `{"joints": {"root": [x, y, z], ...}}`.
        #[arg(long)]
        json: bool,
    },
    /// Build a motion graph from a folder of clips.
    Build {
        #[command(flatten)]
        graph: GraphArgs,
        /// Write the graph here (`.mgraph`, loadable as a Bevy asset).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object with the graph's size and the time of each stage.
        #[arg(long)]
        json: bool,
    },
    /// Draw the frame distance matrix with the chosen transitions (Kovar's Figure 2) as a PNG.
    Heatmap {
        #[command(flatten)]
        graph: GraphArgs,
        /// The PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// Largest side of the image, pixels.
        #[arg(long, default_value_t = 1024)]
        size: usize,
    },
    /// Synthesize motion by a random walk (or by following a path) over the graph and write it
    /// as AMC.
    Synth {
        #[command(flatten)]
        graph: GraphArgs,
        #[command(flatten)]
        synth: SynthArgs,
    },
    /// Write the synthetic sample database (sample.asf and sample_*.amc) into DIR.
    GenerateSample {
        /// Output folder.
        #[arg(default_value = "assets/mocap/sample")]
        dir: PathBuf,
        /// Random seed.
        #[arg(long, default_value_t = bevy_motion_graph::sample::SAMPLE_SEED)]
        seed: u64,
    },
}

#[derive(clap::Args)]
struct SynthArgs {
    /// A prebuilt graph (from `build --out`); its database folder is used unless --db is given.
    /// Built from --db when absent.
    #[arg(long = "graph")]
    graph_file: Option<PathBuf>,
    /// Seconds of motion (the most, when following a path).
    #[arg(long)]
    seconds: f64,
    /// Random seed (default: a different walk every run).
    #[arg(long)]
    seed: Option<u64>,
    /// Follow this ground path: a JSON array of [x, z] points in metres; stops at its end.
    #[arg(long)]
    path: Option<PathBuf>,
    /// Blend length in frames (default: the graph's window).
    #[arg(long)]
    blend: Option<usize>,
    /// Blend curve: the assignment's ease-in/ease-out sine, or Kovar's cubic.
    #[arg(long, value_enum, default_value = "sine")]
    curve: CurveArg,
    /// Skip the foot-skate cleanup.
    #[arg(long)]
    no_cleanup: bool,
    /// The AMC file to write (for the database's skeleton).
    #[arg(long)]
    out: PathBuf,
    /// Also write the transitions taken as JSON.
    #[arg(long)]
    log: Option<PathBuf>,
}

#[derive(clap::Args)]
struct GraphArgs {
    /// Folder with one .asf and the .amc clips (for `synth --graph`, the folder the graph was
    /// built from by default).
    #[arg(long)]
    db: Option<PathBuf>,
    /// The skeleton (default: the only .asf in --db).
    #[arg(long)]
    skeleton: Option<PathBuf>,
    /// Frames per second of the clips.
    #[arg(long, default_value_t = DEFAULT_FPS)]
    fps: f64,
    /// Node shape: transition points at local minima (Kovar), or fixed segments.
    #[arg(long, value_enum, default_value = "transitions")]
    mode: ModeArg,
    /// Segment length in frames (segments mode).
    #[arg(long, default_value_t = 60)]
    segment: usize,
    /// Window (and blend) length in frames.
    #[arg(long, default_value_t = 40)]
    window: usize,
    /// Absolute distance threshold (m² for point-cloud, radians for joint-angle).
    #[arg(long, conflicts_with = "threshold_quantile")]
    threshold: Option<f64>,
    /// Threshold as a quantile of all compared distances (default 0.02).
    #[arg(long)]
    threshold_quantile: Option<f64>,
    /// Pose distance.
    #[arg(long, value_enum, default_value = "point-cloud")]
    metric: MetricArg,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum CurveArg {
    Sine,
    Cubic,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ModeArg {
    Segments,
    Transitions,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum MetricArg {
    PointCloud,
    JointAngle,
}

impl GraphArgs {
    fn params(&self) -> GraphParams {
        GraphParams {
            mode: match self.mode {
                ModeArg::Segments => GraphMode::Segments,
                ModeArg::Transitions => GraphMode::Transitions,
            },
            metric: match self.metric {
                MetricArg::PointCloud => Metric::PointCloud,
                MetricArg::JointAngle => Metric::JointAngle,
            },
            window: self.window,
            segment: self.segment,
            threshold: match (self.threshold, self.threshold_quantile) {
                (Some(t), _) => Threshold::Absolute(t),
                (None, Some(q)) => Threshold::Quantile(q),
                (None, None) => GraphParams::default().threshold,
            },
            ..GraphParams::default()
        }
    }

    fn db(&self) -> Result<&Path, Failure> {
        self.db.as_deref().ok_or_else(|| {
            Failure("--db DIR is required (the folder with the .asf and .amc files)".into())
        })
    }

    fn load(&self) -> Result<Database, Failure> {
        self.load_from(self.db()?)
    }

    fn load_from(&self, dir: &Path) -> Result<Database, Failure> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(Failure(format!("--fps must be positive, got {}", self.fps)));
        }
        Ok(Database::load_dir(dir, self.skeleton.as_deref(), self.fps)?)
    }
}

/// A failure to report as one `FILE:LINE: cause` (or `FILE: cause`) line.
struct Failure(String);

impl From<ReadError> for Failure {
    fn from(e: ReadError) -> Self {
        Failure(e.to_string())
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect {
            file,
            skeleton,
            fps,
            json,
        } => inspect(&file, skeleton.as_deref(), fps, json),
        Command::Fk {
            skeleton,
            motion,
            frame,
            json,
        } => fk(&skeleton, &motion, frame, json),
        Command::GenerateSample { dir, seed } => generate(&dir, seed),
        Command::Build { graph, out, json } => build(&graph, out.as_deref(), json),
        Command::Heatmap { graph, out, size } => heatmap(&graph, &out, size),
        Command::Synth { graph, synth: opts } => synth(&graph, &opts),
    };
    match result {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(Failure(message)) => {
            eprintln!("{}", message.replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}

fn is_asf(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("asf"))
}

fn skeleton_summary(path: &Path, s: &Skeleton, json: bool) -> String {
    let dof = s.bone_dof_count();
    if json {
        serde_json::json!({
            "kind": "skeleton",
            "file": path.display().to_string(),
            "name": s.name,
            "version": s.version,
            "bones": s.bones.len(),
            "joints": s.joint_count(),
            "dof": dof,
            "root_channels": s.root.order.len(),
            "channels": s.channel_count(),
            "units": {"mass": s.units.mass, "length": s.units.length,
                      "angle": format!("{:?}", s.units.angle).to_lowercase()},
            "metres_per_unit": s.scale,
        })
        .to_string()
            + "\n"
    } else {
        let mut out = String::new();
        let _ = writeln!(out, "skeleton {} ({})", path.display(), s.name);
        let _ = writeln!(
            out,
            "  bones {}  dof {} (+{} root channels = {} per frame)",
            s.bones.len(),
            dof,
            s.root.order.len(),
            s.channel_count()
        );
        let _ = writeln!(
            out,
            "  units length {} ({:.6} m per unit), angle {:?}",
            s.units.length, s.scale, s.units.angle
        );
        out
    }
}

fn inspect(file: &Path, skeleton: Option<&Path>, fps: f64, json: bool) -> Result<String, Failure> {
    if is_asf(file) {
        let s = read_asf(file)?;
        return Ok(skeleton_summary(file, &s, json));
    }
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Failure(format!("--fps must be positive, got {fps}")));
    }
    let skeleton_path = match skeleton {
        Some(p) => p.to_path_buf(),
        None => find_skeleton_for(file)?,
    };
    let s = read_asf(&skeleton_path)?;
    let clip = read_amc(file, &s, fps)?;
    let bones = 1 + s.bones.iter().filter(|b| !b.dof.is_empty()).count();
    Ok(if json {
        serde_json::json!({
            "kind": "clip",
            "file": file.display().to_string(),
            "skeleton": skeleton_path.display().to_string(),
            "frames": clip.frame_count(),
            "first_frame": clip.first_frame,
            "fps": clip.fps,
            "seconds": clip.duration_s(),
            "bones": bones,
            "channels": clip.channels_per_frame(),
            "angle": format!("{:?}", clip.angle_unit).to_lowercase(),
        })
        .to_string()
            + "\n"
    } else {
        format!(
            "clip {} (skeleton {})\n  frames {} ({} to {})  {:.3} s at {} fps\n  bones with channels {} (root included), {} channels per frame\n",
            file.display(),
            skeleton_path.display(),
            clip.frame_count(),
            clip.first_frame,
            clip.first_frame + clip.frame_count() as i64 - 1,
            clip.duration_s(),
            clip.fps,
            bones,
            clip.channels_per_frame()
        )
    })
}

fn fk(skeleton: &Path, motion: &Path, frame: usize, json: bool) -> Result<String, Failure> {
    let s = read_asf(skeleton)?;
    let clip = read_amc(motion, &s, DEFAULT_FPS)?;
    if frame >= clip.frame_count() {
        return Err(Failure(format!(
            "{}: frame {frame} is out of range: the clip has {} frames (0 to {})",
            motion.display(),
            clip.frame_count(),
            clip.frame_count() - 1
        )));
    }
    let pose = clip.pose(&s, frame);
    let mut out = JointTransforms::default();
    forward_kinematics(&s, &pose, &mut out);
    let mut text = String::new();
    if json {
        text.push_str("{\"joints\": {");
        for j in 0..s.joint_count() {
            let p = out.positions[j];
            let sep = if j == 0 { "" } else { ", " };
            let _ = write!(
                text,
                "{sep}\"{}\": [{}, {}, {}]",
                s.joint_name(j),
                p.x,
                p.y,
                p.z
            );
        }
        text.push_str("}}\n");
    } else {
        for j in 0..s.joint_count() {
            let p = out.positions[j];
            let _ = writeln!(
                text,
                "{:<10} {:>10.5} {:>10.5} {:>10.5}",
                s.joint_name(j),
                p.x,
                p.y,
                p.z
            );
        }
    }
    Ok(text)
}

fn generate(dir: &Path, seed: u64) -> Result<String, Failure> {
    let files = bevy_motion_graph::sample::write_sample(dir, seed)
        .map_err(|e| Failure(format!("{}: cannot write the sample: {e}", dir.display())))?;
    let mut text = String::new();
    for f in files {
        let _ = writeln!(text, "wrote {}", f.display());
    }
    Ok(text)
}

/// A progress bar on stderr, or nothing when stderr is not a terminal.
fn progress_bar(message: &'static str) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(message);
    bar
}

fn build_with_bar(args: &GraphArgs) -> Result<(Database, MotionGraph, f64), Failure> {
    let t = Instant::now();
    let db = args.load()?;
    let parse = t.elapsed().as_secs_f64();
    let bar = progress_bar("building");
    let graph = build_graph_with_progress(&db, &args.params(), &mut |p| {
        bar.set_position((p * 1000.0) as u64)
    })
    .map_err(|e| {
        Failure(format!(
            "{}: {e}",
            args.db()
                .map(|d| d.display().to_string())
                .unwrap_or_default()
        ))
    })?;
    bar.finish_and_clear();
    Ok((db, graph, parse))
}

fn build(args: &GraphArgs, out: Option<&Path>, json: bool) -> Result<String, Failure> {
    let (_, mut graph, parse) = build_with_bar(args)?;
    let dir = args.db()?;
    graph.source = Some(std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf()));
    if let Some(out) = out {
        graph
            .save(out)
            .map_err(|e| Failure(format!("{}: {e}", out.display())))?;
    }
    let r = &graph.report;
    let s = &r.seconds;
    let value = serde_json::json!({
        "clips": r.clips,
        "frames": r.frames,
        "nodes": graph.nodes.len(),
        "edges": graph.edges.len(),
        "transitions": graph.transition_count(),
        "nodes_in_scc": r.nodes_in_scc,
        "nodes_removed": r.nodes_removed,
        "edges_removed": r.edges_removed,
        "nodes_before_scc": r.nodes_before_scc,
        "frames_kept": r.frames_kept,
        "pairs_compared": r.pairs_compared,
        "local_minima": r.local_minima,
        "candidates": r.candidates,
        "pruned_close": r.pruned_close,
        "threshold": r.threshold,
        "seconds": {
            "parse": parse,
            "fk": s.fk,
            "distance": s.distance,
            "graph": s.graph,
            "prune": s.prune,
            "total": parse + s.total,
        },
    });
    if json {
        return Ok(value.to_string() + "\n");
    }
    Ok(format!(
        "{} clips, {} frames -> {} nodes, {} edges ({} transitions); pruned {} nodes outside the largest SCC\nthreshold {:.6}, {} local minima, {} candidates, {} dropped as too close\nseconds: parse {:.3}, fk {:.3}, distance {:.3}, graph {:.3}, prune {:.3}, total {:.3}\n",
        r.clips,
        r.frames,
        graph.nodes.len(),
        graph.edges.len(),
        graph.transition_count(),
        r.nodes_removed,
        r.threshold,
        r.local_minima,
        r.candidates,
        r.pruned_close,
        parse,
        s.fk,
        s.distance,
        s.graph,
        s.prune,
        parse + s.total
    ))
}

fn heatmap(args: &GraphArgs, out: &Path, size: usize) -> Result<String, Failure> {
    let (db, graph, _) = build_with_bar(args)?;
    let (w, h) = write_heatmap(
        &db,
        &args.params(),
        Some(&graph),
        out,
        &HeatmapOptions { size },
    )
    .map_err(|e| Failure(format!("{}: cannot write: {e}", out.display())))?;
    Ok(format!(
        "wrote {} ({w}x{h}, {} transitions marked)\n",
        out.display(),
        graph.transition_count()
    ))
}

fn synth(args: &GraphArgs, opts: &SynthArgs) -> Result<String, Failure> {
    use bevy_motion_graph::synthesis::{
        BlendCurve, PoseTable, SynthesisOptions, poses_to_clip, synthesize,
    };
    let seconds = opts.seconds;
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(Failure(format!(
            "--seconds must be positive, got {seconds}"
        )));
    }
    if opts.blend == Some(0) {
        return Err(Failure("--blend must be at least 1 frame".into()));
    }
    let path = match &opts.path {
        Some(file) => Some(read_path(file)?),
        None => None,
    };
    let t = Instant::now();
    let (db, graph, dir) = match &opts.graph_file {
        Some(file) => {
            let g =
                MotionGraph::load(file).map_err(|e| Failure(format!("{}: {e}", file.display())))?;
            let dir = match (&args.db, &g.source) {
                (Some(d), _) => d.clone(),
                (None, Some(s)) => s.clone(),
                (None, None) => {
                    return Err(Failure(format!(
                        "{}: the graph does not record its database folder; pass --db DIR",
                        file.display()
                    )));
                }
            };
            let db = args.load_from(&dir)?;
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
    let fps = db.clips[0].fps;
    let options = SynthesisOptions {
        frames: (seconds * fps).round().max(1.0) as usize,
        seed: opts.seed,
        curve: match opts.curve {
            CurveArg::Sine => BlendCurve::Sine,
            CurveArg::Cubic => BlendCurve::KovarCubic,
        },
        blend: opts.blend,
        path,
        cleanup: !opts.no_cleanup,
        ..Default::default()
    };
    let motion = synthesize(&db, &graph, &table, &options);
    let name = opts
        .out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut clip = poses_to_clip(&db.skeleton, &motion.poses, fps, &name);
    clip.comments.push(format!(
        " synthesized by bevy_motion_graph from {}",
        dir.display()
    ));
    let out = &opts.out;
    let text = bevy_motion_graph::formats::write_amc_with(&clip, &db.skeleton, Some(6))
        .map_err(|e| Failure(format!("{}: {e}", out.display())))?;
    std::fs::write(out, text)
        .map_err(|e| Failure(format!("{}: cannot write: {e}", out.display())))?;
    if let Some(log) = &opts.log {
        let json = serde_json::to_string_pretty(&motion.transitions).unwrap_or_default();
        std::fs::write(log, json)
            .map_err(|e| Failure(format!("{}: cannot write: {e}", log.display())))?;
    }
    Ok(format!(
        "wrote {} ({} frames, {:.1} s, {} transitions) in {:.3} s (graph ready in {:.3} s)\n",
        out.display(),
        motion.poses.len(),
        motion.poses.len() as f64 / fps,
        motion.transitions.len(),
        t.elapsed().as_secs_f64(),
        prepared
    ))
}

/// Reads a ground path: a JSON array of `[x, z]` points in metres (or of `{"x":…, "z":…}`).
fn read_path(file: &Path) -> Result<bevy_motion_graph::synthesis::GroundPath, Failure> {
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum Point {
        Pair([f64; 2]),
        Named { x: f64, z: f64 },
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
    let points: Vec<[f64; 2]> = points
        .into_iter()
        .map(|p| match p {
            Point::Pair(p) => p,
            Point::Named { x, z } => [x, z],
        })
        .collect();
    bevy_motion_graph::synthesis::GroundPath::new(&points)
        .map_err(|e| Failure(format!("{}: {e}", file.display())))
}
