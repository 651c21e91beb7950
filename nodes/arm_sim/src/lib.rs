//! Physics core of the packing cell's arm simulation, without DDS.
//!
//! [`episode::run_order`] executes one order in a fresh [`cell::Cell`]: the order loop
//! ([`sequencing`]) asks the planner ([`next_object::NextObject`]) what to pack next and skips what
//! fits nowhere now; each object is picked with a top-down grasp, turned into the resting pose the
//! [`placement`] search chose ([`orient`]; a modelled regrasp), carried along IK-followed paths
//! ([`motion`]) and released; the outcome says where everything ended, what is in the box and
//! below its rim, and the peak load on every fragile object ([`loads`]). An [`episode::Observer`]
//! sees joint states and frame poses at 50 Hz of simulated time, for `/joint_states`, `/tf` and
//! `/clock`. [`executor::Executor`] is the node's step: one `/packing_sequence` in, the statuses
//! and `/placements` out; [`execution_log::ExecutionLog`] remembers what it finished across
//! restarts.

pub mod cell;
pub mod convert;
pub mod episode;
pub mod execution_log;
pub mod executor;
pub mod grasp;
pub mod layout;
pub mod loads;
pub mod motion;
pub mod next_object;
pub mod orient;
pub mod people_faces;
pub mod placement;
pub mod policy;
pub mod replay;
pub mod scene;
pub mod sequencing;

pub use convert::FramePose;
pub use episode::{
    run_order, EpisodeConfig, EpisodeOutcome, ObjectOutcome, Observer, OrderOutcome, Snapshot,
};
pub use loads::FragileLoad;
pub use next_object::{NextAnswer, NextObject};
