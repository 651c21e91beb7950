//! The cell's graph contract: every topic and service the nodes, the CLI and the tests use, by
//! name, message type and QoS, so a name is written once and a type cannot be mismatched.
//!
//! Names without a leading `/` resolve in the node's namespace (`/cell1/orders`); the VR rig's
//! streams are absolute, as the recorder and the bags name them.

use crate::action::PackOrder;
use crate::control_msgs::action::{FollowJointTrajectory, GripperCommand};
use crate::msg::{
    DemoEvent, DemoScene, Order, OrderStatus, PackingSequence, PlacementResult, RecorderStatus,
};
use crate::srv::{NextObject, PlaceObject, StartRecording, StopRecording};
use crate::{
    geometry_msgs, qos, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs, visualization_msgs,
};
use ros2_client::QosProfile;
use std::marker::PhantomData;

/// How a topic is delivered: reliable, and latched (transient-local) or not, keeping `depth`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Qos {
    Reliable(usize),
    Latched(usize),
}

impl Qos {
    pub fn profile(self) -> QosProfile {
        match self {
            Qos::Reliable(depth) => qos::reliable(depth),
            Qos::Latched(depth) => qos::latched(depth),
        }
    }
}

/// A topic: its name, the message type `M` it carries and its QoS.
#[derive(Debug)]
pub struct Topic<M> {
    pub name: &'static str,
    pub qos: Qos,
    message: PhantomData<fn() -> M>,
}

impl<M> Clone for Topic<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Topic<M> {}

impl<M> Topic<M> {
    pub const fn new(name: &'static str, qos: Qos) -> Self {
        Topic {
            name,
            qos,
            message: PhantomData,
        }
    }

    /// The same topic with another QoS (a reader that keeps more samples, say).
    pub const fn with_qos(self, qos: Qos) -> Self {
        Topic::new(self.name, qos)
    }
}

/// An action: its name and the action type `A`.
#[derive(Debug)]
pub struct Action<A> {
    pub name: &'static str,
    action: PhantomData<fn() -> A>,
}

impl<A> Clone for Action<A> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<A> Copy for Action<A> {}

impl<A> Action<A> {
    pub const fn new(name: &'static str) -> Self {
        Action {
            name,
            action: PhantomData,
        }
    }
}

/// A service: its name and the service type `S`.
#[derive(Debug)]
pub struct Service<S> {
    pub name: &'static str,
    service: PhantomData<fn() -> S>,
}

impl<S> Clone for Service<S> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S> Copy for Service<S> {}

impl<S> Service<S> {
    pub const fn new(name: &'static str) -> Self {
        Service {
            name,
            service: PhantomData,
        }
    }
}

// Orders, plans and their execution. Statuses, plans and placements are latched: a late joiner
// gets them (a client whose discovery of the arm ends after the order did still hears where
// everything went; with DDS Security that discovery takes a second or two).
pub const ORDERS: Topic<Order> = Topic::new("orders", Qos::Reliable(1000));
pub const ORDERS_ACCEPTED: Topic<Order> = Topic::new("orders/accepted", Qos::Latched(100));
pub const ORDER_STATUS: Topic<OrderStatus> = Topic::new("order_status", Qos::Latched(100));
/// Orders to stop (their `order_id`; items empty): the arm stops after the object in hand and the
/// order ends CANCELED. Latched, so an arm that gets the order later still hears it was canceled.
pub const ORDERS_CANCEL: Topic<Order> = Topic::new("orders/cancel", Qos::Latched(100));
pub const PACKING_SEQUENCE: Topic<PackingSequence> =
    Topic::new("packing_sequence", Qos::Latched(100));
pub const NEXT_OBJECT: Service<NextObject> = Service::new("next_object");
/// An order as one long piece of work (intake): feedback as each object is placed, the result at
/// its end; cancel stops it after the object in hand.
pub const PACK_ORDER: Action<PackOrder> = Action::new("pack_order");
/// Where and how to put an object in the box (the placer node).
pub const PLACE_OBJECT: Service<PlaceObject> = Service::new("place_object");
pub const PLACEMENTS: Topic<PlacementResult> = Topic::new("placements", Qos::Latched(1000));

// The arm's state, at the rate the simulation publishes it.
pub const JOINT_STATES: Topic<sensor_msgs::JointState> =
    Topic::new("joint_states", Qos::Reliable(10));
