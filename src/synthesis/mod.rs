//! Synthesis building blocks: blend weights, pose alignment and blending, and random walks over
//! a [`crate::graph::MotionGraph`].
//!
//! [`Player`] plays a walk incrementally (the Bevy runtime calls it every frame);
//! [`synthesize`] uses it offline: random walks or path following ([`plan_path`], branch and
//! bound), foot-skate cleanup ([`clean_foot_skate`]), and export to AMC ([`poses_to_clip`]).

mod blend;
mod cleanup;
mod contact;
mod controller;
mod evaluate;
mod export;
mod motion;
mod plan;
mod player;
mod table;
mod walk;

pub use crate::skeleton::quat_to_euler;
pub use blend::{
    BlendCurve, align_pose, align_pose_in_place, blend_into, blend_poses, blend_weight,
    blend_weight_at,
};
pub use cleanup::{CLEANUP_RAMP, clean_foot_skate};
pub use contact::{CONTACT_HEIGHT, CONTACT_SPEED, MIN_CONTACT_FRAMES, detect_contacts};
pub use controller::{Control, Controller, RECENT_NODES, RECENT_WEIGHT};
pub use evaluate::{MotionStats, motion_stats};
pub use export::poses_to_clip;
pub use motion::{
    LoggedFrame, SynthesisOptions, Synthesized, TransitionLog, synthesize, synthesize_random,
};
pub use plan::{GroundPath, PathError, Plan, PlanConfig, PlanStart, plan_path};
pub use player::{Player, PlayerConfig, TakenEdge};
pub use table::{Foot, PoseTable, is_thigh};
pub use walk::{RandomWalk, Step};
