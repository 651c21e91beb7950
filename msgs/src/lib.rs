//! Rust types of the `packing_msgs` ROS 2 interfaces and of the standard ROS 2 messages the cell
//! uses, generated at build time from the `.msg` / `.srv` files beside this crate (see `build.rs`).
//!
//! Own messages are in [`msg`], services in [`srv`]; standard ones keep their ROS package name
//! ([`geometry_msgs::Pose`], [`builtin_interfaces::Time`], ...). Field order follows the files, so
//! the plain CDR that ros2-client writes is what any ROS 2 node expects.
//!
//! [`topics`] is the graph contract (every topic and service with its type and QoS), [`qos`] the
//! QoS profiles it is made of.

include!(concat!(env!("OUT_DIR"), "/generated.rs"));

pub mod qos;
pub mod topics;

/// A message type as ROS 2 names it, with its full definition text (the `ros2msg` schema).
pub trait RosMessage: ros2_client::Message + Clone + Send + 'static {
    const PACKAGE: &'static str;
    const NAME: &'static str;
    /// The `.msg` text followed by every dependency, as rosbag2 stores it.
    const DEFINITION: &'static str;
    /// Its RIHS01 type hash, as rosidl computes it from the same files (`build/type_hash.rs`).
    const TYPE_HASH: &'static str;

    fn type_name() -> ros2_client::MessageTypeName {
        ros2_client::MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }
    /// `package/msg/Name`, as `ros2 topic info` and rosbag2 print it.
    fn ros_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
}

/// A service type: its request and response messages.
pub trait RosService {
    type Request: ros2_client::Message + Clone + Send + 'static;
    type Response: ros2_client::Message + Clone + Send + 'static;
    const PACKAGE: &'static str;
    const NAME: &'static str;
    /// The RIHS01 hashes of its request and response, which its request and reply topics
    /// announce (as rmw does).
    const REQUEST_HASH: &'static str;
    const RESPONSE_HASH: &'static str;

    fn type_name() -> ros2_client::ServiceTypeName {
        ros2_client::ServiceTypeName::new(Self::PACKAGE, Self::NAME)
    }
}

/// An action type: its goal, result and feedback messages (ROS 2's convention for long work).
pub trait RosAction {
    type Goal: ros2_client::Message + Clone + Send + 'static;
    type Result: ros2_client::Message + Clone + Send + 'static;
    type Feedback: ros2_client::Message + Clone + Send + 'static;
    const PACKAGE: &'static str;
    const NAME: &'static str;
    /// The RIHS01 hashes its goal and result services and its feedback topic announce.
    const TYPE_HASHES: ros2_client::action::ActionTypeHashes;

    fn type_name() -> ros2_client::ActionTypeName {
        ros2_client::ActionTypeName::new(Self::PACKAGE, Self::NAME)
    }
}

/// The `/tf` frame of an object id: `004 sugar box #2` -> `004_sugar_box_2` (tf2 frame ids
/// should not contain spaces or `#`). The arm publishes its objects under these frames, and the
/// scene markers are locked to them.
pub fn object_frame_id(id: &str) -> String {
    let mut out = String::with_capacity(id.len());
    for c in id.chars() {
        match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '_' => out.push(c),
            '#' => {}
            _ => {
                if !out.ends_with('_') {
                    out.push('_');
                }
            }
        }
    }
    out.trim_matches('_').to_string()
}

impl msg::PlacementResult {
    /// Adds this placement to an order's `placements` (kept in packing order), replacing the one
    /// at its index: a placement sent again says its object moved since, so the last one counts.
    pub fn replace_in(self, placements: &mut Vec<msg::PlacementResult>) {
        match placements.binary_search_by_key(&self.index, |p| p.index) {
            Ok(k) => placements[k] = self,
            Err(k) => placements.insert(k, self),
        }
    }
}

