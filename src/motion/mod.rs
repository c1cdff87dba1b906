//! What a piece of motion does, read from its poses alone (no labels): when feet are planted
//! ([`detect_contacts`]) and per-frame descriptors — ground speed, turn rate, root height above
//! standing, airborne, standing still ([`FrameMotion`], [`frame_motion`]) — that the graph
//! stores per node ([`NodeMotion`]) and the controller steers by.

mod contact;
mod descriptors;

pub(crate) use contact::contact_runs;
pub use contact::detect_contacts;
pub(crate) use contact::detect_contacts_of;
pub(crate) use descriptors::FrameMotionBuilder;
pub(crate) use descriptors::STILL_SPEED;
pub use descriptors::{FrameMotion, NodeMotion, frame_motion, speed_histogram};
