//! The recorder's logic, free of DDS:
//!
//! - this module: which topics to record, and their types (a well-known topic needs none);
//! - [`recording`]: [`Recording`], one recording's bags (one, or one per scene) and counts;
//! - [`writer`]: [`Writer`], the writer thread's step type: start, stop, messages, flush and
//!   status timing, each command answered with the effects the node carries out.
//!
//! The node (`main.rs`) subscribes, serves `recorder/start` and `recorder/stop`, feeds the
//! writer on its own thread and publishes, logs and answers what the writer says.

pub mod recording;
pub mod writer;

pub use recording::{Note, Options, Recording};
pub use writer::{Command, Effect, Reply, Writer};

use anyhow::{anyhow, bail, Result};
use bag::TopicSpec;
use packing_msgs::topics::{self, Topic};
use packing_msgs::RosMessage;

/// What the recorder records unless told otherwise (the `topics` parameter): the demo streams.
pub const DEFAULT_TOPICS: [&str; 6] = [
    topics::DEMO_SCENE.name,
    topics::DEMO_PICK.name,
    topics::DEMO_PLACE.name,
    topics::VR_HEADSET.name,
    topics::VR_CONTROLLER.name,
    topics::VR_GRIP.name,
];
pub const SCENE_TOPIC: &str = topics::DEMO_SCENE.name;

/// [`DEFAULT_TOPICS`] as the `topics` parameter writes them.
pub fn default_topics() -> String {
    DEFAULT_TOPICS.join(",")
}

/// Calls `$apply!(T, ...)` with every message type the recorder can record: the one list of
/// them (used for definitions here and for subscriptions in the node).
#[macro_export]
macro_rules! with_known_types {
    ($apply:ident) => {
        $apply!(
            packing_msgs::geometry_msgs::PoseStamped,
            packing_msgs::std_msgs::Bool,
            packing_msgs::msg::DemoScene,
            packing_msgs::msg::DemoEvent,
            packing_msgs::msg::RecorderStatus,
            packing_msgs::msg::Order,
            packing_msgs::msg::OrderStatus,
            packing_msgs::msg::PackingSequence,
            packing_msgs::msg::PlacementResult,
            packing_msgs::rosgraph_msgs::Clock,
            packing_msgs::sensor_msgs::JointState,
            packing_msgs::tf2_msgs::TFMessage,
            packing_msgs::std_msgs::String,
            packing_msgs::visualization_msgs::MarkerArray
        )
    };
}

/// The message types the recorder can subscribe to, by `package/msg/Name`.
pub fn definition_of(type_name: &str) -> Option<&'static str> {
    macro_rules! pick {
        ($($t:ty),*) => {
            $( if type_name == <$t>::ros_name() { return Some(<$t as RosMessage>::DEFINITION); } )*
        };
    }
    with_known_types!(pick);
    None
}

/// The type of a well-known topic: the demo streams, the orders and plans and the arm's state of
/// the graph contract (`packing_msgs::topics`), by absolute name, and `/tf_static`.
pub fn known_type(topic: &str) -> Option<String> {
    fn type_of<M: RosMessage>(_: Topic<M>) -> String {
        M::ros_name()
    }
    let name = topic.strip_prefix('/')?;
    macro_rules! pick {
        ($($t:expr),*) => {
            $( if name == $t.name.trim_start_matches('/') { return Some(type_of($t)); } )*
        };
    }
    pick!(
        topics::VR_HEADSET,
        topics::VR_CONTROLLER,
        topics::VR_GRIP,
        topics::DEMO_SCENE,
        topics::DEMO_PICK,
        topics::DEMO_PLACE,
        topics::CLOCK,
        topics::TF,
        topics::JOINT_STATES,
        topics::ORDERS,
        topics::ORDERS_ACCEPTED,
        topics::ORDER_STATUS,
        topics::PACKING_SEQUENCE,
        topics::PLACEMENTS,
        topics::ROBOT_DESCRIPTION,
        topics::CELL_MARKERS
    );
    (name == "tf_static").then(|| type_of(topics::TF))
}

