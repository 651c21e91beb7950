//! The cell checked by real ROS 2: rclpy from the ROS 2 Jazzy wheels on Fast DDS
//! (`tests/python/rclpy_peer.py`), as a ROS 2 user's own node would talk to it, and the arm's
//! `control_msgs` actions as ros2_control and MoveIt see them. Each test runs in its own network
//! namespace.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::*;
use packing_msgs::topics;
use ros2_client::action::{AsyncActionServer, GoalEndStatus};
use serde_json::Value;
use std::process::Stdio;
use std::time::Duration;

/// What `rclpy_peer.py COMMAND ARGS...` printed.
fn peer(command: &str, args: &[&str]) -> Value {
    let mut all = vec![command];
    all.extend(args);
    let stdout = run_ok(&mut rclpy("rclpy_peer.py", &all));
    serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("rclpy_peer.py {all:?} printed no JSON ({e}): {stdout}"))
}

/// The cell's nodes for an order, arm_sim with `arm` parameters.
fn cell_for_orders(state: &std::path::Path, arm: &[&str]) -> [NodeProcess; 3] {
    [
        NodeProcess::ready("intake", &[]),
        start_planner(state),
        start_arm(state, arm),
    ]
}

/// Every endpoint of the cell's nodes announces a type hash, and it is the one rclpy computes for
/// the same type (messages, service requests and replies, the `/pack_order` action's services and
/// topics on both sides, ros2-client's own endpoints).
#[test]
fn rclpy_sees_every_endpoint_with_its_own_type_hash() {
    if !isolated("rclpy_sees_every_endpoint_with_its_own_type_hash") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _cell = cell_for_orders(state.path(), &["placer:=service"]);
    let _placer = NodeProcess::ready("placer", &[]);
    // The other side of the action: a client, as `packing order` makes one.
    let mut client = test_peer("pack_order_client");
    let _goals = client
        .action_client(topics::PACK_ORDER, ros2_client::ServiceMapping::Enhanced)
        .unwrap();
    let nodes = [
        "intake",
        "planner",
        "arm_sim",
        "placer",
        "pack_order_client",
    ];
    let graph = peer("graph", &nodes);
    let own = graph["rclpy"].as_object().unwrap();
    let endpoints = graph["endpoints"].as_array().unwrap();
    let mut compared = 0;
    for e in endpoints {
        let (topic, ty, hash) = (&e["topic"], e["type"].as_str().unwrap(), &e["hash"]);
        assert!(hash.as_str().unwrap().starts_with("RIHS01_"), "{e}");
        if let Some(theirs) = own.get(ty) {
            assert_eq!(hash, theirs, "{topic} ({ty}): our hash is not rclpy's");
            compared += 1;
        }
    }
    let client_side = |kind: &str, ty: &str| {
        endpoints.iter().any(|e| {
            e["node"] == "pack_order_client" && e["kind"] == kind && e["type"].as_str() == Some(ty)
        })
    };
    assert!(client_side(
        "subscription",
        "packing_msgs::action::dds_::PackOrder_FeedbackMessage_"
    ));
    assert!(client_side(
        "publisher",
        "packing_msgs::action::dds_::PackOrder_SendGoal_Request_"
    ));
    for ty in [
        "packing_msgs::msg::dds_::Order_",
        "packing_msgs::msg::dds_::PlacementResult_",
        "packing_msgs::srv::dds_::NextObject_Request_",
        "packing_msgs::srv::dds_::PlaceObject_Response_",
        "rcl_interfaces::msg::dds_::Log_",
        "rcl_interfaces::srv::dds_::SetParameters_Request_",
        "rosgraph_msgs::msg::dds_::Clock_",
        "packing_msgs::action::dds_::PackOrder_SendGoal_Request_",
        "packing_msgs::action::dds_::PackOrder_GetResult_Response_",
        "packing_msgs::action::dds_::PackOrder_FeedbackMessage_",
        "action_msgs::srv::dds_::CancelGoal_Request_",
        "action_msgs::msg::dds_::GoalStatusArray_",
    ] {
        assert!(own.contains_key(ty), "rclpy saw no endpoint of {ty}");
    }
    assert!(compared > 40, "only {compared} endpoints compared");
}

