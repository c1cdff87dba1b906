//! File formats: the Acclaim skeleton (`.asf`) and motion (`.amc`) files, read and written;
//! Biovision Hierarchy (`.bvh`) files, read and written; glTF 2.0 (`.glb`) written.
//!
//! Parsers are pure functions from text (or bytes) to values; errors carry the line and cause,
//! and [`ParseError::with_file`] adds the file.

mod amc;
mod asf;
pub mod bvh;
mod error;
pub mod gltf;
mod in_place;
pub(crate) mod text;

pub use amc::{
    Amc, AmcOptions, ClipDoesNotFit, DEFAULT_FPS, NotWholeFrames, parse_amc, write_amc,
    write_amc_with,
};
pub use asf::{
    AngleUnit, Asf, AsfBone, AsfRoot, Axis, Dof, RotationOrder, SkeletonDifference, Units,
    parse_asf, pose_from_channels, write_asf,
};
pub use bvh::{Bvh, BvhChannel, BvhJoint, parse_bvh, write_bvh};
pub use error::{ParseError, ParseErrorKind};
#[cfg(test)]
pub(crate) use in_place::CONTACT_HEIGHT as IN_PLACE_CONTACT_HEIGHT;
pub use in_place::{IN_PLACE_SPEED, root_ground_speed, travel_from_feet};
mod files;
pub(crate) use files::default_skeleton_name;
pub use files::{
    ReadError, files_with_extension, find_skeleton_for, only_asf_in, read_amc, read_asf, read_bvh,
};
