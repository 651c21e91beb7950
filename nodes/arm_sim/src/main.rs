//! The arm simulation node: executes every order that arrives on `/packing_sequence` in the
//! simulated cell (see the crate's README for the contract).
//!
//! In: `/packing_sequence` (`packing_msgs/PackingSequence`); asks `/next_object` before each pick.
//! Out: `/order_status` (EXECUTING, then DONE or FAILED with the reason), `/placements` (one
//! `packing_msgs/PlacementResult` per object when the order ends), `/joint_states`, `/tf` and
//! `/clock` at `joint_state_hz` of simulated time. The physics is the `arm_sim` library; this file
//! only turns its results into messages.

use arm_sim::cell::tf_frame_id;
use arm_sim::episode::{run_order, EpisodeConfig, EpisodeOutcome, OrderOutcome, Snapshot};
use arm_sim::scene::SceneTable;
use arm_sim::FramePose;
use cell_runtime::call::{call_until_answered, CallError};
use cell_runtime::{run_until_shutdown, CellNode, ParamValue};
use futures::StreamExt;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{OrderStatus, PackingSequence, PlacementResult};
use packing_msgs::srv::NextObjectRequest;
use packing_msgs::topics::{self, Qos};
use packing_msgs::{geometry_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs};
use std::process::ExitCode;
use std::time::{Duration, Instant};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("[arm_sim] ERROR {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<()> {
    let mut cell = CellNode::start(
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
        ],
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
    config.cell.mesh_dir = match cell.param_str("mesh_dir") {
        d if d.is_empty() => None,
        d => Some(d.into()),
    };
    let real_time = match cell.param_str("pacing").as_str() {
        "realtime" | "real_time" => true,
        "fast" | "" => false,
        other => anyhow::bail!("pacing `{other}` is not one of: fast, realtime"),
    };
    let auto_execute = cell.param_bool("auto_execute").unwrap_or(true);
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

    // Read volatile: the executor acts on the sequences published while it runs.
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE.with_qos(Qos::Reliable(100)))?;
    let next_object = cell.client_of(topics::NEXT_OBJECT, mapping)?;
    let statuses = cell.advertise(topics::ORDER_STATUS)?;
    let placements = cell.advertise(topics::PLACEMENTS)?;
    let joint_states = cell.advertise(topics::JOINT_STATES)?;
    let tf = cell.advertise(topics::TF)?;
    let clock = cell.advertise(topics::CLOCK)?;
    let log = &cell.logger;
    let node = &cell.node;
    log.info(&format!(
        "ready: {} Hz physics, {} pacing, shapes from {}",
        (1.0 / config.cell.dt).round(),
        if real_time {
            "real-time"
        } else {
            "as-fast-as-possible"
        },
        config
            .cell
            .mesh_dir
            .as_ref()
            .map_or("the catalog's primitives".to_string(), |d| d
                .display()
                .to_string())
    ));

    // Simulated time runs on across orders, so /clock never goes back.
    let mut sim_offset = 0.0;
    let work = sequences.async_stream().for_each(|sample| {
        let seq = match sample {
            Ok((seq, _)) => seq,
            Err(e) => {
                log.warn(&format!("dropped a malformed /packing_sequence sample: {e:?}"));
                return futures::future::ready(());
            }
        };
        if !auto_execute {
            log.info(&format!("not executing {} (auto_execute is off)", seq.order_id));
            return futures::future::ready(());
        }
        let status = |state: u8, reason: String| {
            let msg = OrderStatus { stamp: Time::now(), order_id: seq.order_id.clone(), state, reason };
            if let Err(e) = statuses.publish(msg) {
                log.error(&format!("could not publish the status of {}: {e:?}", seq.order_id));
            }
        };
        status(OrderStatus::EXECUTING, String::new());
        let mut config = config.clone();
        if let Some(table) = &scene {
            match table.layout_for(&seq.objects, &catalog) {
                Ok(layout) => config.cell.layout = layout,
                Err(e) => {
                    log.warn(&format!("failed {}: {e}", seq.order_id));
                    status(OrderStatus::FAILED, e.to_string());
                    return futures::future::ready(());
                }
            }
        }
        log.info(&format!(
            "executing {}: {} objects, laid out {}",
            seq.order_id,
            seq.objects.len(),
            scene.as_ref().map_or("automatically".to_string(), |t| format!("as on the table of {}", t.key))
        ));

        let ask = |placed: &[String]| -> Result<Option<String>, String> {
            let request = NextObjectRequest { order_id: seq.order_id.clone(), placed: placed.to_vec() };
            // The answer is idempotent: a request lost to a planner that just (re)started is sent
            // again every second until `timeout`.
            match call_until_answered(&next_object, node, &request, timeout, Duration::from_secs(1)) {
                Err(CallError::Timeout(_)) => {
                    Err(format!("no answer from /next_object within {} s", timeout.as_secs_f64()))
                }
                Err(e) => Err(format!("/next_object {e}")),
                Ok(a) if !a.ok => Err(a.error),
                Ok(a) if a.done || a.object.is_empty() => Ok(None),
                Ok(a) => Ok(Some(a.object)),
            }
        };
        let wall_start = Instant::now();
        let offset = sim_offset;
        let mut publish_snapshot = |s: &Snapshot| {
            if real_time {
                let due = Duration::from_secs_f64(s.time);
                if let Some(wait) = due.checked_sub(wall_start.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
            let stamp = sim_time(offset + s.time);
            let _ = clock.publish(rosgraph_msgs::Clock { clock: stamp.clone() });
            let _ = joint_states.publish(sensor_msgs::JointState {
                header: std_msgs::Header { stamp: stamp.clone(), frame_id: String::new() },
                name: s.joint_names.to_vec(),
                position: s.joint_positions.to_vec(),
                velocity: Vec::new(),
                effort: Vec::new(),
            });
            let transforms = s
                .frames
                .iter()
                .map(|(id, pose)| geometry_msgs::TransformStamped {
                    header: std_msgs::Header { stamp: stamp.clone(), frame_id: "world".into() },
                    child_frame_id: tf_frame_id(id),
                    transform: transform(pose),
                })
                .collect();
            let _ = tf.publish(tf2_msgs::TFMessage { transforms });
        };
        let out = run_order(&config, &catalog, &seq.order_id, &seq.objects, ask, &mut publish_snapshot);
        sim_offset += out.sim_time;
        for msg in placement_results(&out) {
            if let Err(e) = placements.publish(msg) {
                log.error(&format!("could not publish a placement of {}: {e:?}", seq.order_id));
            }
        }
        let in_box = out.objects.iter().filter(|o| o.in_box).count();
        match &out.outcome {
            OrderOutcome::Done => {
                log.info(&format!(
                    "done {}: {in_box} of {} objects in the box, {} fragile overloads, {:.1} s simulated in {:.2} s",
                    seq.order_id,
                    out.objects.len(),
                    out.violations().len(),
                    out.sim_time,
                    wall_start.elapsed().as_secs_f64()
                ));
                status(OrderStatus::DONE, String::new());
            }
            OrderOutcome::Failed(reason) => {
                log.warn(&format!("failed {}: {reason}", seq.order_id));
                status(OrderStatus::FAILED, reason.clone());
            }
        }
        futures::future::ready(())
    });
    run_until_shutdown(work)?;
    log.info("shutting down");
    Ok(())
}

fn sim_time(seconds: f64) -> Time {
    Time::from_nanos((seconds * 1e9).round() as i64)
}

fn pose(p: &FramePose) -> geometry_msgs::Pose {
    let [x, y, z] = p.position;
    let [qx, qy, qz, qw] = p.orientation;
    geometry_msgs::Pose {
        position: geometry_msgs::Point { x, y, z },
        orientation: geometry_msgs::Quaternion {
            x: qx,
            y: qy,
            z: qz,
            w: qw,
        },
    }
}

fn transform(p: &FramePose) -> geometry_msgs::Transform {
    let geometry_msgs::Pose {
        position,
        orientation,
    } = pose(p);
    geometry_msgs::Transform {
        translation: geometry_msgs::Vector3 {
            x: position.x,
            y: position.y,
            z: position.z,
        },
        rotation: orientation,
    }
}

/// One message per object: packed ones in packing order, then those left on the table.
fn placement_results(out: &EpisodeOutcome) -> Vec<PlacementResult> {
    let failed = matches!(out.outcome, OrderOutcome::Failed(_));
    out.objects
        .iter()
        .enumerate()
        .map(|(index, o)| PlacementResult {
            stamp: Time::now(),
            order_id: out.order_id.clone(),
            object: o.name.clone(),
            index: index as u32,
            pose: pose(&o.pose),
            in_box: o.in_box,
            fragile_below: o.fragile_below.iter().map(|f| f.object.clone()).collect(),
            peak_load: o.fragile_below.iter().map(|f| f.peak_load).collect(),
            load_limit: o.fragile_below.iter().map(|f| f.limit).collect(),
            note: match (o.placed, o.in_box) {
                (true, true) => format!("frame {}", tf_frame_id(&o.object)),
                (true, false) => format!(
                    "frame {}: placed, but ended outside the box",
                    tf_frame_id(&o.object)
                ),
                (false, _) if failed => format!(
                    "frame {}: not packed, the order failed before it",
                    tf_frame_id(&o.object)
                ),
                (false, _) => format!("frame {}: not packed", tf_frame_id(&o.object)),
            },
        })
        .collect()
}
