//! The packing cell's executive for any arm under ros2_control, without DDS and without physics
//! (no rapier in its dependency tree).
//!
//! It drives the arm only through what ros2_control's controllers serve ([`Controllers`]: a
//! joint trajectory to follow, a gripper command) and sees the cell only as a real cell shows
//! it ([`Seen`]: the joints, and each object's pose as a perception node publishes it on
//! `/tf`). Kinematics come from the URDF ([`arm_kinematics`]). [`pick_place::PickPlace`] packs
//! one object where the placer's answer says: over the table to above the object, down, close
//! the gripper on it, up to the carrying height, in towards the base and round on the place's
//! bearing (the answer's approach), out, down until the place or until the arm stops on what is
//! below, open, back out. [`seen`] judges from the observed poses and the catalog whether an
//! object is in the box.

pub mod controllers;
pub mod order;
pub mod pick_place;
pub mod report;
pub mod request;
pub mod seen;

pub use controllers::{Controllers, Stopped};
pub use pick_place::{PickPlace, PickPlaceError};
pub use seen::Seen;

#[cfg(test)]
mod tests;
