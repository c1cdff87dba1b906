//! A game character as its own motion database: `tests/fixtures/cmu16_character.glb`, six clips
//! cut from CMU subject 16 at 30 fps (idle, walk, jog, run, turn_left, jump) and exported by
//! Blender under a control rig's ten helper bones (`tools/blender-rig/make-character.sh`). The
//! helpers are dropped, every clip keeps a node of the graph, a long random walk plays every
//! clip as smoothly as the clips themselves, asked ground speeds are reached, and the same
//! clips made in place walk from their feet.

mod common;

use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::gltf::{GltfOptions, parse_gltf, read_gltf};
use bevy_motion_graph::formats::root_ground_speed;
use bevy_motion_graph::graph::{GraphParams, MotionGraph, build_graph};
use bevy_motion_graph::stats::quantile;
use bevy_motion_graph::synthesis::{
    GroundPath, PoseTable, SynthesisOptions, Synthesized, ground_speeds, motion_stats, synthesize,
};
use std::path::PathBuf;

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cmu16_character.glb")
}

/// A third party's kind of download (`tools/blender-rig/make-draco-character.sh`): idle, walk
/// and run from the same capture at 24 fps, the mesh Draco-compressed.
fn draco_fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cmu16_draco_character.glb")
}

fn character() -> (Database, MotionGraph) {
    character_of(fixture())
}

fn character_of(file: PathBuf) -> (Database, MotionGraph) {
    let db = Database::load_gltf(&[file], &GltfOptions::default()).unwrap();
    let g = build_graph(&db, &GraphParams::default()).unwrap();
    (db, g)
}

fn walk(db: &Database, g: &MotionGraph, seconds: f64, speed: Option<f64>) -> Synthesized {
    let t = PoseTable::new(db);
    synthesize(
        db,
        g,
        &t,
        &SynthesisOptions {
            frames: (seconds * t.fps) as usize,
            seed: Some(3),
            speed,
            ..Default::default()
        },
    )
}

/// The skin lists 41 bones; the ten a control rig adds (IK controls and poles under `Master`,
/// foot-roll cursors under the feet, a spine mechanism bone) weight no vertex and are dropped,
/// and the body's 31 joints are CMU's.
#[test]
fn the_character_reads_without_its_control_rig() {
    let m = read_gltf(fixture(), &GltfOptions::default()).unwrap();
    let names: Vec<&str> = m.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        ["idle", "jog", "jump", "run", "turn_left", "walk"],
        "one clip per animation, by name"
    );
    assert_eq!(m.fps, 30.0);
    let mut dropped = m.dropped_joints.clone();
    dropped.sort();
    assert_eq!(
        dropped,
        [
            "Ctrl_Foot_IK.L",
            "Ctrl_Foot_IK.R",
            "Ctrl_Hand_IK.L",
            "Ctrl_Hand_IK.R",
            "Foot_Roll_Cursor.L",
            "Foot_Roll_Cursor.R",
            "Knee_Pole.L",
            "Knee_Pole.R",
            "MCH-Spine_Twist",
            "Master",
        ]
    );
    assert_eq!(m.skeleton.name, "root");
    for j in 1..m.skeleton.joint_count() {
        let n = m.skeleton.joint_name(j);
        assert!(
            !n.contains("Ctrl") && !n.contains("Roll") && !n.contains("MCH"),
            "{n}"
        );
    }
    for bone in [
        "lfemur", "ltibia", "lfoot", "ltoes", "head", "rhand", "lthumb",
    ] {
        assert!(m.skeleton.bone_index(bone).is_some(), "{bone}");
    }
    // Kept on request: the helpers below the hips join the skeleton.
    let all = read_gltf(
        fixture(),
        &GltfOptions {
            keep_all_joints: true,
            ..Default::default()
        },
    )
    .unwrap();
    for helper in ["Foot_Roll_Cursor.L", "MCH-Spine_Twist"] {
        assert!(all.skeleton.bone_index(helper).is_some(), "{helper}");
    }
}

/// Every clip keeps a node (the window fits the one-second idle at 30 fps), ten minutes of
/// random walk play every clip, and its p99 joint acceleration is within 1.1x the clips' own.
#[test]
fn every_clip_is_in_the_graph_and_played() {
    let (db, g) = character();
    every_clip_kept_and_played(&db, &g, 1.1);
}

