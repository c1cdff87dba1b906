//! Hot reload for real (feature `file_watcher`): a clip rewritten on disk rebuilds its
//! database's graph and the characters carry on; a clip added to the folder joins it.

mod common;

use bevy::asset::{AssetPlugin, UnapprovedPathMode};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_motion_graph::prelude::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// The runtime tests' headless app, watching its asset folder.
fn watching_app(assets: &Path) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: assets.to_string_lossy().into_owned(),
            unapproved_path_mode: UnapprovedPathMode::Allow,
            watch_for_changes_override: Some(true),
            ..Default::default()
        },
        TransformPlugin,
        MotionGraphPlugin::default(),
    ));
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    app.finish();
    app.cleanup();
    app
}

/// Updates (in real time: the watcher runs on its own clock) until `done`, at most `seconds`.
fn update_until(app: &mut App, seconds: f64, what: &str, done: impl Fn(&App) -> bool) {
    let start = Instant::now();
    while !done(app) {
        assert!(
            start.elapsed().as_secs_f64() < seconds,
            "{what}: not within {seconds} s"
        );
        app.update();
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn ready(app: &App, db: Entity) -> Option<(u64, usize)> {
    let graphs = app.world().resource::<MotionGraphs>();
    let g = graphs.get("walks")?;
    let _ = db;
    Some((g.generation, g.database.clips.len()))
}

#[test]
fn a_clip_rewritten_or_added_on_disk_rebuilds_the_graph_and_characters_carry_on() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("walks");
    std::fs::create_dir(&dir).unwrap();
    let sample = common::sample_dir();
    // Three of the sample's clips to start with; a fourth is added later.
    let mut names: Vec<_> = std::fs::read_dir(&sample)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".amc"))
        .collect();
    names.sort();
    std::fs::copy(sample.join("sample.asf"), dir.join("sample.asf")).unwrap();
    for n in &names[..3] {
        std::fs::copy(sample.join(n), dir.join(n)).unwrap();
    }
    let mut app = watching_app(tmp.path());
    let db = app
        .world_mut()
        .spawn(MotionDatabase::new("walks", "walks"))
        .id();
    update_until(&mut app, 120.0, "the first graph", |app| {
        ready(app, db).is_some()
    });
    let characters: Vec<Entity> = (0..3)
        .map(|i| {
            app.world_mut()
                .spawn(MotionCharacter::new("walks").with_seed(i))
                .id()
        })
        .collect();
    for _ in 0..60 {
        app.update();
    }
    let (first, clips) = ready(&app, db).unwrap();
    assert_eq!(clips, 3);

    // Rewrite a clip: its first half only.
    let text = std::fs::read_to_string(sample.join(&names[1])).unwrap();
    let frames = text
        .lines()
        .filter(|l| l.trim().parse::<u32>().is_ok())
        .count();
    let mut kept = String::new();
    let mut seen = 0;
    for line in text.lines() {
        if line.trim().parse::<u32>().is_ok() {
            seen += 1;
            if seen > frames / 2 {
                break;
            }
        }
        kept.push_str(line);
        kept.push('\n');
    }
    std::fs::write(dir.join(&names[1]), kept).unwrap();
    update_until(&mut app, 60.0, "the rebuild after a rewrite", |app| {
        ready(app, db).is_some_and(|(g, _)| g > first)
    });
    let (second, _) = ready(&app, db).unwrap();
    let graphs = app.world().resource::<MotionGraphs>();
    let rewritten = graphs
        .get("walks")
        .unwrap()
        .database
        .clips
        .iter()
        .find(|c| names[1].starts_with(c.name.as_str()))
        .map(|c| c.frame_count())
        .unwrap();
    assert_eq!(
        rewritten,
        frames / 2,
        "the rebuilt database holds the rewritten clip"
    );

    // Add a clip.
    std::fs::copy(sample.join(&names[3]), dir.join(&names[3])).unwrap();
    update_until(&mut app, 60.0, "the rebuild after a new file", |app| {
        ready(app, db).is_some_and(|(g, clips)| g > second && clips == 4)
    });

    // The characters carry on, bound to the newest graph, posed finitely.
    for _ in 0..120 {
        app.update();
    }
    let newest = ready(&app, db).unwrap().0;
    for &c in &characters {
        let m = app.world().get::<CharacterMotion>(c).unwrap();
        assert_eq!(m.graph().generation, newest);
        for &j in m.joints() {
            let p = app.world().get::<GlobalTransform>(j).unwrap().translation();
            assert!(p.is_finite(), "{p}");
        }
    }
}
