//! `mograph inspect`, `fk` and `generate-sample`: looking at files, and making the sample.

use crate::Failure;
use bevy_motion_graph::database::is_gltf_file;
use bevy_motion_graph::formats::Asf;
use bevy_motion_graph::formats::bvh::fk::{BvhPose, bvh_forward_kinematics};
use bevy_motion_graph::formats::gltf::GltfOptions;
use bevy_motion_graph::formats::{Bvh, find_skeleton_for, read_amc, read_asf, read_bvh};
use bevy_motion_graph::formats::{IN_PLACE_SPEED, root_ground_speed};
use bevy_motion_graph::skeleton::{JointTransforms, forward_kinematics};
use std::fmt::Write as _;
use std::path::Path;

pub(crate) fn is_asf(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("asf"))
}

pub(crate) fn skeleton_summary(path: &Path, s: &Asf, json: bool) -> String {
    let dof: usize = s.bones.iter().map(|b| b.dof.len()).sum();
    if json {
        crate::json_line(serde_json::json!({
            "kind": "skeleton",
            "file": path.display().to_string(),
            "name": s.name,
            "version": s.version,
            "bones": s.bones.len(),
            "joints": s.joint_count(),
            "dof": dof,
            "root_channels": s.root.order.len(),
            "channels": s.channel_count(),
            "units": {"mass": s.units.mass, "length": s.units.length,
                      "angle": format!("{:?}", s.units.angle).to_lowercase()},
            "metres_per_unit": s.scale,
        }))
    } else {
        let mut out = String::new();
        let _ = writeln!(out, "skeleton {} ({})", path.display(), s.name);
        let _ = writeln!(
            out,
            "  bones {}  dof {} (+{} root channels = {} per frame)",
            s.bones.len(),
            dof,
            s.root.order.len(),
            s.channel_count()
        );
        let _ = writeln!(
            out,
            "  units length {} ({:.6} m per unit), angle {:?}",
            s.units.length, s.scale, s.units.angle
        );
        out
    }
}

/// A glTF file as motion: its skeleton's joints and each animation's clip.
fn gltf_summary(path: &Path, json: bool, options: &GltfOptions) -> Result<String, Failure> {
    let m = bevy_motion_graph::formats::gltf::read_gltf(path, options)
        .map_err(|e| Failure(e.to_string()))?;
    let kept: Vec<&str> = (1..m.skeleton.joint_count())
        .map(|j| m.skeleton.joint_name(j))
        .filter(|n| !n.contains('>'))
        .collect();
    let clips: Vec<GltfClip> = m
        .clips
        .iter()
        .zip(&m.from_feet)
        .map(|(c, &from_feet)| GltfClip::of(c, m.fps, from_feet))
        .collect();
    if json {
        return Ok(crate::json_line(serde_json::json!({
            "kind": "gltf",
            "file": path.display().to_string(),
            "joints": m.skeleton.joint_count(),
            "root": m.skeleton.name,
            "joints_kept": kept,
            "joints_dropped": m.dropped_joints,
            "skipped": m.skipped,
            "fps": m.fps,
            "clips": clips.iter().map(|c| serde_json::json!({
                "name": c.name, "frames": c.frames, "seconds": c.seconds,
                "root_speed": c.root_speed, "in_place": c.in_place(),
                "travel_from_feet": c.from_feet,
            })).collect::<Vec<_>>(),
        })));
    }
    let mut s = format!(
        "{}: glTF skin from `{}`, {} joints; {} clip{} at {} fps\n",
        path.display(),
        m.skeleton.name,
        m.skeleton.joint_count(),
        clips.len(),
        if clips.len() == 1 { "" } else { "s" },
        m.fps
    );
    if !m.dropped_joints.is_empty() {
        let _ = writeln!(
            s,
            "  {} joint{} dropped (above the root, or a rig's helpers; --keep-all-joints keeps \
             them): {}",
            m.dropped_joints.len(),
            if m.dropped_joints.len() == 1 { "" } else { "s" },
            m.dropped_joints.join(", ")
        );
    }
    for line in &m.skipped {
        let _ = writeln!(s, "  not read: {line}");
    }
    for c in &clips {
        let travel = if c.from_feet {
            format!(
                "in place in the file; its feet carry it {:.2} m/s",
                c.root_speed
            )
        } else if c.in_place() {
            "in place (the root does not travel, nor do its feet carry it)".to_string()
        } else {
            format!("the root travels {:.2} m/s", c.root_speed)
        };
        let _ = writeln!(
            s,
            "  {}: {} frames, {:.2} s, {travel}",
            c.name, c.frames, c.seconds
        );
    }
    Ok(s)
}

/// What `inspect` says of one clip of a glTF file.
struct GltfClip {
    name: String,
    frames: usize,
    seconds: f64,
    /// The root's ground path length per second (m/s), as read (with travel from the feet
    /// where the file has the clip in place).
    root_speed: f64,
    /// In place in the file; the travel is its feet's.
    from_feet: bool,
}