pub const TF: Topic<tf2_msgs::TFMessage> = Topic::new("tf", Qos::Reliable(100));
pub const CLOCK: Topic<rosgraph_msgs::Clock> = Topic::new("clock", Qos::Reliable(10));

// The arm's controllers, as ros2_control names them (a joint_trajectory_controller named
// `arm_controller`, a gripper_action_controller named `gripper_controller`), so MoveIt, a real
// arm's controllers and the simulated arm are one launch change apart.
/// Moves the arm's joints along a trajectory (`control_msgs/action/FollowJointTrajectory`).
pub const FOLLOW_JOINT_TRAJECTORY: Action<FollowJointTrajectory> =
    Action::new("arm_controller/follow_joint_trajectory");
/// Opens or closes the gripper (`control_msgs/action/GripperCommand`).
pub const GRIPPER_COMMAND: Action<GripperCommand> = Action::new("gripper_controller/gripper_cmd");

// What the cell looks like (nodes/viz): the URDF of the arm and the cell, as
// robot_state_publisher latches it, and the scene (box, table, the order's objects in their own
// `/tf` frames, a status text) as one marker array, re-sent whole (DELETEALL first) on each change.
pub const ROBOT_DESCRIPTION: Topic<std_msgs::String> =
    Topic::new("robot_description", Qos::Latched(1));
pub const CELL_MARKERS: Topic<visualization_msgs::MarkerArray> =
    Topic::new("cell_markers", Qos::Latched(1));

// The VR rig's demonstration streams (absolute: the bags name them so).
pub const VR_HEADSET: Topic<geometry_msgs::PoseStamped> =
    Topic::new("/vr/headset/pose", Qos::Reliable(5000));
pub const VR_CONTROLLER: Topic<geometry_msgs::PoseStamped> =
    Topic::new("/vr/controller/pose", Qos::Reliable(5000));
pub const VR_GRIP: Topic<std_msgs::Bool> = Topic::new("/vr/controller/grip", Qos::Reliable(5000));
pub const DEMO_SCENE: Topic<DemoScene> = Topic::new("/demo/scene", Qos::Reliable(100));
pub const DEMO_PICK: Topic<DemoEvent> = Topic::new("/demo/pick", Qos::Reliable(5000));
pub const DEMO_PLACE: Topic<DemoEvent> = Topic::new("/demo/place", Qos::Reliable(5000));

// The recorder.
pub const RECORDER_STATUS: Topic<RecorderStatus> =
    Topic::new("recorder/status", Qos::Reliable(100));
pub const RECORDER_START: Service<StartRecording> = Service::new("recorder/start");
pub const RECORDER_STOP: Service<StopRecording> = Service::new("recorder/stop");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_written_once_and_resolve_as_ros_names() {
        let names = [
            ORDERS.name,
            ORDERS_ACCEPTED.name,
            ORDER_STATUS.name,
            PACKING_SEQUENCE.name,
            NEXT_OBJECT.name,
            PACK_ORDER.name,
            ORDERS_CANCEL.name,
            PLACE_OBJECT.name,
            PLACEMENTS.name,
            JOINT_STATES.name,
            TF.name,
            CLOCK.name,
            FOLLOW_JOINT_TRAJECTORY.name,
            GRIPPER_COMMAND.name,
            ROBOT_DESCRIPTION.name,
            CELL_MARKERS.name,
            VR_HEADSET.name,
            VR_CONTROLLER.name,
            VR_GRIP.name,
            DEMO_SCENE.name,
            DEMO_PICK.name,
            DEMO_PLACE.name,
            RECORDER_STATUS.name,
            RECORDER_START.name,
            RECORDER_STOP.name,
        ];
        for (i, a) in names.iter().enumerate() {
            assert!(names[i + 1..].iter().all(|b| a != b), "{a} twice");
            assert!(
                !a.is_empty() && !a.ends_with('/') && !a.contains("//"),
                "{a}"
            );
        }
    }

    #[test]
    fn another_depth_keeps_the_name() {
        let reader = ORDER_STATUS.with_qos(Qos::Latched(1000));
        assert_eq!(reader.name, "order_status");
        assert_eq!(reader.qos, Qos::Latched(1000));
    }
}
