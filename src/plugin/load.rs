//! Databases: their folders listed and loaded as assets, their graphs built on the
//! `AsyncComputeTaskPool` and published to [`MotionGraphs`]; files changed on disk mark them
//! for a rebuild.

use super::components::{GraphFailed, GraphReady, GraphStatus, MotionDatabase};
use super::error::BuildError;
use super::folder::{FolderFiles, list_folder};
use super::loaders::{BvhAsset, ClipAsset, GltfMotionAsset, MotionGraphAsset, SkeletonAsset};
use super::resources::{MotionGraphs, PlaybackConfig, ReadyGraph};
use crate::clip::Clip;
use crate::database::{Database, carry_clip, join_clips};
use crate::formats::gltf::GltfOptions;
use crate::formats::{Asf, SkeletonDifference};
use crate::graph::{BuildOptions, GraphError, MotionGraph, build_graph_with};
use crate::skeleton::Skeleton;
use crate::synthesis::PoseTable;
use crate::synthesis::matching::{MatchFeatures, MatchIndex, MatchWeights};
use bevy::asset::{LoadState, RecursiveDependencyLoadState, UntypedAssetId, UntypedHandle};
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, block_on, poll_once};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, OnceLock};

/// The asset server and the three asset collections a database is assembled from.
#[derive(SystemParam)]
pub(crate) struct MocapAssets<'w> {
    server: Res<'w, AssetServer>,
    clips: Res<'w, Assets<ClipAsset>>,
    bvhs: Res<'w, Assets<BvhAsset>>,
    gltfs: Res<'w, Assets<GltfMotionAsset>>,
    skeletons: Res<'w, Assets<SkeletonAsset>>,
    prebuilt: Res<'w, Assets<MotionGraphAsset>>,
}

/// The two messages a database's build ends with.
#[derive(SystemParam)]
pub(crate) struct BuildMessages<'w> {
    ready: MessageWriter<'w, GraphReady>,
    failed: MessageWriter<'w, GraphFailed>,
}

impl BuildMessages<'_> {
    fn fail(&mut self, database: Entity, status: &mut GraphStatus, error: BuildError) {
        *status = GraphStatus::Failed(error.clone());
        self.failed.write(GraphFailed { database, error });
    }
}

/// Loading state of one database entity.
#[derive(Component)]
pub(crate) struct DatabaseLoad {
    /// Each folder's `.asf`, `.amc` and `.bvh` files (the database's folders in order), each
    /// loaded on its own (one bad clip fails only itself), or why the folder could not be
    /// listed; while the listing runs on the IO task pool, its task.
    files: Vec<FolderFiles>,
    prebuilt: Option<Handle<MotionGraphAsset>>,
    task: Option<Task<Result<Built, BuildError>>>,
    progress: Arc<AtomicU32>,
    /// Set to stop the running build: when the database changes under it, or goes away
    /// (`Drop`: the entity despawned or the component removed).
    cancel: Arc<AtomicBool>,
    /// Clip and skeleton asset ids of the folder, to notice changes on disk.
    ids: Vec<UntypedAssetId>,
    dirty: bool,
    generation: u64,
}

/// Starts listing every folder of `db`.
fn list_folders(server: &AssetServer, db: &MotionDatabase) -> Vec<FolderFiles> {
    db.folders()
        .enumerate()
        .map(|(i, f)| list_folder(server, f, if i == 0 { &db.files } else { &[] }))
        .collect()
}

/// The files of every folder, folder by folder, once all are listed (`None` before), or the
/// first folder's error.
fn all_files(
    server: &AssetServer,
    listings: &mut [FolderFiles],
    folders: &[&str],
    gltf: &GltfOptions,
) -> Option<Result<Vec<Vec<UntypedHandle>>, BuildError>> {
    let mut all = Vec::new();
    let mut pending = false;
    for (listing, folder) in listings.iter_mut().zip(folders) {
        match listing.poll(server, folder, gltf) {
            None => pending = true,
            Some(Err(e)) => return Some(Err(e.clone())),
            Some(Ok(files)) => all.push(files.to_vec()),
        }
    }
    (!pending).then_some(Ok(all))
}

impl DatabaseLoad {
    /// Stops the running build, if any; the next one gets a fresh flag.
    fn cancel_build(&mut self) {
        if self.task.take().is_some() {
            self.cancel.store(true, Ordering::Relaxed);
            self.cancel = Arc::new(AtomicBool::new(false));
        }
    }
}

