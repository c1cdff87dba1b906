//! The ground a character walks on, as the game describes it: a height and an upward normal at
//! each ground point `(x, z)`. The runtime's foot placement ([`crate::synthesis::FootLock`])
//! asks it where the root and each foot stand; a game answers from its terrain, its level
//! geometry or a physics engine's ray cast (see `docs/feet.md`).
//!
//! What the game answers is checked ([`GroundPoint::checked`]): a non-finite height or normal,
//! or a normal that does not point up, is no answer, and the last good one is used instead.

use glam::Vec3;
use std::fmt;

/// The ground at one point: its height (m, world y) and its upward unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPoint {
    /// Height of the surface (world y, metres).
    pub height: f32,
    /// The surface's normal, pointing up (`y > 0`); need not be unit length.
    pub normal: Vec3,
}

impl GroundPoint {
    /// Flat ground at `height`.
    pub fn flat(height: f32) -> Self {
        GroundPoint {
            height,
            normal: Vec3::Y,
        }
    }

    /// This point with a unit normal, or `None` when it cannot be ground: a height or a normal
    /// that is not finite, a normal of zero length or one that points sideways or down
    /// (`y ≤ 0.05` once normalised, steeper than about 87°).
    pub fn checked(self) -> Option<Self> {
        let normal = self.normal.try_normalize()?;
        (self.height.is_finite() && normal.y > 0.05).then_some(GroundPoint {
            height: self.height,
            normal,
        })
    }
}

/// A walkable surface: where the ground is under each point. Implemented for closures
/// `Fn(f32, f32) -> Option<GroundPoint>` (`None` where there is no ground there), for
/// [`FlatGround`] and for [`HeightField`].
///
/// It is asked a few times per character and frame, from the runtime's parallel systems, so
/// it should be cheap and must be `Send + Sync`.
pub trait GroundSurface: Send + Sync + 'static {
    /// The ground under `(x, z)` (world metres), or `None` where there is none.
    fn ground_at(&self, x: f32, z: f32) -> Option<GroundPoint>;

    /// The height alone of the ground under `(x, z)`, asked where no normal is needed (under
    /// the root, under a held toe, under a foot's heel and ball, ahead of a swinging foot). By
    /// default [`GroundSurface::ground_at`]'s, `None` where that answer is not good ground
    /// ([`GroundPoint::checked`]); a surface whose normals cost something may answer faster.
    fn height_at(&self, x: f32, z: f32) -> Option<f32> {
        self.ground_at(x, z)
            .and_then(GroundPoint::checked)
            .map(|g| g.height)
    }
}

impl<F> GroundSurface for F
where
    F: Fn(f32, f32) -> Option<GroundPoint> + Send + Sync + 'static,
{
    fn ground_at(&self, x: f32, z: f32) -> Option<GroundPoint> {
        self(x, z)
    }
}

/// A horizontal plane at a height.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlatGround(pub f32);

impl GroundSurface for FlatGround {
    fn ground_at(&self, _x: f32, _z: f32) -> Option<GroundPoint> {
        Some(GroundPoint::flat(self.0))
    }

    fn height_at(&self, _x: f32, _z: f32) -> Option<f32> {
        Some(self.0)
    }
}

/// Heights on a regular grid, read bilinearly between its samples (and at the nearest edge
/// outside it); the normal is the bilinear patch's.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    origin: [f32; 2],
    spacing: f32,
    /// `1 / spacing`, kept: every query divides by the spacing.
    inv_spacing: f32,
    columns: usize,
    rows: usize,
    heights: Vec<f32>,
}

/// Why a [`HeightField`] could not be made.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightFieldError(String);

impl fmt::Display for HeightFieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "height field: {}", self.0)
    }
}

impl std::error::Error for HeightFieldError {}

impl HeightField {
    /// A grid of `columns × rows` heights (row-major, `heights[row * columns + column]`), its
    /// first sample at ground point `origin` (`[x, z]`), samples `spacing` metres apart along
    /// +x (columns) and +z (rows). At least 2 × 2 samples, all finite; a positive spacing.
    pub fn new(
        origin: [f32; 2],
        spacing: f32,
        columns: usize,
        rows: usize,
        heights: Vec<f32>,
    ) -> Result<Self, HeightFieldError> {
        let err = |m: String| Err(HeightFieldError(m));
        if columns < 2 || rows < 2 {
            return err(format!("{columns} × {rows} samples; needs at least 2 × 2"));
        }
        if columns.checked_mul(rows) != Some(heights.len()) {
            return err(format!(
                "{} heights for {columns} × {rows} samples",
                heights.len()
            ));
        }
        if !(spacing.is_finite() && spacing > 0.0) {
            return err(format!("spacing {spacing}; needs a positive number"));
        }
        if !origin.iter().all(|v| v.is_finite()) {
            return err(format!("origin {origin:?} is not finite"));
        }
        if let Some(i) = heights.iter().position(|h| !h.is_finite()) {
            return err(format!("height {i} is {}", heights[i]));
        }
        Ok(HeightField {
            origin,
            spacing,
            inv_spacing: 1.0 / spacing,
            columns,
            rows,
            heights,
        })
    }

