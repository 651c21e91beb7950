//! Seeing the cell: the launch script's cell, now with `cell_description` and `viz`, watched by a
//! Foxglove WebSocket client no one here wrote the protocol of (Python: PyPI `websockets`, and
//! `mcap-ros2-support`'s ros2msg decoder) while an order is packed.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::*;
use serde_json::Value;
use std::path::Path;
use std::time::{Duration, Instant};

/// launch_scripts/demo.sh's order (the customer's ten items).
const DEMO: [&str; 10] = cell_tests::customer::TEN;
const WAIT: Duration = Duration::from_secs(30);
const EXECUTION: Duration = Duration::from_secs(240);
const URL: &str = "ws://127.0.0.1:8765";
const TOPICS: [&str; 8] = [
    "/joint_states",
    "/tf",
    "/cell_markers",
    "/robot_description",
    "/order_status",
    "/packing_sequence",
    "/placements",
    "/clock",
];

fn launch_cell(home: &Path, args: &[&Path]) -> NodeProcess {
    let mut script = std::process::Command::new(workspace_root().join("launch_scripts/cell.sh"));
    script
        .args(args)
        .env("HOME", home)
        .env("PACKING_BIN", bin_dir());
    let launch = NodeProcess::start_command("cell.sh", script);
    let recorder = ["recorder"];
    let nodes = ["intake", "planner", "arm_sim", "cell_description", "viz"];
    let recorded = if args.is_empty() {
        &[][..]
    } else {
        &recorder[..]
    };
    for node in recorded.iter().chain(&nodes) {
        assert!(
            launch.wait_for_log(&format!("{node} | INFO ready"), WAIT),
            "{node} did not start"
        );
    }
    launch
}

/// The Python Foxglove client, started; it says `subscribed` once it is.
fn foxglove_client(out: &Path, extra: &[&str]) -> NodeProcess {
    let mut command = std::process::Command::new(python());
    command
        .arg(workspace_root().join("tests/python/foxglove_client.py"))
        .arg(URL)
        .arg(out);
    for topic in TOPICS {
        command.args(["--topic", topic]);
    }
    command.args(extra);
    NodeProcess::start_command("foxglove_client", command)
}

