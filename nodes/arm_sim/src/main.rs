//! The arm simulation node: executes every order that arrives on `/packing_sequence` in the
//! simulated cell (see the crate's README for the contract).
//!
//! In: `/packing_sequence` (`packing_msgs/PackingSequence`); asks `/next_object` before each pick.
//! Out: `/order_status` (EXECUTING, then DONE or FAILED with the reason), `/placements` (one
//! `packing_msgs/PlacementResult` per object when the order ends), `/joint_states`, `/tf` and
//! `/clock` at `joint_state_hz` of simulated time. The physics is the `arm_sim` library; this file
//! only turns its results into messages.

use arm_episode::episode::{EpisodeConfig, ObjectOutcome, Observer, Snapshot, OBSERVE_HZ};
use arm_episode::place::{PlaceObject, PlacerError};
use arm_episode::{NextAnswer, NextObject, OrderFailure};
use cell_runtime::call::{call_until_answered, CallError};
use cell_runtime::logger::Logger;
use cell_runtime::params::defaults;
use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use cell_world::cell::RATE_HZ;
use cell_world::scene::SceneTable;
use futures::StreamExt;
use order_execution::execution_log::{ExecutionLog, INTERRUPTED};
use order_execution::executor::{self, Executor};
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{Order, OrderStatus, PackingSequence, PlacementResult};
use packing_msgs::srv::{
    NextObjectRequest, NextObjectResponse, PlaceObjectRequest, PlaceObjectResponse,
};
use packing_msgs::topics;
use packing_msgs::{rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs};
use placement::service::{PlaceAnswer, PlaceRequest, Placer};
use placement::MAX_ABOVE_RIM;
use ros2_client::{Client, Node, Publisher, Subscription};
use std::cell::RefCell;
use std::collections::HashSet;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

mod hardware;
mod params;

fn main() -> ExitCode {
    cell_runtime::exit_code("arm_sim", run())
}

/// Checks parameter values, at start and when set through the parameter services: a bad one is
/// refused with the reason, never replaced by a default.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    cell_runtime::params::validate("arm_sim", &params::declared(), name, value)
}

fn run() -> anyhow::Result<()> {
    let stopping = cell_runtime::shutdown::shutdown_flag()?;
    let mut cell = CellNode::start_validated("arm_sim", &defaults(&params::declared()), validate)?;
    let catalog = match cell.param_str("catalog").as_str() {
        "" => catalog::Catalog::builtin(),
        path => catalog::Catalog::load(path.as_ref())?,
    };
    let settings = Settings::of(&cell)?;
    let scene = scene_table(&cell, &catalog);
    // Latched: a restarted executor hears the sequences it missed, and its log says which of
    // them it already finished.
    let state_dir = cell_runtime::params::expand_home(&cell.param_str("state_dir"));
    let (mut executions, cut_off, skipped) = ExecutionLog::open(&state_dir)?;
    for line in &skipped {
        warn!(cell.logger, "state: skipped {line}");
    }
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let cancels = Cancels {
        requests: cell.subscribe(topics::ORDERS_CANCEL)?,
        ids: RefCell::new(HashSet::new()),
    };
    let next_object = cell.client_of(topics::NEXT_OBJECT, settings.mapping)?;
    let mut placing = if cell.param_str("placer") == "service" {
        // Relative names resolve in the node's namespace; `/place_object` is one shared placer.
        let name = &settings.place_object_service;
        Placing::Service(cell.client::<packing_msgs::srv::PlaceObject>(name, settings.mapping)?)
    } else {
        let (cell_config, place) = (settings.config.cell.clone(), settings.config.place.clone());
        Placing::InProcess(Placer::new(catalog.clone(), cell_config, place)?)
    };
    let out = Outputs::advertise(&mut cell)?;
    if !cell.param_bool("executive").unwrap_or(true) {
        return serve_as_hardware(&mut cell, &out, &settings, &catalog);
    }
    let log = &cell.logger;
    log.info(&settings.ready_line());
    for id in &cut_off {
        warn!(log, "{id} was cut off mid-order by a crash: FAILED");
        let interrupted = (INTERRUPTED.into(), OrderStatus::REASON_INTERRUPTED);
        out.status(log, id, OrderStatus::FAILED, interrupted);
    }
    let run = Run {
        settings: &settings,
        log,
        node: &cell.node,
        out: &out,
        next_object: &next_object,
        cancels: &cancels,
        stopping: &stopping,
    };
    let mut executor = Executor::new(settings.config.clone(), catalog, scene);
    let work = sequences.async_stream().for_each(|sample| {
        match sample {
            Ok((seq, _)) if run.takes(&seq, &executions) => {
                run.execute(&seq, &mut executor, &mut placing, &mut executions)
            }
            Ok(_) => {}
            Err(e) => log.warn(&format!(
                "dropped a malformed /packing_sequence sample: {e:?}"
            )),
        }
        futures::future::ready(())
    });
    run_until_shutdown(work)?;
    // The last statuses (an order interrupted by the signal) are queued on reliable writers:
    // give DDS a moment to deliver them before the participant goes.
    std::thread::sleep(Duration::from_millis(200));
    log.info("shutting down");
    Ok(())
}

