//! The order intake node over real DDS, as a separate process.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_runtime::qos;
use cell_tests::*;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs::PoseArray;
use packing_msgs::msg::{Order, OrderStatus};
use packing_msgs::topics::{self, Qos};
use packing_msgs::RosMessage;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(20);

fn order(id: &str, items: &[&str]) -> Order {
    Order {
        layout: Default::default(),
        stamp: Time::now(),
        order_id: id.into(),
        items: items.iter().map(|s| s.to_string()).collect(),
    }
}

struct Cell {
    _intake: NodeProcess,
    peer: cell_runtime::CellNode,
    orders: ros2_client::Publisher<Order>,
    statuses: ros2_client::Subscription<OrderStatus>,
}

impl Cell {
    fn start() -> Cell {
        let intake = NodeProcess::start("intake", &[]);
        assert!(intake.wait_for_log("ready", WAIT), "intake did not start");
        let mut peer = test_peer("intake_test");
        let orders = peer
            .advertise(topics::ORDERS.with_qos(Qos::Reliable(2000)))
            .unwrap();
        let statuses = peer.subscribe(topics::ORDER_STATUS).unwrap();
        wait_for_subscriber(&peer, &orders, WAIT);
        Cell {
            _intake: intake,
            peer,
            orders,
            statuses,
        }
    }

    fn status_of(&self, order: Order) -> OrderStatus {
        let id = order.order_id.clone();
        self.orders.publish(order).unwrap();
        receive_until(&self.statuses, WAIT, |s| s.order_id == id)
            .unwrap_or_else(|| panic!("no status for {id:?}"))
    }

    fn rejection(&self, order: Order) -> String {
        let status = self.status_of(order);
        assert_eq!(status.state, OrderStatus::REJECTED, "{status:?}");
        status.reason
    }
}

#[test]
fn valid_order_is_accepted_and_republished_with_canonical_names() {
    if !isolated("valid_order_is_accepted_and_republished_with_canonical_names") {
        return;
    }
    let mut cell = Cell::start();
    let accepted = cell.peer.subscribe(topics::ORDERS_ACCEPTED).unwrap();
    let status = cell.status_of(order(
        "o-1",
        &["sugar_box", "Cracker Box", "013 apple", "apple"],
    ));
    assert_eq!(
        (status.state, status.reason.as_str()),
        (OrderStatus::ACCEPTED, "")
    );
    let republished =
        receive_until(&accepted, WAIT, |o| o.order_id == "o-1").expect("accepted order");
    assert_eq!(
        republished.items,
        ["004 sugar box", "003 cracker box", "013 apple", "013 apple"]
    );
}

#[test]
fn every_rejection_class_says_why() {
    if !isolated("every_rejection_class_says_why") {
        return;
    }
    let cell = Cell::start();
    assert!(cell.rejection(order("e1", &[])).contains("no items"));
    assert!(cell
        .rejection(order("", &["apple"]))
        .contains("order_id is empty"));
    assert!(cell
        .rejection(order(&"x".repeat(129), &["apple"]))
        .contains("at most 128"));
    assert_eq!(
        cell.status_of(order("dup", &["apple"])).state,
        OrderStatus::ACCEPTED
    );
    assert!(cell
        .rejection(order("dup", &["pear"]))
        .contains("duplicate order_id 'dup'"));
    let unknown = cell.rejection(order("u1", &["apple", "suger box"]));
    assert!(
        unknown.contains("'suger box' (did you mean '004 sugar box'?)"),
        "{unknown}"
    );
    assert!(cell
        .rejection(order("big", &vec!["golf ball"; 201]))
        .contains("201 items; at most 200"));
    let volume = cell.rejection(order("vol", &["bleach cleanser"; 8]));
    assert!(
        volume.contains("13.9 L") && volume.contains("13.0 L"),
        "{volume}"
    );
    let mut laid_out = order("lay", &["apple", "pear", "plum"]);
    laid_out.layout = hostile_layout();
    let layout = cell.rejection(laid_out.clone());
    assert!(layout.contains("layout frame"), "{layout}");
    laid_out.layout.header.frame_id = "world".into();
    let layout = cell.rejection(Order {
        order_id: "lay2".into(),
        ..laid_out
    });
    assert!(layout.contains("layout pose 0 is not finite"), "{layout}");
}

/// A CDR string with arbitrary bytes: what a buggy or hostile peer can put on the wire.
#[derive(Debug)]
struct RawString(Vec<u8>);

impl Serialize for RawString {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        // CDR strings are a length (with the NUL), the bytes, a NUL: exactly `bytes` + 0 as octets.
        let mut with_nul = self.0.clone();
        with_nul.push(0);
        serializer.serialize_bytes(&with_nul)
    }
}

#[derive(Debug, Serialize)]
struct RawOrder {
    stamp: Time,
    order_id: RawString,
    items: Vec<RawString>,
    layout: PoseArray,
}

impl<'de> serde::Deserialize<'de> for RawOrder {
    fn deserialize<D: serde::Deserializer<'de>>(_: D) -> Result<Self, D::Error> {
        unreachable!("only ever written")
    }
}
impl ros2_client::Message for RawOrder {}

/// Poses no cell could mean: NaN and infinities, in a frame no one knows.
fn hostile_layout() -> PoseArray {
    let mut layout = PoseArray::default();
    layout.header.frame_id = "💥\u{0}".into();
    layout.poses = vec![Default::default(); 3];
    layout.poses[0].position.x = f64::NAN;
    layout.poses[1].orientation.w = f64::INFINITY;
    layout
}

