//! `mograph convert`: a clip in another format, with the same world joint positions.

use crate::Failure;
use crate::write::{extension, write_motion};
use bevy_motion_graph::clip::DEFAULT_FPS;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::{find_skeleton_for, read_amc, read_asf, read_bvh};
use std::path::Path;

pub(crate) fn convert(
    skeleton: Option<&Path>,
    motion: &Path,
    scale: Option<f64>,
    out: &Path,
) -> Result<String, Failure> {
    let from = extension(motion);
    let to = extension(out);
    if from == to
        || !matches!(
            (from.as_str(), to.as_str()),
            ("amc", "bvh") | ("bvh", "amc")
        )
    {
        return Err(Failure(format!(
            "{}: cannot convert .{from} to .{to} (.amc to .bvh, or .bvh to .amc)",
            out.display()
        )));
    }
    if let Some(s) = scale
        && !(s.is_finite() && s > 0.0)
    {
        return Err(Failure(format!("--scale must be positive, got {s}")));
    }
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
        if scale.is_some() {
            return Err(Failure(
                "--scale is for .bvh motions; an .asf states its own units".into(),
            ));
        }
        let skeleton = match skeleton {
            Some(p) => p.to_path_buf(),
            None => find_skeleton_for(motion)?,
        };
        let s = read_asf(&skeleton)?;
        let clip = read_amc(motion, &s, DEFAULT_FPS)?;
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
