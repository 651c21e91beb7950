//! The placer node over real DDS, as separate processes: a client that is not arm_sim packs an
//! order with `/next_object` and `/place_object` alone, bad requests get a clear error, and a
//! placer restarted mid-order answers the next call as the first would have.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::*;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs::{Point, Pose, Quaternion};
use packing_msgs::msg::{Order, OrderStatus, PackingSequence};
use packing_msgs::srv::{
    NextObjectRequest, NextObjectResponse, PlaceObjectRequest, PlaceObjectResponse,
};
use packing_msgs::topics::{self, Qos};
use ros2_client::{Client, ServiceMapping};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(30);
/// A placement with ten drop tests takes tens of milliseconds; a slow machine gets more.
const ANSWER: Duration = Duration::from_secs(60);
/// Robust objects in the box under the slow request's fragile ones.
const UNDER: [&str; 3] = ["cracker box", "sugar box", "mustard bottle"];
const ITEMS: [&str; 6] = [
    "cracker box",
    "tomato soup can",
    "tuna fish can",
    "pudding box",
    "apple",
    "banana",
];

struct Peer {
    peer: cell_runtime::CellNode,
    place: Client<PlaceObjectRequest, PlaceObjectResponse>,
}

impl Peer {
    fn new() -> Peer {
        let mut peer = test_peer("placer_test");
        let place = peer
            .client_of(topics::PLACE_OBJECT, ServiceMapping::Enhanced)
            .unwrap();
        wait_for_service(&peer, &place, WAIT);
        Peer { peer, place }
    }

    fn place(&self, request: &PlaceObjectRequest) -> PlaceObjectResponse {
        call_until_answered(&self.peer, &self.place, request.clone(), ANSWER)
            .expect("/place_object answered")
    }
}

fn pose(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: Point { x, y, z },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        },
    }
}

/// Object `object` standing on the table in front of the arm (world frame), the box as `packed`
/// says (box frame: the request's frame is one, so the table pose is given in it too).
fn request(object: &str, packed: &[(String, Pose)], to_come: &[String]) -> PlaceObjectRequest {
    PlaceObjectRequest {
        object: object.into(),
        pose: pose(-0.4, 0.5, 0.05),
        frame: "box".into(),
        contents: packed.iter().map(|(n, _)| n.clone()).collect(),
        content_poses: packed.iter().map(|(_, p)| p.clone()).collect(),
        to_come: to_come.to_vec(),
        to_come_poses: Vec::new(),
        avoid: Vec::new(),
        max_above_rim: -1.0,
        drop_tests: -1,
        quick: false,
        ..Default::default()
    }
}

fn inside_the_box(p: &Pose) -> bool {
    let a = &p.position;
    a.x.abs() < 0.173 && a.y.abs() < 0.114 && a.z > 0.0 && a.z < 0.3
}