/// The arm's two ros2_control actions (`control_msgs` FollowJointTrajectory on
/// `arm_controller/follow_joint_trajectory`, GripperCommand on `gripper_controller/gripper_cmd`),
/// served and called from Rust, announce on every endpoint the type hash rclpy computes from
/// control_msgs (ros-controls' files, built by `tests/setup_ros.sh` unless the venv has its own):
/// MoveIt and real controllers match them.
#[test]
fn rclpy_sees_the_controller_actions_with_control_msgs_own_type_hashes() {
    if !isolated("rclpy_sees_the_controller_actions_with_control_msgs_own_type_hashes") {
        return;
    }
    let mapping = ros2_client::ServiceMapping::Enhanced;
    let mut controllers = test_peer("controllers");
    let _arm = controllers
        .action_server(topics::FOLLOW_JOINT_TRAJECTORY, mapping)
        .unwrap();
    let _gripper = controllers
        .action_server(topics::GRIPPER_COMMAND, mapping)
        .unwrap();
    let mut executor = test_peer("executor");
    let _arm_goals = executor
        .action_client(topics::FOLLOW_JOINT_TRAJECTORY, mapping)
        .unwrap();
    let _gripper_goals = executor
        .action_client(topics::GRIPPER_COMMAND, mapping)
        .unwrap();
    let graph = peer("graph", &["controllers", "executor"]);
    let own = graph["rclpy"].as_object().unwrap();
    let endpoints = graph["endpoints"].as_array().unwrap();
    let mut compared = 0;
    for e in endpoints {
        let (topic, ty, hash) = (&e["topic"], e["type"].as_str().unwrap(), &e["hash"]);
        if ty.starts_with("control_msgs::") {
            let theirs = own.get(ty).unwrap_or_else(|| panic!("rclpy has no {ty}"));
            assert_eq!(hash, theirs, "{topic} ({ty}): our hash is not rclpy's");
            compared += 1;
        }
    }
    for (action, topic) in [
        (
            "FollowJointTrajectory",
            "arm_controller/follow_joint_trajectory",
        ),
        ("GripperCommand", "gripper_controller/gripper_cmd"),
    ] {
        for part in [
            "SendGoal_Request",
            "SendGoal_Response",
            "GetResult_Request",
            "GetResult_Response",
            "FeedbackMessage",
        ] {
            let ty = format!("control_msgs::action::dds_::{action}_{part}_");
            assert!(own.contains_key(&ty), "rclpy saw no endpoint of {ty}");
        }
        let feedback = format!("rt/{topic}/_action/feedback");
        assert!(
            endpoints.iter().any(|e| e["topic"] == feedback.as_str()
                && e["node"] == "controllers"
                && e["kind"] == "publisher"),
            "no feedback publisher on {feedback}"
        );
    }
    // Each action: goal and result requests and replies on both sides, feedback published and
    // heard.
    assert!(compared >= 20, "only {compared} endpoints compared");
}

/// Serves one goal: accepts it, publishes `answer`'s feedback, then its result (SUCCEEDED).
async fn serve_one_goal<G, R, F>(
    server: &AsyncActionServer<G, R, F>,
    answer: impl FnOnce(G) -> (F, R),
) -> Result<(), String>
where
    G: ros2_client::Message + Clone + 'static,
    R: ros2_client::Message + Clone + 'static,
    F: ros2_client::Message + std::fmt::Debug,
{
    let new = server
        .receive_new_goal()
        .await
        .map_err(|e| format!("goal: {e:?}"))?;
    let goal = server
        .get_new_goal(new.clone())
        .ok_or("no goal behind the handle")?;
    let (feedback, result) = answer(goal);
    let accepted = server
        .accept_goal(new)
        .await
        .map_err(|e| format!("accept: {e:?}"))?;
    let executing = server
        .start_executing_goal(accepted)
        .await
        .map_err(|e| format!("execute: {e:?}"))?;
    // The client's feedback reader discovered, not only its goal request.
    smol::Timer::after(Duration::from_millis(500)).await;
    server
        .publish_feedback(executing.clone(), feedback)
        .await
        .map_err(|e| format!("feedback: {e:?}"))?;
    server
        .send_result_response(executing, GoalEndStatus::Succeeded, result)
        .await
        .map_err(|e| format!("result: {e:?}"))
}

