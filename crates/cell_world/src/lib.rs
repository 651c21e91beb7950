//! The packing cell's simulated world, without DDS: the rapier world with the URDF arm, the table,
//! the box and an order's objects (catalog primitives or BoxED mesh hulls) ([`cell`]); table
//! layouts the arm reaches ([`layout`], [`scene`]); the arm's reach with the tool down
//! ([`reach`]); which colliders an object touches ([`touch`]); the loads on fragile objects
//! ([`loads`]); "in the box" ([`mod@box_fit`]); and the one place geometry changes type
//! ([`convert`]).

pub mod box_fit;
pub mod cell;
pub mod convert;
pub mod layout;
pub mod loads;
pub mod reach;
pub mod scene;
pub mod touch;

pub use box_fit::{box_fit, in_box, BoxFit};
pub use convert::FramePose;
pub use loads::FragileLoad;