/// Only the simulated hardware: the arm's two actions, each `/packing_sequence`'s objects laid
/// out on a fresh table.
fn serve_as_hardware(
    cell: &mut CellNode,
    out: &Outputs,
    settings: &Settings,
    catalog: &catalog::Catalog,
) -> anyhow::Result<()> {
    let config = &settings.config;
    let pacing = hardware::Pacing {
        real_time: settings.real_time,
        steps_per_snapshot: ((1.0 / config.cell.dt) / config.observe_hz)
            .round()
            .max(1.0) as u64,
    };
    let world = |items: &[String]| Ok(cell_world::cell::Cell::new(&config.cell, catalog, items)?);
    hardware::serve(cell, out, world, pacing)?;
    cell.logger.info("shutting down");
    Ok(())
}

/// What the parameters say, read once at start.
struct Settings {
    config: EpisodeConfig,
    real_time: bool,
    auto_execute: bool,
    next_object_timeout: Duration,
    place_object_timeout: Duration,
    /// The placer's service (relative: in the node's namespace).
    place_object_service: String,
    mapping: ros2_client::ServiceMapping,
}

impl Settings {
    fn of(cell: &CellNode) -> anyhow::Result<Settings> {
        let number = |name: &str, default: f64| cell.param_f64(name).unwrap_or(default);
        let mut config = EpisodeConfig::default();
        config.cell.dt = 1.0 / number("rate_hz", RATE_HZ).clamp(30.0, 2000.0);
        config.observe_hz = number("joint_state_hz", OBSERVE_HZ).clamp(1.0, 1000.0);
        config.cell.seed = cell.param_i64("seed").unwrap_or(0) as u64;
        let folder = |name: &str| match cell.param_str(name) {
            d if d.is_empty() => None,
            d => Some(d.into()),
        };
        config.cell.urdf_dir = folder("urdf_dir");
        config.cell.mesh_dir = folder("mesh_dir");
        config.place.max_above_rim = number("max_above_rim", MAX_ABOVE_RIM).clamp(0.0, 0.5);
        config.send_layout = cell.param_bool("send_layout").unwrap_or(false);
        Ok(Settings {
            config,
            real_time: cell.param_str("pacing") == "realtime",
            auto_execute: cell.param_bool("auto_execute").unwrap_or(true),
            next_object_timeout: Duration::from_secs_f64(
                number("next_object_timeout", 10.0).max(0.1),
            ),
            place_object_timeout: Duration::from_secs_f64(
                number("place_object_timeout", 60.0).max(0.1),
            ),
            place_object_service: cell.param_str("place_object_service"),
            mapping: cell_runtime::service_mapping(&cell.param_str("service_mapping"))?,
        })
    }

    /// The log line that says the node is ready, and how it simulates.
    fn ready_line(&self) -> String {
        let shapes = self.config.cell.mesh_dir.as_ref();
        format!(
            "ready: {} Hz physics, {} pacing, tops up to {:.2} m above the rim, shapes from {}",
            (1.0 / self.config.cell.dt).round(),
            if self.real_time {
                "real-time"
            } else {
                "as-fast-as-possible"
            },
            self.config.place.max_above_rim,
            shapes.map_or("the catalog's primitives".to_string(), |d| d
                .display()
                .to_string())
        )
    }
}

