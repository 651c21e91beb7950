//! The executive's pure parts: what is seen, the order of tries, the final status.

use super::*;
use crate::order::{OrderFailure, OrderObjects};
use crate::seen::BoxSeen;
use arm_kinematics::nalgebra::{Translation3, UnitQuaternion};
use arm_kinematics::Pose;
use packing_msgs::msg::OrderStatus;

fn at(x: f64, y: f64, z: f64, roll: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, 0.0, 0.0),
    )
}

#[test]
fn an_object_is_in_the_box_as_seen_when_its_bounds_are_inside_the_walls_and_under_the_limit() {
    let catalog = catalog::Catalog::builtin();
    let can = catalog.lookup("005 tomato soup can").expect("a can");
    let the_box = BoxSeen {
        floor: at(0.5, 0.0, 0.8, 0.0),
        inner: [0.4, 0.3, 0.2],
    };
    let h = can.size[2] / 2.0;
    assert!(the_box.holds(can, &at(0.5, 0.0, 0.8 + h, 0.0), 0.1));
    assert!(
        !the_box.holds(can, &at(0.5, 0.16, 0.8 + h, 0.0), 0.1),
        "over a wall"
    );
    assert!(
        !the_box.holds(can, &at(0.5, 0.0, 1.2, 0.0), 0.1),
        "too high"
    );
    // Lying down it is as wide as it was tall.
    let lying = at(
        0.5,
        0.15 - h,
        0.8 + can.size[0] / 2.0,
        std::f64::consts::FRAC_PI_2,
    );
    assert!(the_box.holds(can, &lying, 0.1));
}

#[test]
fn an_orders_objects_are_named_as_the_cell_names_their_frames() {
    let catalog = catalog::Catalog::builtin();
    let items = ["apple", "013 apple", "sugar box"].map(String::from);
    let order = OrderObjects::of(&items, &catalog).expect("catalog items");
    assert_eq!(order.names, ["013 apple", "013 apple", "004 sugar box"]);
    assert_eq!(
        order.frames,
        ["013_apple_1", "013_apple_2", "004_sugar_box_1"]
    );
    assert!(OrderObjects::of(&["anvil".to_string()], &catalog).is_err());
}

#[test]
fn an_order_ends_done_only_with_everything_in_the_box_as_seen() {
    let catalog = catalog::Catalog::builtin();
    let items = ["apple", "sugar box"].map(String::from);
    let order = OrderObjects::of(&items, &catalog).expect("catalog items");
    let done = report::final_status(&Ok(()), &[true, true], &order);
    assert_eq!(
        done,
        (OrderStatus::DONE, String::new(), OrderStatus::REASON_NONE)
    );
    let (state, reason, code) = report::final_status(&Ok(()), &[true, false], &order);
    assert_eq!(
        (state, code),
        (OrderStatus::FAILED, OrderStatus::REASON_OUTSIDE_THE_BOX)
    );
    assert_eq!(
        reason,
        "1 of 2 objects in the box; outside: 004_sugar_box_1"
    );
    let full = OrderFailure::BoxFull {
        left: vec!["004_sugar_box_1".into()],
        packed: 1,
        total: 2,
    };
    let (state, reason, code) = report::final_status(&Err(full), &[true, false], &order);
    assert_eq!(
        (state, code),
        (OrderStatus::FAILED, OrderStatus::REASON_BOX_FULL)
    );
    assert!(reason.contains("004_sugar_box_1 (box full)"), "{reason}");
}
