//! The channel vocabulary the Acclaim files share with BVH: axes, Euler rotation orders, a
//! bone's degrees of freedom and the unit of angles.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Axis {
    /// The X axis.
    X,
    /// The Y axis (up, in Acclaim files and in Bevy).
    Y,
    /// The Z axis.
    Z,
}

impl Axis {
    /// The unit vector along this axis.
    pub(crate) fn unit(self) -> Vec3 {
        match self {
            Axis::X => Vec3::X,
            Axis::Y => Vec3::Y,
            Axis::Z => Vec3::Z,
        }
    }

    fn letter(self) -> char {
        match self {
            Axis::X => 'X',
            Axis::Y => 'Y',
            Axis::Z => 'Z',
        }
    }
}

/// An Euler rotation order, as the order tokens of the ASF spell it (`XYZ`, `ZYX`, …).
///
/// The first letter is the rotation applied first: `XYZ` means the matrix `Rz · Ry · Rx` acting
/// on column vectors, which is how the Acclaim format (and the CMU viewer) reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct RotationOrder(pub [Axis; 3]);

impl RotationOrder {
    /// `XYZ`, the order every bone of the CMU database uses.
    pub const XYZ: RotationOrder = RotationOrder([Axis::X, Axis::Y, Axis::Z]);

    /// Parses a three-letter permutation of `XYZ` (case-insensitive).
    pub fn parse(token: &str) -> Option<Self> {
        let mut axes = [Axis::X; 3];
        let bytes = token.as_bytes();
        if bytes.len() != 3 {
            return None;
        }
        for (slot, b) in axes.iter_mut().zip(bytes) {
            *slot = match b.to_ascii_uppercase() {
                b'X' => Axis::X,
                b'Y' => Axis::Y,
                b'Z' => Axis::Z,
                _ => return None,
            };
        }
        let distinct = axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
        distinct.then_some(RotationOrder(axes))
    }

    /// The quaternion of angles (radians, indexed by axis: `[x, y, z]`) applied in this order.
    pub(crate) fn to_quat(self, angles: [f64; 3]) -> Quat {
        let mut q = Quat::IDENTITY;
        for axis in self.0 {
            let a = angles[axis as usize];
            if a != 0.0 {
                q = axis_quat(axis, a) * q;
            }
        }
        q
    }
}

impl std::fmt::Display for RotationOrder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for a in self.0 {
            write!(f, "{}", a.letter())?;
        }
        Ok(())
    }
}

/// A rotation of `angle` radians about `axis`, computed in f64 for accuracy.
pub(crate) fn axis_quat(axis: Axis, angle: f64) -> Quat {
    let (s, c) = (angle * 0.5).sin_cos();
    let (s, c) = (s as f32, c as f32);
    match axis {
        Axis::X => Quat::from_xyzw(s, 0.0, 0.0, c),
        Axis::Y => Quat::from_xyzw(0.0, s, 0.0, c),
        Axis::Z => Quat::from_xyzw(0.0, 0.0, s, c),
    }
}

/// One degree of freedom of a bone or of the root: a channel of the AMC file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dof {
    /// Rotation about X.
    Rx,
    /// Rotation about Y.
    Ry,
    /// Rotation about Z.
    Rz,
    /// Translation along X.
    Tx,
    /// Translation along Y.
    Ty,
    /// Translation along Z.
    Tz,
    /// Change of the bone's length (translation along its direction).
    L,
}

impl Dof {
    /// Parses a dof token (`rx`, `TX`, `l`, …; case-insensitive).
    pub(crate) fn parse(token: &str) -> Option<Self> {
        Some(match token.to_ascii_lowercase().as_str() {
            "rx" => Dof::Rx,
            "ry" => Dof::Ry,
            "rz" => Dof::Rz,
            "tx" => Dof::Tx,
            "ty" => Dof::Ty,
            "tz" => Dof::Tz,
            "l" => Dof::L,
            _ => return None,
        })
    }

    /// The token as bone `dof` lines write it (lower case).
    pub(crate) fn token(self) -> &'static str {
        match self {
            Dof::Rx => "rx",
            Dof::Ry => "ry",
            Dof::Rz => "rz",
            Dof::Tx => "tx",
            Dof::Ty => "ty",
            Dof::Tz => "tz",
            Dof::L => "l",
        }
    }

    /// The rotation axis, for `rx`/`ry`/`rz`.
    pub fn rotation_axis(self) -> Option<Axis> {
        match self {
            Dof::Rx => Some(Axis::X),
            Dof::Ry => Some(Axis::Y),
            Dof::Rz => Some(Axis::Z),
            _ => None,
        }
    }

    /// The translation axis, for `tx`/`ty`/`tz`.
    pub(crate) fn translation_axis(self) -> Option<Axis> {
        match self {
            Dof::Tx => Some(Axis::X),
            Dof::Ty => Some(Axis::Y),
            Dof::Tz => Some(Axis::Z),
            _ => None,
        }
    }
}

/// The unit angles are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AngleUnit {
    /// Degrees (`deg` in the ASF, `:DEGREES` in the AMC); the CMU database uses these.
    #[default]
    Degrees,
    /// Radians (`rad`, `:RADIANS`).
    Radians,
}

impl AngleUnit {
    /// Converts a value in this unit to radians.
    #[inline]
    pub(crate) fn to_radians(self, v: f64) -> f64 {
        match self {
            AngleUnit::Degrees => v.to_radians(),
            AngleUnit::Radians => v,
        }
    }
}
