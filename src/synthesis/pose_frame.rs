//! Where a character's pose is in the world: the runtime's foot placement works in the
//! database skeleton's pose coordinates, and a character on its own, differently sized rig
//! travels its rig's scale times the database's metres ([`super::foot_lock`]).

use glam::Vec3;

/// Where the pose's coordinates are in the world: ground points map as
/// `origin + (p − origin) · scale` (a character on its own, differently sized rig travels
/// `scale` times the database's metres), heights as `body + y · scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PoseFrame {
    pub(crate) origin: Vec3,
    pub(crate) scale: f32,
}

impl PoseFrame {
    pub(crate) const WORLD: PoseFrame = PoseFrame {
        origin: Vec3::ZERO,
        scale: 1.0,
    };

    /// Where point `p` of the pose is in the world, the pose's floor at height `floor`.
    pub(crate) fn place(&self, p: Vec3, floor: f32) -> Vec3 {
        Vec3::new(
            self.origin.x + (p.x - self.origin.x) * self.scale,
            floor + p.y * self.scale,
            self.origin.z + (p.z - self.origin.z) * self.scale,
        )
    }

    pub(super) fn ground_point(&self, p: Vec3) -> (f32, f32) {
        let w = self.place(p, 0.0);
        (w.x, w.z)
    }
}
