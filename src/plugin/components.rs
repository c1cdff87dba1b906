//! The runtime's public components and messages: what a game spawns and reads.

use super::error::BuildError;
use crate::formats::gltf::GltfOptions;
use crate::graph::GraphParams;
use crate::synthesis::TakenEdge;
use bevy::prelude::*;

/// A motion database to load and build a graph from: a folder of one `.asf` and its `.amc`
/// clips, or of `.bvh` files (an asset path), under a name characters refer to; more folders
/// (`more_folders`, [`MotionDatabase::and_folder`]) and folders holding several skeletons make
/// one database of several subjects, assembled as `mograph build --db A --db B` assembles it
/// ([`crate::database::Database::load_subjects`]: the first folder's skeleton plays every clip,
/// clips in folder order, then by name; clips of other skeletons of the same rig carried onto
/// it: [`crate::database::carry_clip`]), so a graph that command wrote is used as it is
/// ([`MotionDatabase::prebuilt`]). Spawn it
/// as an entity; its [`GraphStatus`] tells how loading and building go. Changing it rebuilds
/// the graph.
#[derive(Component, Reflect, Debug, Clone)]
#[reflect(Component)]
#[require(GraphStatus)]
pub struct MotionDatabase {
    /// The name characters use ([`MotionCharacter::database`]).
    pub name: String,
    /// Asset folder with the skeleton and clips (e.g. `"mocap/sample"`; `.asf`/`.amc`, `.bvh`,
    /// or `.glb`/`.gltf` files), or one glTF file (`"characters/hero.glb"`,
    /// [`MotionDatabase::gltf`]).
    pub folder: String,
    /// Further asset folders whose clips join the same database (other subjects).
    pub more_folders: Vec<String>,
    /// The files of `folder` (names within it) to load instead of listing it; empty: list it.
    /// The web's asset reader cannot list a folder: name its files there
    /// ([`MotionDatabase::with_files`]).
    pub files: Vec<String>,
    /// Graph parameters.
    #[reflect(ignore)]
    pub params: GraphParams,
    /// A prebuilt graph (`.mgraph` asset path) to use instead of building, when it matches the
    /// clips and the parameters; otherwise the graph is built.
    pub prebuilt: Option<String>,
    /// How its glTF files are read (helper joints kept or not, the root joint, clips left in
    /// place; [`MotionDatabase::with_gltf_options`]). A file already loaded keeps the options
    /// it was loaded with.
    #[reflect(ignore)]
    pub gltf: GltfOptions,
}

impl MotionDatabase {
    /// A database with default graph parameters.
    pub fn new(name: impl Into<String>, folder: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            folder: folder.into(),
            more_folders: Vec::new(),
            files: Vec::new(),
            params: GraphParams::default(),
            prebuilt: None,
            gltf: GltfOptions::default(),
        }
    }

    /// The same database with its glTF files read with `options` (e.g. `keep_all_joints` for a
    /// rig whose body bones have names a helper would have).
    pub fn with_gltf_options(mut self, options: GltfOptions) -> Self {
        self.gltf = options;
        self
    }

    /// A database of a game character's own clips: the skin and animations of one `.glb` or
    /// `.gltf` asset (a rig's helper bones dropped, clips made in place given the travel of
    /// their feet; [`crate::formats::gltf::read_gltf`]). Characters can wear the same file's
    /// scene through [`super::CharacterRig`].
    pub fn gltf(name: impl Into<String>, file: impl Into<String>) -> Self {
        Self::new(name, file)
    }

    /// The same database with `folder`'s files named rather than listed: `files` are names
    /// within it (`["sample.asf", "sample_walk_01.amc"]`). Needed on the web, where Bevy's asset
    /// reader fetches files over HTTP and cannot list a folder; elsewhere it loads just these.
    pub fn with_files<S: Into<String>>(mut self, files: impl IntoIterator<Item = S>) -> Self {
        self.files = files.into_iter().map(Into::into).collect();
        self
    }

    /// The same database with the clips of `folder` too.
    pub fn and_folder(mut self, folder: impl Into<String>) -> Self {
        self.more_folders.push(folder.into());
        self
    }

    /// Every folder of the database, the first one first.
    pub(crate) fn folders(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.folder.as_str()).chain(self.more_folders.iter().map(String::as_str))
    }
}

/// Where a [`MotionDatabase`] stands.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub enum GraphStatus {
    /// Loading the folder's files.
    #[default]
    Loading,
    /// Building the graph; `progress` runs from 0 to 1.
    Building {
        /// Fraction done.
        progress: f32,
    },
    /// The graph is in [`MotionGraphs`](super::MotionGraphs).
    Ready {
        /// Nodes in the graph.
        nodes: usize,
        /// Edges in the graph.
        edges: usize,
        /// Transitions among the edges.
        transitions: usize,
        /// Seconds the build took (0 for a prebuilt graph).
        build_seconds: f64,
    },
    /// Nothing could be built, and why.
    Failed(BuildError),
}

/// Written when a database's graph is ready (again, after a rebuild).
#[derive(Message, Debug, Clone)]
pub struct GraphReady {
    /// The database entity.
    pub database: Entity,
    /// The database's name.
    pub name: String,
    /// Its generation ([`super::ReadyGraph::generation`]).
    pub generation: u64,
}

/// Written when a database's graph could not be built.
#[derive(Message, Debug, Clone)]
pub struct GraphFailed {
    /// The database entity.
    pub database: Entity,
    /// Why.
    pub error: BuildError,
}

/// Written for every transition a character takes (when its blend starts).
#[derive(Message, Debug, Clone, Copy)]
pub struct TransitionTaken {
    /// The character entity.
    pub character: Entity,
    /// The edge, nodes and frames.
    pub edge: TakenEdge,
}

