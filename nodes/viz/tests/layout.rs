//! The Foxglove layout in `config/foxglove_layout.json` shows what the cell serves: every topic
//! a panel reads is one `viz` bridges, the 3D panel draws the URDF from `/robot_description`, and
//! every panel of the layout tree is configured.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use packing_msgs::topics;
use serde_json::Value;

fn layout() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/foxglove_layout.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Every string value under `value`.
fn strings(value: &Value, out: &mut Vec<String>) {
    match value {
        Value::String(s) => out.push(s.clone()),
        Value::Array(a) => a.iter().for_each(|v| strings(v, out)),
        Value::Object(o) => o.values().for_each(|v| strings(v, out)),
        _ => {}
    }
}

#[test]
fn the_layout_reads_only_topics_the_cell_serves() {
    let served: Vec<String> = [
        topics::TF.name,
        topics::JOINT_STATES.name,
        topics::CLOCK.name,
        topics::ROBOT_DESCRIPTION.name,
        topics::CELL_MARKERS.name,
        topics::ORDER_STATUS.name,
        topics::PACKING_SEQUENCE.name,
        topics::PLACEMENTS.name,
        topics::ORDERS_ACCEPTED.name,
    ]
    .iter()
    .map(|t| format!("/{t}"))
    .collect();
    let layout = layout();
    let config = &layout["configById"];
    let mut read = Vec::new();
    strings(config, &mut read);
    let read: Vec<String> = read
        .into_iter()
        .filter(|s| s.starts_with('/') && s != "/clicked_point")
        .map(|s| s.split('.').next().unwrap().to_string())
        .collect();
    assert!(!read.is_empty());
    for topic in &read {
        assert!(
            served.contains(topic),
            "the layout reads {topic}, which viz does not serve"
        );
    }
    for topic in config["3D!cell"]["topics"].as_object().unwrap().keys() {
        assert!(served.contains(topic), "{topic}");
    }
    let urdf = &config["3D!cell"]["layers"]["cell-urdf"];
    assert_eq!(urdf["layerId"], "foxglove.Urdf");
    assert_eq!(urdf["sourceType"], "topic");
    assert_eq!(urdf["topic"], "/robot_description");
}

#[test]
fn every_panel_in_the_layout_tree_is_configured() {
    let layout = layout();
    let mut panels = Vec::new();
    strings(&layout["layout"], &mut panels);
    let panels: Vec<String> = panels
        .into_iter()
        .filter(|p| p != "row" && p != "column")
        .collect();
    assert_eq!(panels.len(), 5, "{panels:?}");
    for panel in &panels {
        assert!(
            layout["configById"].get(panel).is_some(),
            "{panel} has no config"
        );
    }
}
