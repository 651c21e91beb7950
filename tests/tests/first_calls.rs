//! A fresh ROS 2 client's first call, timed from rclpy (ROS 2 Jazzy wheels, Fast DDS). Its own
//! test binary, so nothing else runs beside it: a timing under load measures the load.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::*;

/// A fresh Fast DDS client's first call is answered at once, not after Fast DDS's next
/// heartbeat (3 s): RustDDS asks for the request it dropped before matching the writer. The
/// bound is the defect's, not the target's: the target (none of 100 over 100 ms) is a benchmark
/// (`tests/python/first_calls.py`, README), as timings on a loaded machine measure the load.
#[test]
fn thirty_fresh_rclpy_clients_are_each_answered_at_once_not_after_a_heartbeat() {
    if !isolated("thirty_fresh_rclpy_clients_are_each_answered_at_once_not_after_a_heartbeat") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _planner = start_planner(state.path());
    let stdout = run_ok(&mut rclpy(
        "first_calls.py",
        &["--calls", "30", "--late-ms", "1000"],
    ));
    let calls: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(calls["calls"], 30);
    assert_eq!(calls["late"], 0, "first calls later than 1 s: {calls}");
}
