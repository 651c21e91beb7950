//! The sequence planner node over real DDS, with the intake in front of it, as separate processes.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_runtime::qos;
use cell_tests::*;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{Order, OrderStatus, PackingSequence};
use packing_msgs::srv::{NextObjectRequest, NextObjectResponse};
use packing_msgs::topics::{self, Qos};
use ros2_client::{Client, Publisher, ServiceMapping, Subscription};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(20);
const ITEMS: [&str; 8] = [
    "bread",
    "cracker box",
    "apple",
    "apple",
    "sugar box",
    "tuna fish can",
    "pudding box",
    "banana",
];

struct Cell {
    _intake: NodeProcess,
    planner: NodeProcess,
    state: tempfile::TempDir,
    peer: cell_runtime::CellNode,
    orders: Publisher<Order>,
    sequences: Subscription<PackingSequence>,
    next: Client<NextObjectRequest, NextObjectResponse>,
}

impl Cell {
    fn start() -> Cell {
        let intake = NodeProcess::start("intake", &[]);
        let state = tempfile::tempdir().unwrap();
        let planner = start_planner(state.path());
        assert!(intake.wait_for_log("ready", WAIT));
        let mut peer = test_peer("planner_test");
        let orders = peer
            .advertise(topics::ORDERS.with_qos(Qos::Reliable(100)))
            .unwrap();
        let sequences = peer.subscribe(topics::PACKING_SEQUENCE).unwrap();
        let next = peer
            .client_of(topics::NEXT_OBJECT, ServiceMapping::Enhanced)
            .unwrap();
        wait_for_subscriber(&peer, &orders, WAIT);
        wait_for_service(&peer, &next, WAIT);
        Cell {
            _intake: intake,
            planner,
            state,
            peer,
            orders,
            sequences,
            next,
        }
    }

    fn sequence_of(&self, id: &str, items: &[&str]) -> PackingSequence {
        let order = Order {
            layout: Default::default(),
            stamp: Time::now(),
            order_id: id.into(),
            items: items.iter().map(|s| s.to_string()).collect(),
        };
        self.orders.publish(order).unwrap();
        receive_until(&self.sequences, WAIT, |s| s.order_id == id)
            .unwrap_or_else(|| panic!("no sequence for {id}"))
    }

    fn ask(&self, id: &str, placed: &[String]) -> NextObjectResponse {
        let request = NextObjectRequest {
            layout: Default::default(),
            order_id: id.into(),
            placed: placed.to_vec(),
        };
        call_until_answered(&self.peer, &self.next, request, WAIT)
            .unwrap_or_else(|| panic!("no answer from /next_object for {id} {placed:?}"))
    }

    /// Follows the plan to the end through /next_object.
    fn execute(&self, id: &str, from: &[String]) -> Vec<String> {
        let mut placed = from.to_vec();
        loop {
            let answer = self.ask(id, &placed);
            assert!(answer.ok, "{answer:?}");
            if answer.done {
                return placed;
            }
            placed.push(answer.object);
        }
    }
}

#[test]
fn an_order_goes_in_its_sequence_comes_out_and_next_object_follows_it() {
    if !isolated("an_order_goes_in_its_sequence_comes_out_and_next_object_follows_it") {
        return;
    }
    let cell = Cell::start();
    let statuses = {
        let mut peer = test_peer("status_watch");
        let sub = peer.subscribe(topics::ORDER_STATUS).unwrap();
        (peer, sub)
    };
    let sequence = cell.sequence_of("p-1", &ITEMS);
    assert_eq!(sequence.method, "choice_medoid");
    assert_eq!(sequence.objects.len(), ITEMS.len());
    assert_eq!(sequence.scores.len(), ITEMS.len());
    assert!(receive_until(&statuses.1, WAIT, |s| s.order_id == "p-1"
        && s.state == OrderStatus::PLANNED)
    .is_some());
    assert_eq!(cell.execute("p-1", &[]), sequence.objects);
    let done = cell.ask("p-1", &sequence.objects);
    assert!(
        done.ok && done.done && done.object.is_empty() && done.remaining.is_empty(),
        "{done:?}"
    );
}

#[test]
fn a_deviation_replans_and_bad_requests_get_a_reason() {
    if !isolated("a_deviation_replans_and_bad_requests_get_a_reason") {
        return;
    }
    let cell = Cell::start();
    let sequence = cell.sequence_of("p-2", &ITEMS);
    let deviated = vec![sequence.objects.last().unwrap().clone()];
    let answer = cell.ask("p-2", &deviated);
    assert!(
        answer.ok && !answer.remaining.contains(&answer.object) || answer.object == "013 apple",
        "{answer:?}"
    );
    assert_eq!(
        cell.ask("p-2", &deviated),
        answer,
        "same request, same answer"
    );
    let mut all = cell.execute("p-2", &deviated);
    let mut planned = sequence.objects.clone();
    all.sort();
    planned.sort();
    assert_eq!(all, planned);

    let unknown = cell.ask("no-such-order", &[]);
    assert!(
        !unknown.ok && unknown.error.contains("unknown order"),
        "{unknown:?}"
    );
    let foreign = cell.ask("p-2", &["golf ball".into()]);
    assert!(
        !foreign.ok && foreign.error.contains("not in order"),
        "{foreign:?}"
    );
    let three_apples = vec!["013 apple".to_string(); 3];
    let too_many = cell.ask("p-2", &three_apples);
    assert!(
        !too_many.ok && too_many.error.contains("more often"),
        "{too_many:?}"
    );
    // Still serving.
    assert!(cell.ask("p-2", &[]).ok);
}

