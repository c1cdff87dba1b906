//! `--onto RIG`: motion written for another skeleton (`synth`, `convert`), through
//! [`bevy_motion_graph::retarget`].

use crate::Failure;
use crate::write::extension;
use bevy_motion_graph::clip::Clip;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::{read_asf, read_bvh, write_asf};
use bevy_motion_graph::retarget::{
    GroundOptions, JointMap, Retarget, planted_toe_height, reference_pose, retarget_motion,
};
use bevy_motion_graph::skeleton::{Pose, Skeleton};
use std::path::Path;

/// A skeleton that receives motion: its database (for writing in its format and units), the
/// pose its rotations are measured from, and where its toes stand (from its own motion, for a
/// `.bvh` rig).
pub(crate) struct Rig {
    pub(crate) db: Database,
    reference: Pose,
    toe_height: Option<f32>,
}

/// Reads `--onto RIG`: an `.asf` or a `.bvh` (its hierarchy and units; `scale` metres per unit,
/// else guessed).
pub(crate) fn read_rig(path: &Path, scale: Option<f64>) -> Result<Rig, Failure> {
    match extension(path).as_str() {
        "asf" => {
            let skeleton = read_asf(path)?;
            Ok(Rig {
                reference: Pose::rest(&skeleton),
                db: Database {
                    skeleton: skeleton.skeleton().clone(),
                    asf: Some(skeleton),
                    clips: Vec::new(),
                    bvh: None,
                },
                toe_height: None,
            })
        }
        "bvh" => {
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let db = Database::from_bvh(vec![(name, read_bvh(path)?)], scale)
                .map_err(|e| Failure(format!("{}: {e}", path.display())))?;
            let clip = &db.clips[0];
            let poses: Vec<Pose> = clip.poses();
            Ok(Rig {
                reference: reference_pose(&db.skeleton, &poses),
                toe_height: planted_toe_height(&db.skeleton, &poses, clip.fps),
                db,
            })
        }
        other => Err(Failure(format!(
            "{}: --onto takes an .asf or a .bvh skeleton, not .{other}",
            path.display()
        ))),
    }
}

/// Parses `--map SOURCE=TARGET` pairs (an empty SOURCE leaves the target bone at rest).
pub(crate) fn parse_pairs(pairs: &[String]) -> Result<Vec<(String, String)>, Failure> {
    pairs
        .iter()
        .map(|p| match p.split_once('=') {
            Some((s, t)) if !t.trim().is_empty() => {
                Ok((s.trim().to_string(), t.trim().to_string()))
            }
            _ => Err(Failure(format!(
                "--map {p}: expected SOURCE=TARGET bone names (SOURCE may be empty)"
            ))),
        })
        .collect()
}

/// `poses` of `source` at `fps`, retargeted onto `rig` (its feet planted by the cleanup unless
/// `no_cleanup`) as a clip named `name`, with a line saying what was done.
pub(crate) fn onto(
    source: &Skeleton,
    source_poses: &[Pose],
    fps: f64,
    rig: &Rig,
    pairs: &[(String, String)],
    no_cleanup: bool,
    name: &str,
) -> Result<(Clip, String), Failure> {
    let target = &rig.db.skeleton;
    let map = JointMap::new(source, target, pairs).map_err(|e| Failure(e.to_string()))?;
    let mapped = map.mapped();
    let retarget = Retarget::with_references(
        source,
        &reference_pose(source, source_poses),
        target,
        &rig.reference,
        map,
    );
    let motion = retarget_motion(
        &retarget,
        source_poses,
        fps,
        GroundOptions {
            toe_height: rig.toe_height,
            no_cleanup,
        },
    );
    if motion
        .poses
        .iter()
        .any(|p| !p.root_translation.is_finite() || p.rotations.iter().any(|q| !q.is_finite()))
    {
        return Err(Failure(
            "the retargeted motion is not finite; nothing written".into(),
        ));
    }
    let clip = Clip::from_poses(name, fps, &motion.poses);
    let said = format!(
        "onto `{}`: {mapped} of {} bones mapped, root travel x{:.3} (leg lengths), feet {}",
        target.name,
        target.bone_count(),
        retarget.scale,
        motion.feet.len()
    );
    Ok((clip, said))
}

/// Writes `clip` for `rig` to `out` (an AMC header's `comments` with it); an `.amc` gets the
/// rig's `.asf` beside it.
pub(crate) fn write_onto(
    rig: &Rig,
    clip: &Clip,
    comments: &[String],
    out: &Path,
) -> Result<String, Failure> {
    let written = crate::write::write_motion(&rig.db, clip, None, comments, out, Some(6))?;
    if let (Some(skeleton), "amc", None) = (&rig.db.asf, extension(out).as_str(), &rig.db.bvh) {
        let asf = out.with_extension("asf");
        std::fs::write(&asf, write_asf(skeleton))
            .map_err(|e| Failure(format!("{}: cannot write: {e}", asf.display())))?;
        return Ok(format!("{written} and {}", asf.display()));
    }
    Ok(written)
}
