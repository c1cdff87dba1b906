#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod clip;
pub mod database;
pub mod formats;
pub mod graph;
pub mod plugin;
pub mod sample;
pub mod skeleton;
pub mod synthesis;

pub use clip::Clip;
pub use skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};

/// The types most users need.
pub mod prelude {
    pub use crate::clip::Clip;
    pub use crate::formats::{ParseError, parse_amc, parse_asf, write_amc, write_asf};
    pub use crate::plugin::{
        CharacterArrived, CharacterMotion, ClipAsset, FollowPath, GraphReady, GraphStatus,
        MocapAssetPlugin, MotionCharacter, MotionDatabase, MotionGraphPlugin, MotionGraphSystems,
        MotionGraphs, Paused, SkeletonAsset, SteerHeading, SteerTarget, TransitionTaken,
    };
    pub use crate::skeleton::{JointTransforms, Pose, Skeleton, forward_kinematics};
}
