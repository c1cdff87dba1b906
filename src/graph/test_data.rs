//! Small databases for the graph module's unit tests.

use crate::clip::Clip;
use crate::database::Database;

/// ~1,500 frames of the sample: the first 500 frames of three clips.
pub(crate) fn small_db() -> Database {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/sample");
    let db = Database::load_dir(&dir, None, 120.0).unwrap();
    let clips = db
        .clips
        .iter()
        .take(3)
        .map(|c| Clip::from_poses(c.name.clone(), c.fps, &c.poses()[..500]))
        .collect();
    Database::from_acclaim(db.asf.expect("the sample is Acclaim"), clips).unwrap()
}
