//! The arm simulation node: executes every order that arrives on `/packing_sequence` in the
//! simulated cell (see the crate's README for the contract).
//!
//! In: `/packing_sequence` (`packing_msgs/PackingSequence`); asks `/next_object` before each pick.
//! Out: `/order_status` (EXECUTING, then DONE or FAILED with the reason), `/placements` (one
//! `packing_msgs/PlacementResult` per object when the order ends), `/joint_states`, `/tf` and
//! `/clock` at `joint_state_hz` of simulated time. The physics is the `arm_sim` library; this file
//! only turns its results into messages.

use arm_episode::episode::{EpisodeConfig, ObjectOutcome, Observer, Snapshot};
use arm_episode::place::PlaceObject;
use arm_episode::{NextAnswer, NextObject};
use arm_sim::execution_log::{ExecutionLog, INTERRUPTED};
use arm_sim::executor::{self, Executor};
use cell_runtime::call::{call_until_answered, CallError};
use cell_runtime::logger::Logger;
use cell_runtime::params::check;
use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use cell_world::scene::SceneTable;
use futures::StreamExt;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{Order, OrderStatus, PlacementResult};
use packing_msgs::srv::{
    NextObjectRequest, NextObjectResponse, PlaceObjectRequest, PlaceObjectResponse,
};
use packing_msgs::topics;
use packing_msgs::{rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs};
use placement::service::{PlaceAnswer, PlaceRequest, Placer};
use ros2_client::{Client, Node, Publisher, Subscription};
use std::cell::RefCell;
use std::collections::HashSet;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn main() -> ExitCode {
    cell_runtime::exit_code("arm_sim", run())
}

fn default_state_dir() -> String {
    let home = std::env::var("HOME").unwrap_or_else(|_| ".".into());
    format!("{home}/.ros/packing_cell/arm_sim")
}

/// Checks parameter values, at start and when set through the parameter services: a bad one is
/// refused with the reason, never replaced by a default.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    match name {
        "catalog" | "mesh_dir" | "scene" | "state_dir" | "urdf_dir" => check::text(value).map(drop),
        "rate_hz" => check::number(value, 30.0..=2000.0).map(drop),
        "joint_state_hz" => check::number(value, 1.0..=1000.0).map(drop),
        "pacing" => check::one_of(value, &["fast", "realtime"]).map(drop),
        "auto_execute" | "send_layout" => check::boolean(value).map(drop),
        "seed" => check::integer(value, 0..=i64::MAX).map(drop),
        "service_mapping" => check::one_of(value, &["enhanced", "cyclone"]).map(drop),
        "next_object_timeout" => check::number(value, 0.1..=3600.0).map(drop),
        "max_above_rim" => check::number(value, 0.0..=0.5).map(drop),
        "placer" => check::one_of(value, &["in_process", "service"]).map(drop),
        "place_object_timeout" => check::number(value, 0.1..=3600.0).map(drop),
        _ => Err("is not a parameter of arm_sim".into()),
    }
}

