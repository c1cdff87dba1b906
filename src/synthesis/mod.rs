//! Synthesis building blocks: blend weights, pose alignment and blending, and random walks over
//! a [`crate::graph::MotionGraph`].
//!
//! [`Player`] plays a walk incrementally (the Bevy runtime calls it every frame);
//! [`synthesize`] uses it offline: random walks or path following ([`Control::Path`], branch and
//! bound), foot-skate cleanup ([`clean_foot_skate`]); [`crate::Clip::from_poses`] writes the
//! result as AMC channels.

mod blend;
mod cleanup;
mod controller;
mod evaluate;
mod feet_step;
mod foot_lock;
mod foot_way;
mod inertia;
mod knee_side;
mod leg_limits;
pub mod matching;
mod motion;
mod pace;
mod plan;
mod pose_frame;
mod prefetch;
pub(crate) use prefetch::prefetch_slice;
mod player;
mod response;
mod route;
mod stick;
mod table;
mod toe_floor;
mod variety;

pub use blend::BlendCurve;
pub(crate) use blend::blend_weight_at;
pub use cleanup::clean_foot_skate;
pub(crate) use cleanup::{REACH_MARGIN, clean_foot_skate_raised};
pub(crate) use controller::ActionOutcome;
pub use controller::{Action, Control, Controller};
pub use evaluate::{MotionStats, ground_speeds, motion_stats};
pub use foot_lock::FootLock;
pub(crate) use foot_lock::{
    FeetState, FeetStep, GroundInput, Legs, PoseFrame, drop_needed, place_feet, toe_ends,
};
pub use motion::{LoggedFrame, SynthesisOptions, Synthesized, TransitionLog, synthesize};
pub use pace::{PaceCache, PaceValues};
pub use plan::{GroundPath, PathError, PlanConfig};
pub use player::{Player, PlayerConfig, TakenEdge, TransitionStyle};
pub use response::{StickResponse, ground_track, percentile, stick_response, turn_rates};
pub use stick::{Stick, StickCommand, StickError, StickMix};
pub use table::PoseTable;
