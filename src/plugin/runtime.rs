//! The runtime: databases loaded as assets and built into graphs off the main thread, and
//! characters driven through them every frame.

use super::loaders::{ClipAsset, MotionGraphAsset, SkeletonAsset};
use crate::clip::Clip;
use crate::database::Database;
use crate::graph::{
    Alignment, FrameRef, GraphParams, MotionGraph, build_graph_with_progress, facing_angle,
};
use crate::skeleton::Pose;
use crate::synthesis::{
    BlendCurve, Control, Controller, GroundPath, Player, PlayerConfig, PoseTable, TakenEdge,
};
use bevy::asset::{LoadState, RecursiveDependencyLoadState, UntypedHandle};
use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, block_on, poll_once};
use bevy::transform::components::TransformTreeChanged;
use glam::{Affine3A, Quat, Vec3};
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

/// A motion database to load and build a graph from: a folder of one `.asf` and its `.amc`
/// clips (an asset path), under a name characters refer to. Spawn it as an entity; its
/// [`GraphStatus`] tells how loading and building go. Changing `params` rebuilds the graph.
#[derive(Component, Debug, Clone)]
#[require(GraphStatus)]
pub struct MotionDatabase {
    /// The name characters use ([`MotionCharacter::graph`]).
    pub name: String,
    /// Asset folder with the skeleton and clips (e.g. `"mocap/sample"`).
    pub folder: String,
    /// Graph parameters.
    pub params: GraphParams,
    /// A prebuilt graph (`.mgraph` asset path) to use instead of building, when it matches the
    /// clips and the parameters; otherwise the graph is built.
    pub prebuilt: Option<String>,
}

impl MotionDatabase {
    /// A database with default graph parameters.
    pub fn new(name: impl Into<String>, folder: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            folder: folder.into(),
            params: GraphParams::default(),
            prebuilt: None,
        }
    }
}

/// Where a [`MotionDatabase`] stands.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub enum GraphStatus {
    /// Loading the folder's files.
    #[default]
    Loading,
    /// Building the graph; `progress` runs from 0 to 1.
    Building {
        /// Fraction done.
        progress: f32,
    },
    /// The graph is in [`MotionGraphs`].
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
    /// Nothing could be built.
    Failed(String),
}

/// A graph ready for characters: the database, the graph, and the decoded poses.
#[derive(Debug)]
pub struct ReadyGraph {
    /// The database's name.
    pub name: String,
    /// Increases each time the database's graph is rebuilt.
    pub generation: u64,
    /// Skeleton and clips.
    pub database: Database,
    /// The graph.
    pub graph: MotionGraph,
    /// Every frame decoded.
    pub table: PoseTable,
    /// Clips that could not be loaded, with the loader's message.
    pub skipped: Vec<String>,
    /// Seconds the build took.
    pub build_seconds: f64,
}

/// How characters play (from [`super::MotionGraphPlugin`]); `curve` and `blend` are read when
/// a character is bound, `change_ticks` every frame.
#[derive(Resource, Debug, Clone, Copy, Default)]
pub struct PlaybackConfig {
    /// Blend weight shape.
    pub curve: BlendCurve,
    /// Blend length in frames (the graph's window when `None`).
    pub blend: Option<usize>,
    /// Whether pose writes set Bevy's change ticks and leave propagation to Bevy, see
    /// [`super::MotionGraphPlugin::change_ticks`].
    pub change_ticks: bool,
}

/// Every ready graph, by database name.
#[derive(Resource, Debug, Default)]
pub struct MotionGraphs {
    graphs: HashMap<String, Arc<ReadyGraph>>,
}

impl MotionGraphs {
    /// The graph of database `name`, once ready.
    pub fn get(&self, name: &str) -> Option<&Arc<ReadyGraph>> {
        self.graphs.get(name)
    }

    /// Names of the ready graphs.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.graphs.keys().map(String::as_str)
    }
}

/// Written when a database's graph is ready (again, after a rebuild).
#[derive(Message, Debug, Clone)]
pub struct GraphReady {
    /// The database entity.
    pub database: Entity,
    /// The database's name.
    pub name: String,
    /// Its generation ([`ReadyGraph::generation`]).
    pub generation: u64,
}

/// Written when a database's graph could not be built.
#[derive(Message, Debug, Clone)]
pub struct GraphFailed {
    /// The database entity.
    pub database: Entity,
    /// Why.
    pub error: String,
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
#[derive(Component, Debug, Clone)]
#[require(Transform)]
pub struct MotionCharacter {
    /// The [`MotionDatabase::name`] to use.
    pub graph: String,
    /// Random seed (OS entropy when `None`: every run differs).
    pub seed: Option<u64>,
    /// Playback speed (1 = as captured).
    pub speed: f32,
}

impl MotionCharacter {
    /// A character on graph `graph`, unseeded, at normal speed.
    pub fn new(graph: impl Into<String>) -> Self {
        Self {
            graph: graph.into(),
            seed: None,
            speed: 1.0,
        }
    }

