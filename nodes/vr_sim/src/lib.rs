//! The VR rig as topic streams: BoxED scenes replayed as the headset, hand controller and demo
//! events would have been streamed, in ROS frames (converted by `boxed::frame`).
//!
//! - [`schedule`]: one scene as a timed list of messages ([`schedule::replay`]), the pace.
//!
//! The node (`main.rs`) only loads scenes, waits, and publishes.

pub mod schedule;

/// The shared BoxED scenes for tests (`$BOXED_DATASET`, else beside the workspace); None, with a
/// message, when they are absent.
#[cfg(test)]
pub(crate) fn shared_dataset() -> Option<std::path::PathBuf> {
    boxed::dataset::shared_for_tests()
}