    /// The grid from a function of the ground point, sampled at each grid point.
    pub fn from_fn(
        origin: [f32; 2],
        spacing: f32,
        columns: usize,
        rows: usize,
        height: impl Fn(f32, f32) -> f32,
    ) -> Result<Self, HeightFieldError> {
        let heights = (0..rows.saturating_mul(columns).min(1 << 26))
            .map(|i| {
                let (r, c) = (i / columns.max(1), i % columns.max(1));
                height(
                    origin[0] + c as f32 * spacing,
                    origin[1] + r as f32 * spacing,
                )
            })
            .collect();
        Self::new(origin, spacing, columns, rows, heights)
    }
}

impl HeightField {
    /// The grid cell under `(x, z)`: where in it the point is (`u` along x, `v` along z, each
    /// 0 to 1) and its corners' heights `[h00, h01, h10, h11]` (`h01` one column on).
    fn patch(&self, x: f32, z: f32) -> Option<(f32, f32, [f32; 4])> {
        if !(x.is_finite() && z.is_finite()) {
            return None;
        }
        let inv = self.inv_spacing;
        let gx = ((x - self.origin[0]) * inv).clamp(0.0, (self.columns - 1) as f32);
        let gz = ((z - self.origin[1]) * inv).clamp(0.0, (self.rows - 1) as f32);
        // Both are at least 0, where truncating is flooring: `floor` is a library call on
        // x86-64's baseline (no SSE4.1), asked several times per character and frame.
        let (c, r) = (
            (gx as usize).min(self.columns - 2),
            (gz as usize).min(self.rows - 2),
        );
        let h = |r: usize, c: usize| self.heights[r * self.columns + c];
        Some((
            gx - c as f32,
            gz - r as f32,
            [h(r, c), h(r, c + 1), h(r + 1, c), h(r + 1, c + 1)],
        ))
    }
}

/// The bilinear height at `(u, v)` of a cell with corners `[h00, h01, h10, h11]`.
fn bilinear(u: f32, v: f32, [h00, h01, h10, h11]: [f32; 4]) -> f32 {
    (h00 * (1.0 - u) + h01 * u) * (1.0 - v) + (h10 * (1.0 - u) + h11 * u) * v
}

impl GroundSurface for HeightField {
    fn ground_at(&self, x: f32, z: f32) -> Option<GroundPoint> {
        let (u, v, h) = self.patch(x, z)?;
        let [h00, h01, h10, h11] = h;
        // The patch's slopes along x and z (per metre).
        let inv = self.inv_spacing;
        let dx = ((h01 - h00) * (1.0 - v) + (h11 - h10) * v) * inv;
        let dz = ((h10 - h00) * (1.0 - u) + (h11 - h01) * u) * inv;
        // Finite heights make a finite, upward normal; its length is the caller's to fix.
        Some(GroundPoint {
            height: bilinear(u, v, h),
            normal: Vec3::new(-dx, 1.0, -dz),
        })
    }

    fn height_at(&self, x: f32, z: f32) -> Option<f32> {
        let (u, v, h) = self.patch(x, z)?;
        Some(bilinear(u, v, h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_height_field_reads_a_plane_exactly() {
        // A 15° slope rising along +x.
        let slope = 15f32.to_radians().tan();
        let f = HeightField::from_fn([-5.0, -5.0], 0.5, 21, 21, |x, _| x * slope).unwrap();
        let p = f.ground_at(1.3, -2.2).unwrap().checked().unwrap();
        assert!((p.height - 1.3 * slope).abs() < 1e-5, "{p:?}");
        let want = Vec3::new(-slope, 1.0, 0.0).normalize();
        assert!((p.normal - want).length() < 1e-5, "{p:?}");
        // Outside the grid: the nearest edge's height.
        assert!((f.ground_at(50.0, 0.0).unwrap().height - 5.0 * slope).abs() < 1e-4);
        assert_eq!(f.ground_at(f32::NAN, 0.0), None);
        // The height alone is the same height.
        assert_eq!(f.height_at(1.3, -2.2), Some(p.height));
        assert_eq!(f.height_at(f32::NAN, 0.0), None);
    }

    #[test]
    fn bad_grids_and_bad_points_are_refused() {
        assert!(HeightField::new([0.0, 0.0], 1.0, 1, 4, vec![0.0; 4]).is_err());
        assert!(HeightField::new([0.0, 0.0], 1.0, 2, 2, vec![0.0; 3]).is_err());
        assert!(HeightField::new([0.0, 0.0], 0.0, 2, 2, vec![0.0; 4]).is_err());
        let e = HeightField::new([0.0, 0.0], 1.0, 2, 2, vec![0.0, f32::NAN, 0.0, 0.0]);
        assert_eq!(e.unwrap_err().to_string(), "height field: height 1 is NaN");
        let bad = |height, normal| GroundPoint { height, normal }.checked();
        assert_eq!(bad(f32::INFINITY, Vec3::Y), None);
        assert_eq!(bad(0.0, Vec3::NEG_Y), None);
        assert_eq!(bad(0.0, Vec3::ZERO), None);
        assert_eq!(bad(0.0, Vec3::new(f32::NAN, 1.0, 0.0)), None);
        assert_eq!(bad(0.0, Vec3::X), None);
        assert_eq!(bad(2.0, Vec3::Y * 3.0), Some(GroundPoint::flat(2.0)));
    }
}
