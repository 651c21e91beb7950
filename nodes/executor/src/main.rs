//! The executor node: packs each order that arrives on `/packing_sequence` through the arm's
//! ros2_control controllers (see the crate's README for the contract). The executive is the
//! `arm_executive` library; this file moves messages between it and DDS.

mod over_dds;
mod params;

use arm_executive::order::{OrderObjects, Packing, Placer, Planner};
use arm_executive::seen::BoxSeen;
use arm_executive::{report, Controllers, PickPlace};
use arm_kinematics::kinematics::{BUILTIN_ARM_URDF, BUILTIN_CELL_URDF};
use arm_kinematics::{cell_frame, Kinematics, Speeds};
use cell_runtime::call::call_until_answered;
use cell_runtime::params::defaults;
use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::StreamExt;
use over_dds::OverDds;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{OrderStatus, PackingSequence, PlacementResult};
use packing_msgs::srv::{
    NextObjectRequest, NextObjectResponse, PlaceObjectRequest, PlaceObjectResponse,
};
use packing_msgs::topics;
use ros2_client::{Client, Node, Publisher};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

fn main() -> ExitCode {
    cell_runtime::exit_code("executor", run())
}

fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    cell_runtime::params::validate("executor", &params::declared(), name, value)
}

/// The robot description: `arm.urdf` and `cell.urdf` from `urdf_dir`, or the cell's own.
fn urdfs(cell: &CellNode) -> anyhow::Result<(String, String)> {
    match cell.param_str("urdf_dir") {
        d if d.is_empty() => Ok((BUILTIN_ARM_URDF.into(), BUILTIN_CELL_URDF.into())),
        d => {
            let read = |f: &str| std::fs::read_to_string(std::path::Path::new(&d).join(f));
            Ok((read("arm.urdf")?, read("cell.urdf")?))
        }
    }
}

fn run() -> anyhow::Result<()> {
    let stopping = cell_runtime::shutdown::shutdown_flag()?;
    let mut cell = CellNode::start_validated("executor", &defaults(&params::declared()), validate)?;
    let catalog = match cell.param_str("catalog").as_str() {
        "" => catalog::Catalog::builtin(),
        path => catalog::Catalog::load(path.as_ref())?,
    };
    let (arm_urdf, cell_urdf) = urdfs(&cell)?;
    let kinematics = Kinematics::from_urdf(&arm_urdf, &cell_urdf)?;
    let the_box = BoxSeen {
        floor: cell_frame(&cell_urdf, "box")?,
        inner: catalog.box_spec.inner,
    };
    let settings = Settings::of(&cell);
    let mapping = cell_runtime::service_mapping(&cell.param_str("service_mapping"))?;
    let enhanced = ros2_client::ServiceMapping::Enhanced;
    let io = Io {
        arm: cell.action_client(topics::FOLLOW_JOINT_TRAJECTORY, enhanced)?,
        gripper: cell.action_client(topics::GRIPPER_COMMAND, enhanced)?,
        joint_states: cell.subscribe(topics::JOINT_STATES)?,
        tf: cell.subscribe(topics::TF)?,
        next_object: cell.client_of(topics::NEXT_OBJECT, mapping)?,
        place_object: cell.client::<packing_msgs::srv::PlaceObject>(
            &cell.param_str("place_object_service"),
            mapping,
        )?,
        statuses: cell.advertise(topics::ORDER_STATUS)?,
        placements: cell.advertise(topics::PLACEMENTS)?,
    };
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let run = Run {
        io: &io,
        node: &cell.node,
        log: &cell.logger,
        settings: &settings,
        kinematics: &kinematics,
        catalog: &catalog,
        the_box,
        stopping: &stopping,
    };
    cell.logger.info(&format!(
        "ready: {} arm joints, the box at {:?}",
        kinematics.joints().len(),
        the_box.floor.translation.vector.as_slice()
    ));
    let work = sequences.async_stream().for_each(|sample| {
        match sample {
            Ok((seq, _)) => run.execute(&seq),
            Err(e) => warn!(
                run.log,
                "dropped a malformed /packing_sequence sample: {e:?}"
            ),
        }
        futures::future::ready(())
    });
    run_until_shutdown(work)?;
    std::thread::sleep(Duration::from_millis(200));
    cell.logger.info("shutting down");
    Ok(())
}

/// The node's endpoints.
struct Io {
    arm: over_dds::ArmClient,
    gripper: over_dds::GripClient,
    joint_states: ros2_client::Subscription<packing_msgs::sensor_msgs::JointState>,
    tf: ros2_client::Subscription<packing_msgs::tf2_msgs::TFMessage>,
    next_object: Client<NextObjectRequest, NextObjectResponse>,
    place_object: Client<PlaceObjectRequest, PlaceObjectResponse>,
    statuses: Publisher<OrderStatus>,
    placements: Publisher<PlacementResult>,
}

/// What the parameters say, read once at start.
struct Settings {
    max_above_rim: f64,
    rate_hz: f64,
    controller_timeout: Duration,
    next_object_timeout: Duration,
    place_object_timeout: Duration,
}

