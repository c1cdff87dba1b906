//! Motion matching on the graph's database (Clavet, GDC 2016; Holden et al. 2020): every
//! ~0.1 s, and at once when the input changes much, the frame whose pose and future
//! trajectory best fit the pose shown and the trajectory the input asks for is searched over
//! every frame the graph keeps; when it beats playing on by a margin, the character jumps
//! there and inertialization hides the jump. Between jumps the graph plays on, choosing its
//! own transitions at node ends toward the same heading and pace, so a character answers a
//! stick at once and still plays the graph's clean transitions where they serve.
//!
//! `features.rs`: what is compared; `search.rs`: the exact search over a tree of boxes,
//! measured along the data's principal axes (`principal.rs`);
//! `trajectory.rs`: the future the input asks for; `steer.rs`: when to search and jump;
//! `orientation.rs`: the facing turned toward what is asked, for the graph's planner too.

mod features;
mod orientation;
mod principal;
mod search;
mod steer;
mod trajectory;

pub(crate) use features::travel_minus_facing;
pub use features::{MatchFeatures, MatchWeights, TRAJECTORY_DIMS};
pub(crate) use orientation::adjust_orientation;
pub use search::{Match, MatchIndex};
pub(crate) use steer::Ask;
pub use steer::MatchConfig;
pub(crate) use steer::{Steered, steer};
pub use trajectory::{DesiredMotion, RootState, predicted_trajectory};