/// A BoxED scene's table, which replaces the automatic layout; a bad folder is reported and
/// ignored.
fn scene_table(cell: &CellNode, catalog: &catalog::Catalog) -> Option<SceneTable> {
    match cell.param_str("scene") {
        d if d.is_empty() => None,
        d => match SceneTable::load(d.as_ref(), catalog) {
            Ok(t) => Some(t),
            Err(e) => {
                cell.logger.error(&format!(
                    "parameter scene: {e}; laying out orders automatically instead"
                ));
                None
            }
        },
    }
}

/// What the node publishes.
struct Outputs {
    statuses: Publisher<OrderStatus>,
    placements: Publisher<PlacementResult>,
    joint_states: Publisher<sensor_msgs::JointState>,
    tf: Publisher<tf2_msgs::TFMessage>,
    clock: Publisher<rosgraph_msgs::Clock>,
}

impl Outputs {
    fn advertise(cell: &mut CellNode) -> anyhow::Result<Outputs> {
        Ok(Outputs {
            statuses: cell.advertise(topics::ORDER_STATUS)?,
            placements: cell.advertise(topics::PLACEMENTS)?,
            joint_states: cell.advertise(topics::JOINT_STATES)?,
            tf: cell.advertise(topics::TF)?,
            clock: cell.advertise(topics::CLOCK)?,
        })
    }

    /// `reason` and its `OrderStatus::REASON_*` code.
    fn status(&self, log: &Logger, order_id: &str, state: u8, reason: (String, u8)) {
        let msg = OrderStatus {
            stamp: Time::now(),
            order_id: order_id.to_string(),
            state,
            reason: reason.0,
            reason_code: reason.1,
        };
        if let Err(e) = self.statuses.publish(msg) {
            error!(log, "could not publish the status of {order_id}: {e:?}");
        }
    }

    /// The arm as it is at simulated time `stamp`: the clock, its joints (with their velocities
    /// when given), every frame.
    fn snapshot(&self, s: &Snapshot, stamp: Time, velocity: &[f64]) {
        let _ = self.clock.publish(rosgraph_msgs::Clock {
            clock: stamp.clone(),
        });
        let _ = self.joint_states.publish(sensor_msgs::JointState {
            header: std_msgs::Header {
                stamp: stamp.clone(),
                frame_id: String::new(),
            },
            name: s.joint_names.to_vec(),
            position: s.joint_positions.to_vec(),
            velocity: velocity.to_vec(),
            effort: Vec::new(),
        });
        let _ = self.tf.publish(tf2_msgs::TFMessage {
            transforms: executor::transforms(s, &stamp),
        });
    }
}

/// What executing a sequence needs of the node.
struct Run<'a> {
    settings: &'a Settings,
    log: &'a Logger,
    node: &'a Node,
    out: &'a Outputs,
    next_object: &'a Client<NextObjectRequest, NextObjectResponse>,
    cancels: &'a Cancels,
    stopping: &'a AtomicBool,
}