    /// With a seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }

    /// With a speed.
    pub fn with_speed(mut self, speed: f32) -> Self {
        self.speed = speed;
        self
    }
}

/// Walk toward this ground point (y ignored), re-planned at every node; removed on arrival.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct SteerTarget(pub Vec3);

/// Walk along this heading (radians about +Y, 0 = +Z), re-planned at every node.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct SteerHeading(pub f32);

/// Follow this ground path (y ignored; at least two distinct points); removed at its end.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct FollowPath(pub Vec<Vec3>);

/// Holds a character still in its current pose while present.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct Paused;

/// A joint entity of a character: which character, and which joint (0 = root, `1 + i` = the
/// end of bone `i`).
#[derive(Component, Debug, Clone, Copy)]
pub struct Joint {
    /// The character entity.
    pub character: Entity,
    /// Joint index.
    pub index: u16,
}

/// A bound character's playback state.
#[derive(Component)]
pub struct CharacterMotion {
    graph: Arc<ReadyGraph>,
    player: Player,
    controller: Controller,
    /// Mocap frames to play at the next transition step.
    pending: f64,
    /// The pose's root position and rotation (world).
    root_translation: Vec3,
    root_rotation: Quat,
    /// What [`apply_pose`] writes for each joint (index as [`Joint::index`]), one cache line
    /// each.
    out: Vec<JointOut>,
    /// The character entity's own transform (root motion).
    body: Transform,
    /// The joint entities.
    joints: Vec<Entity>,
    /// The last transitions taken, newest last (at most 8).
    recent: VecDeque<TakenEdge>,
    /// Sampled since the pose was last applied to the entities.
    posed: bool,
    /// The character entity's world transform, as last written by [`apply_pose`].
    body_global: Affine3A,
    /// Whether the joint entities form the skeleton's hierarchy directly under the character
    /// entity (each joint's parent is its parent joint), so their `GlobalTransform`s can be
    /// written from [`JointOut`]'s relative transforms.
    direct: bool,
    /// How many joints hang under each joint (index as [`Joint::index`]); the character
    /// entity's own count is at the end.
    joint_children: Vec<u16>,
    /// Whether this frame's pose was left to Bevy's propagation (change ticks set).
    plain: bool,
    /// Whether some joint has children that are not joints (meshes, props); `None` when a
    /// child was attached to or detached from a joint since it was last found out.
    attachments: Option<bool>,
}

/// Characters one of whose joints gained or lost a child (kept by observers of `ChildOf`).
#[derive(Resource, Default)]
pub(crate) struct AttachmentsChanged(Vec<Entity>);

/// Observer of `ChildOf` being inserted (`E` = `Insert`) or about to be replaced or removed
/// (`Discard`): if the parent is a joint, its character's attachments are looked at again.
pub(crate) fn note_attachment<E: EntityEvent>(
    ev: On<E, ChildOf>,
    child_of: Query<&ChildOf>,
    joints: Query<&Joint>,
    mut changed: ResMut<AttachmentsChanged>,
) {
    if let Ok(j) = child_of
        .get(ev.event_target())
        .and_then(|c| joints.get(c.parent()))
    {
        changed.0.push(j.character);
    }
}

impl CharacterMotion {
    /// The graph being played.
    pub fn graph(&self) -> &Arc<ReadyGraph> {
        &self.graph
    }

    /// The node being played.
    pub fn node(&self) -> usize {
        self.player.node()
    }

    /// The clip frame being played.
    pub fn frame(&self) -> FrameRef {
        self.player.frame()
    }

    /// Whether a transition is being blended.
    pub fn blending(&self) -> bool {
        self.player.blending()
    }

    /// The last transitions taken, newest last.
    pub fn recent_transitions(&self) -> impl Iterator<Item = &TakenEdge> {
        self.recent.iter()
    }

    /// The joint entities (index as [`Joint::index`]).
    pub fn joints(&self) -> &[Entity] {
        &self.joints
    }

    /// The current pose, in world coordinates (the Acclaim convention of [`Pose`], as
    /// `forward_kinematics` takes it).
    pub fn pose(&self) -> Pose {
        let sk = &self.graph.database.skeleton;
        let mut rotations = vec![self.root_rotation];
        rotations.extend(self.out.iter().skip(1).enumerate().map(|(i, o)| {
            let c = sk.bone_axis_rotation(i);
            c.conjugate() * o.rotation * c
        }));
        let offsets = if sk.has_bone_translation() {
            self.out
                .iter()
                .skip(1)
                .map(|o| o.rotation.conjugate() * o.translation)
                .collect()
        } else {
            Vec::new()
        };
        Pose {
            root_translation: self.root_translation,
            rotations,
            offsets,
        }
    }