#[test]
fn a_client_that_is_not_arm_sim_packs_an_order_with_next_object_and_place_object() {
    if !isolated("a_client_that_is_not_arm_sim_packs_an_order_with_next_object_and_place_object") {
        return;
    }
    let intake = NodeProcess::start("intake", &[]);
    let state = tempfile::tempdir().unwrap();
    let _planner = start_planner(state.path());
    let _placer = NodeProcess::ready("placer", &[]);
    assert!(intake.wait_for_log("ready", WAIT));
    let mut client = Peer::new();
    let orders = client
        .peer
        .advertise(topics::ORDERS.with_qos(Qos::Reliable(10)))
        .unwrap();
    let statuses = client.peer.subscribe(topics::ORDER_STATUS).unwrap();
    let sequences = client
        .peer
        .subscribe::<PackingSequence>(topics::PACKING_SEQUENCE)
        .unwrap();
    let next: Client<NextObjectRequest, NextObjectResponse> = client
        .peer
        .client_of(topics::NEXT_OBJECT, ServiceMapping::Enhanced)
        .unwrap();
    wait_for_subscriber(&client.peer, &orders, WAIT);
    wait_for_service(&client.peer, &next, WAIT);
    orders
        .publish(Order {
            layout: Default::default(),
            stamp: Time::now(),
            order_id: "own-arm".into(),
            items: ITEMS.map(String::from).to_vec(),
        })
        .unwrap();
    assert!(receive_until(&statuses, WAIT, |s| s.order_id == "own-arm"
        && s.state == OrderStatus::PLANNED)
    .is_some());
    assert!(receive_until(&sequences, WAIT, |s| s.order_id == "own-arm").is_some());
    // The client's own bookkeeping: what it put where (the predicted settled poses).
    let mut packed: Vec<(String, Pose)> = Vec::new();
    loop {
        let names: Vec<String> = packed.iter().map(|(n, _)| n.clone()).collect();
        let ask = NextObjectRequest {
            layout: Default::default(),
            order_id: "own-arm".into(),
            placed: names,
        };
        let answer = call_until_answered(&client.peer, &next, ask, WAIT).unwrap();
        assert!(answer.ok, "{answer:?}");
        if answer.done {
            break;
        }
        let placed = client.place(&request(&answer.object, &packed, &answer.remaining));
        assert!(placed.ok, "{placed:?}");
        assert_eq!(
            placed.result,
            PlaceObjectResponse::PLACED,
            "{}: {}",
            answer.object,
            placed.reason
        );
        assert!(inside_the_box(&placed.release_pose), "{placed:?}");
        assert!(inside_the_box(&placed.settled_pose), "{placed:?}");
        assert_eq!(placed.approach.len(), 3, "{placed:?}");
        packed.push((answer.object.clone(), placed.settled_pose.clone()));
    }
    assert_eq!(packed.len(), ITEMS.len());
    // The placer itself refuses contents that overlap: the predicted poses, sent back as the
    // box, are accepted.
    client.place = client_again(&mut client.peer);
    let check = client.place(&request("golf ball", &packed, &[]));
    assert!(check.ok, "the predicted poses overlap: {}", check.error);
    drop(client);
}

fn client_again(
    peer: &mut cell_runtime::CellNode,
) -> Client<PlaceObjectRequest, PlaceObjectResponse> {
    let place = peer
        .client_of(topics::PLACE_OBJECT, ServiceMapping::Enhanced)
        .unwrap();
    wait_for_service(peer, &place, WAIT);
    place
}

#[test]
fn bad_requests_get_a_clear_error_and_the_placer_answers_the_next_one() {
    if !isolated("bad_requests_get_a_clear_error_and_the_placer_answers_the_next_one") {
        return;
    }
    let mut placer = NodeProcess::ready("placer", &[]);
    let client = Peer::new();
    let can = |x: f64| ("tuna fish can".to_string(), pose(x, 0.0, 0.017));
    let cracker = || ("cracker box".to_string(), pose(0.0, 0.0, 0.107));
    let mut nan = request("apple", &[can(0.0)], &[]);
    nan.content_poses[0].position.x = f64::NAN;
    let mut frame = request("apple", &[], &[]);
    frame.frame = "map".into();
    let mut many = request("apple", &[], &[]);
    many.to_come = vec!["apple".into(); 500];
    let bad = [
        (request("anvil", &[], &[]), "not in the catalog"),
        (
            request("apple", &[("anvil".into(), pose(0.0, 0.0, 0.02))], &[]),
            "anvil",
        ),
        (request("apple", &[cracker(), cracker()], &[]), "overlap"),
        (request("apple", &[can(0.5)], &[]), "outside the box"),
        (frame, "unknown frame"),
        (nan, "not a finite pose"),
        (many, "at most 100"),
    ];
    for (request, why) in &bad {
        let answer = client.place(request);
        assert!(
            !answer.ok && answer.error.contains(why),
            "{why}: {answer:?}"
        );
        assert!(answer.approach.is_empty() && answer.reason.is_empty());
    }
    let good = client.place(&request("apple", &[can(0.0)], &[]));
    assert!(
        good.ok && good.result == PlaceObjectResponse::PLACED,
        "{good:?}"
    );
    assert!(placer.is_running());
}

