//! `mograph`: offline work on Acclaim motion databases (inspect, forward kinematics, sample data).

mod build;
mod convert;
mod gltf_args;
mod inspect;
mod onto;
mod synth;
mod write;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::DEFAULT_FPS;
use bevy_motion_graph::formats::ReadError;
use bevy_motion_graph::graph::{GraphMode, GraphParams, Metric, Threshold};
use clap::{Parser, Subcommand};
use gltf_args::GltfArgs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
    /// Summarise a skeleton (.asf), a clip (.amc, .bvh) or a character's glTF file (.glb,
    /// .gltf: joints kept and dropped, clips, root motion).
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
        #[command(flatten)]
        gltf: GltfArgs,
    },
    /// World joint positions (metres, Y up) of one frame.
    Fk {
        /// The skeleton (.asf) of an .amc motion; found by the CMU naming rule (or as the only
        /// .asf in the folder) when left out. Not used for .bvh.
        #[arg(long)]
        skeleton: Option<PathBuf>,
        /// The clip (.amc or .bvh).
        #[arg(long)]
        motion: PathBuf,
        /// Metres per file unit of a .bvh (guessed from the standing height when left out).
        #[arg(long)]
        scale: Option<f64>,
        /// Frame index, from 0 (the first frame in the file).
        #[arg(long)]
        frame: usize,
        /// Print `{"joints": {"root": [x, y, z], ...}}`.
        #[arg(long)]
        json: bool,
    },
    /// Convert a clip between formats with the same world joint positions: Acclaim .amc to .bvh
    /// (lengths in centimetres), .bvh to .amc (the .asf is written beside it), either to .glb
    /// (glTF: skeleton, skinned mannequin, animation); or onto another skeleton (--onto).
    Convert {
        /// The skeleton (.asf) of an .amc motion; found by the CMU naming rule when left out.
        #[arg(long)]
        skeleton: Option<PathBuf>,
        /// The clip to convert.
        #[arg(long)]
        motion: PathBuf,
        /// Metres per unit of a .bvh motion (default: guessed from the standing height).
        #[arg(long)]
        scale: Option<f64>,
        /// The file to write; its extension names the format.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        onto: OntoArgs,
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
        // Boxed: the largest variant by far (clippy's `large_enum_variant`).
        #[command(flatten)]
        synth: Box<SynthArgs>,
    },
    /// Write the synthetic sample database (sample.asf and sample_*.amc) into DIR.
    GenerateSample {
        /// Output folder.
        #[arg(default_value = "assets/mocap/sample")]
        dir: PathBuf,
        /// Random seed.
        #[arg(long, default_value_t = bevy_motion_graph::sample::SAMPLE_SEED)]
        seed: u64,
        /// Write this many minutes of motion (the clip scripts repeated with fresh variation)
        /// instead of the sample's ten clips: a test database of any size.
        #[arg(long)]
        minutes: Option<f64>,
        /// Frames per second of the generated clips (with --minutes; read them back with
        /// `build --db DIR --fps F`).
        #[arg(long, default_value_t = DEFAULT_FPS, requires = "minutes")]
        fps: f64,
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
    /// Keep this ground speed (m/s) all along, through the graph (0 stands still); with
    /// --path, the pace along it
    #[arg(long)]
    speed: Option<f64>,
    /// Follow this ground path: a JSON array of [x, z] points in metres, or [x, z, speed]
    /// with a speed (m/s) per point; stops at its end.
    #[arg(long)]
    path: Option<PathBuf>,
    /// Steer by a player's stick over time: a JSON array of {"t": s, "heading": radians about
    /// +Y (0 = +Z) or null, "speed": m/s or null}, each held until the next; prints how fast
    /// the motion answered it.
    #[arg(long, conflicts_with = "path")]
    stick: Option<PathBuf>,
    /// With --stick: the graph's transitions alone, no motion-matching jumps.
    #[arg(long, requires = "stick")]
    no_matching: bool,
    /// How the graph's transitions play: a SLERP blend over the window, or inertialization.
    #[arg(long, value_enum, default_value = "blend")]
    transitions: TransitionsArg,
    /// Inertialization half-life in seconds (matching jumps, --transitions inertialize).
    #[arg(long, default_value_t = 0.1)]
    inertia_halflife: f64,
    /// Blend length in frames (default: the graph's window).
    #[arg(long)]
    blend: Option<usize>,
    /// Blend curve: an ease-in/ease-out sine, or Kovar's cubic.
    #[arg(long, value_enum, default_value = "sine")]
    curve: CurveArg,
    /// Skip the foot-skate cleanup.
    #[arg(long)]
    no_cleanup: bool,
    /// The file to write; its extension names the format: .amc (for the database's skeleton),
    /// .bvh, or .glb (glTF 2.0: skeleton, skinned mannequin, one key per frame).
    #[arg(long)]
    out: PathBuf,
    /// Also write the transitions taken as JSON.
    #[arg(long)]
    log: Option<PathBuf>,
    #[command(flatten)]
    onto: OntoArgs,
}

