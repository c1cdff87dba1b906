//! Saving and loading built graphs: a versioned envelope that records the hashes of the
//! database and the parameters, so a stale cache is detected and rebuilt.

use super::{GraphError, GraphParams, MotionGraph, build_graph};
use crate::database::{Database, Fnv};
use crate::formats::text::one_line;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The cache format version; files of another version are rejected (and rebuilt by
/// [`MotionGraph::load_or_build`]). 3: the database hash is taken over the clips' poses, not
/// their AMC channels (a version 2 file's hash could never match again).
pub const FORMAT_VERSION: u32 = 3;
const MAGIC: &str = "bevy_motion_graph/mgraph";

/// What a file holds beside its [`Header`] (read first, so a wrong version is named before the
/// graph is parsed).
#[derive(Deserialize)]
struct Envelope {
    database_hash: u64,
    params_hash: u64,
    graph: MotionGraph,
}

/// The whole file as written: the [`Header`]'s fields, then the [`Envelope`]'s with the graph
/// borrowed (a clone of a half-million-frame graph would double what saving it takes).
#[derive(Serialize)]
struct EnvelopeRef<'a> {
    magic: &'a str,
    version: u32,
    database_hash: u64,
    params_hash: u64,
    graph: &'a MotionGraph,
}

#[derive(Deserialize)]
struct Header {
    magic: String,
    version: u32,
}

/// Why a cached graph could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The reason.
        source: std::io::Error,
    },
    /// The bytes are not a motion graph file.
    #[error("not a bevy_motion_graph .mgraph file: {0}")]
    Format(String),
    /// The graph's parts do not fit together ([`MotionGraph::check_structure`]): read from a
    /// damaged or hand-edited file, or about to be written.
    #[error("inconsistent graph: {0}")]
    Inconsistent(String),
    /// A file of another format version.
    #[error(".mgraph format version {found}, this build reads version {expected}")]
    Version {
        /// The file's version.
        found: u32,
        /// The version this build writes.
        expected: u32,
    },
    /// Building the graph (when the cache was stale) failed.
    #[error(transparent)]
    Build(#[from] GraphError),
}

/// A stable hash of the parameters.
pub(crate) fn params_hash(p: &GraphParams) -> u64 {
    let mut h = Fnv::default();
    h.write(serde_json::to_string(p).unwrap_or_default().as_bytes());
    h.finish()
}

impl MotionGraph {
    /// Serialises the graph with its format version and hashes; a graph that
    /// [`MotionGraph::check_structure`] refuses is not written (it could not be read back).
    pub fn to_bytes(&self) -> Result<Vec<u8>, CacheError> {
        let env = self.envelope()?;
        serde_json::to_vec(&env).map_err(|e| CacheError::Inconsistent(e.to_string()))
    }

    /// What [`Self::to_bytes`] and [`Self::save`] write, once the graph is known to read back.
    fn envelope(&self) -> Result<EnvelopeRef<'_>, CacheError> {
        self.check_structure()
            .map_err(|e| CacheError::Inconsistent(one_line(&e.to_string())))?;
        Ok(EnvelopeRef {
            magic: MAGIC,
            version: FORMAT_VERSION,
            database_hash: self.database_hash,
            params_hash: params_hash(&self.params),
            graph: self,
        })
    }

    /// Reads a graph written by [`MotionGraph::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, CacheError> {
        let header: Header = serde_json::from_slice(bytes)
            .map_err(|e| CacheError::Format(one_line(&e.to_string())))?;
        if header.magic != MAGIC {
            return Err(CacheError::Format(one_line(&format!(
                "magic `{}`",
                header.magic
            ))));
        }
        if header.version != FORMAT_VERSION {
            return Err(CacheError::Version {
                found: header.version,
                expected: FORMAT_VERSION,
            });
        }
        let env: Envelope = serde_json::from_slice(bytes)
            .map_err(|e| CacheError::Format(one_line(&e.to_string())))?;
        let g = env.graph;
        if env.params_hash != params_hash(&g.params) || env.database_hash != g.database_hash {
            return Err(CacheError::Format("hashes do not match the content".into()));
        }
        g.check_structure()
            .map_err(|e| CacheError::Inconsistent(one_line(&e.to_string())))?;
        Ok(g)
    }

    /// Writes the graph to `path` (conventionally `*.mgraph`), the bytes of
    /// [`Self::to_bytes`]. They are streamed to a file beside `path` that is renamed over it
    /// when complete: the file of a 500,000-frame graph is 0.7 GB, which a buffer in memory
    /// would add to the build's peak, and a failed write leaves what was at `path` as it was.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), CacheError> {
        let path = path.as_ref();
        let env = self.envelope()?;
        let io = |source| CacheError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        let partial = std::path::PathBuf::from(partial);
        let written = std::fs::File::create(&partial).and_then(|file| {
            let mut out = std::io::BufWriter::new(file);
            serde_json::to_writer(&mut out, &env)?;
            out.into_inner().map_err(|e| e.into_error())?.sync_all()
        });
        if let Err(e) = written.and_then(|()| std::fs::rename(&partial, path)) {
            let _ = std::fs::remove_file(&partial);
            return Err(io(e));
        }
        Ok(())
    }

    /// Reads a graph from `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, CacheError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| CacheError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes)
    }

    /// Whether this graph was built from exactly `db` with exactly `params` (compared in the
    /// database's frames, as [`GraphParams::for_database`] gives them).
    pub fn is_current(&self, db: &Database, params: &GraphParams) -> bool {
        let params = &params.for_database(db);
        self.params == *params
            && params_hash(&self.params) == params_hash(params)
            && self.database_hash == db.content_hash()
    }

    /// Loads the cache at `path` if it is current for `db` and `params`; otherwise builds the
    /// graph and writes the cache. Returns the graph and whether it was (re)built.
    pub fn load_or_build(
        path: impl AsRef<Path>,
        db: &Database,
        params: &GraphParams,
    ) -> Result<(Self, bool), CacheError> {
        let path = path.as_ref();
        if let Ok(g) = Self::load(path)
            && g.is_current(db, params)
        {
            return Ok((g, false));
        }
        let g = build_graph(db, params)?;
        g.save(path)?;
        Ok((g, true))
    }
}