impl Drop for DatabaseLoad {
    fn drop(&mut self) {
        // The database is gone: its build's threads stop at their next check.
        self.cancel.store(true, Ordering::Relaxed);
    }
}

struct Built {
    database: Database,
    graph: MotionGraph,
    table: PoseTable,
    matching: MatchIndex,
    skipped: Vec<String>,
    seconds: f64,
}

/// Starts loading new databases, assembles loaded ones, builds graphs on the
/// `AsyncComputeTaskPool` and publishes them.
pub(crate) fn drive_databases(
    mut commands: Commands,
    assets: MocapAssets,
    mut graphs: ResMut<MotionGraphs>,
    mut dbs: Query<(
        Entity,
        Ref<MotionDatabase>,
        &mut GraphStatus,
        Option<&mut DatabaseLoad>,
    )>,
    mut messages: BuildMessages,
    config: Option<Res<PlaybackConfig>>,
) {
    let server = &assets.server;
    let weights = config.map_or_else(MatchWeights::default, |c| c.matching.weights);
    for (entity, db, mut status, load) in &mut dbs {
        let Some(mut load) = load else {
            commands.entity(entity).insert(DatabaseLoad {
                files: list_folders(server, &db),
                prebuilt: db.prebuilt.as_ref().map(|p| server.load(p.clone())),
                task: None,
                progress: Arc::new(AtomicU32::new(0)),
                cancel: Arc::new(AtomicBool::new(false)),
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
            load.files = list_folders(server, &db);
            *status = GraphStatus::Loading;
            // A build of the old parameters or folder is no longer wanted.
            load.cancel_build();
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
                            messages.ready.write(GraphReady {
                                database: entity,
                                name: db.name.clone(),
                                generation: g.generation,
                            });
                            graphs.graphs.insert(db.name.clone(), Arc::new(g));
                        }
                        Err(BuildError::Graph(GraphError::Cancelled)) => {}
                        Err(error) => {
                            error!("{}: {error}", db.name);
                            messages.fail(entity, &mut status, error);
                        }
                    }
                }
            }
            continue;
        }
        let folders: Vec<&str> = db.folders().collect();
        let mut added = false;
        for (i, (files, folder)) in load.files.iter_mut().zip(&folders).enumerate() {
            // A folder whose files are named is not listed again.
            if i > 0 || db.files.is_empty() {
                added |= files.added_files(server, folder, &db.gltf);
            }
        }
        if added {
            // Hot reload: a file joined a folder.
            load.dirty = true;
        }
        if !load.dirty {
            continue;
        }
        // Wait until every file of every folder has settled (loaded or failed).
        let load = &mut *load;
        let files = match all_files(server, &mut load.files, &folders, &db.gltf) {
            None => continue,
            Some(Ok(files)) => files,
            Some(Err(error)) => {
                messages.fail(entity, &mut status, error);
                load.dirty = false;
                continue;
            }
        };
        let settled = files.iter().flatten().all(|h| {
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
        let folder = match database_from_folder(&assets, &db.folder, &files) {
            Ok(x) => x,
            Err(error) => {
                messages.fail(entity, &mut status, error);
                continue;
            }
        };
        let LoadedFolder {
            assemble,
            skipped,
            ids,
        } = folder;
        load.ids = ids;
        let params = db.params.clone();
        let pre = load
            .prebuilt
            .as_ref()
            .and_then(|h| assets.prebuilt.get(h))
            .map(|g| g.0.clone());
        let progress = load.progress.clone();
        progress.store(0f32.to_bits(), Ordering::Relaxed);
        let cancel = load.cancel.clone();
        *status = GraphStatus::Building { progress: 0.0 };
        load.task = Some(AsyncComputeTaskPool::get().spawn(async move {
            let t = bevy::platform::time::Instant::now();
            let database = assemble()?;
            let pre = pre.filter(|g| {
                g.database_hash == database.content_hash()
                    && g.params == params.for_database(&database)
                    && g.check_database(&database).is_ok()
            });
            let graph = match pre {
                Some(g) => g,
                None => build_graph_with(
                    &database,
                    &params,
                    BuildOptions {
                        progress: Some(&mut |p| progress.store(p.to_bits(), Ordering::Relaxed)),
                        cancel: Some(&cancel),
                        ..Default::default()
                    },
                )?,
            };
            let table = PoseTable::new(&database);
            // The matching index too, here and not at the first stick's frame: at 100,000
            // frames its features and tree take 0.3 s here (benches/matching.rs).
            let matching = MatchIndex::new(
                MatchFeatures::new(&database.skeleton, &table, weights),
                &graph,
                &table,
            );
            Ok(Built {
                database,
                graph,
                table,
                matching,
                skipped,
                seconds: t.elapsed().as_secs_f64(),
            })
        }));
    }
}