/// rclpy sends goals to the two controller actions served from Rust: a FollowJointTrajectory
/// goal (two joints, two points, a goal tolerance) and a GripperCommand goal arrive whole, and
/// the feedback and results rclpy reads back are what Rust sent: the CDR of every part matches.
#[test]
fn rclpy_goals_to_the_controller_actions_arrive_whole_and_their_results_come_back() {
    if !isolated("rclpy_goals_to_the_controller_actions_arrive_whole_and_their_results_come_back") {
        return;
    }
    use packing_msgs::control_msgs::action::{
        FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
        GripperCommandFeedback, GripperCommandGoal, GripperCommandResult,
    };
    let mapping = ros2_client::ServiceMapping::Enhanced;
    let mut controllers = test_peer("controllers");
    let arm = controllers
        .action_server(topics::FOLLOW_JOINT_TRAJECTORY, mapping)
        .unwrap();
    let gripper = controllers
        .action_server(topics::GRIPPER_COMMAND, mapping)
        .unwrap();
    let peer = rclpy("rclpy_peer.py", &["controllers"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let follow = |goal: FollowJointTrajectoryGoal| {
        let trajectory = &goal.trajectory;
        let last = trajectory.points.last().cloned().unwrap_or_default();
        let tolerances: Vec<String> = goal
            .goal_tolerance
            .iter()
            .map(|t| format!("{} {}", t.name, t.position))
            .collect();
        let summary = format!(
            "{} points for {} in {}; goal tolerance {}; within {} s",
            trajectory.points.len(),
            trajectory.joint_names.join(","),
            trajectory.header.frame_id,
            tolerances.join(","),
            goal.goal_time_tolerance.sec
        );
        let mut feedback = FollowJointTrajectoryFeedback {
            joint_names: trajectory.joint_names.clone(),
            desired: last,
            ..Default::default()
        };
        feedback.header.frame_id = trajectory.header.frame_id.clone();
        let result = FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::SUCCESSFUL,
            error_string: summary,
        };
        (feedback, result)
    };
    let grip = |goal: GripperCommandGoal| {
        let feedback = GripperCommandFeedback {
            position: goal.command.position / 2.0,
            ..Default::default()
        };
        let result = GripperCommandResult {
            position: goal.command.position,
            effort: goal.command.max_effort,
            stalled: false,
            reached_goal: true,
        };
        (feedback, result)
    };
    let served = within(Duration::from_secs(90), async {
        serve_one_goal(&arm, follow).await?;
        serve_one_goal(&gripper, grip).await
    });
    let output = peer.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "rclpy_peer.py controllers failed: {}\n{stdout}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(served, Some(Ok(())), "the goals were not served in time");
    let out: Value = serde_json::from_str(stdout.trim()).unwrap();
    let follow = &out["follow"];
    assert_eq!(follow["status"], 4, "SUCCEEDED: {out}");
    assert_eq!(follow["error_code"], 0, "{out}");
    assert_eq!(
        follow["error_string"],
        "2 points for shoulder,elbow in base_link; goal tolerance elbow 0.01; within 3 s",
        "{out}"
    );
    let feedback = &follow["feedback"][0];
    assert_eq!(
        feedback["joint_names"],
        serde_json::json!(["shoulder", "elbow"])
    );
    assert_eq!(feedback["desired"], serde_json::json!([0.3, 0.4]), "{out}");
    assert_eq!(feedback["desired_at"], serde_json::json!([2, 500]), "{out}");
    assert_eq!(feedback["frame_id"], "base_link", "{out}");
    let gripper = &out["gripper"];
    assert_eq!(gripper["status"], 4, "SUCCEEDED: {out}");
    assert_eq!(gripper["position"], 0.04, "{out}");
    assert_eq!(gripper["effort"], 20.0, "{out}");
    assert_eq!(gripper["reached_goal"], true, "{out}");
    assert_eq!(gripper["feedback"][0]["position"], 0.02, "{out}");
}

/// An rclpy `rosgraph_msgs/Clock` publisher drives a node started with `use_sim_time:=true`:
/// the node stamps its parameter events with that clock.
#[test]
fn an_rclpy_clock_drives_a_node_started_with_use_sim_time() {
    if !isolated("an_rclpy_clock_drives_a_node_started_with_use_sim_time") {
        return;
    }
    let _intake = NodeProcess::ready("intake", &["use_sim_time:=true"]);
    let event = peer("clock", &["intake", "1234.5"]);
    let stamp = event["stamp"].as_f64().unwrap();
    assert!(
        (stamp - 1234.5).abs() < 1e-6,
        "stamped {stamp}, not sim time"
    );
}

/// rclpy lists, reads and describes a node's parameters; a bad value is refused with its reason.
#[test]
fn rclpy_reads_parameters_and_hears_why_a_bad_value_is_refused() {
    if !isolated("rclpy_reads_parameters_and_hears_why_a_bad_value_is_refused") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _planner = start_planner(state.path());
    let params = peer("params", &["planner", "method", "astrology"]);
    let names = params["names"].as_array().unwrap();
    assert!(names.contains(&"method".into()) && names.contains(&"use_sim_time".into()));
    assert_eq!(params["described"], params["names"]);
    assert_eq!(params["set_ok"], false);
    assert!(
        params["set_reason"]
            .as_str()
            .unwrap()
            .contains("must be one of"),
        "{params}"
    );
}

/// An order from rclpy goes through the real cell: accepted, planned, executed and DONE, with
/// its sequence and a placement per object; `/next_object` answers for it.
#[test]
fn an_rclpy_order_is_packed_and_its_sequence_placements_and_next_object_arrive() {
    if !isolated("an_rclpy_order_is_packed_and_its_sequence_placements_and_next_object_arrive") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _cell = cell_for_orders(state.path(), &[]);
    let out = peer("order", &["rclpy-1", "058 golf ball", "007 tuna fish can"]);
    let states: Vec<u64> = out["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_u64().unwrap())
        .collect();
    assert_eq!(
        states,
        [1, 3, 4, 5],
        "ACCEPTED, PLANNED, EXECUTING, DONE: {out}"
    );
    assert_eq!(out["reason_code"], "REASON_NONE", "{out}");
    assert_eq!(out["sequence"].as_array().unwrap().len(), 2, "{out}");
    let placements = out["placements"].as_array().unwrap();
    assert_eq!(placements.len(), 2, "{out}");
    assert!(placements.iter().all(|p| p["in_box"] == true), "{out}");
    assert_eq!(out["next_object"]["ok"], true, "{out}");
}

/// `/pack_order` from rclpy: feedback as each object is placed, and a result with the final
/// state and every placement. A goal `/orders` would reject is refused.
#[test]
fn an_rclpy_goal_packs_an_order_with_feedback_per_object_and_every_placement() {
    if !isolated("an_rclpy_goal_packs_an_order_with_feedback_per_object_and_every_placement") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _cell = cell_for_orders(state.path(), &[]);
    let out = peer(
        "pack",
        &["goal-1", "058 golf ball", "007 tuna fish can", "013 apple"],
    );
    assert_eq!(out["status"], 4, "SUCCEEDED: {out}");
    assert_eq!(out["state"], 5, "DONE: {out}");
    assert_eq!(out["reason_code"], "REASON_NONE", "{out}");
    let placements = out["placements"].as_array().unwrap();
    assert_eq!(placements.len(), 3, "{out}");
    assert!(placements.iter().all(|p| p["in_box"] == true), "{out}");
    let placed: Vec<u64> = out["feedback"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["placed"].as_u64().unwrap())
        .collect();
    for k in 1..=3 {
        assert!(placed.contains(&k), "no feedback at {k} placed: {out}");
    }
    let refused = peer("pack", &["goal-2", "999 anvil"]);
    assert_eq!(refused["accepted"], false, "{refused}");
    let again = peer("pack", &["goal-1", "013 apple"]);
    assert_eq!(again["accepted"], false, "a second goal-1: {again}");
}

/// A cancel mid-order stops the arm after the object in hand: CANCELED, and what it placed stays
/// in the box (arm_sim in real time, so the order is still going when the cancel comes).
#[test]
fn an_rclpy_cancel_stops_the_order_after_the_object_in_hand() {
    if !isolated("an_rclpy_cancel_stops_the_order_after_the_object_in_hand") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _cell = cell_for_orders(state.path(), &["pacing:=realtime"]);
    let items = [
        "058 golf ball",
        "007 tuna fish can",
        "013 apple",
        "018 plum",
        "017 orange",
    ];
    let mut args = vec!["--cancel-after", "1", "goal-c"];
    args.extend(items);
    let out = peer("pack", &args);
    assert_eq!(out["cancel_accepted"], true, "{out}");
    assert_eq!(out["status"], 5, "CANCELED: {out}");
    assert_eq!(out["state"], 7, "CANCELED: {out}");
    assert_eq!(out["reason_code"], "REASON_CANCELED", "{out}");
    assert!(
        out["reason"]
            .as_str()
            .unwrap()
            .contains("canceled on request"),
        "{out}"
    );
    let placements = out["placements"].as_array().unwrap();
    assert_eq!(
        placements.len(),
        items.len(),
        "every object has its placement: {out}"
    );
    let in_box = placements.iter().filter(|p| p["in_box"] == true).count();
    assert!(
        (1..items.len()).contains(&in_box),
        "{in_box} in the box: {out}"
    );
}

/// rclpy drives arm_sim's simulated hardware (`executive:=false`) as MoveIt drives a
/// ros2_control arm: a FollowJointTrajectory goal to a joint configuration succeeds with
/// `/joint_states` there; one naming a joint the arm does not have ends INVALID_JOINTS; the
/// gripper closed on nothing reaches its goal; a goal canceled mid-motion ends CANCELED with the
/// arm stopped short of it.
#[test]
fn rclpy_drives_the_simulated_arm_as_moveit_would() {
    if !isolated("rclpy_drives_the_simulated_arm_as_moveit_would") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _arm = start_arm(state.path(), &["executive:=false", "pacing:=realtime"]);
    let out = peer("drive_arm", &[]);
    let (succeeded, canceled, aborted) = (4, 5, 6);
    let moved = &out["moved"];
    assert_eq!(moved["status"], succeeded, "{out}");
    assert_eq!(moved["error_code"], 0, "{out}");
    assert!(moved["off_by"].as_f64().unwrap() < 1e-3, "{out}");
    assert!(moved["feedback"].as_u64().unwrap() > 10, "{out}");
    let wrong = &out["wrong_names"];
    assert_eq!(wrong["status"], aborted, "{out}");
    assert_eq!(wrong["error_code"], -2, "INVALID_JOINTS: {out}");
    assert!(
        wrong["error_string"]
            .as_str()
            .unwrap()
            .contains("`shoulder`"),
        "{out}"
    );
    let gripper = &out["gripper"];
    assert_eq!(gripper["status"], succeeded, "{out}");
    assert_eq!(gripper["reached_goal"], true, "{out}");
    assert_eq!(gripper["stalled"], false, "{out}");
    assert_eq!(gripper["position"], 0.0, "{out}");
    let cancel = &out["canceled"];
    assert_eq!(cancel["status"], canceled, "{out}");
    assert_eq!(cancel["cancel_accepted"], true, "{out}");
    assert!(cancel["moved_after"].as_f64().unwrap() < 1e-9, "{out}");
    assert!(cancel["short_of_goal"].as_f64().unwrap() > 0.05, "{out}");
}
