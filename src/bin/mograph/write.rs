//! Writing motion in the format its file name asks for, whatever format the database was read
//! from: `.amc` (with the `.asf` beside it when the skeleton came from BVH) or `.bvh` (in a BVH
//! database's own hierarchy and units; an Acclaim or glTF skeleton's in centimetres) or `.glb`
//! (the skeleton, a skinned mannequin and the motion as glTF 2.0).

use crate::Failure;
use bevy_motion_graph::clip::Clip;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::bvh::{acclaim_to_bvh, poses_to_bvh};
use bevy_motion_graph::formats::{Amc, write_amc_with, write_asf, write_bvh};
use std::path::Path;

/// The formats `--out` may name.
pub(crate) const FORMATS: &str = ".amc, .bvh or .glb";

/// The lower-cased extension of `path`.
pub(crate) fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// Refuses an `--out` whose extension names no format written, before any work is done.
pub(crate) fn check_out(out: &Path) -> Result<(), Failure> {
    match extension(out).as_str() {
        "amc" | "bvh" | "glb" => Ok(()),
        other => Err(Failure(format!(
            "{}: cannot write .{other} motion (the extension names the format: {FORMATS})",
            out.display()
        ))),
    }
}

/// Writes `clip` (of `db`'s skeleton) to `out`; `decimals` rounds AMC values (`None`: exact).
/// AMC (and a BVH database's BVH) are written from `channels` where the clip was read with
/// them (a conversion: the file's own values, exactly), else from the poses, with `comments`
/// in an AMC's header. Returns a description of what was written.
pub(crate) fn write_motion(
    db: &Database,
    clip: &Clip,
    channels: Option<&Amc>,
    comments: &[String],
    out: &Path,
    decimals: Option<usize>,
) -> Result<String, Failure> {
    check_out(out)?;
    let save = |path: &Path, text: String| {
        std::fs::write(path, text)
            .map_err(|e| Failure(format!("{}: cannot write: {e}", path.display())))
    };
    // Every format gets the motion an .amc of it plays: the poses as the bones' dofs hold them
    // (a blend's slerp turns a one-dof knee a little about its other axes, too). A clip read
    // with its channels is already that; a database without an Acclaim skeleton plays its
    // poses as they are.
    let (made, decoded);
    let (amc, played) = match (channels, db.acclaim()) {
        (Some(amc), _) => (Some(amc), clip),
        (None, Some(asf)) => {
            let mut amc = Amc::from_poses(asf, &clip.poses(), clip.fps, &clip.name);
            amc.comments.extend_from_slice(comments);
            made = amc;
            decoded = made.to_clip(asf);
            (Some(&made), &decoded)
        }
        (None, None) => (None, clip),
    };
    if extension(out) == "glb" {
        let poses = played.poses();
        let mesh = bevy_motion_graph::mannequin::mannequin(&db.skeleton);
        let bytes = bevy_motion_graph::formats::gltf::write_glb(
            &db.skeleton,
            &mesh,
            &poses,
            clip.fps,
            &clip.name,
        );
        std::fs::write(out, bytes)
            .map_err(|e| Failure(format!("{}: cannot write: {e}", out.display())))?;
        return Ok(format!(
            "{} (glTF: {} joints, skinned mannequin, {} keys)",
            out.display(),
            db.skeleton.joint_count(),
            poses.len()
        ));
    }
    // A database read from glTF has no Acclaim skeleton: .bvh is written from its poses (the
    // core), .amc would need an .asf made up for it.
    let (Some(amc), Some(acclaim)) = (amc, db.acclaim()) else {
        if extension(out) == "bvh" {
            let bvh = poses_to_bvh(&db.skeleton, &played.poses(), clip.fps)
                .map_err(|e| Failure(format!("{}: {e}", out.display())))?;
            save(out, write_bvh(&bvh))?;
            return Ok(format!(
                "{} (BVH, {} joints, centimetres)",
                out.display(),
                bvh.joints.len()
            ));
        }
        return Err(Failure(format!(
            "{}: the database has no Acclaim skeleton to write .amc with (write .bvh or .glb)",
            out.display()
        )));
    };
    if extension(out) == "bvh" {
        let (bvh, unit) = match &db.bvh {
            Some(b) => (
                b.to_bvh(amc)
                    .map_err(|e| Failure(format!("{}: {e}", out.display())))?,
                b.unit.clone(),
            ),
            None => (
                acclaim_to_bvh(acclaim, played)
                    .map_err(|e| Failure(format!("{}: {e}", out.display())))?,
                "centimetres".to_string(),
            ),
        };
        save(out, write_bvh(&bvh))?;
        return Ok(format!(
            "{} (BVH, {} joints, {unit})",
            out.display(),
            bvh.joints.len()
        ));
    }
    let text = write_amc_with(amc, acclaim, decimals)
        .map_err(|e| Failure(format!("{}: {e}", out.display())))?;
    save(out, text)?;
    if db.bvh.is_some() {
        let asf = out.with_extension("asf");
        save(&asf, write_asf(acclaim))?;
        return Ok(format!("{} and {}", out.display(), asf.display()));
    }
    Ok(out.display().to_string())
}