impl msg::OrderStatus {
    /// The state's name, as `packing order` prints it (`ACCEPTED`, ..., `UNKNOWN`).
    pub fn state_name(state: u8) -> &'static str {
        match state {
            Self::ACCEPTED => "ACCEPTED",
            Self::REJECTED => "REJECTED",
            Self::PLANNED => "PLANNED",
            Self::EXECUTING => "EXECUTING",
            Self::DONE => "DONE",
            Self::FAILED => "FAILED",
            Self::CANCELED => "CANCELED",
            _ => "UNKNOWN",
        }
    }

    /// The terminal states: nothing more will happen to the order.
    pub fn is_final(state: u8) -> bool {
        matches!(
            state,
            Self::REJECTED | Self::DONE | Self::FAILED | Self::CANCELED
        )
    }
}

/// The frames a table layout may be given in: the world's, or the box's own (its origin at
/// the box's centre, as `urdf/cell.urdf`'s `box` link).
pub const LAYOUT_FRAMES: [&str; 2] = ["world", "box"];

/// A table layout in `frame`: one pose per position, upright (only positions are read).
pub fn layout_of(
    frame: &str,
    positions: impl IntoIterator<Item = [f64; 3]>,
) -> geometry_msgs::PoseArray {
    let pose = |[x, y, z]: [f64; 3]| geometry_msgs::Pose {
        position: geometry_msgs::Point { x, y, z },
        orientation: geometry_msgs::Quaternion {
            w: 1.0,
            ..Default::default()
        },
    };
    let mut layout = geometry_msgs::PoseArray::default();
    layout.header.frame_id = frame.to_string();
    layout.poses = positions.into_iter().map(pose).collect();
    layout
}

/// What is wrong with a table layout of `items` poses (an order's, or what is left of it), if
/// anything: no poses is a layout not known, and fine.
pub fn layout_problem(layout: &geometry_msgs::PoseArray, items: usize) -> Option<String> {
    if layout.poses.is_empty() {
        return None;
    }
    let frame = &layout.header.frame_id;
    if !LAYOUT_FRAMES.contains(&frame.as_str()) {
        return Some(format!(
            "layout frame {frame:?} is not one the planner knows ({})",
            LAYOUT_FRAMES.join(", ")
        ));
    }
    if layout.poses.len() != items {
        return Some(format!(
            "layout has {} poses for {items} items (one per item, or none)",
            layout.poses.len()
        ));
    }
    let bad = layout.poses.iter().position(|p| {
        let (t, q) = (&p.position, &p.orientation);
        ![t.x, t.y, t.z, q.x, q.y, q.z, q.w]
            .iter()
            .all(|v| v.is_finite())
    });
    bad.map(|i| format!("layout pose {i} is not finite (NaN or infinite)"))
}

impl builtin_interfaces::Time {
    /// Wall-clock time now.
    pub fn now() -> Self {
        let since_epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self::from_nanos(since_epoch.as_nanos() as i64)
    }

    pub fn from_nanos(nanos: i64) -> Self {
        Self {
            sec: nanos.div_euclid(1_000_000_000) as i32,
            nanosec: nanos.rem_euclid(1_000_000_000) as u32,
        }
    }

    pub fn as_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_hashes_are_those_of_ros_2_jazzy() {
        // From Jazzy's own interface packages (share/<pkg>/msg/<Name>.json): nested types,
        // strings and arrays all hash as rosidl hashes them.
        let jazzy = [
            (
                builtin_interfaces::Time::TYPE_HASH,
                "b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
            ),
            (
                std_msgs::String::TYPE_HASH,
                "df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
            ),
            (
                std_msgs::Header::TYPE_HASH,
                "f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
            ),
            (
                geometry_msgs::PoseStamped::TYPE_HASH,
                "10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
            ),
            (
                rosgraph_msgs::Clock::TYPE_HASH,
                "692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
            ),
        ];
        for (ours, theirs) in jazzy {
            assert_eq!(ours, format!("RIHS01_{theirs}"));
        }
        assert_ne!(
            srv::NextObject::REQUEST_HASH,
            srv::NextObject::RESPONSE_HASH
        );
    }