/// Retargeting the written motion onto another skeleton.
#[derive(clap::Args)]
struct OntoArgs {
    /// Write the motion for this skeleton instead (.asf or .bvh: its bone names, proportions,
    /// rest pose and units), bones paired by body part, feet planted on its legs.
    #[arg(long)]
    onto: Option<PathBuf>,
    /// Metres per unit of a .bvh --onto skeleton (default: guessed from its standing height).
    #[arg(long, requires = "onto")]
    onto_scale: Option<f64>,
    /// Pair a source bone with an --onto bone by name, SOURCE=TARGET, over the pairs found by
    /// body part (`=TARGET` leaves that bone at rest); repeatable.
    #[arg(long = "map", requires = "onto")]
    map: Vec<String>,
}

/// `--transitions`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum TransitionsArg {
    /// SLERP blending over the transition's window.
    Blend,
    /// Jump at the window's middle; the difference decays (inertialization).
    Inertialize,
}

#[derive(clap::Args)]
struct GraphArgs {
    /// Folder with one .asf and the .amc clips, or a .bvh folder (for `synth --graph`, the
    /// folder the graph was built from by default). Given several times, or naming a folder of
    /// several .asf files (SUBJECT.asf with SUBJECT_NN.amc), the clips of every subject play
    /// on one skeleton: --skeleton, else the first folder's.
    #[arg(long)]
    db: Vec<PathBuf>,
    /// The skeleton (default: the only .asf in --db).
    #[arg(long)]
    skeleton: Option<PathBuf>,
    /// Frames per second of the clips (.amc files do not say; .bvh files do, and ignore this).
    #[arg(long, default_value_t = DEFAULT_FPS)]
    fps: f64,
    /// Metres per unit of a folder of .bvh files (default: guessed from the standing height).
    #[arg(long)]
    scale: Option<f64>,
    /// Node shape: transition points at local minima (Kovar), or fixed segments.
    #[arg(long, value_enum, default_value = "transitions")]
    mode: ModeArg,
    /// Segment length in frames of the database's rate (segments mode; default 0.5 s: 60
    /// frames at 120 fps).
    #[arg(long)]
    segment: Option<usize>,
    /// Window (and blend) length in frames of the database's rate (default 0.23 s: 28 frames
    /// at 120 fps; at least 10 when scaled, so 10 at 30 fps).
    #[arg(long)]
    window: Option<usize>,
    /// Absolute distance threshold (m² for point-cloud, radians for joint-angle).
    #[arg(long, conflicts_with = "threshold_quantile")]
    threshold: Option<f64>,
    /// Threshold as a quantile of all compared distances (default 0.02).
    #[arg(long)]
    threshold_quantile: Option<f64>,
    /// The most a bridge between otherwise separate parts of the graph may cost, as a multiple
    /// of the threshold (default 16; 0 for no bridges, Kovar's plain threshold graph).
    #[arg(long)]
    bridge_cap: Option<f64>,
    /// One threshold for every pair of windows (Kovar's), instead of one relative to how
    /// fast each pair's poses change.
    #[arg(long)]
    plain_threshold: bool,
    /// Search the distance matrix at this frame rate, then refine each transition at full rate
    /// (coarse-to-fine), whatever the database's size. By default databases over 30,000 frames
    /// are searched at 30 fps (a 120 fps one on every 4th frame, a 30 fps one on every frame).
    #[arg(long, conflicts_with = "full_rate")]
    coarse_fps: Option<f64>,
    /// Search the distance matrix on every frame (the exhaustive, slower search).
    #[arg(long)]
    full_rate: bool,
    /// The most local minima one row of the distance matrix keeps, its cheapest (default 32;
    /// 0 keeps all).
    #[arg(long)]
    minima_per_row: Option<usize>,
    /// The most frames the coarse search streams: above it the search step grows so no more are
    /// searched (default 200,000; 0 for no bound). A 30 fps database of 500,000 frames is
    /// searched at 10 fps.
    #[arg(long)]
    search_frames: Option<usize>,
    /// Pose distance.
    #[arg(long, value_enum, default_value = "point-cloud")]
    metric: MetricArg,
    /// Threads for the distance matrix (default: every core; the graph is the same for any
    /// count, 1 is the single-threaded reference).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    threads: Option<u16>,
    /// The most memory (MiB) the distance stream's buffers take over all threads (default
    /// 128; the graph is the same for any value, fewer threads run below ~6 MiB each).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_048_576))]
    stream_memory: Option<u32>,
    #[command(flatten)]
    gltf: GltfArgs,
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
    /// The graph parameters for `db`: the defaults are durations (scaled from 120 fps, the
    /// window fitted to a small clip set's shortest clip), frame counts given on the command
    /// line are the database's frames.
    fn params(&self, db: &Database) -> GraphParams {
        let defaults = GraphParams::default().for_database(db);
        GraphParams {
            mode: match self.mode {
                ModeArg::Segments => GraphMode::Segments,
                ModeArg::Transitions => GraphMode::Transitions,
            },
            metric: match self.metric {
                MetricArg::PointCloud => Metric::PointCloud,
                MetricArg::JointAngle => Metric::JointAngle,
            },
            window: self.window.unwrap_or(defaults.window),
            segment: self.segment.unwrap_or(defaults.segment),
            threshold: match (self.threshold, self.threshold_quantile) {
                (Some(t), _) => Threshold::Absolute(t),
                (None, Some(q)) => Threshold::Quantile(q),
                (None, None) => defaults.threshold,
            },
            bridge_cap: match self.bridge_cap {
                Some(c) if c <= 1.0 => None,
                Some(c) => Some(c),
                None => defaults.bridge_cap,
            },
            pace_threshold: !self.plain_threshold,
            coarse_rate: if self.full_rate {
                None
            } else {
                self.coarse_fps.or(defaults.coarse_rate)
            },
            coarse_above: if self.coarse_fps.is_some() {
                0
            } else {
                defaults.coarse_above
            },
            minima_per_row: match self.minima_per_row {
                Some(0) => None,
                Some(n) => Some(n),
                None => defaults.minima_per_row,
            },
            search_frames: match self.search_frames {
                Some(0) => None,
                Some(n) => Some(n),
                None => defaults.search_frames,
            },
            ..defaults
        }
    }