/// Every clip of `g` keeps a node, ten minutes of random walk play every clip, and its p99
/// joint acceleration is within `accel` times the clips' own.
fn every_clip_kept_and_played(db: &Database, g: &MotionGraph, accel: f32) {
    let kept = g.frames_kept_per_clip();
    eprintln!(
        "kept: {:?}",
        db.clips
            .iter()
            .map(|c| &c.name)
            .zip(&kept)
            .collect::<Vec<_>>()
    );
    for (c, k) in db.clips.iter().zip(&kept) {
        assert!(*k > 0, "clip {} keeps no node", c.name);
    }
    let m = walk(db, g, 600.0, None);
    let mut played = vec![0usize; db.clips.len()];
    for &n in &m.nodes {
        played[g.nodes[n as usize].clip as usize] += 1;
    }
    eprintln!("nodes played per clip: {played:?}");
    assert!(played.iter().all(|&p| p > 0), "{played:?}");
    let fps = db.fps();
    let source: Vec<_> = db.clips.iter().map(|c| c.poses()).collect();
    let src = motion_stats(&db.skeleton, &source, fps);
    let syn = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), fps);
    eprintln!(
        "accel p99: {} synthesized, {} source",
        syn.accel_p99, src.accel_p99
    );
    assert!(syn.accel_p99 <= accel * src.accel_p99, "{syn:?} vs {src:?}");
}