    /// Mocap frames played since the character was bound.
    pub fn clock(&self) -> f64 {
        self.player.clock()
    }
}

/// One joint's transforms: in its parent's frame (its `Transform`) and relative to the
/// character entity (for its `GlobalTransform`).
#[derive(Debug, Clone, Copy, Default)]
struct JointOut {
    rotation: Quat,
    rel_rotation: Quat,
    translation: Vec3,
    rel_translation: Vec3,
}

/// Loading state of one database entity.
#[derive(Component)]
pub(crate) struct DatabaseLoad {
    /// The folder's `.asf` and `.amc` files, each loaded on its own (one bad clip fails only
    /// itself), or why the folder could not be listed.
    files: Result<Vec<UntypedHandle>, String>,
    prebuilt: Option<Handle<MotionGraphAsset>>,
    task: Option<Task<Result<Built, String>>>,
    progress: Arc<AtomicU32>,
    /// Clip and skeleton asset ids of the folder, to notice changes on disk.
    ids: Vec<bevy::asset::UntypedAssetId>,
    dirty: bool,
    generation: u64,
}

struct Built {
    database: Database,
    graph: MotionGraph,
    table: PoseTable,
    skipped: Vec<String>,
    seconds: f64,
}

/// Starts loading new databases, assembles loaded ones, builds graphs on the
/// `AsyncComputeTaskPool` and publishes them.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn drive_databases(
    mut commands: Commands,
    server: Res<AssetServer>,
    clips: Res<Assets<ClipAsset>>,
    skeletons: Res<Assets<SkeletonAsset>>,
    prebuilt: Res<Assets<MotionGraphAsset>>,
    mut graphs: ResMut<MotionGraphs>,
    mut dbs: Query<(
        Entity,
        Ref<MotionDatabase>,
        &mut GraphStatus,
        Option<&mut DatabaseLoad>,
    )>,
    mut ready: MessageWriter<GraphReady>,
    mut failed: MessageWriter<GraphFailed>,
) {
    for (entity, db, mut status, load) in &mut dbs {
        let Some(mut load) = load else {
            commands.entity(entity).insert(DatabaseLoad {
                files: list_folder(&server, &db.folder),
                prebuilt: db.prebuilt.as_ref().map(|p| server.load(p.clone())),
                task: None,
                progress: Arc::new(AtomicU32::new(0)),
                ids: Vec::new(),
                dirty: true,
                generation: 0,
            });
            continue;
        };
        if db.is_changed() && !db.is_added() {
            // New parameters or another folder: list the folder again (files added since are
            // picked up) and rebuild.
            load.dirty = true;
            load.files = list_folder(&server, &db.folder);
            *status = GraphStatus::Loading;
        }
        let p = f32::from_bits(load.progress.load(Ordering::Relaxed));
        if let Some(task) = load.task.as_mut() {
            match block_on(poll_once(task)) {
                None => {
                    let building = GraphStatus::Building { progress: p };
                    if *status != building {
                        *status = building;
                    }
                }
                Some(result) => {
                    load.task = None;
                    match result {
                        Ok(built) => {
                            load.generation += 1;
                            let g = ReadyGraph::new(&db.name, load.generation, built);
                            *status = GraphStatus::Ready {
                                nodes: g.graph.nodes.len(),
                                edges: g.graph.edges.len(),
                                transitions: g.graph.transition_count(),
                                build_seconds: g.build_seconds,
                            };
                            for s in &g.skipped {
                                warn!("{}: skipped {s}", db.name);
                            }
                            ready.write(GraphReady {
                                database: entity,
                                name: db.name.clone(),
                                generation: g.generation,
                            });
                            graphs.graphs.insert(db.name.clone(), Arc::new(g));
                        }
                        Err(error) => {
                            error!("{}: {error}", db.name);
                            *status = GraphStatus::Failed(error.clone());
                            failed.write(GraphFailed {
                                database: entity,
                                error,
                            });
                        }
                    }
                }
            }
            continue;
        }
        if !load.dirty {
            continue;
        }
        // Wait until every file of the folder has settled (loaded or failed).
        let load = &mut *load;
        let files = match &load.files {
            Ok(files) => files,
            Err(e) => {
                let error = format!("{}: {e}", db.folder);
                *status = GraphStatus::Failed(error.clone());
                failed.write(GraphFailed {
                    database: entity,
                    error,
                });
                load.dirty = false;
                continue;
            }
        };
        let settled = files.iter().all(|h| {
            matches!(server.load_state(h.id()), LoadState::Failed(_))
                || !matches!(
                    server.recursive_dependency_load_state(h.id()),
                    RecursiveDependencyLoadState::Loading | RecursiveDependencyLoadState::NotLoaded
                )
        });
        let prebuilt_settled = load.prebuilt.as_ref().is_none_or(|h| {
            !matches!(
                server.load_state(h.id()),
                LoadState::Loading | LoadState::NotLoaded
            )
        });
        if !(settled && prebuilt_settled) {
            continue;
        }
        load.dirty = false;
        let (database, skipped, ids) = match assemble(&server, files, &clips, &skeletons) {
            Ok(x) => x,
            Err(error) => {
                let error = format!("{}: {error}", db.folder);
                *status = GraphStatus::Failed(error.clone());
                failed.write(GraphFailed {
                    database: entity,
                    error,
                });
                continue;
            }
        };
        load.ids = ids;
        let params = db.params.clone();
        let pre = load
            .prebuilt
            .as_ref()
            .and_then(|h| prebuilt.get(h))
            .map(|g| g.0.clone())
            .filter(|g| g.database_hash == database.content_hash() && g.params == params);
        let progress = load.progress.clone();
        progress.store(0f32.to_bits(), Ordering::Relaxed);
        *status = GraphStatus::Building { progress: 0.0 };
        load.task = Some(AsyncComputeTaskPool::get().spawn(async move {
            let t = std::time::Instant::now();
            let graph = match pre {
                Some(g) => g,
                None => build_graph_with_progress(&database, &params, &mut |p| {
                    progress.store(p.to_bits(), Ordering::Relaxed)
                })
                .map_err(|e| e.to_string())?,
            };
            let table = PoseTable::new(&database).with_local_rotations(&database.skeleton);
            Ok(Built {
                database,
                graph,
                table,
                skipped,
                seconds: t.elapsed().as_secs_f64(),
            })
        }));
    }
}