impl GltfClip {
    fn of(clip: &bevy_motion_graph::Clip, fps: f64, from_feet: bool) -> Self {
        Self {
            name: clip.name.clone(),
            frames: clip.frame_count(),
            seconds: clip.frame_count() as f64 / fps,
            root_speed: root_ground_speed(clip),
            from_feet,
        }
    }

    /// In place in the file (travel from the feet, or none at all).
    fn in_place(&self) -> bool {
        self.from_feet || self.root_speed < IN_PLACE_SPEED
    }
}

pub(crate) fn inspect(
    file: &Path,
    skeleton: Option<&Path>,
    fps: f64,
    json: bool,
    gltf: &GltfOptions,
) -> Result<String, Failure> {
    if is_gltf_file(file) {
        return gltf_summary(file, json, gltf);
    }
    if is_asf(file) {
        let s = read_asf(file)?;
        return Ok(skeleton_summary(file, &s, json));
    }
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"))
    {
        return Ok(bvh_summary(file, &read_bvh(file)?, json));
    }
    crate::check_fps(fps)?;
    let skeleton_path = match skeleton {
        Some(p) => p.to_path_buf(),
        None => find_skeleton_for(file)?,
    };
    let s = read_asf(&skeleton_path)?;
    let clip = read_amc(file, &s, fps)?;
    let bones = 1 + s.bones.iter().filter(|b| !b.dof.is_empty()).count();
    Ok(if json {
        crate::json_line(serde_json::json!({
            "kind": "clip",
            "file": file.display().to_string(),
            "skeleton": skeleton_path.display().to_string(),
            "frames": clip.frame_count(),
            "first_frame": clip.first_frame,
            "fps": clip.fps,
            "seconds": clip.duration_s(),
            "bones": bones,
            "channels": clip.channels_per_frame(),
            "angle": format!("{:?}", clip.angle_unit).to_lowercase(),
        }))
    } else {
        format!(
            "clip {} (skeleton {})\n  frames {} ({} to {})  {:.3} s at {} fps\n  bones with channels {} (root included), {} channels per frame\n",
            file.display(),
            skeleton_path.display(),
            clip.frame_count(),
            clip.first_frame,
            clip.first_frame + clip.frame_count() as i64 - 1,
            clip.duration_s(),
            clip.fps,
            bones,
            clip.channels_per_frame()
        )
    })
}

pub(crate) fn fk(
    skeleton: Option<&Path>,
    motion: &Path,
    scale: Option<f64>,
    frame: usize,
    json: bool,
) -> Result<String, Failure> {
    if motion
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"))
    {
        return bvh_fk(motion, scale, frame, json);
    }
    let (s, clip) = crate::read_acclaim_motion(skeleton, motion, scale)?;
    if frame >= clip.frame_count() {
        return Err(Failure(format!(
            "{}: frame {frame} is out of range: the clip has {} frames (0 to {})",
            motion.display(),
            clip.frame_count(),
            clip.frame_count() - 1
        )));
    }
    let pose = clip.to_clip(&s).pose(frame);
    let mut out = JointTransforms::default();
    forward_kinematics(&s, &pose, &mut out);
    let names: Vec<&str> = (0..s.joint_count()).map(|j| s.joint_name(j)).collect();
    all_finite(
        motion,
        frame,
        &names,
        out.positions.iter().map(|p| p.as_dvec3().to_array()),
    )?;
    let mut text = String::new();
    if json {
        // Through serde, so any bone name comes out as valid JSON.
        let joints: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .zip(&out.positions)
            .map(|(name, p)| (name.to_string(), serde_json::json!([p.x, p.y, p.z])))
            .collect();
        text = crate::json_line(serde_json::json!({ "joints": joints }));
    } else {
        for j in 0..s.joint_count() {
            let p = out.positions[j];
            let _ = writeln!(
                text,
                "{:<10} {:>10.5} {:>10.5} {:>10.5}",
                s.joint_name(j),
                p.x,
                p.y,
                p.z
            );
        }
    }
    Ok(text)
}

/// The most minutes `generate-sample --minutes` writes (a week of motion; about 60 GB of text
/// at 30 fps).
const MAX_MINUTES: f64 = 10_080.0;

pub(crate) fn generate_minutes(
    dir: &Path,
    minutes: f64,
    fps: f64,
    seed: u64,
) -> Result<String, Failure> {
    if !(minutes.is_finite() && minutes > 0.0 && minutes <= MAX_MINUTES) {
        return Err(Failure(format!(
            "--minutes must be in (0, {MAX_MINUTES}], got {}",
            crate::shown(minutes)
        )));
    }
    crate::check_fps(fps)?;
    let (files, frames) = bevy_motion_graph::sample::write_minutes(dir, minutes, fps, seed)
        .map_err(|e| Failure(format!("{}: cannot write the sample: {e}", dir.display())))?;
    Ok(format!(
        "wrote {} clips and sample.asf to {} ({frames} frames at {fps} fps, {:.1} minutes)\n",
        files.len() - 1,
        dir.display(),
        frames as f64 / fps / 60.0
    ))
}