impl Settings {
    fn of(cell: &CellNode) -> Settings {
        let number = |name: &str| cell.param_f64(name).unwrap_or(1.0);
        let seconds = |name: &str| Duration::from_secs_f64(number(name));
        Settings {
            max_above_rim: number("max_above_rim"),
            rate_hz: number("trajectory_hz"),
            controller_timeout: seconds("controller_timeout"),
            next_object_timeout: seconds("next_object_timeout"),
            place_object_timeout: seconds("place_object_timeout"),
        }
    }
}

/// What executing an order needs.
struct Run<'a> {
    io: &'a Io,
    node: &'a Node,
    log: &'a cell_runtime::logger::Logger,
    settings: &'a Settings,
    kinematics: &'a Kinematics,
    catalog: &'a catalog::Catalog,
    the_box: BoxSeen,
    stopping: &'a AtomicBool,
}

impl Run<'_> {
    /// Packs `seq`: EXECUTING, then its placements and the final status.
    fn execute(&self, seq: &PackingSequence) {
        let id = &seq.order_id;
        self.status(
            id,
            OrderStatus::EXECUTING,
            String::new(),
            OrderStatus::REASON_NONE,
        );
        let order = match OrderObjects::of(&seq.objects, self.catalog) {
            Ok(o) => o,
            Err(e) => {
                return self.status(
                    id,
                    OrderStatus::FAILED,
                    e,
                    OrderStatus::REASON_INVALID_ORDER,
                )
            }
        };
        info!(self.log, "executing {id}: {} objects", order.names.len());
        let mut arm = OverDds {
            arm: &self.io.arm,
            gripper: &self.io.gripper,
            joint_states: &self.io.joint_states,
            tf: &self.io.tf,
            joint_names: self.kinematics.joint_names(),
            timeout: self.settings.controller_timeout,
            stopping: self.stopping,
            seen: Default::default(),
        };
        if let Err(e) = self.wait_for_objects(&mut arm, &order) {
            return self.status(id, OrderStatus::FAILED, e, OrderStatus::REASON_ARM_FAILED);
        }
        let executive = PickPlace {
            kinematics: self.kinematics,
            speeds: Speeds::default(),
            rate_hz: self.settings.rate_hz,
        };
        let mut planner = OverDdsPlanner { run: self };
        let mut placer = OverDdsPlacer { run: self };
        let mut packing = Packing {
            order_id: id,
            executive: &executive,
            planner: &mut planner,
            placer: &mut placer,
            catalog: self.catalog,
            the_box: self.the_box,
            max_above_rim: self.settings.max_above_rim,
        };
        let mut placed = Vec::new();
        let end = packing.pack(&mut arm, &order, &mut placed);
        let seen = arm.see();
        let in_box = packing.in_box(&seen, &order);
        for p in report::placements(id, &order, &placed, &seen, &in_box) {
            if let Err(e) = self.io.placements.publish(p) {
                error!(self.log, "could not publish a placement of {id}: {e:?}");
            }
        }
        let (state, reason, code) = report::final_status(&end, &in_box, &order);
        let packed = in_box.iter().filter(|&&b| b).count();
        info!(
            self.log,
            "{} {id}: {packed} of {} in the box {reason}",
            OrderStatus::state_name(state),
            in_box.len()
        );
        self.status(id, state, reason, code);
    }

    /// Waits until every object of `order` is on `/tf` (10 s at most).
    fn wait_for_objects(&self, arm: &mut OverDds, order: &OrderObjects) -> Result<(), String> {
        for _ in 0..200 {
            let seen = arm.see();
            if order.frames.iter().all(|f| seen.frame(f).is_some())
                && seen.joint_values(&arm.joint_names).is_some()
            {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Err("the order's objects and the arm's joints were not all seen on /tf and /joint_states within 10 s".into())
    }

    fn status(&self, order_id: &str, state: u8, reason: String, reason_code: u8) {
        let msg = OrderStatus {
            stamp: Time::now(),
            order_id: order_id.to_string(),
            state,
            reason,
            reason_code,
        };
        if let Err(e) = self.io.statuses.publish(msg) {
            error!(
                self.log,
                "could not publish the status of {order_id}: {e:?}"
            );
        }
    }

    /// Calls `client` until answered (its answers depend on the request alone).
    fn ask<Req, Resp>(
        &self,
        client: &Client<Req, Resp>,
        request: &Req,
        timeout: Duration,
        name: &str,
    ) -> Result<Resp, String>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        call_until_answered(client, self.node, request, timeout, Duration::from_secs(1))
            .map_err(|e| format!("{name}: {e}"))
    }
}

/// The planner over DDS: `/next_object`.
struct OverDdsPlanner<'a> {
    run: &'a Run<'a>,
}

impl Planner for OverDdsPlanner<'_> {
    fn next_object(&mut self, request: &NextObjectRequest) -> Result<NextObjectResponse, String> {
        let timeout = self.run.settings.next_object_timeout;
        self.run
            .ask(&self.run.io.next_object, request, timeout, "/next_object")
    }
}

/// The placer over DDS: `/place_object`.
struct OverDdsPlacer<'a> {
    run: &'a Run<'a>,
}

impl Placer for OverDdsPlacer<'_> {
    fn place_object(
        &mut self,
        request: &PlaceObjectRequest,
    ) -> Result<PlaceObjectResponse, String> {
        let timeout = self.run.settings.place_object_timeout;
        self.run
            .ask(&self.run.io.place_object, request, timeout, "/place_object")
    }
}