#[test]
fn a_killed_planner_comes_back_where_it_was() {
    if !isolated("a_killed_planner_comes_back_where_it_was") {
        return;
    }
    let mut cell = Cell::start();
    let sequence = cell.sequence_of("p-3", &ITEMS);
    let placed = sequence.objects[..3].to_vec();
    let before = cell.ask("p-3", &placed);
    cell.planner.kill_hard();
    cell.planner = start_planner(cell.state.path());
    assert!(
        cell.planner.wait_for_log("1 orders restored", WAIT),
        "{:?}",
        cell.planner.log_lines()
    );
    wait_for_service(&cell.peer, &cell.next, WAIT);
    assert_eq!(cell.ask("p-3", &placed), before);
    assert_eq!(cell.execute("p-3", &placed), sequence.objects);
}

#[test]
fn fifty_orders_in_flight_with_interleaved_calls_all_answer_right() {
    if !isolated("fifty_orders_in_flight_with_interleaved_calls_all_answer_right") {
        return;
    }
    let cell = Cell::start();
    let ids: Vec<String> = (0..50).map(|i| format!("many-{i}")).collect();
    for (i, id) in ids.iter().enumerate() {
        let items: Vec<String> = ITEMS
            .iter()
            .cycle()
            .skip(i % ITEMS.len())
            .take(3 + i % 6)
            .map(|s| s.to_string())
            .collect();
        cell.orders
            .publish(Order {
                layout: Default::default(),
                stamp: Time::now(),
                order_id: id.clone(),
                items,
            })
            .unwrap();
    }
    let mut plans = std::collections::HashMap::new();
    while plans.len() < ids.len() {
        let s = receive_until(&cell.sequences, WAIT, |s| s.order_id.starts_with("many-"))
            .expect("all 50 sequences");
        plans.insert(s.order_id.clone(), s.objects);
    }
    // Round-robin: one step of every order at a time.
    let mut placed: Vec<Vec<String>> = vec![Vec::new(); ids.len()];
    loop {
        let mut progressed = false;
        for (i, id) in ids.iter().enumerate() {
            let answer = cell.ask(id, &placed[i]);
            assert!(answer.ok, "{answer:?}");
            if !answer.done {
                assert_eq!(answer.object, plans[id][placed[i].len()], "{id}");
                placed[i].push(answer.object);
                progressed = true;
            }
        }
        if !progressed {
            break;
        }
    }
    for (i, id) in ids.iter().enumerate() {
        assert_eq!(placed[i], plans[id]);
    }
}

#[test]
fn a_cyclone_dds_peer_gets_the_packing_sequence() {
    if !isolated("a_cyclone_dds_peer_gets_the_packing_sequence") {
        return;
    }
    let _cell = Cell::start();
    let stdout = cyclone_order(&[
        "--order-id",
        "cyclone-seq",
        "--sequence",
        "--timeout",
        "20",
        "sugar box",
        "apple",
        "bread",
    ]);
    assert!(
        stdout.contains("sequence cyclone-seq choice_medoid: "),
        "{stdout}"
    );
}

#[test]
fn parameters_are_visible_and_settable_through_the_parameter_services() {
    if !isolated("parameters_are_visible_and_settable_through_the_parameter_services") {
        return;
    }
    use ros2_client::rcl_interfaces::*;
    use ros2_client::{Parameter, ParameterValue};
    let mut cell = Cell::start();
    let list = parameter_client::<ListParametersRequest, ListParametersResponse>(
        &mut cell,
        "list_parameters",
        "ListParameters",
    );
    let set = parameter_client::<SetParametersRequest, SetParametersResponse>(
        &mut cell,
        "set_parameters",
        "SetParameters",
    );
    let names = call_until_answered(
        &cell.peer,
        &list,
        ListParametersRequest {
            prefixes: vec![],
            depth: 0,
        },
        WAIT,
    )
    .expect("list")
    .result
    .names;
    for expected in [
        "method",
        "beam_width",
        "chunk_length",
        "model",
        "state_dir",
        "service_mapping",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} not in {names:?}"
        );
    }
    let set_method = |method: &str| {
        let parameter = Parameter {
            name: "method".into(),
            value: ParameterValue::String(method.into()),
        };
        call_until_answered(
            &cell.peer,
            &set,
            SetParametersRequest {
                parameter: vec![parameter.into()],
            },
            WAIT,
        )
        .expect("set")
        .results
        .remove(0)
    };
    let refused = set_method("astrology");
    assert!(
        !refused.successful && refused.reason.contains("must be one of"),
        "{refused:?}"
    );
    assert!(set_method("choice").successful);
    assert_eq!(cell.sequence_of("p-choice", &ITEMS).method, "choice");
}

/// A client of one of the planner's `rcl_interfaces` parameter services.
fn parameter_client<Req, Resp>(cell: &mut Cell, service: &str, type_name: &str) -> Client<Req, Resp>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let qos = qos::service();
    cell.peer
        .node
        .create_client::<Req, Resp>(
            ServiceMapping::Enhanced,
            &ros2_client::Name::new("/planner", service).unwrap(),
            &ros2_client::ServiceTypeName::new("rcl_interfaces", type_name),
            qos.clone(),
            qos,
        )
        .unwrap()
}