pub(crate) fn generate(dir: &Path, seed: u64) -> Result<String, Failure> {
    let files = bevy_motion_graph::sample::write_sample(dir, seed)
        .map_err(|e| Failure(format!("{}: cannot write the sample: {e}", dir.display())))?;
    let mut text = String::new();
    for f in files {
        let _ = writeln!(text, "wrote {}", f.display());
    }
    Ok(text)
}

/// `inspect` on a `.bvh`: the hierarchy's size and the motion's length and rate (lengths stay
/// in the file's units, which BVH does not state).
fn bvh_summary(path: &Path, b: &Bvh, json: bool) -> String {
    let frames = b.frame_count();
    let seconds = frames as f64 * b.frame_time;
    let end_sites = b.joints.iter().filter(|j| j.end_site.is_some()).count();
    let root = b.joints.first().map_or("", |j| j.name.as_str());
    let unit = b.guess_unit();
    if json {
        crate::json_line(serde_json::json!({
            "kind": "bvh",
            "file": path.display().to_string(),
            "root": root,
            "joints": b.joints.len(),
            "end_sites": end_sites,
            "channels": b.channel_count(),
            "frames": frames,
            "frame_time": b.frame_time,
            "fps": b.fps(),
            "seconds": seconds,
            "pose_height": b.pose_height(),
            "guessed_unit": unit.map(|u| u.name),
            "metres_per_unit": unit.map(|u| u.metres),
        }))
    } else {
        format!(
            "bvh {} (root {root})\n  joints {} (+{end_sites} end sites), {} channels per frame\n  frames {frames}  {seconds:.3} s at {:.3} fps\n  first frame {:.3} units tall: {}\n",
            path.display(),
            b.joints.len(),
            b.channel_count(),
            b.fps(),
            b.pose_height(),
            match unit {
                Some(u) => format!("{} guessed ({} m per unit)", u.name, u.metres),
                None => "no unit can be guessed".into(),
            }
        )
    }
}

/// `fk` on a `.bvh`: world joint positions of one frame in metres, keyed by the file's joint
/// names (the root included), at `--scale` or the guessed unit.
/// Every joint position is a finite number, or the command fails naming the first that is not:
/// finite inputs can still overflow (a bone `length 1e308`, a value of `1e41`).
fn all_finite(
    file: &Path,
    frame: usize,
    names: &[&str],
    positions: impl IntoIterator<Item = [f64; 3]>,
) -> Result<(), Failure> {
    match names
        .iter()
        .zip(positions)
        .find(|(_, p)| !p.iter().all(|v| v.is_finite()))
    {
        Some((name, _)) => Err(Failure(format!(
            "{}: frame {frame}: the position of `{}` is not a finite number (a bone length or channel value too large to pose)",
            file.display(),
            name.escape_debug()
        ))),
        None => Ok(()),
    }
}

fn bvh_fk(motion: &Path, scale: Option<f64>, frame: usize, json: bool) -> Result<String, Failure> {
    let b = read_bvh(motion)?;
    let metres = match crate::checked_scale(scale)? {
        Some(s) => s,
        None => b.guess_unit().map(|u| u.metres).ok_or_else(|| {
            Failure(format!(
                "{}: the first frame has no height to guess a unit from; give --scale",
                motion.display()
            ))
        })?,
    };
    let frames = b.frame_count();
    if frame >= frames {
        return Err(Failure(format!(
            "{}: frame {frame} is out of range: the file has {frames} frames{}",
            motion.display(),
            if frames > 0 {
                format!(" (0 to {})", frames - 1)
            } else {
                String::new()
            }
        )));
    }
    let mut pose = BvhPose::default();
    bvh_forward_kinematics(&b, frame, &mut pose);
    let names: Vec<&str> = b.joints.iter().map(|j| j.name.as_str()).collect();
    let metric: Vec<_> = pose.positions.iter().map(|p| *p * metres).collect();
    all_finite(motion, frame, &names, metric.iter().map(|p| p.to_array()))?;
    let mut text = String::new();
    if json {
        let joints: serde_json::Map<String, serde_json::Value> = b
            .joints
            .iter()
            .zip(&pose.positions)
            .map(|(j, p)| {
                let m = *p * metres;
                (j.name.clone(), serde_json::json!([m.x, m.y, m.z]))
            })
            .collect();
        text = crate::json_line(serde_json::json!({ "joints": joints, "metres_per_unit": metres }));
    } else {
        for (j, p) in b.joints.iter().zip(&pose.positions) {
            let m = *p * metres;
            let _ = writeln!(
                text,
                "{:<14} {:>10.5} {:>10.5} {:>10.5}",
                j.name, m.x, m.y, m.z
            );
        }
    }
    Ok(text)
}
