//! The arm's kinematics from its URDF, without physics (no rapier): what an executive that
//! drives a real arm through its controllers computes for itself.
//!
//! [`Kinematics`] reads `arm.urdf` (the arm, from `base_link` to the `tcp` link) and
//! `cell.urdf` (where the arm stands: the `arm_mount` link) with the `k` crate, and answers the
//! tool-centre point's pose for joint values and the joint values for a pose (damped least
//! squares IK seeded from where the arm is). [`path`] turns a Cartesian move of the TCP into a joint
//! trajectory for a controller: points at a fixed rate, each with velocities, on a smooth time
//! law, within the URDF's limits.

pub mod kinematics;
pub mod path;

pub use k::nalgebra;
pub use kinematics::{cell_frame, Joint, Kinematics, KinematicsError};
pub use path::{Move, PathKind, Speeds};

/// A pose in the world frame (REP 103: x forward, y left, z up, metres).
pub type Pose = nalgebra::Isometry3<f64>;

#[cfg(test)]
mod tests;
