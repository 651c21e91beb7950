//! `/place_object` latency (release build, private network namespace), with 0, 10 and 20
//! objects in the box and the drop tests on: over DDS from a Rust client to the placer node, and
//! in-process, split into the rebuild of the box, the map search (no drop tests) and the drop
//! tests.
//!   `cargo run --release -p cell_tests --bin place_bench -- [--calls N] [--meshes DIR]`
//! Build the node binaries first: cargo build --release --workspace --bins

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::*;
use cell_world::convert::FramePose;
use placement::service::{Frame, Item, PlaceRequest, Placer};
use ros2_client::ServiceMapping;
use std::time::{Duration, Instant};

/// Let the rest of discovery finish before measuring.
const DISCOVERY_SETTLES: Duration = Duration::from_millis(300);

fn main() {
    enter_private_network();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let calls: usize = value("--calls").and_then(|n| n.parse().ok()).unwrap_or(50);
    let meshes = value("--meshes")
        .or_else(|| boxed::dataset::default_meshes_dir().map(|d| d.display().to_string()));
    let config = cell_world::cell::CellConfig {
        mesh_dir: meshes.clone().map(Into::into),
        ..Default::default()
    };
    let placer = Placer::new(catalog::Catalog::builtin(), config, Default::default()).unwrap();
    println!(
        "shapes: {}",
        meshes.as_deref().unwrap_or("the catalog's primitives")
    );
    let requests = requests(&placer);
    for (n, request) in &requests {
        in_process(&placer, *n, request, calls);
    }
    let params: Vec<String> = meshes.iter().map(|d| format!("mesh_dir:={d}")).collect();
    let params: Vec<&str> = params.iter().map(String::as_str).collect();
    let _node = NodeProcess::ready("placer", &params);
    let mut peer = test_peer("place_bench");
    let client = peer
        .client_of(packing_msgs::topics::PLACE_OBJECT, ServiceMapping::Enhanced)
        .unwrap();
    wait_for_service(&peer, &client, Duration::from_secs(20));
    std::thread::sleep(DISCOVERY_SETTLES);
    for (n, request) in &requests {
        let message = place_service::message_of(request);
        let mut latencies = Vec::with_capacity(calls);
        for _ in 0..calls {
            let sent = Instant::now();
            let answer = call(&client, message.clone(), Duration::from_secs(30)).unwrap();
            latencies.push(sent.elapsed());
            assert!(answer.ok, "{}", answer.error);
        }
        let (p50, p99) = percentiles_us(&mut latencies);
        println!(
            "/place_object over DDS, {n:2} in the box, {calls} calls: p50 {:.1} ms, p99 {:.1} ms",
            p50 / 1e3,
            p99 / 1e3
        );
    }
}

/// The twenty objects of the bench's hull episode packed one after another by the placer, each
/// at its predicted settled pose: the requests for the first, the eleventh and the twenty-first
/// object (a golf ball when the twenty are in).
fn requests(placer: &Placer) -> Vec<(usize, PlaceRequest)> {
    let mut items = arm_episode::policy::twenty_small_items();
    items.push("058 golf ball".into());
    let on_table = FramePose {
        position: [-0.2, 0.5, 0.9],
        orientation: [0.0, 0.0, 0.0, 1.0],
    };
    let item = |name: &str| Item {
        name: name.into(),
        pose: on_table,
    };
    let mut contents: Vec<Item> = Vec::new();
    let mut out = Vec::new();
    for (k, name) in items.iter().enumerate() {
        let request = PlaceRequest {
            contents: contents.clone(),
            to_come: items[k + 1..].iter().map(|n| item(n)).collect(),
            ..PlaceRequest::new(item(name), Frame::World)
        };
        if [0, 10, 20].contains(&k) {
            out.push((k, request.clone()));
        }
        if let Ok(Ok(place)) = placer.answer(&request) {
            contents.push(Item {
                name: name.clone(),
                pose: place.settled,
            });
        }
    }
    out
}

/// The in-process cost of one request, and its parts: the rebuild, the search without drop
/// tests, and the drop tests (the rest).
fn in_process(placer: &Placer, n: usize, request: &PlaceRequest, calls: usize) {
    let time = |f: &dyn Fn()| {
        let mut samples: Vec<Duration> = (0..calls)
            .map(|_| {
                let start = Instant::now();
                f();
                start.elapsed()
            })
            .collect();
        percentiles_us(&mut samples)
    };
    let (whole, whole99) = time(&|| {
        let _ = placer.answer(request);
    });
    let (rebuild, _) = time(&|| {
        let _ = placement::rebuild::rebuild(placer, request);
    });
    let no_drops = PlaceRequest {
        drop_tests: Some(0),
        ..request.clone()
    };
    let (search, _) = time(&|| {
        let _ = placer.answer(&no_drops);
    });
    println!(
        "in-process, {n:2} in the box: p50 {:.1} ms (p99 {:.1}): rebuild {:.1} ms, map search {:.1} ms, drop tests {:.1} ms",
        whole / 1e3,
        whole99 / 1e3,
        rebuild / 1e3,
        (search - rebuild) / 1e3,
        (whole - search) / 1e3
    );
}