    /// The first `--db` folder.
    fn db(&self) -> Result<&Path, Failure> {
        self.db.first().map(PathBuf::as_path).ok_or_else(|| {
            Failure("--db DIR is required (the folder with the .asf and .amc files)".into())
        })
    }

    fn load(&self) -> Result<Database, Failure> {
        if let Some(files) = bevy_motion_graph::database::gltf_sources(&self.db) {
            return self.load_gltf(&files);
        }
        if self.db.len() < 2 {
            return self.load_from(self.db()?);
        }
        check_fps(self.fps)?;
        for dir in &self.db {
            if !dir.is_dir() {
                return Err(Failure(format!("{}: no such folder", dir.display())));
            }
        }
        if self.scale.is_some() {
            return Err(Failure(
                "--scale is for one folder of .bvh files; several --db folders are Acclaim subjects"
                    .into(),
            ));
        }
        Ok(Database::load_subjects(
            &self.db,
            self.skeleton.as_deref(),
            self.fps,
        )?)
    }

    /// The database of glTF `files` (what `gltf_sources` found).
    fn load_gltf(&self, files: &[PathBuf]) -> Result<Database, Failure> {
        if self.skeleton.is_some() || self.scale.is_some() {
            return Err(Failure(format!(
                "{}: a glTF file states its own skeleton and units (no --skeleton, --scale)",
                files[0].display()
            )));
        }
        Ok(Database::load_gltf(files, &self.gltf.options())?)
    }

    fn load_from(&self, dir: &Path) -> Result<Database, Failure> {
        check_fps(self.fps)?;
        if let Some(files) = bevy_motion_graph::database::gltf_sources(&[dir.to_path_buf()]) {
            return self.load_gltf(&files);
        }
        if !dir.is_dir() {
            return Err(Failure(format!(
                "{}: {}; --db names the folder of .asf and .amc (or .bvh) files",
                dir.display(),
                if dir.exists() {
                    "not a folder"
                } else {
                    "no such folder"
                }
            )));
        }
        if let Some(scale) = checked_scale(self.scale)? {
            if self.skeleton.is_some() {
                return Err(Failure(
                    "--scale is for folders of .bvh files; an .asf states its own units".into(),
                ));
            }
            return Ok(Database::load_bvh_dir(dir, Some(scale))?);
        }
        Ok(Database::load_dir(dir, self.skeleton.as_deref(), self.fps)?)
    }
}

