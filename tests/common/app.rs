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
    headless_app_with(App::new(), assets, plugin, false)
}

/// [`headless_app`] from `app` (asset sources already registered on it), with
/// [`gltf_plugins`] when `gltf`.
fn headless_app_with(mut app: App, assets: &Path, plugin: MotionGraphPlugin, gltf: bool) -> App {
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: assets.to_string_lossy().into_owned(),
            unapproved_path_mode: UnapprovedPathMode::Allow,
            ..Default::default()
        },
        TransformPlugin,
    ));
    if gltf {
        gltf_plugins(&mut app);
    }
    app.add_plugins(plugin);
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

/// What Bevy's glTF loader needs to load a `.glb` and spawn its scene headless: meshes,
/// images, animations and scenes (`WorldAsset`s), then the loader itself. Add after
/// `AssetPlugin`.
pub fn gltf_plugins(app: &mut App) {
    app.add_plugins((
        bevy::mesh::MeshPlugin,
        ImagePlugin::default(),
        bevy::animation::AnimationPlugin,
        bevy::world_serialization::WorldSerializationPlugin,
        bevy::gltf::GltfPlugin::default(),
    ));
}

/// [`headless_app`] that also loads glTF files, with the test fixtures
/// (`tests/fixtures/`) as the `fixtures://` asset source.
pub fn headless_gltf_app(assets: &Path, plugin: MotionGraphPlugin) -> App {
    let mut app = App::new();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    app.register_asset_source(
        "fixtures",
        bevy::asset::io::AssetSourceBuilder::platform_default(&fixtures.to_string_lossy(), None),
    );
    headless_app_with(app, assets, plugin, true)
}

/// The entity named `name` below `under` (panics if there is none).
pub fn named(app: &mut App, under: Entity, name: &str) -> Entity {
    let mut q = app.world_mut().query::<(Entity, &Name, &ChildOf)>();
    let all: Vec<(Entity, String, Entity)> = q
        .iter(app.world())
        .map(|(e, n, c)| (e, n.as_str().to_string(), c.parent()))
        .collect();
    let inside = |mut e: Entity| {
        while let Some(p) = all.iter().find(|a| a.0 == e).map(|a| a.2) {
            if p == under {
                return true;
            }
            e = p;
        }
        false
    };
    all.iter()
        .find(|a| a.1 == name && inside(a.0))
        .unwrap_or_else(|| panic!("no {name}"))
        .0
}
