//! The arm simulation node's step types, free of DDS: [`executor::Executor`] executes one
//! `/packing_sequence` (the layout, the episode of `arm_episode`, simulated time running on
//! across orders) and maps the outcome to `/order_status` and `/placements`;
//! [`execution_log::ExecutionLog`] remembers what it started and finished across restarts;
//! [`planner_call`] asks `/next_object` with a request and turns the response into the episode's
//! answer.

pub mod execution_log;
pub mod executor;
pub mod planner_call;
