//! What the executive asks of the arm: the two ros2_control controllers, and what the cell
//! shows. Over DDS these are the FollowJointTrajectory and GripperCommand actions, `/joint_states`
//! and `/tf`; in the bench, the simulated hardware in-process.

use crate::seen::Seen;
use joint_trajectory::Trajectory;

/// Why a trajectory did not reach its end.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Stopped {
    /// The controller refused it (`INVALID_JOINTS`, `INVALID_GOAL`).
    #[error("refused: {0}")]
    Refused(String),
    /// The arm stopped on the way (`PATH_TOLERANCE_VIOLATED`, `GOAL_TOLERANCE_VIOLATED`): what
    /// it holds pressed on something.
    #[error("stopped: {0}")]
    Blocked(String),
    /// The controller did not answer, or the node is stopping.
    #[error("{0}")]
    Lost(String),
}

/// How a gripper command ended (`control_msgs/action/GripperCommand`'s result).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gripped {
    pub position: f64,
    pub stalled: bool,
    pub reached_goal: bool,
}

/// The arm's controllers and what the cell shows.
pub trait Controllers {
    /// Follows `trajectory` to its end, or says why it stopped.
    fn follow(&mut self, trajectory: Trajectory) -> Result<(), Stopped>;
    /// Moves each finger to `position` (m), closing with at most `max_effort` (N).
    fn grip(&mut self, position: f64, max_effort: f64) -> Result<Gripped, Stopped>;
    /// Holds still for `seconds` (the world goes on: what was let go settles).
    fn wait(&mut self, seconds: f64) -> Result<(), Stopped>;
    /// The joints and every frame as they are now.
    fn see(&mut self) -> Seen;
}
