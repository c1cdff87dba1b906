//! `mograph convert`: a clip in another format (`.amc`, `.bvh`, `.glb`), with the same world
//! joint positions, or onto another skeleton (`--onto`).

use crate::write::{extension, write_motion};
use crate::{Failure, OntoArgs};
use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::read_bvh;
use std::path::Path;

pub(crate) fn convert(
    skeleton: Option<&Path>,
    motion: &Path,
    scale: Option<f64>,
    out: &Path,
    onto: &OntoArgs,
) -> Result<String, Failure> {
    let from = extension(motion);
    let to = extension(out);
    if let Some(rig) = &onto.onto {
        return convert_onto(skeleton, motion, scale, out, rig, onto);
    }
    if !matches!(
        (from.as_str(), to.as_str()),
        ("amc", "bvh") | ("bvh", "amc") | ("amc" | "bvh", "glb")
    ) {
        return Err(Failure(format!(
            "{}: cannot convert .{from} to .{to} (.amc to .bvh or .glb, or .bvh to .amc or .glb)",
            out.display()
        )));
    }
    let scale = crate::checked_scale(scale)?;
    let name = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (db, channels) = if from == "bvh" {
        if skeleton.is_some() {
            return Err(Failure(
                "--skeleton is for .amc motions; a .bvh holds its own".into(),
            ));
        }
        let bvh = read_bvh(motion)?;
        let db = Database::from_bvh(vec![(name.clone(), bvh.clone())], scale)
            .map_err(|e| Failure(format!("{}: {e}", motion.display())))?;
        // The file's own channels, so AMC and BVH out are written from them, exactly.
        let channels = db.bvh.as_ref().map(|m| m.channels(&bvh, &name)).transpose();
        let channels = channels.map_err(|e| Failure(format!("{}: {e}", motion.display())))?;
        (db, channels)
    } else {
        let (s, amc) = crate::read_acclaim_motion(skeleton, motion, scale)?;
        let clip = amc.to_clip(&s);
        let db = Database::from_acclaim(s, vec![clip])
            .map_err(|e| Failure(format!("{}: {e}", motion.display())))?;
        (db, Some(amc))
    };
    let clip = &db.clips[0];
    let written = write_motion(&db, clip, channels.as_ref(), &[], out, None)?;
    Ok(format!(
        "wrote {written}: {} frames at {:.3} fps\n",
        clip.frame_count(),
        clip.fps
    ))
}

/// `convert --onto RIG`: one clip retargeted onto another skeleton, written in `out`'s format.
fn convert_onto(
    skeleton: Option<&Path>,
    motion: &Path,
    scale: Option<f64>,
    out: &Path,
    rig: &Path,
    onto: &OntoArgs,
) -> Result<String, Failure> {
    crate::write::check_out(out)?;
    let pairs = crate::onto::parse_pairs(&onto.map)?;
    let rig = crate::onto::read_rig(rig, crate::checked_scale(onto.onto_scale)?)?;
    let scale = crate::checked_scale(scale)?;
    let name = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (source, clip) = if extension(motion) == "bvh" {
        let db = Database::from_bvh(vec![(name.clone(), read_bvh(motion)?)], scale)
            .map_err(|e| Failure(format!("{}: {e}", motion.display())))?;
        (db.skeleton, db.clips.into_iter().next())
    } else {
        let (s, c) = crate::read_acclaim_motion(skeleton, motion, scale)?;
        let c = c.to_clip(&s);
        (s.skeleton().clone(), Some(c))
    };
    let clip = clip.ok_or_else(|| Failure(format!("{}: no frames", motion.display())))?;
    let poses = clip.poses();
    let (retargeted, said) =
        crate::onto::onto(&source, &poses, clip.fps, &rig, &pairs, false, &name)?;
    let written = crate::onto::write_onto(&rig, &retargeted, &[], out)?;
    Ok(format!(
        "wrote {written}: {} frames at {:.3} fps, {said}\n",
        retargeted.frame_count(),
        retargeted.fps
    ))
}