    #[test]
    fn own_messages_follow_the_files() {
        let status = msg::OrderStatus {
            state: msg::OrderStatus::REJECTED,
            ..Default::default()
        };
        assert_eq!(status.state, 2);
        assert_eq!(msg::OrderStatus::FAILED, 6);
        let mut layout = geometry_msgs::PoseArray::default();
        assert_eq!(
            layout_problem(&layout, 3),
            None,
            "no poses: not known, fine"
        );
        layout.poses = vec![geometry_msgs::Pose::default(); 2];
        assert!(layout_problem(&layout, 2).unwrap().contains("frame \"\""));
        layout.header.frame_id = "world".into();
        assert_eq!(layout_problem(&layout, 2), None);
        assert!(layout_problem(&layout, 3)
            .unwrap()
            .contains("2 poses for 3 items"));
        layout.poses[1].position.y = f64::NAN;
        assert!(layout_problem(&layout, 2)
            .unwrap()
            .contains("pose 1 is not finite"));
        assert_eq!(
            <msg::Order as RosMessage>::ros_name(),
            "packing_msgs/msg/Order"
        );
        assert!(msg::Order::DEFINITION.starts_with("# An order to pack"));
    }

    #[test]
    fn definitions_carry_their_dependencies_once() {
        let tf = tf2_msgs::TFMessage::DEFINITION;
        for dependency in [
            "MSG: geometry_msgs/TransformStamped",
            "MSG: std_msgs/Header",
            "MSG: builtin_interfaces/Time",
            "MSG: geometry_msgs/Transform",
            "MSG: geometry_msgs/Vector3",
            "MSG: geometry_msgs/Quaternion",
        ] {
            let line = format!("{dependency}\n");
            assert_eq!(tf.matches(&line).count(), 1, "{dependency} in\n{tf}");
        }
    }

    #[test]
    fn markers_carry_the_definitions_foxglove_and_rviz_read() {
        let array = visualization_msgs::MarkerArray::DEFINITION;
        assert!(array.starts_with("Marker[] markers\n"));
        for dependency in [
            "MSG: visualization_msgs/Marker",
            "MSG: std_msgs/Header",
            "MSG: std_msgs/ColorRGBA",
            "MSG: builtin_interfaces/Duration",
            "MSG: sensor_msgs/CompressedImage",
            "MSG: visualization_msgs/UVCoordinate",
            "MSG: visualization_msgs/MeshFile",
        ] {
            let line = format!("{dependency}\n");
            assert_eq!(array.matches(&line).count(), 1, "{dependency} in\n{array}");
        }
        assert!(
            !array.contains("/msg/"),
            "Foxglove reads `MSG: pkg/Name` only"
        );
        assert_eq!(visualization_msgs::Marker::DELETEALL, 3);
        assert_eq!(
            <std_msgs::String as RosMessage>::ros_name(),
            "std_msgs/msg/String"
        );
    }

    #[test]
    fn services_name_their_parts() {
        let request = srv::NextObjectRequest {
            layout: Default::default(),
            order_id: "o1".into(),
            placed: vec!["004 sugar box".into()],
        };
        assert_eq!(request.placed.len(), 1);
        assert_eq!(<srv::NextObject as RosService>::NAME, "NextObject");
    }

    #[test]
    fn a_placement_sent_again_replaces_the_one_at_its_index() {
        let at = |index, in_box| msg::PlacementResult {
            index,
            in_box,
            ..Default::default()
        };
        let mut placements = Vec::new();
        for p in [at(1, true), at(0, true), at(1, false)] {
            p.replace_in(&mut placements);
        }
        let kept: Vec<(u32, bool)> = placements.iter().map(|p| (p.index, p.in_box)).collect();
        assert_eq!(kept, [(0, true), (1, false)]);
    }

    #[test]
    fn time_round_trips_through_nanoseconds() {
        let t = builtin_interfaces::Time::from_nanos(-1);
        assert_eq!((t.sec, t.nanosec), (-1, 999_999_999));
        assert_eq!(t.as_nanos(), -1);
    }
}
