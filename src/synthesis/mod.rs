//! Synthesis building blocks: blend weights, pose alignment and blending, and random walks over
//! a [`crate::graph::MotionGraph`].
//!
//! Groundwork for the synthesis issue: random-walk synthesis with alignment and blending, and
//! export to AMC. Path following, steering and foot-skate cleanup are still to come.

mod blend;
mod evaluate;
mod export;
mod motion;
mod walk;

pub use blend::{BlendCurve, align_pose, blend_poses, blend_weight};
pub use evaluate::{MotionStats, motion_stats};
pub use export::{poses_to_clip, quat_to_euler};
pub use motion::{LoggedFrame, Synthesized, TransitionLog, compose, synthesize_random};
pub use walk::{RandomWalk, Step};
