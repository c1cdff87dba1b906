//! Feet on the game's ground: the [`Ground`] resource a game fills, and [`NoFootLock`] to leave
//! one character's feet as the motion has them. The placing itself is
//! [`crate::synthesis::FootLock`]'s, run in the `Sample` step.

use crate::surface::GroundSurface;
use bevy::prelude::*;
use std::sync::Arc;

/// Where the ground is, for every character: its height and normal under each ground point.
/// Without it the ground is flat at each character's own height (its `Transform`'s y, as the
/// game sets it). With it the characters' heights follow the ground under them (the runtime
/// writes their `Transform`'s y) and their feet stand on it.
///
/// ```
/// use bevy::prelude::*;
/// use bevy_motion_graph::plugin::Ground;
/// use bevy_motion_graph::surface::GroundPoint;
///
/// // A hill: y = 0.5 cos(x / 3) in metres, normal from its slope.
/// let hill = Ground::new(|x: f32, _z: f32| {
///     Some(GroundPoint {
///         height: 0.5 * (x / 3.0).cos(),
///         normal: Vec3::new(0.5 / 3.0 * (x / 3.0).sin(), 1.0, 0.0),
///     })
/// });
/// App::new().insert_resource(hill);
/// ```
#[derive(Resource, Clone)]
pub struct Ground(pub Arc<dyn GroundSurface>);

impl Ground {
    /// The ground of a surface: a closure `Fn(x, z) -> Option<GroundPoint>`, a
    /// [`crate::surface::HeightField`], a [`crate::surface::FlatGround`] or your own
    /// [`GroundSurface`] (a physics engine's ray cast, see `docs/feet.md`).
    pub fn new(surface: impl GroundSurface) -> Self {
        Ground(Arc::new(surface))
    }
}

impl std::fmt::Debug for Ground {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Ground(..)")
    }
}

/// Leaves this character's planted feet unlocked (they slide as the blends make them); a
/// [`Ground`] still carries them onto its surface. Locking for every character is
/// [`super::PlaybackConfig::feet`] (`FootLock::enabled`).
#[derive(Component, Reflect, Debug, Clone, Copy, Default)]
#[reflect(Component)]
pub struct NoFootLock;
