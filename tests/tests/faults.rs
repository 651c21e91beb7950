//! The cell under faults of the network: packets lost at random, and a cell spread over two hosts.
//! The packet filter is the kernel's (nftables, installed by `tests/setup.sh`); the hosts are
//! network namespaces this test makes and removes itself, joined by a veth pair.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::customer::Customer;
use cell_tests::*;
use packing_msgs::msg::OrderStatus;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(60);

fn run(program: &str, args: &[&str]) {
    let output = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {program} (tests/setup.sh installs it): {e}"));
    assert!(
        output.status.success(),
        "{program} {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Every UDP packet that arrives in this network namespace is dropped with probability
/// `percent` / 100 (nftables `numgen random`), DDS discovery included.
fn drop_udp_at_random(percent: u32) {
    run("nft", &["add", "table", "inet", "loss"]);
    run(
        "nft",
        &[
            "add",
            "chain",
            "inet",
            "loss",
            "input",
            "{ type filter hook input priority 0 ; policy accept ; }",
        ],
    );
    let rule = format!("meta l4proto udp numgen random mod 100 < {percent} drop");
    let mut args = vec!["add", "rule", "inet", "loss", "input"];
    args.extend(rule.split(' '));
    run("nft", &args);
}

#[test]
fn ten_orders_over_a_network_that_loses_a_fifth_of_its_packets_each_end_done_once() {
    if !isolated("ten_orders_over_a_network_that_loses_a_fifth_of_its_packets_each_end_done_once") {
        return;
    }
    drop_udp_at_random(20);
    let state = tempfile::tempdir().unwrap();
    let _intake = NodeProcess::ready("intake", &[]);
    let _planner = start_planner(state.path());
    let arm_state = tempfile::tempdir().unwrap();
    let _arm = start_arm(arm_state.path(), &[]);
    let customer = Customer::new();
    let items = ["sugar box", "apple", "tuna fish can"];
    let ids: Vec<String> = (0..10).map(|i| format!("lossy-{i}")).collect();
    for id in &ids {
        customer.send(id, &items);
    }
    // Every final status heard, per order: exactly one each, and DONE.
    let mut ends: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    let deadline = std::time::Instant::now() + Duration::from_secs(300);
    while ends.values().map(Vec::len).sum::<usize>() < ids.len()
        && std::time::Instant::now() < deadline
    {
        if let Some(s) = receive_until(&customer.statuses, Duration::from_secs(5), |s| {
            matches!(
                s.state,
                OrderStatus::DONE | OrderStatus::FAILED | OrderStatus::REJECTED
            )
        }) {
            ends.entry(s.order_id).or_default().push(s.state);
        }
    }
    // A late duplicate would show up here.
    while let Some(s) = receive_until(&customer.statuses, Duration::from_secs(2), |_| true) {
        if matches!(s.state, OrderStatus::DONE | OrderStatus::FAILED) {
            ends.entry(s.order_id).or_default().push(s.state);
        }
    }
    for id in &ids {
        assert_eq!(
            ends.get(id).map(Vec::as_slice),
            Some(&[OrderStatus::DONE][..]),
            "{id}: {ends:?}"
        );
    }
}

/// Two "hosts": named network namespaces joined by a veth pair, with a multicast route each,
/// removed when dropped.
struct TwoHosts {
    a: String,
    b: String,
}

impl TwoHosts {
    fn new() -> TwoHosts {
        let tag = std::process::id();
        let (a, b) = (format!("pc_a_{tag}"), format!("pc_b_{tag}"));
        for host in [&a, &b] {
            if Path::new("/run/netns").join(host).exists() {
                run("ip", &["netns", "del", host]);
            }
            run("ip", &["netns", "add", host]);
        }
        let hosts = TwoHosts { a, b };
        run(
            "ip",
            &[
                "link", "add", "veth_a", "netns", &hosts.a, "type", "veth", "peer", "name",
                "veth_b", "netns", &hosts.b,
            ],
        );
        for (host, dev, address) in [
            (&hosts.a, "veth_a", "10.77.0.1/24"),
            (&hosts.b, "veth_b", "10.77.0.2/24"),
        ] {
            let inside = |args: &[&str]| {
                let mut all = vec!["netns", "exec", host, "ip"];
                all.extend(args);
                run("ip", &all);
            };
            inside(&["addr", "add", address, "dev", dev]);
            inside(&["link", "set", dev, "up"]);
            inside(&["link", "set", dev, "multicast", "on"]);
            inside(&["link", "set", "lo", "up"]);
            inside(&["route", "add", "224.0.0.0/4", "dev", dev]);
        }
        hosts
    }

    /// A node binary started on `host`.
    fn start(&self, host: &str, binary_name: &str, params: &[&str]) -> NodeProcess {
        let mut command = Command::new("ip");
        command
            .args(["netns", "exec", host])
            .arg(binary(binary_name));
        command.arg("--ros-args");
        for param in params {
            command.args(["-p", param]);
        }
        let node = NodeProcess::start_command(binary_name, command);
        assert!(
            node.wait_for_log("ready", WAIT),
            "{binary_name} did not start"
        );
        node
    }
}

impl Drop for TwoHosts {
    fn drop(&mut self) {
        for host in [&self.a, &self.b] {
            let _ = Command::new("ip")
                .args(["netns", "del", host])
                .stderr(std::process::Stdio::null())
                .status();
        }
    }
}

#[test]
fn an_order_is_packed_by_a_cell_spread_over_two_hosts() {
    // The namespaces are this test's own; it needs root, as the other DDS tests do.
    let hosts = TwoHosts::new();
    let state = tempfile::tempdir().unwrap();
    let state_param = format!("state_dir:={}", state.path().display());
    let intake = hosts.start(&hosts.a, "intake", &[]);
    let planner = hosts.start(&hosts.a, "planner", &[&state_param]);
    let arm_state = format!("state_dir:={}", state.path().join("arm").display());
    let arm = hosts.start(&hosts.b, "arm_sim", &[&arm_state]);
    // The customer is on the arm's host: its order crosses to intake and planner and back.
    let output = Command::new("ip")
        .args(["netns", "exec", &hosts.b])
        .arg(binary("packing"))
        .args([
            "order",
            "--id",
            "two-hosts",
            "sugar box",
            "apple",
            "tuna fish can",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let logs = || {
        [&intake, &planner, &arm]
            .iter()
            .map(|n| format!("--- {}\n{}", n.name, n.log_lines().join("\n")))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(output.status.success(), "{stdout}\n{}", logs());
    assert!(stdout.contains("status DONE"), "{stdout}");
    assert_eq!(stdout.matches(") in the box").count(), 3, "{stdout}");
}
