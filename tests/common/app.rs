//! A headless Bevy app with the motion-graph plugin, for the runtime tests.

use bevy::asset::{AssetPlugin, UnapprovedPathMode};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_motion_graph::prelude::*;
use std::path::Path;
use std::time::Duration;

/// `MinimalPlugins`, assets read from `assets`, transforms and `plugin`, stepping 1/60 s per
/// update.
pub fn headless_app(assets: &Path, plugin: MotionGraphPlugin) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: assets.to_string_lossy().into_owned(),
            unapproved_path_mode: UnapprovedPathMode::Allow,
            ..Default::default()
        },
        TransformPlugin,
        plugin,
    ));
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    app.finish();
    app.cleanup();
    app
}

/// Updates until the database is ready (or failed); panics after a generous wait.
pub fn wait_ready(app: &mut App, db: Entity) -> GraphStatus {
    for _ in 0..60_000 {
        app.update();
        let s = app.world().get::<GraphStatus>(db).unwrap().clone();
        if matches!(s, GraphStatus::Ready { .. } | GraphStatus::Failed(_)) {
            return s;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("the graph was never built");
}
