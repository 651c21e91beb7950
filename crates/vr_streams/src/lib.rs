//! The VR rig as topic streams: BoxED scenes replayed as the headset, hand controller and demo
//! events would have been streamed, in ROS frames (converted by `boxed::frame`).
//!
//! - [`schedule`]: one scene as a timed list of messages ([`schedule::replay`]);
//! - [`pacer`]: when to publish each of them ([`pacer::Pacer`]): at the pace (real time, N
//!   times faster, as fast as possible) and, when asked, within the recorder's window.
//!
//! The node (`main.rs`) only loads scenes, asks the pacer, sleeps as it says, and publishes.

pub mod pacer;
pub mod schedule;

/// The shared BoxED scenes for tests (`$BOXED_DATASET`, else beside the workspace); None, with a
/// message, when they are absent.
#[cfg(test)]
pub(crate) fn shared_dataset() -> Option<std::path::PathBuf> {
    boxed::dataset::shared_for_tests()
}