fn wait_for_exit(process: &mut NodeProcess, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while process.is_running() {
        assert!(Instant::now() < deadline, "{} did not finish", process.name);
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("the client wrote no {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn strings(value: &Value) -> Vec<String> {
    value
        .as_array()
        .unwrap_or_else(|| panic!("not an array: {value}"))
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect()
}

/// p50 and p99 of a topic's latencies (DDS in -> WebSocket message decoded), in ms.
fn latency_ms(topic: &Value) -> (f64, f64) {
    let mut ns: Vec<i64> = topic["latency_ns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    ns.sort();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize] as f64 / 1e6;
    (at(0.5), at(0.99))
}

#[test]
fn a_foxglove_client_sees_the_arm_the_scene_and_the_urdf_while_an_order_is_packed() {
    if !isolated("a_foxglove_client_sees_the_arm_the_scene_and_the_urdf_while_an_order_is_packed") {
        return;
    }
    let home = tempfile::tempdir().unwrap();
    let _cell = launch_cell(home.path(), &[]);
    let out = home.path().join("live.json");
    let mut client = foxglove_client(&out, &["--timeout", "240"]);
    assert!(
        client.wait_for_log("subscribed", WAIT),
        "the Foxglove client did not subscribe"
    );

    // The demo's order, sent by the CLI, which draws the packed box at the end.
    let picture = home.path().join("packed.svg");
    let printed = run_ok(
        std::process::Command::new(binary("packing"))
            .args(["order", "--id", "viz-1", "--svg"])
            .arg(&picture)
            .args(DEMO),
    );
    wait_for_exit(&mut client, EXECUTION);
    let seen = read_json(&out);
    assert_eq!(seen["subprotocol"], "foxglove.sdk.v1");
    assert_ne!(seen["timed_out"], true, "the order did not end: {seen}");

    // Every topic advertised as ROS 2 CDR with its ros2msg schema.
    for (topic, schema) in [
        ("/joint_states", "sensor_msgs/msg/JointState"),
        ("/tf", "tf2_msgs/msg/TFMessage"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/robot_description", "std_msgs/msg/String"),
        ("/cell_markers", "visualization_msgs/msg/MarkerArray"),
        ("/order_status", "packing_msgs/msg/OrderStatus"),
        ("/packing_sequence", "packing_msgs/msg/PackingSequence"),
        ("/placements", "packing_msgs/msg/PlacementResult"),
        ("/orders/accepted", "packing_msgs/msg/Order"),
    ] {
        let channel = &seen["channels"][topic];
        assert_eq!(channel["encoding"], "cdr", "{topic}");
        assert_eq!(channel["schemaName"], schema, "{topic}");
        assert_eq!(channel["schemaEncoding"], "ros2msg", "{topic}");
    }
    for topic in TOPICS {
        let t = &seen["topics"][topic];
        assert!(t["count"].as_u64().unwrap() > 0, "nothing on {topic}: {t}");
        assert_eq!(t["errors"], serde_json::json!([]), "{topic}");
    }

    // The arm moves: joint states with the arm's joints, /tf with every link and object.
    let joints = &seen["topics"]["/joint_states"];
    assert!(joints["count"].as_u64().unwrap() > 100, "{joints}");
    let names = strings(&joints["first"]["names"]);
    assert!(names.iter().any(|n| n == "shoulder_pan_joint"), "{names:?}");
    assert_eq!(names.len(), 8);
    let tf = &seen["topics"]["/tf"]["last"];
    let frames = strings(&tf["frames"]);
    for frame in [
        "table",
        "box",
        "base_link",
        "tool0",
        "tcp",
        "004_sugar_box_1",
        "013_apple_1",
    ] {
        assert!(
            frames.iter().any(|f| f == frame),
            "{frame} not on /tf: {frames:?}"
        );
    }
    assert_eq!(strings(&tf["parents"]), ["world"]);

    // The scene: each object in its own /tf frame (exactly the ones the arm publishes), the box,
    // the table, a text that followed the order.
    let markers = &seen["topics"]["/cell_markers"];
    let last = markers["last"]["markers"].as_array().unwrap();
    assert_eq!(last[0]["action"], 3, "DELETEALL first");
    let objects: Vec<String> = last
        .iter()
        .filter(|m| m["ns"] == "objects")
        .map(|m| m["frame"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(objects.len(), DEMO.len(), "{objects:?}");
    for frame in &objects {
        assert!(
            frames.contains(frame),
            "{frame} is not a /tf frame: {frames:?}"
        );
    }
    assert!(last
        .iter()
        .all(|m| m["action"] == 3 || m["frame_locked"] == true));
    assert_eq!(last.iter().filter(|m| m["ns"] == "box").count(), 5);
    let texts = strings(&markers["texts"]);
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("order viz-1: EXECUTING\npicking ")),
        "{texts:?}"
    );
    let final_text = texts.last().unwrap();
    assert!(final_text.starts_with("order viz-1: DONE"), "{final_text}");

    // The URDF of the arm and the cell, from the latched /robot_description.
    let urdf = seen["urdf"].as_str().unwrap();
    assert!(urdf.contains("<robot name=\"packing_cell\">"));
    for link in ["table", "box", "base_link", "tool0", "left_finger"] {
        assert!(urdf.contains(&format!("<link name=\"{link}\"")), "{link}");
    }

    for topic in ["/joint_states", "/tf"] {
        let (p50, p99) = latency_ms(&seen["topics"][topic]);
        eprintln!(
            "{topic}: {} messages, DDS in -> WebSocket decoded p50 {p50:.2} ms, p99 {p99:.2} ms",
            seen["topics"][topic]["count"]
        );
    }

    // The picture holds every object the CLI saw packed, from above and from the side.
    let svg = std::fs::read_to_string(&picture).unwrap();
    let packed: Vec<&str> = printed
        .lines()
        .filter(|l| l.starts_with("placed ") && l.contains(") in the box"))
        .map(|l| l.split_once(' ').unwrap().1.split_once(' ').unwrap().1)
        .map(|l| l.split_once(':').unwrap().0)
        .collect();
    assert!(
        packed.len() >= 8,
        "most of the demo order is packed:\n{printed}"
    );
    for object in &packed {
        for view in ["top", "side"] {
            let tag = format!("<g data-view=\"{view}\" data-object=\"{object}\">");
            assert!(svg.contains(&tag), "{object} is not drawn {view}:\n{svg}");
        }
    }
    assert_eq!(svg.matches("<g data-view=\"top\"").count(), packed.len());
    assert!(svg.contains(&format!("{} of {} in the box", packed.len(), DEMO.len())));

    // A client that comes late still gets the latched description and scene, once.
    let late_out = home.path().join("late.json");
    let mut late = foxglove_client(&late_out, &["--late"]);
    wait_for_exit(&mut late, WAIT);
    let late = read_json(&late_out);
    assert_eq!(late["topics"]["/robot_description"]["count"], 1);
    assert_eq!(late["urdf"].as_str(), Some(urdf));
    assert_eq!(late["topics"]["/cell_markers"]["count"], 1);
    let scene = &late["topics"]["/cell_markers"]["last"];
    assert_eq!(
        scene, &markers["last"],
        "the late client sees the scene as it is"
    );
}

#[test]
fn an_execution_bag_holds_the_arm_the_scene_and_the_urdf_and_rosbags_reads_it() {
    if !isolated("an_execution_bag_holds_the_arm_the_scene_and_the_urdf_and_rosbags_reads_it") {
        return;
    }
    let home = tempfile::tempdir().unwrap();
    let bag = home.path().join("execution");
    let mut cell = launch_cell(home.path(), &[Path::new("--record"), &bag]);
    run_ok(std::process::Command::new(binary("packing")).args([
        "order",
        "--id",
        "rec-1",
        "sugar box",
        "apple",
        "lemon",
    ]));
    // What the arm published last reaches the recorder; then SIGTERM closes the bag.
    std::thread::sleep(Duration::from_secs(1));
    cell.stop();

    let summary: Value = serde_json::from_str(&run_ok(
        std::process::Command::new(python())
            .arg(workspace_root().join("tests/python/read_execution_bag.py"))
            .arg(&bag),
    ))
    .unwrap();
    let topics = &summary["topics"];
    for (topic, type_name) in [
        ("/tf", "tf2_msgs/msg/TFMessage"),
        ("/joint_states", "sensor_msgs/msg/JointState"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/robot_description", "std_msgs/msg/String"),
        ("/cell_markers", "visualization_msgs/msg/MarkerArray"),
        ("/order_status", "packing_msgs/msg/OrderStatus"),
        ("/packing_sequence", "packing_msgs/msg/PackingSequence"),
        ("/placements", "packing_msgs/msg/PlacementResult"),
    ] {
        assert_eq!(topics[topic]["type"], type_name, "{topic} in {summary}");
        assert!(topics[topic]["count"].as_u64().unwrap() > 0, "{topic}");
    }
    assert!(topics["/tf"]["count"].as_u64().unwrap() > 100);
    // One per object as it settles, and again at the end for those that moved since.
    let placements = topics["/placements"]["count"].as_u64().unwrap();
    assert!(
        (3..=6).contains(&placements),
        "{placements} placements of 3 objects"
    );
    let frames = strings(&topics["/tf"]["last"]["frames"]);
    assert!(frames.iter().any(|f| f == "004_sugar_box_1"), "{frames:?}");
    let markers = topics["/cell_markers"]["last"]["markers"]
        .as_array()
        .unwrap();
    let objects: Vec<&str> = markers
        .iter()
        .filter(|m| m["ns"] == "objects")
        .map(|m| m["frame"].as_str().unwrap())
        .collect();
    let mut sorted = objects.clone();
    sorted.sort();
    assert_eq!(
        sorted,
        ["004_sugar_box_1", "013_apple_1", "014_lemon_1"],
        "{markers:?}"
    );
    for frame in &objects {
        assert!(frames.iter().any(|f| f == frame), "{frame}");
    }
    let urdf = summary["urdf"].as_str().unwrap();
    assert!(urdf.contains("<robot name=\"packing_cell\">"));
    assert!(urdf.contains("<link name=\"tool0\""));
}