/// Written when a character reaches its [`SteerTarget`] or the end of its [`FollowPath`] (the
/// component is then removed and it walks at random again).
#[derive(Message, Debug, Clone, Copy)]
pub struct CharacterArrived {
    /// The character entity.
    pub character: Entity,
}

/// A character driven through a graph. Spawn it with a `Transform` (where it starts, facing its
/// +Z); the plugin then spawns one child entity per joint, named after the ASF bones (the root
/// joint is `root`), or binds to descendants that already carry those names.
#[derive(Component, Reflect, Debug, Clone)]
#[reflect(Component)]
#[require(Transform)]
pub struct MotionCharacter {
    /// The [`MotionDatabase::name`] of the database whose graph it plays.
    pub database: String,
    /// Random seed (OS entropy when `None`: every run differs).
    pub seed: Option<u64>,
    /// Playback rate (1 = as captured; 2 plays the capture twice as fast, feet and all). Not a
    /// ground speed: for "walk at 1.5 m/s" use [`DesiredSpeed`], which picks slower or faster
    /// motion from the graph instead. (Formerly `speed`, which read as a ground speed.)
    pub playback_rate: f32,
}

impl MotionCharacter {
    /// A character playing the graph of database `database`, unseeded, at normal speed.
    pub fn new(database: impl Into<String>) -> Self {
        Self {
            database: database.into(),
            seed: None,
            playback_rate: 1.0,
        }
    }

    /// With a seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }

    /// With a playback rate ([`Self::playback_rate`]; a ground speed is [`DesiredSpeed`]).
    pub fn with_playback_rate(mut self, rate: f32) -> Self {
        self.playback_rate = rate;
        self
    }

    /// [`Self::with_playback_rate`] under its old name, which read as a ground speed.
    #[deprecated(
        note = "a playback rate: use `with_playback_rate`; for a ground speed, `DesiredSpeed`"
    )]
    pub fn with_speed(self, speed: f32) -> Self {
        self.with_playback_rate(speed)
    }
}

/// Walk toward this ground point (y ignored), re-planned at every node; removed on arrival.
///
/// Which control decides when several are on one character: [`MovementInput`], then
/// [`FollowPath`], then [`SteerTarget`], then [`SteerHeading`]; with none, the walk is random.
/// [`DesiredSpeed`] combines with the last three.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Component)]
pub struct SteerTarget(pub Vec3);

/// Walk along this heading (radians about +Y, 0 = +Z), re-planned at every node.
///
/// Which control decides when several are on one character: [`MovementInput`], then
/// [`FollowPath`], then [`SteerTarget`], then [`SteerHeading`]; with none, the walk is random.
/// [`DesiredSpeed`] combines with the last three.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Component)]
pub struct SteerHeading(pub f32);

/// Follow this ground path (y ignored; at least two distinct points); removed at its end.
///
/// Which control decides when several are on one character: [`MovementInput`], then
/// [`FollowPath`], then [`SteerTarget`], then [`SteerHeading`]; with none, the walk is random.
/// [`DesiredSpeed`] combines with the last three.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
pub struct FollowPath(pub Vec<Vec3>);

/// A player's stick: travel along `direction` (in the world; y and length ignored) at
/// `speed` m/s; a zero (or non-finite) speed or direction stands. Answered within about a
/// second (a turn in 0.70 s at the median on CMU 16): besides the graph's own transitions
/// toward it, motion matching searches every frame the graph keeps every 0.1 s
/// (and as soon as the input changes much) for the one whose pose and next second fit best,
/// and jumps there when the graph would answer later, the jump hidden by inertialization
/// ([`crate::synthesis::matching`]). While present it decides, over [`SteerHeading`],
/// [`SteerTarget`], [`FollowPath`] and [`DesiredSpeed`].
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Default)]
#[reflect(Component)]
pub struct MovementInput {
    /// Where to go, in the world (only its direction on the ground counts).
    pub direction: Vec3,
    /// Ground pace, m/s.
    pub speed: f32,
}

impl MovementInput {
    /// Travel along `direction` at `speed` m/s.
    pub fn new(direction: Vec3, speed: f32) -> Self {
        Self { direction, speed }
    }
}

/// Keep this ground speed (m/s) through the graph, with any steering (0 stands still where the
/// data has standing): the character changes pace by taking other motion (walk, jog, run),
/// never by playing faster. Remove it to leave the pace to chance again.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Component)]
pub struct DesiredSpeed(pub f32);

/// A one-off request: play this kind of motion as soon as the graph allows. The plugin removes
/// it once the motion starts (or when the graph holds none) and writes [`ActionStarted`];
/// removing it first cancels the request.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Eq)]
#[reflect(Component)]
pub enum RequestAction {
    /// The nearest airborne motion (a jump).
    Jump,
}

/// Written when a [`RequestAction`] is done: its motion started (`available`), or the graph
/// holds none it can reach.
#[derive(Message, Debug, Clone, Copy)]
pub struct ActionStarted {
    /// The character entity.
    pub character: Entity,
    /// The action asked for.
    pub action: RequestAction,
    /// Whether the motion started (false: the graph holds none).
    pub available: bool,
}

/// Holds a character still in its current pose while present.
#[derive(Component, Reflect, Debug, Clone, Copy, Default)]
#[reflect(Component)]
pub struct Paused;

/// A joint entity of a character: which character, and which joint (0 = root, `1 + i` = the
/// end of bone `i`).
#[derive(Component, Reflect, Debug, Clone, Copy)]
#[reflect(Component)]
pub struct Joint {
    /// The character entity.
    pub character: Entity,
    /// Joint index.
    pub index: u16,
}
