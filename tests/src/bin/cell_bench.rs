//! Benchmarks of the cell across processes over DDS (release build, private network namespace):
//!   cargo run --release -p cell_tests --bin cell_bench -- [intake] [--orders N]
//! Build the node binaries first: cargo build --release --workspace --bins

use cell_runtime::qos;
use cell_tests::*;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{Order, OrderStatus};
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
}

fn order(id: String) -> Order {
    Order {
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
        .publisher::<Order>("orders", &qos::reliable(1000))
        .unwrap();
    let statuses = peer
        .subscription::<OrderStatus>("order_status", &qos::reliable(1000))
        .unwrap();
    wait_for_subscriber(&peer, &orders, Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(300));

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
