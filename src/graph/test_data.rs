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
        .map(|c| {
            let w = c.channels_per_frame();
            Clip::from_channels(
                c.name.clone(),
                w,
                c.data()[..500 * w].to_vec(),
                c.fps,
                c.angle_unit,
            )
            .unwrap()
        })
        .collect();
    Database::new(db.skeleton, clips).unwrap()
}