fn run() -> anyhow::Result<()> {
    let stopping = cell_runtime::shutdown::shutdown_flag()?;
    let mut cell = CellNode::start_validated(
        "arm_sim",
        &[
            ("catalog", ParamValue::String(String::new())),
            ("mesh_dir", ParamValue::String(String::new())),
            ("rate_hz", ParamValue::Double(240.0)),
            ("joint_state_hz", ParamValue::Double(50.0)),
            ("pacing", ParamValue::String("fast".into())),
            ("auto_execute", ParamValue::Boolean(true)),
            ("seed", ParamValue::Integer(0)),
            ("service_mapping", ParamValue::String("enhanced".into())),
            ("next_object_timeout", ParamValue::Double(10.0)),
            ("scene", ParamValue::String(String::new())),
            ("max_above_rim", ParamValue::Double(0.10)),
            ("state_dir", ParamValue::String(default_state_dir())),
            ("urdf_dir", ParamValue::String(String::new())),
            ("placer", ParamValue::String("in_process".into())),
            ("place_object_timeout", ParamValue::Double(30.0)),
            ("send_layout", ParamValue::Boolean(false)),
        ],
        validate,
    )?;
    let catalog = match cell.param_str("catalog").as_str() {
        "" => catalog::Catalog::builtin(),
        path => catalog::Catalog::load(path.as_ref())?,
    };
    let mut config = EpisodeConfig::default();
    config.cell.dt = 1.0
        / cell
            .param_f64("rate_hz")
            .unwrap_or(240.0)
            .clamp(30.0, 2000.0);
    config.observe_hz = cell
        .param_f64("joint_state_hz")
        .unwrap_or(50.0)
        .clamp(1.0, 1000.0);
    config.cell.seed = cell.param_i64("seed").unwrap_or(0) as u64;
    config.cell.urdf_dir = match cell.param_str("urdf_dir") {
        d if d.is_empty() => None,
        d => Some(d.into()),
    };
    config.cell.mesh_dir = match cell.param_str("mesh_dir") {
        d if d.is_empty() => None,
        d => Some(d.into()),
    };
    config.place.max_above_rim = cell
        .param_f64("max_above_rim")
        .unwrap_or(0.10)
        .clamp(0.0, 0.5);
    let real_time = cell.param_str("pacing") == "realtime";
    let auto_execute = cell.param_bool("auto_execute").unwrap_or(true);
    let send_layout = cell.param_bool("send_layout").unwrap_or(false);
    let timeout = Duration::from_secs_f64(
        cell.param_f64("next_object_timeout")
            .unwrap_or(10.0)
            .max(0.1),
    );
    let mapping = cell_runtime::service_mapping(&cell.param_str("service_mapping"))?;
    // A BoxED scene's table replaces the automatic layout; a bad folder is reported and ignored.
    let scene = match cell.param_str("scene") {
        d if d.is_empty() => None,
        d => match SceneTable::load(d.as_ref(), &catalog) {
            Ok(t) => Some(t),
            Err(e) => {
                cell.logger.error(&format!(
                    "parameter scene: {e}; laying out orders automatically instead"
                ));
                None
            }
        },
    };

    // Latched: a restarted executor hears the sequences it missed, and its log says which of
    // them it already finished.
    let state_dir = std::path::PathBuf::from(cell.param_str("state_dir"));
    let (mut executions, cut_off, skipped) = ExecutionLog::open(&state_dir)?;
    for line in &skipped {
        warn!(cell.logger, "state: skipped {line}");
    }
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let cancels = Cancels {
        requests: cell.subscribe(topics::ORDERS_CANCEL)?,
        ids: RefCell::new(HashSet::new()),
    };
    let next_object = cell.client_of(topics::NEXT_OBJECT, mapping)?;
    let mut placing = if cell.param_str("placer") == "service" {
        Placing::Service(cell.client_of(topics::PLACE_OBJECT, mapping)?)
    } else {
        Placing::InProcess(Placer::new(
            catalog.clone(),
            config.cell.clone(),
            config.place.clone(),
        )?)
    };
    let place_timeout = Duration::from_secs_f64(
        cell.param_f64("place_object_timeout")
            .unwrap_or(30.0)
            .max(0.1),
    );
    let statuses = cell.advertise(topics::ORDER_STATUS)?;
    let placements = cell.advertise(topics::PLACEMENTS)?;
    let joint_states = cell.advertise(topics::JOINT_STATES)?;
    let tf = cell.advertise(topics::TF)?;
    let clock = cell.advertise(topics::CLOCK)?;
    let log = &cell.logger;
    let node = &cell.node;
    log.info(&format!(
        "ready: {} Hz physics, {} pacing, tops up to {:.2} m above the rim, shapes from {}",
        (1.0 / config.cell.dt).round(),
        if real_time {
            "real-time"
        } else {
            "as-fast-as-possible"
        },
        config.place.max_above_rim,
        config
            .cell
            .mesh_dir
            .as_ref()
            .map_or("the catalog's primitives".to_string(), |d| d
                .display()
                .to_string())
    ));

    for id in &cut_off {
        warn!(log, "{id} was cut off mid-order by a crash: FAILED");
        let failed = OrderStatus {
            stamp: Time::now(),
            order_id: id.clone(),
            state: OrderStatus::FAILED,
            reason: INTERRUPTED.into(),
        };
        if let Err(e) = statuses.publish(failed) {
            error!(log, "could not publish the status of {id}: {e:?}");
        }
    }

    let max_above_rim = config.place.max_above_rim;
    let mut executor = Executor::new(config, catalog, scene);
    let work = sequences.async_stream().for_each(|sample| {
        let seq = match sample {
            Ok((seq, _)) => seq,
            Err(e) => {
                log.warn(&format!(
                    "dropped a malformed /packing_sequence sample: {e:?}"
                ));
                return futures::future::ready(());
            }
        };
        if !auto_execute {
            log.info(&format!(
                "not executing {} (auto_execute is off)",
                seq.order_id
            ));
            return futures::future::ready(());
        }
        // Stopping: what has not started is left for the next run (it hears it again, latched).
        if stopping.load(Ordering::Relaxed) {
            return futures::future::ready(());
        }
        if let Some(phase) = executions.phase(&seq.order_id) {
            info!(
                log,
                "not executing {} again: {phase:?} before", seq.order_id
            );
            return futures::future::ready(());
        }
        let status = |state: u8, reason: String| {
            let msg = OrderStatus {
                stamp: Time::now(),
                order_id: seq.order_id.clone(),
                state,
                reason,
            };
            if let Err(e) = statuses.publish(msg) {
                log.error(&format!(
                    "could not publish the status of {}: {e:?}",
                    seq.order_id
                ));
            }
        };
        if cancels.asked_for(&seq.order_id) {
            info!(
                log,
                "not executing {}: canceled before it started", seq.order_id
            );
            let reason = format!("{}: before it started", executor::CANCELED);
            status(OrderStatus::CANCELED, reason);
            return futures::future::ready(());
        }
        if let Err(e) = executions.start(&seq.order_id) {
            error!(log, "not executing {}: {e:#}", seq.order_id);
            return futures::future::ready(());
        }
        status(OrderStatus::EXECUTING, String::new());
        log.info(&format!(
            "executing {}: {} objects, laid out {}",
            seq.order_id,
            seq.objects.len(),
            executor.layout_note()
        ));
        let mut planner = Planner {
            client: &next_object,
            node,
            order_id: &seq.order_id,
            timeout,
            stopping: &stopping,
            cancels: &cancels,
            canceled: false,
            send_layout,
        };
        let (wall_start, offset) = (Instant::now(), executor.sim_offset());
        let mut publish_snapshot = |s: &Snapshot| {
            // A stopping node runs the current motion out at full speed (see `Planner`).
            if real_time && !stopping.load(Ordering::Relaxed) {
                let due = Duration::from_secs_f64(s.time);
                if let Some(wait) = due.checked_sub(wall_start.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
            let stamp = executor::sim_time(offset + s.time);
            let _ = clock.publish(rosgraph_msgs::Clock {
                clock: stamp.clone(),
            });
            let _ = joint_states.publish(sensor_msgs::JointState {
                header: std_msgs::Header {
                    stamp: stamp.clone(),
                    frame_id: String::new(),
                },
                name: s.joint_names.to_vec(),
                position: s.joint_positions.to_vec(),
                velocity: Vec::new(),
                effort: Vec::new(),
            });
            let _ = tf.publish(tf2_msgs::TFMessage {
                transforms: executor::transforms(s, &stamp),
            });
        };
        let mut over_dds;
        let placer: &mut dyn PlaceObject = match &mut placing {
            Placing::InProcess(placer) => placer,
            Placing::Service(client) => {
                over_dds = PlacerOverDds {
                    client,
                    node,
                    timeout: place_timeout,
                    stopping: &stopping,
                };
                &mut over_dds
            }
        };
        // Each placement goes out as its object settles; at the end, every one whose object
        // moved since (the final settle, a push by a later one) and those not sent yet.
        let mut live = Live {
            snapshot: &mut publish_snapshot,
            placements: &placements,
            order_id: &seq.order_id,
            max_above_rim,
            sent: Vec::new(),
            log,
        };
        let mut done =
            executor.execute(&seq.order_id, &seq.objects, &mut planner, placer, &mut live);
        if planner.canceled {
            done = executor.canceled(done);
        }
        for msg in std::mem::take(&mut done.placements) {
            live.send(msg);
        }
        if matches!(done.state, OrderStatus::DONE | OrderStatus::CANCELED) {
            log.info(&done.summary);
        } else {
            log.warn(&done.summary);
        }
        let finished = done.state == OrderStatus::DONE;
        if let Err(e) = executions.finish(&seq.order_id, finished, &done.reason) {
            error!(log, "could not record the end of {}: {e:#}", seq.order_id);
        }
        status(done.state, done.reason);
        futures::future::ready(())
    });
    run_until_shutdown(work)?;
    // The last statuses (an order interrupted by the signal) are queued on reliable writers:
    // give DDS a moment to deliver them before the participant goes.
    std::thread::sleep(Duration::from_millis(200));
    log.info("shutting down");
    Ok(())
}

/// Calls the idempotent service `name` over DDS, sent again every second until `timeout` (its
/// answer depends only on the request, so a server restart mid-order costs nothing). A shutdown
/// signal ends the order at the next pick: FAILED, "interrupted".
fn ask<Req, Resp>(
    client: &Client<Req, Resp>,
    node: &Node,
    request: &Req,
    timeout: Duration,
    stopping: &AtomicBool,
    name: &str,
) -> Result<Resp, String>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    if stopping.load(Ordering::Relaxed) {
        return Err("interrupted: arm_sim was asked to stop".into());
    }
    call_until_answered(client, node, request, timeout, Duration::from_secs(1)).map_err(|e| match e
    {
        CallError::Timeout(_) => {
            format!("no answer from {name} within {} s", timeout.as_secs_f64())
        }
        e => format!("{name} {e}"),
    })
}

/// What the arm shows as it works: each snapshot (`/clock`, `/joint_states`, `/tf`), and each
/// placement once its object has settled.
struct Live<'a> {
    snapshot: &'a mut dyn FnMut(&Snapshot),
    placements: &'a Publisher<PlacementResult>,
    order_id: &'a str,
    max_above_rim: f64,
    /// What went out at each index of the packing order (stamp aside).
    sent: Vec<Option<PlacementResult>>,
    log: &'a Logger,
}