/// `--scale` as given: a positive number of metres per BVH unit, or left out.
fn checked_scale(scale: Option<f64>) -> Result<Option<f64>, Failure> {
    match scale {
        Some(s) if !(s.is_finite() && s > 0.0) => Err(Failure(format!(
            "--scale must be positive, got {}",
            shown(s)
        ))),
        _ => Ok(scale),
    }
}

/// An `.amc` motion and its skeleton (`--skeleton`, else found by the CMU naming rule), at the
/// default rate; `--scale` is refused, an `.asf` stating its own units.
fn read_acclaim_motion(
    skeleton: Option<&Path>,
    motion: &Path,
    scale: Option<f64>,
) -> Result<
    (
        bevy_motion_graph::formats::Asf,
        bevy_motion_graph::formats::Amc,
    ),
    Failure,
> {
    if scale.is_some() {
        return Err(Failure(
            "--scale is for .bvh motions; an .asf states its own units".into(),
        ));
    }
    let skeleton = match skeleton {
        Some(p) => p.to_path_buf(),
        None => bevy_motion_graph::formats::find_skeleton_for(motion)?,
    };
    let s = bevy_motion_graph::formats::read_asf(&skeleton)?;
    let clip = bevy_motion_graph::formats::read_amc(motion, &s, DEFAULT_FPS)?;
    Ok((s, clip))
}

/// A failure to report as one `FILE:LINE: cause` (or `FILE: cause`) line.
struct Failure(String);

impl From<ReadError> for Failure {
    fn from(e: ReadError) -> Self {
        match e {
            // The one failure the command line can fix itself: say how.
            ReadError::NoSkeleton { .. } => Failure(format!("{e}; name one with --skeleton")),
            _ => Failure(e.to_string()),
        }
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
            gltf,
        } => inspect::inspect(&file, skeleton.as_deref(), fps, json, &gltf.options()),
        Command::Fk {
            skeleton,
            motion,
            scale,
            frame,
            json,
        } => inspect::fk(skeleton.as_deref(), &motion, scale, frame, json),
        Command::Convert {
            skeleton,
            motion,
            scale,
            out,
            onto,
        } => convert::convert(skeleton.as_deref(), &motion, scale, &out, &onto),
        Command::GenerateSample {
            dir,
            seed,
            minutes,
            fps,
        } => match minutes {
            None => inspect::generate(&dir, seed),
            Some(m) => inspect::generate_minutes(&dir, m, fps, seed),
        },
        Command::Build { graph, out, json } => build::build(&graph, out.as_deref(), json),
        Command::Heatmap { graph, out, size } => build::heatmap(&graph, &out, size),
        Command::Synth { graph, synth: opts } => synth::synth(&graph, &opts),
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

/// The highest `--fps` taken: capture runs at 30 to 480 fps; beyond this a clip's frame times
/// and the frame counts computed from them stop meaning anything.
pub(crate) const MAX_FPS: f64 = 1000.0;

/// The lowest `--fps` taken: below one frame a second a clip is a slide show, and a tiny rate
/// (`1e-300`) turns every duration into zero frames.
pub(crate) const MIN_FPS: f64 = 1.0;

/// `--fps` is a rate from [`MIN_FPS`] to [`MAX_FPS`].
pub(crate) fn check_fps(fps: f64) -> Result<(), Failure> {
    if !(fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&fps)) {
        return Err(Failure(format!(
            "--fps must be a frame rate in [{MIN_FPS}, {MAX_FPS}], got {}",
            shown(fps)
        )));
    }
    Ok(())
}

/// A number as an error message shows it: as written where that is short, in exponent form
/// where it is not (`1e300`, not its 301 digits; `1e-300`, not 300 zeros).
pub(crate) fn shown(x: f64) -> String {
    let plain = x.to_string();
    if plain.len() <= 16 {
        plain
    } else {
        format!("{x:e}")
    }
}

/// A JSON value as one output line, with unknown fields left out rather than `null` (serde
/// writes `None`, and any non-finite number, as `null`).
pub(crate) fn json_line(mut value: serde_json::Value) -> String {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                map.retain(|_, x| !x.is_null());
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut value);
    value.to_string() + "\n"
}
