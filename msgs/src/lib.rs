//! Rust types of the `packing_msgs` ROS 2 interfaces and of the standard ROS 2 messages the cell
//! uses, generated at build time from the `.msg` / `.srv` files beside this crate (see `build.rs`).
//!
//! Own messages are in [`msg`], services in [`srv`], actions in [`action`]; standard ones keep
//! their ROS package name ([`geometry_msgs::Pose`], [`builtin_interfaces::Time`], ...), and so do
//! ros-controls' ([`control_msgs::JointTolerance`], with its actions in [`control_msgs::action`]).
//! Field order follows the files, so the plain CDR that ros2-client writes is what any ROS 2
//! node expects.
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

    /// A reason code's name, as `OrderStatus.msg` spells it (`BOX_FULL`).
    pub fn reason_name(code: u8) -> &'static str {
        match code {
            Self::REASON_NONE => "NONE",
            Self::REASON_INVALID_ORDER => "INVALID_ORDER",
            Self::REASON_BOX_FULL => "BOX_FULL",
            Self::REASON_OUTSIDE_THE_BOX => "OUTSIDE_THE_BOX",
            Self::REASON_ARM_FAILED => "ARM_FAILED",
            Self::REASON_PLANNER_FAILED => "PLANNER_FAILED",
            Self::REASON_PLACER_FAILED => "PLACER_FAILED",
            Self::REASON_CANCELED => "CANCELED",
            Self::REASON_INTERRUPTED => "INTERRUPTED",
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

impl builtin_interfaces::Duration {
    /// `seconds` to the nearest nanosecond.
    pub fn from_secs_f64(seconds: f64) -> Self {
        let nanos = (seconds * 1e9).round() as i64;
        Self {
            sec: nanos.div_euclid(1_000_000_000) as i32,
            nanosec: nanos.rem_euclid(1_000_000_000) as u32,
        }
    }

    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_duration_goes_to_seconds_and_back() {
        let d = builtin_interfaces::Duration::from_secs_f64(2.5);
        assert_eq!((d.sec, d.nanosec), (2, 500_000_000));
        assert_eq!(d.as_secs_f64(), 2.5);
    }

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
    fn control_msgs_hash_as_ros_controls_control_msgs() {
        // From rosidl_generator_type_description (Jazzy) building msgs/control_msgs, whose files
        // are those of ros-controls/control_msgs (branch jazzy, 5.8.0), and from Jazzy's own
        // trajectory_msgs and geometry_msgs (share/<pkg>/msg/<Name>.json).
        use control_msgs::action::{FollowJointTrajectory, GripperCommand};
        let follow = FollowJointTrajectory::TYPE_HASHES;
        let gripper = GripperCommand::TYPE_HASHES;
        let rosidl = [
            (
                FollowJointTrajectory::GOAL_HASH,
                "8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205",
            ),
            (
                FollowJointTrajectory::RESULT_HASH,
                "8002e99ed2c14c6faa522f2a93c26d744c5982f254f9e98ff9c6f19789bdb220",
            ),
            (
                FollowJointTrajectory::FEEDBACK_HASH,
                "3fd0aaecf71725121ae1ff7f01098a5e0da581e672be18a6b2c286cb43d96b49",
            ),
            (
                follow.send_goal_request,
                "179c93691f1f6d1d115881ff88c3917b7cc6eac2ba4bf56766cc7c4389e19ef1",
            ),
            (
                follow.send_goal_response,
                "e6a48ba740ae254500129a877f0b071be8663a115da1a539b74599cc97921fbf",
            ),
            (
                follow.get_result_request,
                "ecf7ea8463d3beec7084bca75216d0b01b87b6e1e4e09679bb26093041efcbe9",
            ),
            (
                follow.get_result_response,
                "08eefbaa146ce02ba45898d5e99160afd6c4c54a30d159aee0f2ca6035b1580f",
            ),
            (
                follow.feedback_message,
                "80398fcb9674a79081a9906e2ccf0c804dd7cb15e22e362e606ee87186beab71",
            ),
            (
                GripperCommand::GOAL_HASH,
                "607d9f41eb241e1922e90f02125e87ae6bfb78f7f64a71dc92630263d01f8b6d",
            ),
            (
                GripperCommand::RESULT_HASH,
                "bf512d5aa6a0e4fe4d8be22b2ec4a1973c3d250fa1f65e47450322c25c45c0a0",
            ),
            (
                GripperCommand::FEEDBACK_HASH,
                "8f7c520077bab528bb9161ee3b83c81eee1f8aecadb8922ce82c79d667a819c4",
            ),
            (
                gripper.send_goal_request,
                "1b869b7b4042272dc0f8ed65468c4e57c9e532ea5e53ce74fda0767eefbfa983",
            ),
            (
                gripper.send_goal_response,
                "0c8dda5e9d39ab5e3162b66e79b292a4258659ddfcf8722d39463f718b6c59bc",
            ),
            (
                gripper.get_result_request,
                "1a3308da3acbc62cd8a3c823de80ba9e5f9b6bb6f6056d1ad6b29f5f285f97ae",
            ),
            (
                gripper.get_result_response,
                "32ed5e1b5906767a3e9914dca4c4aed22529918f6c2360e6fb382363d4df4b45",
            ),
            (
                gripper.feedback_message,
                "392ff03fcd872f9dc2405cbeb2897fcf011ad9998458b6aa85c603b8a49e431d",
            ),
            (
                control_msgs::GripperCommand::TYPE_HASH,
                "57eb8f326c9889ca8bb34ead82cc94cc09bf6bc5c3b6c09546dca3a00b589890",
            ),
            (
                control_msgs::JointTolerance::TYPE_HASH,
                "c254f9cece0f3b733017b6990fd46d1326e25242d6b8844398c97d9a88e7d648",
            ),
            (
                control_msgs::JointComponentTolerance::TYPE_HASH,
                "739ea7566931944d33830fa10f1bf5e7a7fbdc3172bce7a7eaac642bd6e3ffa4",
            ),
            (
                trajectory_msgs::JointTrajectory::TYPE_HASH,
                "179b33eba59d676f6d967ac71fe35e7ca2f64b2f3928f4a018cec115e213796e",
            ),
            (
                trajectory_msgs::JointTrajectoryPoint::TYPE_HASH,
                "de8907036d8bd45aac6f30cc9044a3d4a329c42cbf719aff7d95a584cfa532d7",
            ),
            (
                trajectory_msgs::MultiDOFJointTrajectory::TYPE_HASH,
                "3a18fd095292a65cfde8833c72985a30af981f3ec44494655c6267262b443a4a",
            ),
            (
                trajectory_msgs::MultiDOFJointTrajectoryPoint::TYPE_HASH,
                "6ada1085b5ee64eaa069b074968e69f0e27c8c5e6f5bb0586dd1c834ef0e32b8",
            ),
            (
                geometry_msgs::Twist::TYPE_HASH,
                "9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a",
            ),
            (
                geometry_msgs::Transform::TYPE_HASH,
                "beb83fbe698636351461f6f35d1abb20010c43d55374d81bd041f1ba2581fddc",
            ),
            (
                builtin_interfaces::Duration::TYPE_HASH,
                "e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b",
            ),
        ];
        for (ours, theirs) in rosidl {
            assert_eq!(ours, format!("RIHS01_{theirs}"));
        }
        assert_eq!(
            (FollowJointTrajectory::PACKAGE, GripperCommand::NAME),
            ("control_msgs", "GripperCommand")
        );
        assert_eq!(
            control_msgs::action::FollowJointTrajectoryResult::PATH_TOLERANCE_VIOLATED,
            -4
        );
        assert_eq!(control_msgs::JointComponentTolerance::ROTATION, 5);
        assert!(
            action::PackOrder::GOAL_HASH != action::PackOrder::RESULT_HASH,
            "every action has its parts' hashes"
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
