//! The test's side of a running cell: a customer that sends orders and hears what becomes of
//! them, over DDS like any ROS 2 peer.

use crate::{receive_until, test_peer, wait_for_subscriber};
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{Order, OrderStatus, PlacementResult};
use packing_msgs::topics::{self, Qos};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(30);
/// How long after its last placement an order's corrections may still come.
const SETTLE: Duration = Duration::from_millis(300);
/// An order's whole execution, in simulated physics at full speed.
pub const EXECUTION: Duration = Duration::from_secs(240);

/// The test's side of the cell: it sends orders and hears what becomes of them.
pub struct Customer {
    pub peer: cell_runtime::CellNode,
    pub orders: ros2_client::Publisher<Order>,
    pub statuses: ros2_client::Subscription<OrderStatus>,
    pub placements: ros2_client::Subscription<PlacementResult>,
}

impl Default for Customer {
    fn default() -> Self {
        Self::new()
    }
}

impl Customer {
    pub fn new() -> Customer {
        Self::of(test_peer("cell_test"))
    }

    /// A customer of the cell in `namespace` (e.g. `/cell1`): its `orders`, `order_status` and
    /// `placements`.
    pub fn in_namespace(namespace: &str) -> Customer {
        let args = ["--ros-args", "-r", &format!("__ns:={namespace}")].map(String::from);
        let peer = cell_runtime::CellNode::start_with_args("cell_test", &[], args)
            .expect("test peer node starts");
        Self::of(peer)
    }

    fn of(mut peer: cell_runtime::CellNode) -> Customer {
        let orders = peer
            .advertise(topics::ORDERS.with_qos(Qos::Reliable(10)))
            .unwrap();
        let statuses = peer.subscribe(topics::ORDER_STATUS).unwrap();
        let placements = peer
            .subscribe(topics::PLACEMENTS.with_qos(Qos::Reliable(500)))
            .unwrap();
        wait_for_subscriber(&peer, &orders, WAIT);
        Customer {
            peer,
            orders,
            statuses,
            placements,
        }
    }

    pub fn send(&self, id: &str, items: &[&str]) {
        let order = Order {
            layout: Default::default(),
            stamp: Time::now(),
            order_id: id.into(),
            items: items.iter().map(|s| s.to_string()).collect(),
        };
        self.orders.publish(order).unwrap();
    }

    /// Waits for the end of an order: its final status and its placements, the last one at each
    /// index (one sent again says its object moved since), in packing order.
    pub fn end_of(&self, id: &str, item_count: usize) -> (OrderStatus, Vec<PlacementResult>) {
        let end = receive_until(&self.statuses, EXECUTION, |s| {
            s.order_id == id && OrderStatus::is_final(s.state)
        })
        .unwrap_or_else(|| panic!("{id} did not end"));
        let mut placements = Vec::new();
        // Every index, then the corrections sent just after the last new one.
        loop {
            let wait = if placements.len() < item_count {
                WAIT
            } else {
                SETTLE
            };
            match receive_until(&self.placements, wait, |p| p.order_id == id) {
                Some(p) => p.replace_in(&mut placements),
                None => break,
            }
        }
        (end, placements)
    }

    /// Sends an order and waits for its end.
    pub fn pack(&self, id: &str, items: &[&str]) -> (OrderStatus, Vec<PlacementResult>) {
        self.send(id, items);
        self.end_of(id, items.len())
    }
}

/// Ten items the cell packs (about a third of the box).
pub const TEN: [&str; 10] = [
    "sugar box",
    "tomato soup can",
    "tuna fish can",
    "pudding box",
    "apple",
    "lemon",
    "orange",
    "plum",
    "golf ball",
    "toothpaste",
];