#[test]
fn a_thousand_hostile_orders_do_not_stop_the_node() {
    if !isolated("a_thousand_hostile_orders_do_not_stop_the_node") {
        return;
    }
    let mut cell = Cell::start();
    let topic = cell
        .peer
        .node
        .create_topic(
            &ros2_client::Name::parse("/orders").unwrap(),
            Order::type_name(),
            &qos::reliable(2000),
        )
        .unwrap();
    let raw = cell
        .peer
        .node
        .create_publisher::<RawOrder>(&topic, Some(qos::reliable(2000)))
        .unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let text = |rng: &mut rand::rngs::StdRng, len: usize| {
        RawString((0..len).map(|_| rng.random()).collect())
    };
    for i in 0..1000 {
        let hostile = match i % 5 {
            0 => RawOrder {
                stamp: Time::now(),
                order_id: text(&mut rng, 16),
                items: vec![text(&mut rng, 300)],
                layout: PoseArray::default(),
            },
            1 => RawOrder {
                stamp: Time::now(),
                order_id: RawString(format!("huge-{i}").into_bytes()),
                items: (0..10_000)
                    .map(|_| RawString(b"golf ball".to_vec()))
                    .collect(),
                layout: PoseArray::default(),
            },
            2 => RawOrder {
                stamp: Time::now(),
                order_id: RawString(format!("ünï-{i}-🍞\u{202e}").into_bytes()),
                items: vec![
                    RawString("пакет 🥚\0\n".as_bytes().to_vec()),
                    RawString(vec![]),
                ],
                layout: PoseArray::default(),
            },
            3 => RawOrder {
                stamp: Time::now(),
                order_id: RawString(vec![]),
                items: vec![],
                layout: hostile_layout(),
            },
            _ => RawOrder {
                stamp: Time {
                    sec: -1,
                    nanosec: u32::MAX,
                },
                order_id: RawString(vec![b'x'; 5000]),
                items: vec![text(&mut rng, 0)],
                layout: PoseArray::default(),
            },
        };
        raw.publish(hostile).unwrap();
    }
    // Whatever it made of those, it must still answer a good order.
    let status = cell.status_of(order("after-the-storm", &["banana"]));
    assert_eq!(status.state, OrderStatus::ACCEPTED, "{status:?}");
    // The 10,000-item orders were answered, not dropped silently.
    let huge = receive_all(
        &cell.peer.subscribe(topics::ORDER_STATUS).unwrap(),
        Duration::from_secs(2),
    );
    assert!(
        huge.iter()
            .any(|s| s.order_id.starts_with("huge-") && s.reason.contains("10000 items")),
        "{huge:?}"
    );
    drop(cell.orders);
    assert!(cell._intake.is_running(), "intake died");
}

#[test]
fn a_late_subscriber_still_gets_the_statuses() {
    if !isolated("a_late_subscriber_still_gets_the_statuses") {
        return;
    }
    let mut cell = Cell::start();
    for id in ["late-1", "late-2", "late-3"] {
        cell.status_of(order(id, &["pear"]));
    }
    let late = cell.peer.subscribe(topics::ORDER_STATUS).unwrap();
    let mut seen = Vec::new();
    let all = receive_until(&late, WAIT, |s| {
        seen.push(s.order_id.clone());
        ["late-1", "late-2", "late-3"]
            .iter()
            .all(|id| seen.iter().any(|s| s == id))
    });
    assert!(all.is_some(), "late subscriber saw only {seen:?}");
}

#[test]
fn a_cyclone_dds_peer_orders_and_hears_back() {
    if !isolated("a_cyclone_dds_peer_orders_and_hears_back") {
        return;
    }
    let _intake = NodeProcess::start("intake", &[]);
    assert!(_intake.wait_for_log("ready", WAIT));
    let stdout = cyclone_order(&[
        "--order-id",
        "cyclone-1",
        "--timeout",
        "20",
        "sugar box",
        "apple",
    ]);
    assert!(stdout.contains("status cyclone-1 ACCEPTED"), "{stdout}");
}

#[test]
fn the_node_stops_cleanly_on_sigterm() {
    if !isolated("the_node_stops_cleanly_on_sigterm") {
        return;
    }
    let mut intake = NodeProcess::start("intake", &[]);
    assert!(intake.wait_for_log("ready", WAIT));
    assert_eq!(intake.stop(), Some(0));
    assert!(intake
        .log_lines()
        .iter()
        .any(|l| l.contains("shutting down")));
}

#[test]
fn namespaces_keep_cells_apart() {
    if !isolated("namespaces_keep_cells_apart") {
        return;
    }
    let cell1 = NodeProcess::start("intake", &["--ros-args", "-r", "__ns:=/cell1"]);
    assert!(cell1.wait_for_log("ready", WAIT));
    let mut peer = test_peer("ns_test");
    let orders = peer
        .publisher::<Order>("/cell1/orders", &qos::reliable(10))
        .unwrap();
    let statuses = peer
        .subscription::<OrderStatus>("/cell1/order_status", &qos::latched(100))
        .unwrap();
    let root = peer
        .subscription::<OrderStatus>("/order_status", &qos::latched(100))
        .unwrap();
    wait_for_subscriber(&peer, &orders, WAIT);
    orders.publish(order("ns-1", &["lemon"])).unwrap();
    assert!(receive_until(&statuses, WAIT, |s| s.order_id == "ns-1").is_some());
    assert!(receive_all(&root, Duration::from_millis(500)).is_empty());
}