impl Live<'_> {
    /// Publishes a placement unless the same one went out at its index already.
    fn send(&mut self, msg: PlacementResult) {
        let k = msg.index as usize;
        let said = Some(PlacementResult {
            stamp: Default::default(),
            ..msg.clone()
        });
        if self.sent.len() <= k {
            self.sent.resize(k + 1, None);
        }
        if self.sent[k] == said {
            return;
        }
        self.sent[k] = said;
        if let Err(e) = self.placements.publish(msg) {
            let id = self.order_id;
            error!(self.log, "could not publish a placement of {id}: {e:?}");
        }
    }
}

impl Observer for Live<'_> {
    fn observe(&mut self, snapshot: &Snapshot) {
        (self.snapshot)(snapshot)
    }

    fn settled(&mut self, index: usize, object: &ObjectOutcome) {
        let msg = executor::placement_result(self.order_id, index, object, self.max_above_rim);
        self.send(msg);
    }
}

/// Orders to stop (`/orders/cancel`), as heard so far.
struct Cancels {
    requests: Subscription<Order>,
    ids: RefCell<HashSet<String>>,
}

impl Cancels {
    /// Whether `order_id` has been canceled (reads every request that has come in).
    fn asked_for(&self, order_id: &str) -> bool {
        let mut ids = self.ids.borrow_mut();
        while let Ok(Some((order, _))) = self.requests.take() {
            ids.insert(order.order_id);
        }
        ids.contains(order_id)
    }
}