/// A database from a loaded folder: the skeleton most clips use, every clip that loaded and
/// fits it (sorted by name); the others are reported.
#[allow(clippy::type_complexity)]
fn assemble(
    server: &AssetServer,
    files: &[UntypedHandle],
    clips: &Assets<ClipAsset>,
    skeletons: &Assets<SkeletonAsset>,
) -> Result<(Database, Vec<String>, Vec<bevy::asset::UntypedAssetId>), String> {
    let mut skipped = Vec::new();
    let mut ids = Vec::new();
    let mut loaded: Vec<(&ClipAsset, AssetId<SkeletonAsset>)> = Vec::new();
    for h in files {
        ids.push(h.id());
        if let LoadState::Failed(e) = server.load_state(h.id()) {
            skipped.push(first_line(&e.to_string()));
            continue;
        }
        if let Ok(typed) = h.clone().try_typed::<ClipAsset>() {
            match clips.get(&typed) {
                Some(c) => {
                    ids.push(c.skeleton.id().untyped());
                    loaded.push((c, c.skeleton.id()));
                }
                None => {
                    if let RecursiveDependencyLoadState::Failed(e) =
                        server.recursive_dependency_load_state(h.id())
                    {
                        skipped.push(first_line(&e.to_string()));
                    }
                }
            }
        }
    }
    let mut counts: HashMap<AssetId<SkeletonAsset>, usize> = HashMap::new();
    for (_, s) in &loaded {
        *counts.entry(*s).or_default() += 1;
    }
    let Some((&skeleton_id, _)) = counts.iter().max_by_key(|(id, n)| (**n, format!("{id:?}")))
    else {
        return Err(if skipped.is_empty() {
            "no .amc clips in the folder".to_string()
        } else {
            format!("no clip loaded: {}", skipped.join("; "))
        });
    };
    let skeleton = skeletons
        .get(skeleton_id)
        .ok_or("the clips' skeleton did not load")?
        .0
        .clone();
    let mut chosen: Vec<Clip> = Vec::new();
    for (c, s) in loaded {
        if s == skeleton_id && c.clip.fits(&skeleton) {
            chosen.push(c.clip.clone());
        } else {
            skipped.push(format!(
                "{}: another skeleton than {}",
                c.clip.name, skeleton.name
            ));
        }
    }
    chosen.sort_by(|a, b| a.name.cmp(&b.name));
    let database = Database::new(skeleton, chosen)?;
    Ok((database, skipped, ids))
}

/// Bevy's load errors carry a backtrace after the message.
fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or_default().to_string()
}

/// Lists an asset folder through its asset source and starts loading every `.asf` and `.amc`
/// file in it.
fn list_folder(server: &AssetServer, folder: &str) -> Result<Vec<UntypedHandle>, String> {
    use bevy::asset::AssetPath;
    use bevy::tasks::futures_lite::StreamExt;
    let path = AssetPath::parse(folder).into_owned();
    let source = server
        .get_source(path.source().clone_owned())
        .map_err(|e| e.to_string())?;
    let reader = source.reader();
    let mut listed: Vec<std::path::PathBuf> = block_on(async {
        let mut stream = reader
            .read_directory(path.path())
            .await
            .map_err(|e| format!("cannot list the folder: {e}"))?;
        let mut out = Vec::new();
        while let Some(p) = stream.next().await {
            out.push(p);
        }
        Ok::<_, String>(out)
    })?;
    listed.sort();
    let mut handles = Vec::new();
    for p in listed {
        let ext = p
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let asset = AssetPath::from(p).with_source(path.source().clone_owned());
        match ext.as_str() {
            "amc" => handles.push(server.load::<ClipAsset>(asset).untyped()),
            "asf" => handles.push(server.load::<SkeletonAsset>(asset).untyped()),
            _ => {}
        }
    }
    Ok(handles)
}

