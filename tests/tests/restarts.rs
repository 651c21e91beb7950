//! Nodes killed and stopped: an intake killed with -9 in the middle of an order and restarted
//! loses nothing it acknowledged and packs nothing twice; SIGTERM stops every node within a
//! second with exit code 0, also while it is busy.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::customer::{Customer, TEN};
use cell_tests::*;
use packing_msgs::msg::OrderStatus;
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(30);

#[test]
fn an_intake_killed_mid_order_is_restarted_and_every_acknowledged_order_ends_once() {
    if !isolated("an_intake_killed_mid_order_is_restarted_and_every_acknowledged_order_ends_once") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let mut intake = NodeProcess::ready("intake", &[]);
    let _planner = start_planner(state.path());
    let _arm = NodeProcess::ready("arm_sim", &[]);
    let customer = Customer::new();
    customer.send("before-crash", &TEN);
    assert!(
        receive_until(&customer.statuses, WAIT, |s| s.order_id == "before-crash"
            && s.state == OrderStatus::ACCEPTED)
        .is_some(),
        "not accepted"
    );
    intake.kill_hard();
    let _intake = NodeProcess::ready("intake", &[]);
    // The restarted intake does not remember the id; the planner does, so a resend of the
    // acknowledged order is not packed again.
    std::thread::sleep(Duration::from_millis(500));
    customer.send("before-crash", &TEN);
    customer.send("after-crash", &["apple", "sugar box"]);
    let mut ends: Vec<(String, u8)> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(240);
    while Instant::now() < deadline && ends.len() < 2 {
        if let Some(s) = receive_until(&customer.statuses, Duration::from_secs(5), |s| {
            matches!(s.state, OrderStatus::DONE | OrderStatus::FAILED)
        }) {
            ends.push((s.order_id, s.state));
        }
    }
    // Anything late (a second DONE) would come now.
    while let Some(s) = receive_until(&customer.statuses, Duration::from_secs(3), |s| {
        matches!(s.state, OrderStatus::DONE | OrderStatus::FAILED)
    }) {
        ends.push((s.order_id, s.state));
    }
    ends.sort();
    assert_eq!(
        ends,
        [
            ("after-crash".to_string(), OrderStatus::DONE),
            ("before-crash".to_string(), OrderStatus::DONE)
        ]
    );
}

/// Sends SIGTERM and measures how long the node takes to exit, and with what code.
fn stop_timed(node: &mut NodeProcess) -> (Option<i32>, Duration) {
    let started = Instant::now();
    let code = node.stop();
    (code, started.elapsed())
}

#[test]
fn sigterm_stops_intake_planner_vr_sim_and_recorder_within_a_second() {
    if !isolated("sigterm_stops_intake_planner_vr_sim_and_recorder_within_a_second") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let bags = tempfile::tempdir().unwrap();
    let output = format!("output:={}", bags.path().join("bag").display());
    let mut nodes = vec![
        NodeProcess::ready("intake", &[]),
        start_planner(state.path()),
        NodeProcess::ready("recorder", &[&output]),
    ];
    // vr_sim busy replaying in real time (a scene lasts tens of seconds).
    if let Some(dataset) = boxed::dataset::shared_for_tests() {
        let dataset = format!("dataset:={}", dataset.display());
        let vr = NodeProcess::with_params("vr_sim", &[&dataset, "scenes:=p10_s1", "rate:=1"]);
        assert!(vr.wait_for_log("ready", WAIT), "vr_sim did not start");
        std::thread::sleep(Duration::from_millis(500));
        nodes.push(vr);
    }
    for node in &mut nodes {
        let (code, took) = stop_timed(node);
        assert_eq!(code, Some(0), "{} exit code", node.name);
        assert!(took < Duration::from_secs(1), "{} took {took:?}", node.name);
    }
}
