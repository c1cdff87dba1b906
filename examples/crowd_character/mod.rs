//! `--character FILE.glb`: every character of the crowd is that glTF scene, loaded with Bevy's
//! glTF loader and driven through a joint map ([`CharacterRig`]) instead of the mannequin on
//! the database's own skeleton.
//!
//! The file is read through an asset source of its own (`character://`), so it may live
//! anywhere. Its rig is found by name (thighs such as `LeftUpLeg`, `UpperLeg_L`, `lfemur`);
//! `mograph synth --onto RIG --out FILE.glb` writes such a file for any `.asf` or `.bvh` rig.

use bevy::asset::io::AssetSourceBuilder;
use bevy::gltf::GltfAssetLabel;
use bevy::prelude::*;
use bevy::world_serialization::{WorldAsset, WorldAssetRoot};
use bevy_motion_graph::plugin::{CharacterRig, RigUnbound};
use std::path::Path;

/// The glTF scene every character wears, when one was given.
#[derive(Resource, Default)]
pub struct Model(Option<Handle<WorldAsset>>);

/// Registers the `character://` source at `file`'s folder: call before `DefaultPlugins`.
pub fn register_source(app: &mut App, file: &Path) {
    let dir = file.parent().unwrap_or(Path::new("."));
    app.register_asset_source(
        "character",
        AssetSourceBuilder::platform_default(&dir.to_string_lossy(), None),
    );
}

/// Loads `file`'s first scene (after the asset plugin is added).
pub fn load(app: &mut App, file: &Path) {
    let name = file.file_name().unwrap().to_string_lossy().into_owned();
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset(format!("character://{name}")));
    app.insert_resource(Model(Some(handle)));
}

/// Gives `character` the model as its rig, when there is one.
pub fn wear(commands: &mut Commands, model: &Model, character: Entity) {
    if let Some(scene) = &model.0 {
        commands
            .entity(character)
            .insert((CharacterRig::default(), WorldAssetRoot(scene.clone())));
    }
}

/// Says on the console why a model's rig did not bind. Where the file's scene cannot load
/// (a Draco-compressed mesh, which Bevy's glTF loader cannot decode; a missing file), the
/// characters take their `CharacterRig` off and move on the database's own skeleton, dressed
/// in the mannequin like any character without a model.
pub fn report(
    mut commands: Commands,
    mut model: ResMut<Model>,
    server: Res<AssetServer>,
    unbound: Query<(Entity, &RigUnbound), Added<RigUnbound>>,
    worn: Query<Entity, With<CharacterRig>>,
) {
    if let Some(scene) = &model.0
        && let bevy::asset::LoadState::Failed(e) = server.load_state(scene)
    {
        eprintln!(
            "--character: {e}\n--character: the characters wear the mannequin on the database's \
             skeleton instead"
        );
        for c in &worn {
            commands
                .entity(c)
                .remove::<(CharacterRig, WorldAssetRoot)>();
        }
        model.0 = None;
    }
    for (e, why) in &unbound {
        eprintln!("--character: {e} not driven: {}", why.0);
    }
}