/// `"/a,/b:pkg/msg/T"` -> topics with their types (a known topic needs no type).
pub fn parse_topics(list: &str) -> Result<Vec<TopicSpec>> {
    let qos = bag::metadata::qos_yaml(true, false, 5000);
    let mut specs: Vec<TopicSpec> = Vec::new();
    for entry in list
        .split([',', ' ', '\n'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let (name, ty) = match entry.split_once(':') {
            Some((n, t)) => (n.to_string(), t.to_string()),
            None => (
                entry.to_string(),
                known_type(entry).ok_or_else(|| {
                    let hint = format!("write it as {entry}:package/msg/Type");
                    anyhow!("topic {entry} has no known type: {hint}")
                })?,
            ),
        };
        if !name.starts_with('/') {
            bail!("topic {name} must be absolute (start with /)");
        }
        let definition = definition_of(&ty)
            .ok_or_else(|| anyhow!("topic {name}: the recorder cannot record type {ty}"))?;
        if !specs.iter().any(|s| s.name == name) {
            specs.push(TopicSpec {
                name,
                type_name: ty,
                definition: definition.to_string(),
                qos: qos.clone(),
            });
        }
    }
    if specs.is_empty() {
        bail!("no topic to record");
    }
    Ok(specs)
}

/// A fresh scratch directory for a test.
#[cfg(test)]
pub(crate) fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("recorder_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_lists_parse() {
        let specs = parse_topics(&default_topics()).unwrap();
        assert_eq!(specs.len(), 6);
        assert_eq!(specs[0].type_name, "packing_msgs/msg/DemoScene");
        let custom = parse_topics("/x:geometry_msgs/msg/PoseStamped /clock").unwrap();
        assert_eq!(custom[1].type_name, "rosgraph_msgs/msg/Clock");
        assert!(parse_topics("/mystery")
            .unwrap_err()
            .to_string()
            .contains("/mystery:package/msg/Type"));
        assert!(parse_topics("/x:foo/msg/Bar").is_err());
        assert!(parse_topics("relative").is_err());
    }

    #[test]
    fn well_known_topics_need_no_type_and_are_all_recordable() {
        let known = [
            ("/vr/headset/pose", "geometry_msgs/msg/PoseStamped"),
            ("/vr/controller/pose", "geometry_msgs/msg/PoseStamped"),
            ("/vr/controller/grip", "std_msgs/msg/Bool"),
            ("/demo/scene", "packing_msgs/msg/DemoScene"),
            ("/demo/pick", "packing_msgs/msg/DemoEvent"),
            ("/demo/place", "packing_msgs/msg/DemoEvent"),
            ("/clock", "rosgraph_msgs/msg/Clock"),
            ("/tf", "tf2_msgs/msg/TFMessage"),
            ("/tf_static", "tf2_msgs/msg/TFMessage"),
            ("/joint_states", "sensor_msgs/msg/JointState"),
            ("/orders", "packing_msgs/msg/Order"),
            ("/orders/accepted", "packing_msgs/msg/Order"),
            ("/order_status", "packing_msgs/msg/OrderStatus"),
            ("/packing_sequence", "packing_msgs/msg/PackingSequence"),
            ("/placements", "packing_msgs/msg/PlacementResult"),
            ("/robot_description", "std_msgs/msg/String"),
            ("/cell_markers", "visualization_msgs/msg/MarkerArray"),
        ];
        for (topic, type_name) in known {
            assert_eq!(known_type(topic).as_deref(), Some(type_name), "{topic}");
            assert!(definition_of(type_name).is_some(), "{type_name}");
        }
        assert_eq!(known_type("clock"), None, "relative names are not known");
        assert_eq!(known_type("/mystery"), None);
    }
}
