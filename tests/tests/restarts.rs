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
    let arm_state = tempfile::tempdir().unwrap();
    let _arm = start_arm(arm_state.path(), &[]);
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
fn sigterm_stops_intake_planner_recorder_vr_sim_and_viz_within_a_second() {
    if !isolated("sigterm_stops_intake_planner_recorder_vr_sim_and_viz_within_a_second") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let bags = tempfile::tempdir().unwrap();
    let output = format!("output:={}", bags.path().join("bag").display());
    let mut nodes = vec![
        NodeProcess::ready("intake", &[]),
        start_planner(state.path()),
        NodeProcess::ready("recorder", &[&output]),
        NodeProcess::ready("cell_description", &[]),
        NodeProcess::ready("viz", &["port:=0"]),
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

/// The final statuses heard for each order within `quiet` of the last one.
fn ends(customer: &Customer, quiet: Duration) -> Vec<(String, u8, String)> {
    let mut ends = Vec::new();
    while let Some(s) = receive_until(&customer.statuses, quiet, |s| {
        matches!(s.state, OrderStatus::DONE | OrderStatus::FAILED)
    }) {
        ends.push((s.order_id, s.state, s.reason));
    }
    ends.sort();
    ends
}

#[test]
fn a_restarted_arm_packs_no_finished_order_again_and_fails_the_one_cut_off() {
    if !isolated("a_restarted_arm_packs_no_finished_order_again_and_fails_the_one_cut_off") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let arm_state = tempfile::tempdir().unwrap();
    let _intake = NodeProcess::ready("intake", &[]);
    let _planner = start_planner(state.path());
    let mut arm = start_arm(arm_state.path(), &[]);
    let customer = Customer::new();
    let small = ["apple", "tuna fish can"];
    for id in ["one", "two", "three"] {
        let (end, _) = customer.pack(id, &small);
        assert_eq!(end.state, OrderStatus::DONE, "{end:?}");
    }
    // Killed in the middle of the fourth order's episode.
    customer.send("cut", &TEN);
    assert!(
        receive_until(&customer.statuses, WAIT, |s| s.order_id == "cut"
            && s.state == OrderStatus::EXECUTING)
        .is_some()
    );
    std::thread::sleep(Duration::from_millis(300));
    arm.kill_hard();
    let started = Instant::now();
    let arm = start_arm(arm_state.path(), &[]);
    // It hears the four latched sequences again and executes none of them; the cut-off order
    // ends FAILED, interrupted.
    let heard = ends(&customer, Duration::from_secs(5));
    let cut: Vec<_> = heard.iter().filter(|(id, ..)| id == "cut").collect();
    assert_eq!(cut.len(), 1, "{heard:?}");
    assert_eq!(cut[0].1, OrderStatus::FAILED);
    assert!(cut[0].2.contains("interrupted"), "{heard:?}");
    assert!(
        heard.iter().all(|(id, ..)| id == "cut"),
        "a finished order ended again: {heard:?}"
    );
    let executed: Vec<String> = arm
        .log_lines()
        .into_iter()
        .filter(|l| l.contains("INFO executing "))
        .collect();
    assert!(executed.is_empty(), "executed again: {executed:?}");
    assert!(started.elapsed() < Duration::from_secs(60));
    let (end, placed) = customer.pack("fifth", &small);
    assert_eq!(end.state, OrderStatus::DONE, "{end:?}");
    assert!(placed.iter().all(|p| p.in_box), "{placed:?}");
}

#[test]
fn sigterm_stops_a_busy_arm_within_a_second_and_the_order_ends_interrupted() {
    if !isolated("sigterm_stops_a_busy_arm_within_a_second_and_the_order_ends_interrupted") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let arm_state = tempfile::tempdir().unwrap();
    let _intake = NodeProcess::ready("intake", &[]);
    let _planner = start_planner(state.path());
    let mut arm = start_arm(arm_state.path(), &["pacing:=realtime"]);
    let customer = Customer::new();
    customer.send("slow", &TEN);
    customer.send("queued", &["apple"]);
    assert!(
        receive_until(&customer.statuses, WAIT, |s| s.order_id == "slow"
            && s.state == OrderStatus::EXECUTING)
        .is_some()
    );
    std::thread::sleep(Duration::from_secs(2));
    // Statuses are read while the node stops: samples a reader has not taken when their writer's
    // participant goes away are dropped by RustDDS.
    let signalled = Instant::now();
    unsafe { libc::kill(arm.pid() as i32, libc::SIGTERM) };
    let mut heard = Vec::new();
    let mut exited_after = None;
    while signalled.elapsed() < Duration::from_secs(4) {
        if let Some(s) = receive_until(&customer.statuses, Duration::from_millis(20), |s| {
            matches!(s.state, OrderStatus::DONE | OrderStatus::FAILED)
        }) {
            heard.push((s.order_id, s.state, s.reason));
        }
        if exited_after.is_none() && !arm.is_running() {
            exited_after = Some(signalled.elapsed());
        }
    }
    let took = exited_after.expect("arm_sim did not exit");
    assert!(took < Duration::from_secs(1), "took {took:?}");
    assert_eq!(arm.stop(), Some(0));
    assert_eq!(heard.len(), 1, "{heard:?}\n{}", arm.log_lines().join("\n"));
    assert_eq!(
        (heard[0].0.as_str(), heard[0].1),
        ("slow", OrderStatus::FAILED)
    );
    assert!(heard[0].2.contains("interrupted"), "{heard:?}");
}
