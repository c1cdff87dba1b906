//! The examples' light: a sun casting shadows from high up, and the sky's ambient light.

use bevy::prelude::*;

/// Spawns the sun and sets the ambient light the example scenes share.
pub fn spawn_daylight(commands: &mut Commands) {
    commands.spawn((
        DirectionalLight {
            illuminance: 9_000.0,
            shadow_maps_enabled: true,
            ..Default::default()
        },
        Transform::from_xyz(8.0, 20.0, 6.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 400.0,
        ..Default::default()
    });
}
