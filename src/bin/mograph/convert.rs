//! `mograph convert`: a clip in another format, with the same world joint positions.

use crate::Failure;
use crate::write::{extension, write_motion};
use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::read_bvh;
use std::path::Path;

pub(crate) fn convert(
    skeleton: Option<&Path>,
    motion: &Path,
    scale: Option<f64>,
    out: &Path,
) -> Result<String, Failure> {
    let from = extension(motion);
    let to = extension(out);
    if !matches!(
        (from.as_str(), to.as_str()),
        ("amc", "bvh") | ("bvh", "amc")
    ) {
        return Err(Failure(format!(
            "{}: cannot convert .{from} to .{to} (.amc to .bvh, or .bvh to .amc)",
            out.display()
        )));
    }
    let scale = crate::checked_scale(scale)?;
    let name = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let db = if from == "bvh" {
        if skeleton.is_some() {
            return Err(Failure(
                "--skeleton is for .amc motions; a .bvh holds its own".into(),
            ));
        }
        let bvh = read_bvh(motion)?;
        Database::from_bvh(vec![(name, bvh)], scale)
            .map_err(|e| Failure(format!("{}: {e}", motion.display())))?
    } else {
        let (s, clip) = crate::read_acclaim_motion(skeleton, motion, scale)?;
        Database::new(s, vec![clip]).map_err(|e| Failure(format!("{}: {e}", motion.display())))?
    };
    let clip = &db.clips[0];
    let written = write_motion(&db, clip, out, None)?;
    Ok(format!(
        "wrote {written}: {} frames at {:.3} fps\n",
        clip.frame_count(),
        clip.fps
    ))
}
