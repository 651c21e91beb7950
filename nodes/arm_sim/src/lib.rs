//! Physics core of the packing cell's arm simulation (issue 5), without DDS.
//!
//! [`episode::run_order`] executes one order in a fresh [`cell::Cell`]: it asks a `next_object`
//! callback what to pack next, picks the object with a top-down grasp, carries it along IK-followed
//! paths, places it where the [`placement`] heuristic says, and reports where everything ended and
//! the peak load on every fragile object ([`loads`]). An [`episode::Observer`] sees joint states
//! and frame poses at 50 Hz of simulated time, for `/joint_states`, `/tf` and `/clock`.

pub mod cell;
pub mod convert;
pub mod episode;
pub mod grasp;
pub mod layout;
pub mod loads;
pub mod motion;
pub mod placement;
pub mod policy;
pub mod scene;

pub use convert::FramePose;
pub use episode::{
    run_order, EpisodeConfig, EpisodeOutcome, ObjectOutcome, Observer, OrderOutcome, Snapshot,
};
pub use loads::FragileLoad;