impl ReadyGraph {
    fn new(name: &str, generation: u64, b: Built) -> Self {
        ReadyGraph {
            name: name.to_string(),
            generation,
            graph: b.graph,
            table: b.table,
            skipped: b.skipped,
            build_seconds: b.seconds,
            database: b.database,
        }
    }
}

/// Marks databases whose clips or skeleton changed on disk for a rebuild.
pub(crate) fn watch_files(
    mut clip_events: MessageReader<AssetEvent<ClipAsset>>,
    mut skeleton_events: MessageReader<AssetEvent<SkeletonAsset>>,
    mut loads: Query<&mut DatabaseLoad>,
) {
    let mut changed: Vec<bevy::asset::UntypedAssetId> = Vec::new();
    for e in clip_events.read() {
        if let AssetEvent::Modified { id } = e {
            changed.push(id.untyped());
        }
    }
    for e in skeleton_events.read() {
        if let AssetEvent::Modified { id } = e {
            changed.push(id.untyped());
        }
    }
    if changed.is_empty() {
        return;
    }
    for mut load in &mut loads {
        if load.ids.iter().any(|id| changed.contains(id)) {
            load.dirty = true;
        }
    }
}

/// Binds new characters (and characters whose graph was rebuilt) to their graph: spawns or
/// finds the joint entities and starts a player where the character stands.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub(crate) fn bind_characters(
    mut commands: Commands,
    graphs: Res<MotionGraphs>,
    mut chars: Query<(
        Entity,
        Ref<MotionCharacter>,
        &Transform,
        Option<&mut CharacterMotion>,
    )>,
    children: Query<&Children>,
    names: Query<&Name>,
    parents: Query<&ChildOf>,
    config: Res<PlaybackConfig>,
    databases: Query<&MotionDatabase>,
    mut warned: Local<std::collections::HashSet<Entity>>,
) {
    // Bound characters need a look only when a graph was (re)published or they changed.
    let republished = graphs.is_changed();
    for (entity, character, transform, motion) in &mut chars {
        if motion.is_some() && !republished && !character.is_changed() {
            continue;
        }
        let Some(graph) = graphs.get(&character.graph) else {
            // Waiting for its graph is normal; naming one no database provides is a mistake.
            if !databases.iter().any(|d| d.name == character.graph) && warned.insert(entity) {
                let known: Vec<&str> = databases.iter().map(|d| d.name.as_str()).collect();
                warn!(
                    "{entity}: MotionCharacter names graph `{}`, but no MotionDatabase has that name (known: {known:?})",
                    character.graph
                );
            }
            continue;
        };
        match motion {
            Some(mut m) if m.graph.generation != graph.generation => {
                // The graph was rebuilt: carry on from where the root is now.
                let origin = Alignment {
                    angle: facing_angle(m.root_rotation),
                    translation: [m.root_translation.x as f64, m.root_translation.z as f64],
                };
                let mut controller = Controller::new(character.seed.map(|s| s ^ graph.generation));
                controller.set(m.controller.control.clone());
                let config = m.player.config;
                m.player = Player::new(
                    &graph.graph,
                    &graph.table,
                    &mut controller,
                    None,
                    origin,
                    config,
                );
                m.controller = controller;
                m.graph = graph.clone();
            }
            Some(_) => {}
            None => {
                let sk = &graph.database.skeleton;
                let n = sk.joint_count();
                // Joints the character already has, by name.
                let mut found: HashMap<String, Entity> = HashMap::new();
                let mut stack = vec![entity];
                while let Some(e) = stack.pop() {
                    if let Ok(kids) = children.get(e) {
                        for &k in kids {
                            if let Ok(name) = names.get(k) {
                                found.insert(name.as_str().to_string(), k);
                            }
                            stack.push(k);
                        }
                    }
                }
                let mut joints: Vec<Entity> = Vec::with_capacity(n);
                let mut direct = true;
                for j in 0..n {
                    let name = sk.joint_name(j).to_string();
                    let parent = sk.joint_parent(j).map_or(entity, |p| joints[p]);
                    let e = match found.get(&name) {
                        Some(&e) => {
                            // A rig of the user's may put other nodes between joints.
                            direct &= parents.get(e).is_ok_and(|c| c.parent() == parent);
                            e
                        }
                        None => commands
                            .spawn((Name::new(name), Transform::default(), ChildOf(parent)))
                            .id(),
                    };
                    commands.entity(e).insert(Joint {
                        character: entity,
                        index: j as u16,
                    });
                    joints.push(e);
                }
                let origin = Alignment {
                    angle: facing_angle(transform.rotation),
                    translation: [
                        transform.translation.x as f64,
                        transform.translation.z as f64,
                    ],
                };
                let mut controller = Controller::new(character.seed);
                let player = Player::new(
                    &graph.graph,
                    &graph.table,
                    &mut controller,
                    None,
                    origin,
                    PlayerConfig {
                        curve: config.curve,
                        blend: config.blend,
                    },
                );
                let rest = Pose::rest(sk);
                let mut joint_children = vec![0u16; n + 1];
                for j in 0..n {
                    joint_children[sk.joint_parent(j).unwrap_or(n)] += 1;
                }
                let mut m = CharacterMotion {
                    graph: graph.clone(),
                    player,
                    controller,
                    pending: 0.0,
                    root_translation: rest.root_translation,
                    root_rotation: rest.rotations[0],
                    out: vec![JointOut::default(); n],
                    body: *transform,
                    joints,
                    recent: VecDeque::new(),
                    posed: false,
                    body_global: Affine3A::IDENTITY,
                    direct,
                    joint_children,
                    plain: true,
                    attachments: None,
                };
                let ground = transform.translation.y;
                sample_into(&mut m, ground, true, &mut (rest.clone(), rest));
                commands.entity(entity).insert(m);
            }
        }
    }
}

