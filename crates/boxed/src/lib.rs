//! The BoxED dataset (Santos et al.: human packing demonstrations collected in VR), for every
//! crate that reads it.
//!
//! - [`dataset`]: the loader (scenes, placements, initial objects, trajectories) and
//!   [`Demonstration`], the packing order that learners train on (from BoxED or from a bag).
//! - [`frame`]: the Unity (left-handed, Y up) to ROS (REP 103) conversion, in one place.

pub mod dataset;
pub mod frame;

pub use dataset::{DatasetError, Demonstration};
