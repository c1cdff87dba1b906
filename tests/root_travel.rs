//! Root travel from the feet ([`travel_from_feet`]), measured on clips whose travel is known:
//! each clip made in place (its root held over its first ground position, its height and
//! rotations kept), then given travel from its feet, against its own root. Clips slower than
//! the bar (standing, jumping on the spot) are left out: what they travel is not a gait's.

mod common;

use bevy_motion_graph::Clip;
use bevy_motion_graph::database::Database;
use bevy_motion_graph::formats::{root_ground_speed, travel_from_feet};
use bevy_motion_graph::stats::quantile;

/// The clip with its root's ground position held at the first frame's.
fn in_place(clip: &Clip) -> Clip {
    let mut poses = clip.poses();
    let start = poses[0].root_translation;
    for p in &mut poses {
        p.root_translation.x = start.x;
        p.root_translation.z = start.z;
    }
    Clip::from_poses(clip.name.clone(), clip.fps, &poses)
}

/// For each clip moving faster than `min_speed`: (name, own speed, speed from the feet,
/// distance between the two end points over the own path's length).
fn estimates(db: &Database, min_speed: f64) -> Vec<(String, f64, f64, f64)> {
    db.clips
        .iter()
        .filter(|c| root_ground_speed(c) > min_speed)
        .map(|c| {
            let mut flat = in_place(c);
            let v = travel_from_feet(&db.skeleton, &mut flat).expect("the skeleton has feet");
            let own = root_ground_speed(c);
            let (a, b) = (c.roots(), flat.roots());
            let path = own * (c.frame_count() - 1) as f64 / c.fps;
            let end = f64::from((a[a.len() - 1] - b[b.len() - 1]).with_y(0.0).length());
            (c.name.clone(), own, v, end / path)
        })
        .collect()
}

fn report(what: &str, e: &[(String, f64, f64, f64)]) -> (f64, f64) {
    let mut speed: Vec<f32> = e.iter().map(|x| ((x.2 - x.1) / x.1).abs() as f32).collect();
    let mut end: Vec<f32> = e.iter().map(|x| x.3 as f32).collect();
    for x in e {
        eprintln!(
            "{what} {}: own {:.2} m/s, from feet {:.2} m/s, end off by {:.1} % of the path",
            x.0,
            x.1,
            x.2,
            x.3 * 100.0
        );
    }
    let (s50, s90) = (
        quantile(&mut speed.clone(), 0.5).unwrap(),
        quantile(&mut speed, 0.9).unwrap(),
    );
    let (e50, e90) = (
        quantile(&mut end.clone(), 0.5).unwrap(),
        quantile(&mut end, 0.9).unwrap(),
    );
    eprintln!(
        "{what}: {} clips, speed error p50 {:.1} % p90 {:.1} %, end error p50 {:.1} % p90 {:.1} %",
        e.len(),
        s50 * 100.0,
        s90 * 100.0,
        e50 * 100.0,
        e90 * 100.0
    );
    (f64::from(s50), f64::from(s90))
}

/// The Blender character's clips cut from CMU 16 at 30 fps (`tests/fixtures`), each made in
/// place: the walk, jog, run and turn travel within 12 % of their own speed from their feet.
#[test]
fn a_characters_clips_made_in_place_travel_at_their_own_speed() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/cmu16_character.glb");
    let db = Database::load_gltf(&[path], &Default::default()).unwrap();
    let (p50, p90) = report("character", &estimates(&db, 0.6));
    assert!(p50 < 0.09 && p90 < 0.12, "p50 {p50} p90 {p90}");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_16_clips_made_in_place_travel_at_their_own_speed() {
    let db = Database::load_dir(&common::cmu_16("root travel"), None, 120.0).unwrap();
    let (p50, p90) = report("cmu 16", &estimates(&db, 0.3));
    assert!(p50 < 0.08 && p90 < 0.13, "p50 {p50} p90 {p90}");
}

/// `db` at `s` times its size: every bone and the roots' positions scaled (a game's small
/// figure, the capture's timing).
fn scaled(db: &Database, s: f32) -> Database {
    let skeleton = common::scaled_skeleton(&db.skeleton, s);
    let clips = db
        .clips
        .iter()
        .map(|c| {
            let mut poses = c.poses();
            for p in &mut poses {
                p.root_translation *= s;
            }
            Clip::from_poses(c.name.clone(), c.fps, &poses)
        })
        .collect();
    Database::new(skeleton, clips).unwrap()
}

/// The same clips on a figure a third of the size (a 0.6 m game character: the feet's lifts,
/// steps and speeds a third of a person's): they travel as well from their feet.
#[test]
fn a_small_figures_clips_made_in_place_travel_at_their_own_speed() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/cmu16_character.glb");
    let db = scaled(
        &Database::load_gltf(&[path], &Default::default()).unwrap(),
        1.0 / 3.0,
    );
    let (p50, p90) = report("small character", &estimates(&db, 0.2));
    assert!(p50 < 0.09 && p90 < 0.12, "p50 {p50} p90 {p90}");
}