#[test]
fn a_placer_restarted_mid_order_answers_the_next_call_as_before_bit_for_bit() {
    if !isolated("a_placer_restarted_mid_order_answers_the_next_call_as_before_bit_for_bit") {
        return;
    }
    let mut placer = NodeProcess::ready("placer", &[]);
    let client = Peer::new();
    let packed = [("tomato soup can".to_string(), pose(0.1, 0.05, 0.051))];
    let request = request("pudding box", &packed, &["apple".into(), "banana".into()]);
    let first = client.place(&request);
    assert!(
        first.ok && first.result == PlaceObjectResponse::PLACED,
        "{first:?}"
    );
    let again = client.place(&request);
    assert_eq!(format!("{first:?}"), format!("{again:?}"));
    placer.kill_hard();
    let _placer = NodeProcess::ready("placer", &[]);
    let after = client.place(&request);
    assert_eq!(format!("{first:?}"), format!("{after:?}"));
}

#[test]
fn a_cyclone_dds_python_peer_packs_an_order_with_next_object_and_place_object() {
    if !isolated("a_cyclone_dds_python_peer_packs_an_order_with_next_object_and_place_object") {
        return;
    }
    let intake = NodeProcess::start("intake", &[]);
    let state = tempfile::tempdir().unwrap();
    let planner_state = format!("state_dir:={}", state.path().display());
    // The peer speaks the rmw_cyclonedds service mapping.
    let _planner = NodeProcess::ready("planner", &["service_mapping:=cyclone", &planner_state]);
    let _placer = NodeProcess::ready("placer", &["service_mapping:=cyclone"]);
    assert!(intake.wait_for_log("ready", WAIT));
    let script = workspace_root().join("tests/python/place_order.py");
    let mut items = vec!["--order-id", "py-1"];
    items.extend(ITEMS);
    let stdout = run_ok(
        std::process::Command::new(python())
            .arg(script)
            .args(&items),
    );
    assert!(
        stdout.contains(&format!("done {}", ITEMS.len())),
        "{stdout}"
    );
    let placed: Vec<[f64; 3]> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("placed "))
        .map(|l| {
            let f: Vec<f64> = l.split(' ').filter_map(|w| w.parse().ok()).collect();
            [f[f.len() - 3], f[f.len() - 2], f[f.len() - 1]]
        })
        .collect();
    assert_eq!(placed.len(), ITEMS.len(), "{stdout}");
    for [x, y, z] in placed {
        assert!(x.abs() < 0.173 && y.abs() < 0.114 && z > 0.0, "{stdout}");
    }
}

/// The box packed by the placer itself with `items`, one after the other: each object's name
/// and predicted settled pose.
fn packed_by(client: &Peer, items: &[&str]) -> Vec<(String, Pose)> {
    let mut packed: Vec<(String, Pose)> = Vec::new();
    for (k, item) in items.iter().enumerate() {
        let to_come: Vec<String> = items[k + 1..].iter().map(|s| s.to_string()).collect();
        let placed = client.place(&request(item, &packed, &to_come));
        if placed.ok && placed.result == PlaceObjectResponse::PLACED {
            packed.push((item.to_string(), placed.settled_pose));
        }
    }
    packed
}