/// How to assemble a database from a loaded folder (run in the build task: carrying other
/// subjects' clips, BVH conversion and checking the clips are work for the task pool, not the
/// frame), the clips left out, and every asset id it came from.
struct LoadedFolder {
    assemble: Box<dyn FnOnce() -> Result<Database, BuildError> + Send>,
    skipped: Vec<String>,
    ids: Vec<UntypedAssetId>,
}

/// A clip's own skeleton, and how it differs from the database's (`None`: the same).
type DifferenceFrom<'a> = (&'a Asf, Option<SkeletonDifference>);

/// A database from loaded folders, assembled by `mograph build`'s rule
/// ([`Database::load_subjects`]), so that a graph it wrote for the same folders is this
/// database's: the skeleton of the first folder's first clip plays everything, clips in
/// folder order, then by name within a folder; a clip of another skeleton of the same rig
/// (another CMU subject) is carried onto it. Clips that fit nothing are reported.
fn database_from_folder(
    assets: &MocapAssets,
    folder: &str,
    folders: &[Vec<UntypedHandle>],
) -> Result<LoadedFolder, BuildError> {
    let (server, clips, skeletons) = (&assets.server, &assets.clips, &assets.skeletons);
    let mut skipped = Vec::new();
    let mut ids = Vec::new();
    let mut loaded: Vec<(usize, &ClipAsset, AssetId<SkeletonAsset>)> = Vec::new();
    let mut bvh: Vec<(usize, String, &BvhAsset)> = Vec::new();
    let mut gltf: Vec<(usize, String, &GltfMotionAsset)> = Vec::new();
    let files = folders
        .iter()
        .enumerate()
        .flat_map(|(i, f)| f.iter().map(move |h| (i, h)));
    for (at, h) in files {
        ids.push(h.id());
        if let LoadState::Failed(e) = server.load_state(h.id()) {
            skipped.push(first_line(&e.to_string()));
            continue;
        }
        if let Ok(typed) = h.clone().try_typed::<BvhAsset>() {
            if let (Some(b), Some(path)) = (assets.bvhs.get(&typed), h.path()) {
                let name = path
                    .path()
                    .file_stem()
                    .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                bvh.push((at, name, b));
            }
            continue;
        }
        if let Ok(typed) = h.clone().try_typed::<GltfMotionAsset>() {
            if let (Some(g), Some(path)) = (assets.gltfs.get(&typed), h.path()) {
                gltf.push((at, path.to_string(), g));
            }
            continue;
        }
        if let Ok(typed) = h.clone().try_typed::<ClipAsset>() {
            match clips.get(&typed) {
                Some(c) => {
                    ids.push(c.skeleton.id().untyped());
                    loaded.push((at, c, c.skeleton.id()));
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
    if loaded.is_empty() && !bvh.is_empty() {
        bvh.sort_by(|a, b| (a.0, &a.1).cmp(&(b.0, &b.1)));
        let bvh = bvh.into_iter().map(|(_, n, b)| (n, b)).collect();
        return bvh_database(folder, bvh, skipped, ids);
    }
    if loaded.is_empty() && bvh.is_empty() && !gltf.is_empty() {
        gltf.sort_by(|a, b| (a.0, &a.1).cmp(&(b.0, &b.1)));
        return Ok(gltf_database(folder, gltf, skipped, ids));
    }
    loaded.sort_by(|a, b| (a.0, &a.1.clip.name).cmp(&(b.0, &b.1.clip.name)));
    let Some(&(_, _, skeleton_id)) = loaded.first() else {
        let folder = folder.to_string();
        return Err(if skipped.is_empty() {
            BuildError::NoClips { folder }
        } else {
            BuildError::NoClipLoaded { folder, skipped }
        });
    };
    let skeleton = skeletons
        .get(skeleton_id)
        .ok_or_else(|| BuildError::SkeletonNotLoaded {
            folder: folder.to_string(),
        })?
        .0
        .clone();
    // How each clip's skeleton differs from the chosen one, as `load_subjects` compares them
    // (`None` for a skeleton not loaded: its clips fit nothing). The same skeleton (another
    // folder's copy of the `.asf`) plays its clips as they are; another subject of the same
    // rig (every CMU subject) is carried onto it, as `Database::load_subjects` carries it.
    let mut differences: HashMap<AssetId<SkeletonAsset>, Option<DifferenceFrom>> = HashMap::new();
    let mut chosen: Vec<(Clip, Option<Skeleton>)> = Vec::new();
    for (_, c, s) in loaded {
        let difference = differences.entry(s).or_insert_with(|| {
            let own = &skeletons.get(s)?.0;
            Some((own, own.difference(&skeleton)))
        });
        match difference {
            Some((_, None)) if c.clip.fits(&skeleton) => chosen.push((c.clip.clone(), None)),
            Some((own, Some(d))) if d.same_rig() && c.clip.fits(own) => {
                chosen.push((c.clip.clone(), Some(own.skeleton().clone())));
            }
            Some((own, Some(cause))) if !cause.same_rig() => skipped.push(format!(
                "{}: {} is another rig than {} ({cause})",
                c.clip.name, own.name, skeleton.name
            )),
            _ => skipped.push(format!(
                "{}: does not fit the skeleton {}",
                c.clip.name, skeleton.name
            )),
        }
    }
    let folder = folder.to_string();
    let assemble = move || {
        let clips = chosen
            .into_iter()
            .map(|(clip, own)| match own {
                Some(own) => carry_clip(&clip, &own, &skeleton),
                None => clip,
            })
            .collect();
        Database::from_acclaim(skeleton, clips)
            .map_err(|source| BuildError::Database { folder, source })
    };
    Ok(LoadedFolder {
        assemble: Box::new(assemble),
        skipped,
        ids,
    })
}

/// A database from the folders' loaded BVH files (in folder order, then by name), read at the
/// first file's unit (its `.bvh.meta` scale, else the guess the loader logged).
fn bvh_database(
    folder: &str,
    files: Vec<(String, &BvhAsset)>,
    skipped: Vec<String>,
    ids: Vec<UntypedAssetId>,
) -> Result<LoadedFolder, BuildError> {
    let scale = files[0].1.metres_per_unit;
    let motions = files.into_iter().map(|(n, b)| (n, b.bvh.clone())).collect();
    let folder = folder.to_string();
    let assemble = move || {
        Database::from_bvh(motions, scale).map_err(|source| BuildError::Bvh { folder, source })
    };
    Ok(LoadedFolder {
        assemble: Box::new(assemble),
        skipped,
        ids,
    })
}

/// A database of glTF files, as `mograph` and [`Database::load_gltf`] assemble one (files in
/// folder order and then by path, joined by their shared rule); a file that does not join is
/// skipped with the reason.
fn gltf_database(
    folder: &str,
    files: Vec<(usize, String, &GltfMotionAsset)>,
    mut skipped: Vec<String>,
    ids: Vec<UntypedAssetId>,
) -> LoadedFolder {
    let (first_path, first) = (&files[0].1, &files[0].2.0);
    let skeleton = first.skeleton.clone();
    let mut clips: Vec<Clip> = Vec::new();
    for (_, path, g) in &files {
        let played = (&skeleton, first.fps);
        if let Err(why) = join_clips(&mut clips, played, first_path, path, &g.0) {
            skipped.push(why);
        }
    }
    let folder = folder.to_string();
    let assemble = move || {
        Database::new(skeleton, clips).map_err(|source| BuildError::Database { folder, source })
    };
    LoadedFolder {
        assemble: Box::new(assemble),
        skipped,
        ids,
    }
}

/// Bevy's load errors carry a backtrace after the message.
fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or_default().to_string()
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
            matching: OnceLock::from(b.matching),
            paces: Default::default(),
        }
    }
}

/// Marks databases whose clips or skeleton changed on disk for a rebuild.
pub(crate) fn watch_files(
    mut clip_events: MessageReader<AssetEvent<ClipAsset>>,
    mut skeleton_events: MessageReader<AssetEvent<SkeletonAsset>>,
    mut bvh_events: MessageReader<AssetEvent<BvhAsset>>,
    mut gltf_events: MessageReader<AssetEvent<GltfMotionAsset>>,
    mut loads: Query<&mut DatabaseLoad>,
) {
    let mut changed: Vec<UntypedAssetId> = Vec::new();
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
    for e in bvh_events.read() {
        if let AssetEvent::Modified { id } = e {
            changed.push(id.untyped());
        }
    }
    for e in gltf_events.read() {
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