/// **Advance**: adds the frame's time × speed × capture rate to each character's clock.
pub(crate) fn advance(
    time: Res<Time>,
    mut chars: Query<(&MotionCharacter, &mut CharacterMotion), Without<Paused>>,
) {
    let dt = time.delta_secs_f64();
    chars.par_iter_mut().for_each(|(c, mut m)| {
        let fps = m.graph.table.fps;
        m.pending += dt * fps * c.speed.max(0.0) as f64;
    });
}

/// **Transition**: applies control components, plays the pending frames (choosing the next
/// edge at each node's end: random walk, path following or steering) and reports transitions
/// and arrivals.
#[allow(clippy::type_complexity)]
pub(crate) fn transition(
    mut commands: Commands,
    mut chars: Query<(
        Entity,
        &mut CharacterMotion,
        Option<Ref<SteerTarget>>,
        Option<Ref<SteerHeading>>,
        Option<Ref<FollowPath>>,
    )>,
    mut taken: MessageWriter<TransitionTaken>,
    mut arrived: MessageWriter<CharacterArrived>,
) {
    for (entity, mut m, target, heading, path) in &mut chars {
        // The control components are read again only when one changed or another one (or
        // none) now decides: a path is not rebuilt every frame.
        let present = match (&path, &target, &heading) {
            (Some(_), _, _) => 1,
            (None, Some(_), _) => 2,
            (None, None, Some(_)) => 3,
            _ => 0,
        };
        let current = match m.controller.control {
            Control::Random => 0,
            Control::Path(_) => 1,
            Control::Toward(_) => 2,
            Control::Heading(_) => 3,
        };
        let changed = path.as_ref().is_some_and(|p| p.is_changed())
            || target.as_ref().is_some_and(|t| t.is_changed())
            || heading.as_ref().is_some_and(|h| h.is_changed());
        if changed || present != current {
            let wanted = match (&path, &target, &heading) {
                (Some(p), _, _) => {
                    let pts: Vec<[f64; 2]> = p.0.iter().map(|v| [v.x as f64, v.z as f64]).collect();
                    match GroundPath::new(&pts) {
                        Ok(g) => Control::Path(g),
                        Err(e) => {
                            warn!("{entity}: FollowPath ignored: {e}");
                            commands.entity(entity).remove::<FollowPath>();
                            Control::Random
                        }
                    }
                }
                (None, Some(t), _) if t.0.is_finite() => {
                    Control::Toward([t.0.x as f64, t.0.z as f64])
                }
                (None, Some(t), _) => {
                    warn!("{entity}: SteerTarget {} ignored: not finite", t.0);
                    commands.entity(entity).remove::<SteerTarget>();
                    Control::Random
                }
                (None, None, Some(h)) if h.0.is_finite() => Control::Heading(h.0 as f64),
                (None, None, Some(h)) => {
                    warn!("{entity}: SteerHeading {} ignored: not finite", h.0);
                    commands.entity(entity).remove::<SteerHeading>();
                    Control::Random
                }
                _ => Control::Random,
            };
            m.controller.set(wanted);
        }
        let m = &mut *m;
        let frames = std::mem::take(&mut m.pending);
        if frames <= 0.0 {
            continue;
        }
        let recent = &mut m.recent;
        m.player.advance(
            &m.graph.graph,
            &m.graph.table,
            &mut m.controller,
            frames,
            |t| {
                if recent.len() == 8 {
                    recent.pop_front();
                }
                recent.push_back(t);
                taken.write(TransitionTaken {
                    character: entity,
                    edge: t,
                });
            },
        );
        if m.controller.take_arrived() {
            arrived.write(CharacterArrived { character: entity });
            commands
                .entity(entity)
                .remove::<(SteerTarget, FollowPath)>();
        }
    }
}