/// A request that takes the placer long: a full box (`packed`), and up to 100 objects in all
/// (for each candidate place the lookahead looks where each still to come would go), with a deadline of its
/// own far off.
fn slow_request(object: &str, packed: &[(String, Pose)]) -> PlaceObjectRequest {
    // Fragile ones: the lookahead finds each its best place on top, in turn.
    let mix = ["half egg carton", "bread", "strawberry", "banana"];
    let count = 99 - packed.len();
    let to_come: Vec<String> = (0..count).map(|k| mix[k % mix.len()].to_string()).collect();
    PlaceObjectRequest {
        deadline: 600.0,
        drop_tests: 1000,
        ..request(object, packed, &to_come)
    }
}

/// Sends `request` without waiting; its id.
fn send(client: &Peer, request: &PlaceObjectRequest) -> ros2_client::RmwRequestId {
    within(WAIT, client.place.async_send_request(request.clone()))
        .expect("sent in time")
        .expect("sent")
}

/// The answers that come within `timeout`, until the one to `wanted`.
fn answers_until(
    client: &Peer,
    wanted: ros2_client::RmwRequestId,
    timeout: Duration,
) -> Vec<(ros2_client::RmwRequestId, PlaceObjectResponse)> {
    let deadline = std::time::Instant::now() + timeout;
    let mut got = Vec::new();
    while std::time::Instant::now() < deadline {
        match client.place.receive_response() {
            Ok(Some((id, answer))) => {
                let done = id == wanted;
                got.push((id, answer));
                if done {
                    break;
                }
            }
            _ => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    got
}

#[test]
fn a_quick_request_is_answered_while_a_full_one_computes_and_sigterm_stops_it_mid_request() {
    if !isolated(
        "a_quick_request_is_answered_while_a_full_one_computes_and_sigterm_stops_it_mid_request",
    ) {
        return;
    }
    let mut placer = NodeProcess::ready("placer", &["workers:=1"]);
    let client = Peer::new();
    let packed = packed_by(&client, &UNDER);
    // Seconds each; the second waits for the one worker.
    let full = [
        send(&client, &slow_request("apple", &packed)),
        send(&client, &slow_request("orange", &packed)),
    ];
    let quick = PlaceObjectRequest {
        quick: true,
        ..request("pudding box", &[], &["apple".into()])
    };
    let quick = send(&client, &quick);
    let answers = answers_until(&client, quick, ANSWER);
    let ids: Vec<_> = answers.iter().map(|(id, _)| *id).collect();
    assert_eq!(
        ids,
        [quick],
        "the quick answer first, the full one still computing"
    );
    let (_, answer) = &answers[0];
    assert!(
        answer.ok && answer.result == PlaceObjectResponse::PLACED,
        "{answer:?}"
    );
    // SIGTERM while the full requests are still being computed: the node ends cleanly, at once.
    assert!(
        client.place.receive_response().unwrap().is_none(),
        "{full:?} answered"
    );
    let asked = std::time::Instant::now();
    let code = placer.stop();
    eprintln!(
        "placer stopped {:?} after SIGTERM, mid-request",
        asked.elapsed()
    );
    assert_eq!(code, Some(0), "{}", placer.log_lines().join("\n"));
}

#[test]
fn an_answer_slower_than_the_resend_interval_is_still_heard() {
    if !isolated("an_answer_slower_than_the_resend_interval_is_still_heard") {
        return;
    }
    let _placer = NodeProcess::ready("placer", &["workers:=1"]);
    let client = Peer::new();
    let packed = packed_by(&client, &UNDER);
    // Seconds to answer, resent every 0.2 s at first as arm_sim resends after its 1 s: every
    // answer but to the last send was once thrown away, and each send queued one more search.
    let retry_every = Duration::from_millis(200);
    let request = slow_request("apple", &packed);
    let asked = std::time::Instant::now();
    let answer = cell_runtime::call::call_until_answered(
        &client.place,
        &client.peer.node,
        &request,
        ANSWER,
        retry_every,
    )
    .expect("answered");
    let took = asked.elapsed();
    assert!(answer.ok, "{answer:?}");
    eprintln!("answered in {took:?}, resent every {retry_every:?} and then less often");
}
