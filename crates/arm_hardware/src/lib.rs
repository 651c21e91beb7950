//! The packing cell's simulated arm as ros2_control hardware, without DDS.
//!
//! [`SimArm`] owns `cell_world`'s rapier world and serves what a real arm's controllers serve:
//! a joint trajectory (`joint_trajectory`: `trajectory_msgs/JointTrajectory`'s points,
//! interpolated as joint_trajectory_controller does), checked against the URDF's joints and limits and
//! followed at physics rate ([`follow`]: FollowJointTrajectory's error codes as
//! [`FollowError`]), stopped by a cancel or when what the gripper holds is pushed against
//! something; and a parallel gripper ([`gripper`]: GripperCommand) whose fingers stop on the
//! first object between the jaws and hold it.

pub mod follow;
pub mod gripper;
pub mod sim_arm;

pub use follow::FollowError;
pub use gripper::GripResult;
pub use joint_trajectory::{Point, Trajectory};
pub use sim_arm::{Ended, SimArm};
