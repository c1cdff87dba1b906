//! A database's folder: listed through its asset source on the IO task pool (a slow or remote
//! source does not stall the frame), its `.asf`, `.amc` and `.bvh` files (or, where it has
//! none, its `.glb` and `.gltf` files; or the one glTF file the database names) then loaded
//! one by one;
//! with the `file_watcher` feature, listed again every few seconds so a file added to the
//! folder joins the database (Bevy's watcher reports changes to files already loaded, not new
//! ones). A folder whose files the database names ([`super::MotionDatabase::with_files`]) is
//! not listed: the web's asset reader (`HttpWasmAssetReader`) cannot list one.

use super::error::BuildError;
use super::loaders::{BvhAsset, ClipAsset, GltfMotionAsset, SkeletonAsset};
use crate::formats::gltf::GltfOptions;
use bevy::asset::{AssetPath, UntypedHandle};
use bevy::prelude::*;
use bevy::tasks::{Task, block_on, poll_once};
use std::path::PathBuf;

/// A listing of a folder's paths, running or done.
type Listing = Task<Result<Vec<PathBuf>, BuildError>>;

/// A database folder's files: being listed, or listed and loading.
pub(crate) enum FolderFiles {
    Listing(Listing),
    Listed {
        /// Each file loading on its own (one bad clip fails only itself), or why the folder
        /// could not be listed.
        files: Result<Vec<UntypedHandle>, BuildError>,
        /// The motion and skeleton files listed.
        paths: Vec<PathBuf>,
        /// A listing again, to notice files added (`file_watcher` only).
        again: Option<Listing>,
        listed_at: bevy::platform::time::Instant,
    },
}

impl FolderFiles {
    /// Moves a finished listing on to loading its files; the handles once there are some.
    pub(crate) fn poll(
        &mut self,
        server: &AssetServer,
        folder: &str,
        gltf: &GltfOptions,
    ) -> Option<&Result<Vec<UntypedHandle>, BuildError>> {
        if let FolderFiles::Listing(task) = self {
            let listed = block_on(poll_once(task))?;
            *self = listed_files(server, folder, listed, gltf);
        }
        match self {
            FolderFiles::Listed { files, .. } => Some(files),
            FolderFiles::Listing(_) => None,
        }
    }

    /// With `file_watcher`: lists the folder again every [`RELIST_SECONDS`]; `true` when the
    /// listing found motion or skeleton files it had not (they are loading now).
    pub(crate) fn added_files(
        &mut self,
        server: &AssetServer,
        folder: &str,
        gltf: &GltfOptions,
    ) -> bool {
        if !cfg!(feature = "file_watcher") {
            return false;
        }
        let FolderFiles::Listed {
            paths,
            again,
            listed_at,
            ..
        } = self
        else {
            return false;
        };
        match again {
            None => {
                if listed_at.elapsed().as_secs_f64() >= RELIST_SECONDS {
                    *again = Some(start_listing(server, folder));
                }
                false
            }
            Some(task) => {
                let Some(listed) = block_on(poll_once(task)) else {
                    return false;
                };
                let known = paths.clone();
                *again = None;
                *listed_at = bevy::platform::time::Instant::now();
                let Ok(listed) = listed else {
                    return false;
                };
                let wanted: Vec<PathBuf> =
                    listed.into_iter().filter(|p| kind(p).is_some()).collect();
                if wanted.iter().all(|p| known.contains(p)) {
                    return false;
                }
                *self = listed_files(server, folder, Ok(wanted), gltf);
                true
            }
        }
    }
}

/// How often a watched folder is listed again (s).
const RELIST_SECONDS: f64 = 2.0;

/// Starts listing `folder` on the IO task pool; where `named` names its files (paths within
/// it), those are the listing.
pub(crate) fn list_folder(server: &AssetServer, folder: &str, named: &[String]) -> FolderFiles {
    if named.is_empty() {
        return FolderFiles::Listing(start_listing(server, folder));
    }
    let dir = AssetPath::parse(folder).path().to_path_buf();
    let paths: Vec<PathBuf> = named.iter().map(|n| dir.join(n)).collect();
    FolderFiles::Listing(bevy::tasks::IoTaskPool::get().spawn(async move { Ok(paths) }))
}

fn start_listing(server: &AssetServer, folder: &str) -> Listing {
    use bevy::tasks::futures_lite::StreamExt;
    let server = server.clone();
    let folder = folder.to_string();
    bevy::tasks::IoTaskPool::get().spawn(async move {
        let path = AssetPath::parse(&folder).into_owned();
        if is_gltf_path(&folder) {
            // One file, not a folder: it is the listing.
            return Ok(vec![path.path().to_path_buf()]);
        }
        let fail = |reason: String| BuildError::ListFolder {
            folder: folder.clone(),
            reason,
        };
        let source = server
            .get_source(path.source().clone_owned())
            .map_err(|e| fail(e.to_string()))?;
        let mut stream = source
            .reader()
            .read_directory(path.path())
            .await
            .map_err(|e| fail(e.to_string()))?;
        let mut out = Vec::new();
        while let Some(p) = stream.next().await {
            out.push(p);
        }
        out.sort();
        Ok(out)
    })
}

/// Which kind of file a path is, by extension: `amc`, `asf`, `bvh`, `glb` or `gltf`.
fn kind(p: &std::path::Path) -> Option<&'static str> {
    let ext = p.extension()?.to_string_lossy().to_ascii_lowercase();
    ["amc", "asf", "bvh", "glb", "gltf"]
        .into_iter()
        .find(|k| *k == ext)
}

/// Whether a database "folder" names one glTF file instead (`MotionDatabase::gltf`).
pub(crate) fn is_gltf_path(folder: &str) -> bool {
    matches!(kind(AssetPath::parse(folder).path()), Some("glb" | "gltf"))
}

/// Starts loading every motion and skeleton file of a listing.
fn listed_files(
    server: &AssetServer,
    folder: &str,
    listed: Result<Vec<PathBuf>, BuildError>,
    gltf: &GltfOptions,
) -> FolderFiles {
    let source = AssetPath::parse(folder).source().clone_owned();
    let mut paths: Vec<PathBuf> = match &listed {
        Ok(l) => l.iter().filter(|p| kind(p).is_some()).cloned().collect(),
        Err(_) => Vec::new(),
    };
    // A folder with capture files is capture, whatever glTF files lie beside them (as
    // `mograph` reads it).
    if paths
        .iter()
        .any(|p| matches!(kind(p), Some("amc" | "asf" | "bvh")))
    {
        paths.retain(|p| !matches!(kind(p), Some("glb" | "gltf")));
    }
    let files = listed.map(|_| {
        paths
            .iter()
            .filter_map(|p| {
                let asset = AssetPath::from(p.clone()).with_source(source.clone());
                Some(match kind(p)? {
                    "amc" => server.load::<ClipAsset>(asset).untyped(),
                    "asf" => server.load::<SkeletonAsset>(asset).untyped(),
                    "bvh" => server.load::<BvhAsset>(asset).untyped(),
                    _ => {
                        let options = gltf.clone();
                        server
                            .load_builder()
                            .with_settings(move |s: &mut GltfOptions| *s = options.clone())
                            .load::<GltfMotionAsset>(asset)
                            .untyped()
                    }
                })
            })
            .collect()
    });
    FolderFiles::Listed {
        files,
        paths,
        again: None,
        listed_at: bevy::platform::time::Instant::now(),
    }
}