/// The Draco-compressed character: its skin and clips read as the uncompressed one's do (the
/// same 31 body joints, the helpers told by their names, the mesh's weights being in the
/// compressed stream), and what was not read is said.
#[test]
fn a_draco_compressed_character_reads_its_skin_and_clips() {
    let m = read_gltf(draco_fixture(), &GltfOptions::default()).unwrap();
    let names: Vec<&str> = m.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["idle", "run", "walk"]);
    assert_eq!(m.fps, 24.0);
    eprintln!("skipped: {:?}", m.skipped);
    assert!(
        m.skipped
            .iter()
            .any(|s| s.contains("KHR_draco_mesh_compression"))
    );
    assert!(m.skipped.iter().any(|s| s.contains("mesh weights")));
    let plain = read_gltf(fixture(), &GltfOptions::default()).unwrap();
    let joints = |m: &bevy_motion_graph::formats::gltf::GltfMotion| {
        (0..m.skeleton.joint_count())
            .map(|j| m.skeleton.joint_name(j).to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(joints(&m), joints(&plain));
    let sorted = |mut v: Vec<String>| {
        v.sort();
        v
    };
    assert_eq!(sorted(m.dropped_joints), sorted(plain.dropped_joints));
}

/// A pack of only idle, walk and run at 24 fps: the idle and the run are further from the walk
/// than the bridges' cap (16 times the threshold; 32 joins them), and kept no node until a
/// small clip set's lost clips were joined at any cost. Now every clip is kept and played and
/// asked paces are reached; those joins are rough (a quarter-second blend from standing to
/// walking, from walking to running): p99 joint acceleration 2.4x the clips' own, against 1.1x
/// on the six-clip character, whose jog and turn lie between.
#[test]
fn a_pack_of_idle_walk_and_run_keeps_and_plays_every_clip() {
    let (db, g) = character_of(draco_fixture());
    every_clip_kept_and_played(&db, &g, 2.6);
    paces_reached(&db, &g, &[1.3, 3.5], 0.3);
}

/// The pack of idle, walk and run has no turn, yet follows an L-shaped path turning left and
/// one turning right: the planned walk's facing is turned toward the path (the orientation
/// adjustment, at most 3 rad/s). Measured 2026-12-25: the 14 m in 11.4 and 13.2 s, 0.040 and
/// 0.068 m from the path on average, ending 0.59 and 0.56 m from its end, toes sliding 0.46x
/// and 0.37x the clips' own; without the adjustment (`matching: None`) 4.1 and 7.1 m off,
/// given up 9.5 and 21.4 m from the end.
#[test]
fn a_pack_without_turns_follows_a_path() {
    let (db, g) = character_of(draco_fixture());
    let table = PoseTable::new(&db);
    let source: Vec<_> = db.clips.iter().map(|c| c.poses()).collect();
    let src = motion_stats(&db.skeleton, &source, table.fps);
    for side in [1.0, -1.0] {
        let path = GroundPath::new(&[[0.0, 0.0], [0.0, 8.0], [6.0 * side, 8.0]]).unwrap();
        let m = synthesize(
            &db,
            &g,
            &table,
            &SynthesisOptions {
                frames: (60.0 * table.fps) as usize,
                seed: Some(2),
                path: Some(path.clone()),
                ..Default::default()
            },
        );
        let roots: Vec<[f64; 2]> = m
            .poses
            .iter()
            .map(|p| [p.root_translation.x as f64, p.root_translation.z as f64])
            .collect();
        // Distance to the L: its first leg along +z, its second at z = 8.
        let off = |q: &[f64; 2]| {
            let first = q[0].hypot((q[1] - q[1].clamp(0.0, 8.0)).abs());
            let x = if side > 0.0 {
                q[0].clamp(0.0, 6.0)
            } else {
                q[0].clamp(-6.0, 0.0)
            };
            first.min((q[0] - x).hypot(q[1] - 8.0))
        };
        let mean = roots.iter().map(off).sum::<f64>() / roots.len() as f64;
        let end = roots.last().unwrap();
        let miss = (end[0] - 6.0 * side).hypot(end[1] - 8.0);
        let syn = motion_stats(&db.skeleton, std::slice::from_ref(&m.poses), table.fps);
        eprintln!(
            "pack, L to {side:+}: {:.1} s, mean distance {mean:.3} m, ends {miss:.2} m from its \
             end, toes {:.2}x",
            m.poses.len() as f64 / table.fps,
            syn.toe_slide / src.toe_slide
        );
        assert!(
            m.poses.len() < (20.0 * table.fps) as usize,
            "{side}: too slow"
        );
        assert!(mean < 0.15, "{side}: mean distance {mean} m");
        assert!(miss < 1.0, "{side}: ended {miss} m from the end");
        assert!(
            syn.toe_slide <= 0.6 * src.toe_slide,
            "{side}: {syn:?} vs {src:?}"
        );
    }
}

/// An asked ground speed is reached through the graph: standing (below 0.3 m/s), walking at
/// 1.4 and running at 3 m/s (within 25 %), the median half-second speed after 3 s.
#[test]
fn asked_speeds_are_reached() {
    let (db, g) = character();
    paces_reached(&db, &g, &[1.4, 3.0], 0.3);
}

/// Thirty seconds at each of `paces` (and at 0 m/s: below `standing`) reach the pace within
/// 25 % (the median half-second ground speed after 3 s).
fn paces_reached(db: &Database, g: &MotionGraph, paces: &[f64], standing: f64) {
    for &target in [0.0].iter().chain(paces) {
        let m = walk(db, g, 30.0, Some(target));
        let mut v = ground_speeds(&m.poses, db.fps(), 0.5).split_off(6);
        let median = f64::from(quantile(&mut v, 0.5).unwrap());
        eprintln!("speed {target}: median {median:.2} m/s");
        if target == 0.0 {
            assert!(median < standing, "speed 0: median {median}");
        } else {
            assert!(
                (median - target).abs() <= 0.25 * target,
                "speed {target}: median {median}"
            );
        }
    }
}

/// The character's clips held on the spot (their roots' ground positions at the first
/// frame's), the figure `scale` times its size, at `fps` (interpolated where it differs).
fn in_place_pack(
    db: &Database,
    scale: f32,
    fps: f64,
) -> Vec<(String, Vec<bevy_motion_graph::Pose>)> {
    db.clips
        .iter()
        .map(|c| {
            let mut poses = c.poses();
            let start = poses[0].root_translation;
            for p in &mut poses {
                p.root_translation.x = start.x;
                p.root_translation.z = start.z;
                p.root_translation *= scale;
            }
            if fps != c.fps {
                let n = ((poses.len() - 1) as f64 * fps / c.fps) as usize + 1;
                poses = (0..n)
                    .map(|i| {
                        let t = i as f64 * c.fps / fps;
                        let a = (t.floor() as usize).min(poses.len() - 1);
                        let b = (a + 1).min(poses.len() - 1);
                        let u = (t - a as f64) as f32;
                        let mut p = poses[a].clone();
                        p.root_translation =
                            poses[a].root_translation.lerp(poses[b].root_translation, u);
                        for (j, r) in p.rotations.iter_mut().enumerate() {
                            *r = poses[a].rotations[j].slerp(poses[b].rotations[j], u);
                        }
                        p
                    })
                    .collect();
            }
            (c.name.clone(), poses)
        })
        .collect()
}

/// A game's small figure (0.6 m tall: the character at 0.34 of its size, its legs 0.29 m), its
/// clips in place at 24 fps, as a third party's pack may come: read back, the walk, jog, run
/// and turn travel from their feet within 12 % of their own speed (measured 2026-12-24: −9, −7,
/// −4, −3 %), the idle and the jump stay put, and a graph of them walks at the asked paces
/// (0 / 0.4 / 1.2 m/s, the figure's own: a walk and a run).
#[test]
fn a_small_figures_in_place_pack_at_24_fps_walks_at_its_paces() {
    let (db, _) = character();
    let scale = 0.6 / 1.75;
    let pack = in_place_pack(&db, scale, 24.0);
    let named: Vec<(&str, &[bevy_motion_graph::Pose])> = pack
        .iter()
        .map(|(n, p)| (n.as_str(), p.as_slice()))
        .collect();
    let skeleton = common::scaled_skeleton(&db.skeleton, scale);
    let mesh = bevy_motion_graph::mannequin::mannequin(&skeleton);
    let glb = bevy_motion_graph::formats::gltf::write_glb_clips(&skeleton, &mesh, &named, 24.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("small.glb");
    std::fs::write(&path, &glb).unwrap();
    let small = Database::load_gltf(&[path], &GltfOptions::default()).unwrap();
    for (clip, own) in small.clips.iter().zip(&db.clips) {
        let (v, want) = (
            root_ground_speed(clip),
            root_ground_speed(own) * f64::from(scale),
        );
        eprintln!("small {}: {want:.2} m/s, {v:.2} from the feet", clip.name);
        if ["walk", "jog", "run", "turn_left"].contains(&clip.name.as_str()) {
            assert!(
                (v - want).abs() <= 0.12 * want,
                "{}: {v} vs {want}",
                clip.name
            );
        } else {
            assert!(v < 0.07, "{} travels {v} m/s", clip.name);
        }
    }
    let g = build_graph(&small, &GraphParams::default()).unwrap();
    paces_reached(&small, &g, &[0.4, 1.2], 0.1);
}

/// A pack whose clips are in place (the hips never travel, as most game packs have them):
/// written as a `.glb` of the character's clips held on the spot and read back, each walk, jog
/// and run gets the travel its feet imply, within 12 % of the capture's own speed; the idle
/// stays put, and `keep_in_place` leaves them all as the file has them.
#[test]
fn an_in_place_pack_walks_from_its_feet() {
    let (db, _) = character();
    let held = in_place_pack(&db, 1.0, 30.0);
    let named: Vec<(&str, &[bevy_motion_graph::Pose])> = held
        .iter()
        .map(|(n, p)| (n.as_str(), p.as_slice()))
        .collect();
    let mesh = bevy_motion_graph::mannequin::mannequin(&db.skeleton);
    let glb = bevy_motion_graph::formats::gltf::write_glb_clips(&db.skeleton, &mesh, &named, 30.0);
    let read = parse_gltf(&glb, None, &GltfOptions::default()).unwrap();
    for ((clip, own), from_feet) in read.clips.iter().zip(&db.clips).zip(&read.from_feet) {
        let (v, want) = (root_ground_speed(clip), root_ground_speed(own));
        eprintln!(
            "{}: {want:.2} m/s captured, {v:.2} m/s from the feet ({from_feet})",
            clip.name
        );
        if ["walk", "jog", "run"].contains(&clip.name.as_str()) {
            assert!(*from_feet, "{}", clip.name);
            assert!(
                (v - want).abs() <= 0.12 * want,
                "{}: {v} vs {want}",
                clip.name
            );
        }
        if clip.name == "idle" {
            assert!(v < 0.2, "the idle travels {v} m/s");
        }
    }
    let kept = parse_gltf(
        &glb,
        None,
        &GltfOptions {
            keep_in_place: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(kept.from_feet.iter().all(|f| !f));
    assert!(kept.clips.iter().all(|c| root_ground_speed(c) < 0.05));
}
