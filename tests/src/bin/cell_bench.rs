//! Benchmarks of the cell across processes over DDS (release build, private network namespace):
//!   `cargo run --release -p cell_tests --bin cell_bench -- [intake] [planner] [security] [--orders N]`
//! (`security`: the same order and `/next_object` latencies and the discovery time, plain DDS
//! against DDS Security with RTPS encryption, one after the other in one run.)
//! Build the node binaries first: cargo build --release --workspace --bins

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::secure::{client_peer, make_keystore, secure_node};
use cell_tests::*;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::Order;
use packing_msgs::srv::NextObjectRequest;
use packing_msgs::topics::{self, Qos};
use ros2_client::ServiceMapping;
use std::time::{Duration, Instant};

fn main() {
    enter_private_network();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count = args
        .iter()
        .position(|a| a == "--orders")
        .and_then(|i| args.get(i + 1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(10_000);
    let all = !args
        .iter()
        .any(|a| !a.starts_with("--") && a.parse::<usize>().is_err());
    if all || args.iter().any(|a| a == "intake") {
        intake(count);
    }
    if all || args.iter().any(|a| a == "planner") {
        planner(count);
    }
    if all || args.iter().any(|a| a == "security") {
        for secure in [false, true] {
            secure_against_plain(secure, count);
        }
    }
}

fn order(id: String) -> Order {
    Order {
        layout: Default::default(),
        stamp: Time::now(),
        order_id: id,
        items: vec![
            "004 sugar box".into(),
            "013 apple".into(),
            "101 bread".into(),
        ],
    }
}

/// Publish -> status latency, one order at a time, then sustained throughput with a window of
/// orders in flight (the reliable status writer keeps 100, so the window stays below that).
fn intake(count: usize) {
    let intake = NodeProcess::start("intake", &[]);
    assert!(intake.wait_for_log("ready", Duration::from_secs(20)));
    let mut peer = test_peer("intake_bench");
    let orders = peer
        .advertise(topics::ORDERS.with_qos(Qos::Reliable(1000)))
        .unwrap();
    let statuses = peer
        .subscribe(topics::ORDER_STATUS.with_qos(Qos::Reliable(1000)))
        .unwrap();
    wait_for_subscriber(&peer, &orders, Duration::from_secs(20));
    std::thread::sleep(DISCOVERY_SETTLES);

    let mut latencies = Vec::with_capacity(count);
    for i in 0..count {
        let id = format!("lat-{i}");
        let sent = Instant::now();
        orders.publish(order(id.clone())).unwrap();
        receive_until(&statuses, Duration::from_secs(5), |s| s.order_id == id).expect("status");
        latencies.push(sent.elapsed());
    }
    let (p50, p99) = percentiles_us(&mut latencies);
    println!("intake: publish -> status over {count} orders: p50 {p50:.0} us, p99 {p99:.0} us");

    let window = 50;
    let started = Instant::now();
    let mut answered = 0;
    let mut sent = 0;
    while answered < count {
        while sent < count && sent - answered < window {
            orders.publish(order(format!("tput-{sent}"))).unwrap();
            sent += 1;
        }
        if receive_until(&statuses, Duration::from_secs(5), |s| {
            s.order_id.starts_with("tput-")
        })
        .is_none()
        {
            println!("intake: throughput run lost statuses ({answered} of {sent} answered)");
            break;
        }
        answered += 1;
    }
    let rate = answered as f64 / started.elapsed().as_secs_f64();
    println!("intake: sustained {rate:.0} orders/s ({answered} orders, {window} in flight)");
}

fn resident_mb(pid: u32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let kb: f64 = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    kb / 1024.0
}

/// Order published -> sequence received; `/next_object` round trips; memory with `count`
/// stored orders; restart time with them.
fn planner(count: usize) {
    let state = tempfile::tempdir().unwrap();
    let start = || {
        let started = Instant::now();
        let planner = start_planner(state.path());
        (planner, started.elapsed())
    };
    let (planner, _) = start();
    let intake = NodeProcess::start("intake", &[]);
    assert!(intake.wait_for_log("ready", Duration::from_secs(20)));
    let mut peer = test_peer("planner_bench");
    let (orders, sequences, next) = planner_endpoints(&mut peer);
    std::thread::sleep(DISCOVERY_SETTLES);

    let items: Vec<String> = [
        "101 bread",
        "003 cracker box",
        "013 apple",
        "013 apple",
        "004 sugar box",
        "007 tuna fish can",
        "008 pudding box",
        "011 banana",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let (mut latencies, last_plan) = order_to_sequence(&orders, &sequences, &items, "seq", count);
    let (p50, p99) = percentiles_us(&mut latencies);
    println!("planner: order published -> sequence received over {count} orders (via intake): p50 {p50:.0} us, p99 {p99:.0} us");

    let last_id = format!("seq-{}", count - 1);
    let mut round_trips = next_object_round_trips(&next, &last_id, &last_plan, count);
    let (p50, p99) = percentiles_us(&mut round_trips);
    println!(
        "planner: /next_object round trip over {count} calls: p50 {p50:.0} us, p99 {p99:.0} us"
    );
    println!(
        "planner: resident memory with {count} stored orders: {:.1} MB",
        resident_mb(planner.pid())
    );
    drop(planner);
    let (restarted, took) = start();
    println!(
        "planner: restart with {count} stored orders: {:.0} ms to ready ({:.1} MB resident)",
        took.as_secs_f64() * 1e3,
        resident_mb(restarted.pid())
    );
}

/// Intake and planner, plain or each in its enclave; a client (plain, or in the client enclave):
/// time from the client's start until it has matched both, order published -> sequence
/// received, and `/next_object` round trips.
fn secure_against_plain(secure: bool, count: usize) {
    let dir = tempfile::tempdir().unwrap();
    let state = format!("state_dir:={}", dir.path().join("planner").display());
    let keystore = make_keystore(dir.path());
    let (_intake, _planner) = if secure {
        (
            secure_node("intake", &keystore, &[]),
            secure_node("planner", &keystore, &[&state]),
        )
    } else {
        (
            NodeProcess::ready("intake", &[]),
            NodeProcess::ready("planner", &[&state]),
        )
    };
    let started = Instant::now();
    let mut peer = if secure {
        client_peer(&keystore, "packing_cli_bench")
    } else {
        test_peer("packing_cli_bench")
    };
    let (orders, sequences, next) = planner_endpoints(&mut peer);
    let discovery = started.elapsed();
    std::thread::sleep(DISCOVERY_SETTLES);

    let items: Vec<String> = ["004 sugar box", "013 apple", "101 bread", "011 banana"]
        .map(String::from)
        .to_vec();
    let (mut latencies, plan) = order_to_sequence(&orders, &sequences, &items, "sec", count);
    let last_id = format!("sec-{}", count - 1);
    let mut round_trips = next_object_round_trips(&next, &last_id, &plan, count);
    let mode = if secure {
        "secure (RTPS encrypted)"
    } else {
        "plain"
    };
    let (order_p50, order_p99) = percentiles_us(&mut latencies);
    let (next_p50, next_p99) = percentiles_us(&mut round_trips);
    println!(
        "security: {mode}: discovery to ready {:.2} s; order -> sequence p50 {order_p50:.0} us, \
         p99 {order_p99:.0} us; /next_object p50 {next_p50:.0} us, p99 {next_p99:.0} us \
         ({count} each)",
        discovery.as_secs_f64()
    );
}

/// Let the rest of discovery (the other endpoints' matches) finish before measuring.
const DISCOVERY_SETTLES: Duration = Duration::from_millis(300);

type NextObjectClient =
    ros2_client::Client<NextObjectRequest, packing_msgs::srv::NextObjectResponse>;

/// The peer's orders writer, sequences reader and `/next_object` client, once the intake and the
/// planner have matched them.
fn planner_endpoints(
    peer: &mut cell_runtime::CellNode,
) -> (
    ros2_client::Publisher<Order>,
    ros2_client::Subscription<packing_msgs::msg::PackingSequence>,
    NextObjectClient,
) {
    let orders = peer
        .advertise(topics::ORDERS.with_qos(Qos::Reliable(1000)))
        .unwrap();
    let sequences = peer
        .subscribe(topics::PACKING_SEQUENCE.with_qos(Qos::Reliable(1000)))
        .unwrap();
    let next = peer
        .client_of(topics::NEXT_OBJECT, ServiceMapping::Enhanced)
        .unwrap();
    wait_for_subscriber(peer, &orders, Duration::from_secs(30));
    wait_for_service(peer, &next, Duration::from_secs(30));
    (orders, sequences, next)
}

/// `count` orders of `items`, one at a time: how long each took from published to its sequence
/// received, and the last plan.
fn order_to_sequence(
    orders: &ros2_client::Publisher<Order>,
    sequences: &ros2_client::Subscription<packing_msgs::msg::PackingSequence>,
    items: &[String],
    id_prefix: &str,
    count: usize,
) -> (Vec<Duration>, Vec<String>) {
    let mut latencies = Vec::with_capacity(count);
    let mut plan = Vec::new();
    for i in 0..count {
        let id = format!("{id_prefix}-{i}");
        let sent = Instant::now();
        orders
            .publish(Order {
                layout: Default::default(),
                stamp: Time::now(),
                order_id: id.clone(),
                items: items.to_vec(),
            })
            .unwrap();
        plan = receive_until(sequences, Duration::from_secs(5), |s| s.order_id == id)
            .expect("sequence")
            .objects;
        latencies.push(sent.elapsed());
    }
    (latencies, plan)
}

/// `count` `/next_object` calls about `order_id`, with ever more of `plan` placed.
fn next_object_round_trips(
    next: &NextObjectClient,
    order_id: &str,
    plan: &[String],
    count: usize,
) -> Vec<Duration> {
    (0..count)
        .map(|i| {
            let request = NextObjectRequest {
                layout: Default::default(),
                order_id: order_id.to_string(),
                placed: plan[..i % plan.len()].to_vec(),
            };
            let sent = Instant::now();
            let answer = call(next, request, Duration::from_secs(5)).expect("answer");
            assert!(answer.ok);
            sent.elapsed()
        })
        .collect()
}
