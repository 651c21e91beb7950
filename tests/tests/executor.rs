//! The executor drives the simulated arm through its ros2_control actions: intake, planner,
//! placer, arm_sim as the simulated hardware (`executive:=false`) and the executor as processes
//! over DDS, in a private network namespace.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::customer::Customer;
use cell_tests::*;
use packing_msgs::msg::OrderStatus;

/// An order is packed by the executor through FollowJointTrajectory and GripperCommand, seeing
/// only `/joint_states` and `/tf`: DONE, every object in the box as the executor sees it.
#[test]
fn the_executor_packs_an_order_through_the_arms_controllers() {
    if !isolated("the_executor_packs_an_order_through_the_arms_controllers") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _intake = NodeProcess::ready("intake", &[]);
    let _planner = start_planner(state.path());
    let _placer = NodeProcess::ready("placer", &[]);
    let _hardware = start_arm(state.path(), &["executive:=false"]);
    let _executor = NodeProcess::ready("executor", &[]);
    let customer = Customer::new();
    let items = ["sugar box", "tomato soup can", "apple", "tuna fish can"];
    let (end, placements) = customer.pack("through-controllers", &items);
    assert_eq!(end.state, OrderStatus::DONE, "{end:?}");
    assert_eq!(end.reason_code, OrderStatus::REASON_NONE, "{end:?}");
    assert_eq!(placements.len(), items.len(), "{placements:?}");
    assert!(placements.iter().all(|p| p.in_box), "{placements:?}");
}
