//! Retargeting: a database's motion played on another skeleton (other bone names, other
//! proportions, another rest pose).
//!
//! [`JointMap`] pairs the two rigs' bones (legs, arms, spine and neck, found from names and the
//! hierarchy, overridable by name); [`Retarget`] carries each frame's world bone rotations across
//! through a common reference pose and scales the root's translation by the ratio of leg lengths;
//! [`retarget_motion`] does that for a whole motion and plants the feet again with the foot-skate
//! cleanup solved on the target's own legs. Plain Rust on `glam`, as the rest of the core.

mod map;
mod motion;
mod parts;
mod reference;
mod transfer;

pub use map::{JointMap, MapError};
pub use motion::{GroundOptions, RetargetedMotion, planted_toe_height, retarget_motion};
pub(crate) use parts::{Arm, BodyParts, Leg};
pub use reference::reference_pose;
pub use transfer::{Retarget, TransferScratch};
