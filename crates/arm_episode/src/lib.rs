//! One order packed by the simulated arm, without DDS.
//!
//! [`episode::run_order`] executes an order in a fresh `cell_world::cell::Cell`: the order loop
//! ([`sequencing`]) asks the planner ([`next_object::NextObject`]) what to pack next and skips
//! what fits nowhere now; each object is picked with a top-down grasp, turned into the resting
//! pose the placement chose (a modelled regrasp), carried along IK-followed paths and released;
//! the outcome says where everything ended, what is in the box and below its rim, and the peak
//! load on every fragile object. An [`episode::Observer`] sees joint states and frame poses at
//! 50 Hz of simulated time, for `/joint_states`, `/tf` and `/clock`. [`policy`] has the order
//! policies of tests and the bench.

pub mod episode;
pub mod next_object;
pub mod outcome;
pub mod place;
pub mod policy;
pub mod sequencing;

pub use episode::{
    run_order, run_order_placing, EpisodeConfig, EpisodeOutcome, ObjectOutcome, Observer,
    OrderFailure, OrderOutcome, Snapshot,
};
pub use next_object::{NextAnswer, NextObject};
