//! Every node checks its parameters: a bad value given at start stops the node with the reason
//! (nothing is silently replaced by a default), and one set at run time through the
//! `rcl_interfaces` parameter services is refused with the reason while the node goes on.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::*;
use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{Parameter, ParameterValue, ServiceMapping};
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(30);

/// Bad values, one per node: (node, parameter, value as given on the command line).
const BAD_AT_START: [(&str, &str, &str); 14] = [
    ("intake", "max_items", "0"),
    ("intake", "use_sim_time", "maybe"),
    ("intake", "order_id_memory_s", ".inf"),
    ("planner", "method", "astrology"),
    ("planner", "order_memory_s", "-1.0"),
    ("vr_sim", "timeout", ".inf"),
    ("vr_sim", "rate", "fast-ish"),
    ("recorder", "compression", "rar"),
    ("recorder", "chunk_size_kb", "0"),
    ("arm_sim", "pacing", "warp"),
    ("arm_sim", "next_object_timeout", ".inf"),
    ("viz", "port", "70000"),
    ("viz", "address", "everywhere"),
    ("cell_description", "catalog", "3"),
];

#[test]
fn a_bad_parameter_at_start_stops_the_node_with_the_reason() {
    if !isolated("a_bad_parameter_at_start_stops_the_node_with_the_reason") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    for (node, name, value) in BAD_AT_START {
        let state_dir = format!("state_dir:={}", state.path().display());
        let bad = format!("{name}:={value}");
        let mut params = vec![bad.as_str()];
        if node == "planner" {
            params.push(&state_dir);
        }
        let mut process = NodeProcess::with_params(node, &params);
        let deadline = Instant::now() + WAIT;
        while process.is_running() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(!process.is_running(), "{node} runs with {bad}");
        let why = format!("parameter `{name}`");
        assert!(
            process.wait_for_log(&why, Duration::from_secs(2)),
            "{node} with {bad} did not say why:\n{}",
            process.log_lines().join("\n")
        );
    }
}

/// Sets one parameter of a running node through its parameter service.
fn set(
    peer: &mut cell_runtime::CellNode,
    node: &str,
    name: &str,
    value: ParameterValue,
) -> (bool, String) {
    let qos = cell_runtime::qos::service();
    let client = peer
        .node
        .create_client::<SetParametersRequest, SetParametersResponse>(
            ServiceMapping::Enhanced,
            &ros2_client::Name::new(&format!("/{node}"), "set_parameters").unwrap(),
            &ros2_client::ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos,
        )
        .unwrap();
    let request = SetParametersRequest {
        parameter: vec![Parameter {
            name: name.into(),
            value,
        }
        .into()],
    };
    let mut answer = call_until_answered(peer, &client, request, WAIT)
        .unwrap_or_else(|| panic!("{node} did not answer set_parameters"))
        .results;
    let result = answer.remove(0);
    (result.successful, result.reason)
}

#[test]
fn a_bad_parameter_set_at_run_time_is_refused_and_the_node_goes_on() {
    if !isolated("a_bad_parameter_set_at_run_time_is_refused_and_the_node_goes_on") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let mut intake = NodeProcess::ready("intake", &[]);
    let mut planner = start_planner(state.path());
    let mut peer = test_peer("parameters_test");
    for (node, name, value, good) in [
        (
            "intake",
            "max_items",
            ParameterValue::Integer(-5),
            ParameterValue::Integer(50),
        ),
        (
            "intake",
            "order_id_memory_s",
            ParameterValue::Double(f64::NAN),
            ParameterValue::Double(60.0),
        ),
        (
            "planner",
            "beam_width",
            ParameterValue::Integer(0),
            ParameterValue::Integer(3),
        ),
    ] {
        let (ok, reason) = set(&mut peer, node, name, value);
        assert!(
            !ok && reason.contains("must be"),
            "{node} {name}: {ok} {reason}"
        );
        let (ok, reason) = set(&mut peer, node, name, good);
        assert!(ok, "{node} {name}: a good value was refused: {reason}");
    }
    assert!(intake.is_running() && planner.is_running());
}

/// `use_sim_time`, the parameter every ROS 2 node has, can be given at start (`-p` or
/// `cell.sh --param NODE use_sim_time:=true`) and set at run time.
#[test]
fn use_sim_time_is_taken_at_start_and_at_run_time() {
    if !isolated("use_sim_time_is_taken_at_start_and_at_run_time") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let state_dir = format!("state_dir:={}", state.path().display());
    let mut intake = NodeProcess::ready("intake", &["use_sim_time:=true"]);
    let mut planner = NodeProcess::ready("planner", &["use_sim_time:=true", &state_dir]);
    let mut peer = test_peer("use_sim_time_test");
    for node in ["intake", "planner"] {
        let (ok, reason) = set(
            &mut peer,
            node,
            "use_sim_time",
            ParameterValue::Boolean(false),
        );
        assert!(ok, "{node}: {reason}");
    }
    assert!(intake.is_running() && planner.is_running());
}