/// The planner over DDS: `/next_object`. A cancel stops the order at the next pick: the object
/// in hand has been placed by then.
struct Planner<'a> {
    client: &'a Client<NextObjectRequest, NextObjectResponse>,
    node: &'a Node,
    order_id: &'a str,
    timeout: Duration,
    stopping: &'a AtomicBool,
    cancels: &'a Cancels,
    canceled: bool,
    /// Tell the planner where the objects were set down (the `send_layout` parameter).
    send_layout: bool,
}

impl NextObject for Planner<'_> {
    fn next_object(&mut self, placed: &[String], table: &[[f64; 2]]) -> Result<NextAnswer, String> {
        if self.cancels.asked_for(self.order_id) {
            self.canceled = true;
            return Err(executor::CANCELED.into());
        }
        let table = if self.send_layout { table } else { &[] };
        let request = arm_sim::planner_call::request(self.order_id, placed, table);
        let response = ask(
            self.client,
            self.node,
            &request,
            self.timeout,
            self.stopping,
            "/next_object",
        )?;
        arm_sim::planner_call::answer_of(response)
    }
}

/// Where placements come from (the `placer` parameter).
#[allow(clippy::large_enum_variant)] // one value for the node's life
enum Placing {
    /// `/place_object`, the placer node.
    Service(Client<PlaceObjectRequest, PlaceObjectResponse>),
    /// The placement library in this node.
    InProcess(Placer),
}

/// The placer over DDS: `/place_object`.
struct PlacerOverDds<'a> {
    client: &'a Client<PlaceObjectRequest, PlaceObjectResponse>,
    node: &'a Node,
    timeout: Duration,
    stopping: &'a AtomicBool,
}

impl PlaceObject for PlacerOverDds<'_> {
    fn place_object(&mut self, request: &PlaceRequest) -> Result<PlaceAnswer, String> {
        let message = placer::message_of(request);
        let response = ask(
            self.client,
            self.node,
            &message,
            self.timeout,
            self.stopping,
            "/place_object",
        )?;
        placer::answer_of(&response)
    }
}