/// **Blend**: samples each character's pose (blending inside a transition's window) and turns
/// it into joint-local transforms and root motion.
pub(crate) fn blend(
    config: Res<PlaybackConfig>,
    mut chars: Query<(&Transform, &mut CharacterMotion), Without<Paused>>,
) {
    // With change ticks Bevy propagates: the body-relative transforms are not needed.
    let relative = !config.change_ticks;
    // The sampled poses go through one pair of buffers per task, which stays in cache.
    chars.par_iter_mut().for_each_init(
        || (empty_pose(), empty_pose()),
        |buffers, (t, mut m)| {
            let ground = t.translation.y;
            sample_into(&mut m, ground, relative, buffers);
        },
    );
}

fn empty_pose() -> Pose {
    Pose {
        root_translation: Vec3::ZERO,
        rotations: Vec::new(),
        offsets: Vec::new(),
    }
}

/// Samples the pose (into `buffers`, the pose and a blend's second pose) and writes the
/// character's root motion and [`JointOut`]s (their body-relative part only when `relative`).
fn sample_into(m: &mut CharacterMotion, ground: f32, relative: bool, buffers: &mut (Pose, Pose)) {
    let CharacterMotion {
        graph,
        player,
        out,
        body,
        posed,
        root_translation,
        root_rotation,
        ..
    } = m;
    *posed = true;
    let (pose, scratch) = buffers;
    player.sample_local(&graph.table, pose, scratch);
    *root_translation = pose.root_translation;
    *root_rotation = pose.rotations[0];
    let sk = &graph.database.skeleton;
    // Root motion: the character entity follows the root on the ground, turned to its facing.
    let root = pose.root_translation;
    let yaw = Quat::from_rotation_y(facing_angle(pose.rotations[0]) as f32);
    body.translation = Vec3::new(root.x, ground, root.z);
    body.rotation = yaw;
    let inv = yaw.conjugate();
    let (rotation, translation) = (
        (inv * pose.rotations[0]).normalize(),
        inv * Vec3::new(0.0, root.y, 0.0),
    );
    out[0] = JointOut {
        rotation,
        rel_rotation: rotation,
        translation,
        rel_translation: translation,
    };
    // Each joint in its parent's frame, and (for `apply_pose`) relative to the character
    // entity, parents first.
    for &i in sk.topological_order() {
        let local = pose.rotations[i + 1];
        let offset = if pose.offsets.is_empty() {
            sk.bone_offset(i)
        } else {
            pose.offsets[i]
        };
        let translation = local * offset;
        let o = &mut out[i + 1];
        (o.rotation, o.translation) = (local, translation);
        if relative {
            let parent = out[sk.bones[i].parent.map_or(0, |p| p + 1)];
            out[i + 1].rel_rotation = parent.rel_rotation * local;
            out[i + 1].rel_translation = parent.rel_translation + parent.rel_rotation * translation;
        }
    }
}