impl Run<'_> {
    /// Whether to execute `seq` now: not when execution is off, the node is stopping (what has
    /// not started is left for the next run, which hears it again, latched), it ran before, or
    /// it was canceled (then it ends CANCELED).
    fn takes(&self, seq: &PackingSequence, executions: &ExecutionLog) -> bool {
        let (log, id) = (self.log, &seq.order_id);
        if !self.settings.auto_execute {
            log.info(&format!("not executing {id} (auto_execute is off)"));
            return false;
        }
        if self.stopping.load(Ordering::Relaxed) {
            return false;
        }
        if let Some(phase) = executions.phase(id) {
            info!(log, "not executing {id} again: {phase:?} before");
            return false;
        }
        if self.cancels.asked_for(id) {
            info!(log, "not executing {id}: canceled before it started");
            let reason = format!("{}: before it started", executor::CANCELED);
            let reason = (reason, OrderStatus::REASON_CANCELED);
            self.out.status(log, id, OrderStatus::CANCELED, reason);
            return false;
        }
        true
    }

    /// Packs `seq`: EXECUTING, each placement as its object settles, then the final status.
    fn execute(
        &self,
        seq: &PackingSequence,
        executor: &mut Executor,
        placing: &mut Placing,
        executions: &mut ExecutionLog,
    ) {
        let (log, id) = (self.log, &seq.order_id);
        if let Err(e) = executions.start(id) {
            error!(log, "not executing {id}: {e:#}");
            return;
        }
        let none = (String::new(), OrderStatus::REASON_NONE);
        self.out.status(log, id, OrderStatus::EXECUTING, none);
        let (n, laid_out) = (seq.objects.len(), executor.layout_note());
        log.info(&format!("executing {id}: {n} objects, laid out {laid_out}"));
        let mut planner = self.planner(id);
        let (wall_start, offset) = (Instant::now(), executor.sim_offset());
        let mut publish_snapshot = |s: &Snapshot| {
            // A stopping node runs the current motion out at full speed (see `Planner`).
            if self.settings.real_time && !self.stopping.load(Ordering::Relaxed) {
                let due = Duration::from_secs_f64(s.time);
                if let Some(wait) = due.checked_sub(wall_start.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
            self.out
                .snapshot(s, executor::sim_time(offset + s.time), &[]);
        };
        let mut over_dds;
        let placer: &mut dyn PlaceObject = match placing {
            Placing::InProcess(placer) => placer,
            Placing::Service(client) => {
                over_dds = PlacerOverDds {
                    client,
                    node: self.node,
                    timeout: self.settings.place_object_timeout,
                    stopping: self.stopping,
                    service: &self.settings.place_object_service,
                };
                &mut over_dds
            }
        };
        // Each placement goes out as its object settles; at the end, every one whose object
        // moved since (the final settle, a push by a later one) and those not sent yet.
        let mut live = Live {
            snapshot: &mut publish_snapshot,
            placements: &self.out.placements,
            order_id: id,
            max_above_rim: self.settings.config.place.max_above_rim,
            sent: Vec::new(),
            log,
        };
        let mut done = executor.execute(id, &seq.objects, &mut planner, placer, &mut live);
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
        if let Err(e) = executions.finish(id, finished, &done.reason) {
            error!(log, "could not record the end of {id}: {e:#}");
        }
        self.out
            .status(log, id, done.state, (done.reason, done.reason_code));
    }

    /// The planner, asked over DDS before each pick of order `order_id`.
    fn planner<'b>(&'b self, order_id: &'b str) -> Planner<'b> {
        Planner {
            client: self.next_object,
            node: self.node,
            order_id,
            timeout: self.settings.next_object_timeout,
            stopping: self.stopping,
            cancels: self.cancels,
            canceled: false,
        }
    }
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
}

impl NextObject for Planner<'_> {
    fn next_object(
        &mut self,
        placed: &[String],
        table: &[[f64; 2]],
    ) -> Result<NextAnswer, OrderFailure> {
        if self.cancels.asked_for(self.order_id) {
            self.canceled = true;
            return Err(OrderFailure::Canceled(executor::CANCELED.into()));
        }
        let request = order_execution::planner_call::request(self.order_id, placed, table);
        let response = ask(
            self.client,
            self.node,
            &request,
            self.timeout,
            self.stopping,
            "/next_object",
        )
        .map_err(|e| match self.stopping.load(Ordering::Relaxed) {
            true => OrderFailure::Interrupted(e),
            false => OrderFailure::Planner(e),
        })?;
        order_execution::planner_call::answer_of(response)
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
    service: &'a str,
}

impl PlaceObject for PlacerOverDds<'_> {
    fn place_object(&mut self, request: &PlaceRequest) -> Result<PlaceAnswer, PlacerError> {
        let service = self.service.to_string();
        let message = place_service::message_of(request);
        let response = ask(
            self.client,
            self.node,
            &message,
            self.timeout,
            self.stopping,
            self.service,
        )
        .map_err(|reason| match self.stopping.load(Ordering::Relaxed) {
            true => PlacerError::Interrupted(reason),
            false => PlacerError::NoAnswer {
                service: service.clone(),
                waited: self.timeout.as_secs_f64(),
            },
        })?;
        place_service::answer_of(&response)
            .map_err(|reason| PlacerError::Refused { service, reason })
    }
}