/// **Apply pose**: writes the joint entities' `Transform`s and moves the character entity, for
/// every character sampled since its last write (not paused ones).
///
/// Every joint moves every frame. Unless [`PlaybackConfig::change_ticks`] is set, the writes
/// skip Bevy's change ticks and this system writes the `GlobalTransform`s of the character
/// entity, its joints and whatever hangs under them itself, from the pose it has just computed:
/// Bevy's `mark_dirty_trees` and `propagate_parent_transforms` then have nothing to do for the
/// character, which they would otherwise do per joint (through an entity lookup each). The
/// results are the same: a character's parent `GlobalTransform` is the one of the frame (when
/// the parent moved this frame, Bevy's propagation recomputes the whole tree from the
/// `Transform`s, which are always written). Characters inside another character's hierarchy
/// (a rider on a horse's joint), and rigs with other nodes between the joints, are left to
/// Bevy's propagation.
#[allow(clippy::type_complexity)]
pub(crate) fn apply_pose(
    config: Res<PlaybackConfig>,
    mut joints: Query<
        (
            &Joint,
            &mut Transform,
            &mut GlobalTransform,
            &mut TransformTreeChanged,
        ),
        Without<CharacterMotion>,
    >,
    mut characters: ParamSet<(
        Query<
            (
                Entity,
                &mut CharacterMotion,
                &mut Transform,
                &mut GlobalTransform,
                Option<&ChildOf>,
                Option<&Children>,
            ),
            Without<Joint>,
        >,
        Query<&CharacterMotion>,
    )>,
    mut others: ParamSet<(
        Query<&GlobalTransform, (Without<CharacterMotion>, Without<Joint>)>,
        Query<
            (&Transform, &mut GlobalTransform, Option<&Children>),
            (Without<CharacterMotion>, Without<Joint>),
        >,
    )>,
    ancestry: Query<(Option<&ChildOf>, Has<Joint>, Has<CharacterMotion>)>,
    children: Query<&Children>,
    mut changed: ResMut<AttachmentsChanged>,
) {
    let mut roots: Vec<Entity> = Vec::new();
    for c in changed.0.drain(..) {
        if let Ok((_, mut m, ..)) = characters.p0().get_mut(c) {
            m.bypass_change_detection().attachments = None;
        }
    }
    // The character entities: their own transforms, and whether the pose goes the fast way.
    {
        let parent_globals = others.p0();
        let mut bodies = characters.p0();
        for (entity, mut m, mut t, mut global, child_of, body_children) in &mut bodies {
            if !m.posed {
                continue;
            }
            let m = &mut *m;
            // Inside another character's hierarchy: leave it all to Bevy, in order.
            let nested = child_of.is_some_and(|c| {
                let mut next = Some(c.parent());
                while let Some(e) = next {
                    match ancestry.get(e) {
                        Ok((_, true, _) | (_, _, true)) => return true,
                        Ok((up, false, false)) => next = up.map(ChildOf::parent),
                        Err(_) => break,
                    }
                }
                false
            });
            m.plain = config.change_ticks || nested || !m.direct;
            if m.plain {
                *t = m.body;
                continue;
            }
            *t.bypass_change_detection() = m.body;
            let parent = child_of
                .and_then(|c| parent_globals.get(c.parent()).ok())
                .map_or(Affine3A::IDENTITY, |g| g.affine());
            m.body_global = parent * m.body.compute_affine();
            *global = GlobalTransform::from(m.body_global);
            let attachments = *m.attachments.get_or_insert_with(|| {
                m.joints.iter().enumerate().any(|(j, &e)| {
                    children
                        .get(e)
                        .is_ok_and(|k| k.len() > m.joint_children[j] as usize)
                })
            });
            let own = m.joint_children[m.joint_children.len() - 1];
            if attachments || body_children.is_some_and(|c| c.len() > own as usize) {
                roots.push(entity);
            }
        }
    }
    // The joints, in their tables' order; a character's joints mostly sit next to each other,
    // so the character is looked up once per run of its joints.
    {
        let motions = characters.p1();
        joints.par_iter_mut().for_each_init(
            || None::<(Entity, Option<&CharacterMotion>)>,
            |last, (j, mut t, mut global, mut tree)| {
                let m = match *last {
                    Some((e, m)) if e == j.character => m,
                    _ => {
                        let m = motions.get(j.character).ok().filter(|m| m.posed);
                        *last = Some((j.character, m));
                        m
                    }
                };
                let Some(m) = m else { return };
                let i = j.index as usize;
                let Some(o) = m.out.get(i) else { return };
                let l = &Transform {
                    translation: o.translation,
                    rotation: o.rotation,
                    scale: Vec3::ONE,
                };
                if m.plain {
                    if config.change_ticks {
                        *t = *l;
                    } else {
                        // Bevy propagates it: mark the joint without walking up from it.
                        *t.bypass_change_detection() = *l;
                        tree.set_changed();
                    }
                    return;
                }
                *t.bypass_change_detection() = *l;
                *global = GlobalTransform::from(
                    m.body_global
                        * Affine3A::from_rotation_translation(o.rel_rotation, o.rel_translation),
                );
            },
        );
    }
    // What hangs under the joints (meshes, props) or beside them under the character entity,
    // propagated like Bevy does.
    roots.sort_unstable();
    roots.dedup();
    if !roots.is_empty() {
        let motions = characters.p1();
        let mut others = others.p1();
        let mut stack: Vec<(Entity, Affine3A)> = Vec::new();
        for &c in &roots {
            let Ok(m) = motions.get(c) else { continue };
            let mut seed = |e: Entity, g: Affine3A| {
                if let Ok(kids) = children.get(e) {
                    stack.extend(kids.iter().map(|k| (k, g)));
                }
            };
            seed(c, m.body_global);
            for &je in &m.joints {
                if let Ok((_, _, g, _)) = joints.get(je) {
                    seed(je, g.affine());
                }
            }
            while let Some((e, parent)) = stack.pop() {
                // Joints were written above; a character inside this one is Bevy's.
                let Ok((t, mut global, kids)) = others.get_mut(e) else {
                    continue;
                };
                let g = parent * t.compute_affine();
                *global = GlobalTransform::from(g);
                if let Some(kids) = kids {
                    stack.extend(kids.iter().map(|k| (k, g)));
                }
            }
        }
    }
    for (_, mut m, ..) in &mut characters.p0() {
        if m.posed {
            m.bypass_change_detection().posed = false;
        }
    }
}
