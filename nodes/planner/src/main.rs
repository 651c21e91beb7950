//! The sequence planner node: `/orders/accepted` in; `/packing_sequence` and `/order_status`
//! (PLANNED) out; serves `/next_object`.

use cell_runtime::logger::Logger;
use cell_runtime::params::check;
use cell_runtime::{
    error, info, run_until_shutdown_polling, service_mapping, warn, CellNode, ParamValue,
};
use futures::StreamExt;
use packing_msgs::msg::{Order, OrderStatus, PackingSequence};
use packing_msgs::srv::{NextObjectRequest, NextObjectResponse};
use packing_msgs::topics;
use planning::{store::OrderStore, Planned, Planner};
use sequence::Method;
use std::cell::RefCell;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

fn main() -> ExitCode {
    cell_runtime::exit_code("planner", run())
}

fn default_state_dir() -> String {
    let home = std::env::var("HOME").unwrap_or_else(|_| ".".into());
    format!("{home}/.ros/packing_cell/planner")
}

/// Checks parameter values, at start and when set through the parameter services.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    match (name, value) {
        ("method", ParamValue::String(m)) if m.parse::<Method>().is_ok() => Ok(()),
        ("method", _) => Err(format!("must be one of: {}", Method::names())),
        ("beam_width" | "chunk_length", ParamValue::Integer(n)) if (1..=64).contains(n) => Ok(()),
        ("beam_width" | "chunk_length", _) => Err("must be an integer from 1 to 64".into()),
        ("busy_poll_us", ParamValue::Integer(n)) if (0..=100_000).contains(n) => Ok(()),
        ("busy_poll_us", _) => Err("must be an integer from 0 to 100000 (microseconds)".into()),
        ("service_mapping", ParamValue::String(m)) if m == "enhanced" || m == "cyclone" => Ok(()),
        ("service_mapping", _) => Err("must be enhanced or cyclone".into()),
        ("order_memory_s", value) => check::number(value, 0.0..=3.0e8).map(drop),
        ("box_x" | "box_y", value) => check::number(value, -100.0..=100.0).map(drop),
        ("careful", value) => check::boolean(value).map(drop),
        ("model" | "state_dir" | "catalog", ParamValue::String(_)) => Ok(()),
        (_, _) => Err("must be a string".into()),
    }
}

/// Method, carefulness, beam width and chunk length are read for every order, so setting them at run time
/// (`ros2 param set /planner method choice`) changes how the next order is planned.
fn configure(cell: &CellNode, planner: &mut Planner) -> anyhow::Result<()> {
    let method: Method = cell.param_str("method").parse()?;
    let width = cell.param_i64("beam_width").unwrap_or(5) as usize;
    let chunk = cell.param_i64("chunk_length").unwrap_or(3) as usize;
    let careful = cell.param_bool("careful").unwrap_or(true);
    planner.configure(method, width, chunk, careful);
    Ok(())
}

fn plan(cell: &CellNode, planner: &RefCell<Planner>, order: &Order) -> anyhow::Result<Planned> {
    let mut planner = planner.borrow_mut();
    configure(cell, &mut planner)?;
    planner.plan_order(order)
}

/// The planner's parameters and their defaults.
fn parameters() -> Vec<(&'static str, ParamValue)> {
    let text = |s: &str| ParamValue::String(s.into());
    vec![
        ("model", text("")),
        ("method", text("choice_medoid")),
        ("careful", ParamValue::Boolean(true)),
        ("beam_width", ParamValue::Integer(5)),
        ("chunk_length", ParamValue::Integer(3)),
        ("state_dir", text(&default_state_dir())),
        ("service_mapping", text("enhanced")),
        ("busy_poll_us", ParamValue::Integer(1000)),
        ("catalog", text("")),
        // The box's centre in the world frame, for layouts given in `world` (cell.urdf's).
        ("box_x", ParamValue::Double(planning::CELL_BOX_XY[0])),
        ("box_y", ParamValue::Double(planning::CELL_BOX_XY[1])),
        // A week; 0 keeps orders for ever.
        ("order_memory_s", ParamValue::Double(604_800.0)),
    ]
}

/// The planner the parameters describe, with the orders its state directory kept (skipped
/// lines are warned about), and that directory.
fn restore_planner(cell: &CellNode) -> anyhow::Result<(Planner, PathBuf)> {
    let model = match cell.param_str("model").as_str() {
        "" => sequence::Model::builtin(),
        path => sequence::Model::load(path.as_ref())?,
    };
    let state_dir = PathBuf::from(cell.param_str("state_dir"));
    let keep = match cell.param_f64("order_memory_s") {
        Some(s) if s > 0.0 => Some(Duration::from_secs_f64(s)),
        _ => None,
    };
    let (store, skipped) = OrderStore::open_keeping(&state_dir, keep)?;
    for line in &skipped {
        warn!(cell.logger, "state: skipped {line}");
    }
    let method: Method = cell.param_str("method").parse()?;
    // The catalog the intake and the arm load, so a product added there is planned here.
    let catalog = match cell.param_str("catalog").as_str() {
        "" => catalog::Catalog::builtin(),
        path => catalog::Catalog::load(path.as_ref())?,
    };
    let box_xy = [
        cell.param_f64("box_x").unwrap_or(planning::CELL_BOX_XY[0]),
        cell.param_f64("box_y").unwrap_or(planning::CELL_BOX_XY[1]),
    ];
    let planner = Planner::new(model, method, store)
        .with_catalog(catalog)
        .with_box_at(box_xy);
    Ok((planner, state_dir))
}

/// The PLANNED status of an order, stamped as its sequence is.
fn planned_status(order: &Order, sequence: &PackingSequence) -> OrderStatus {
    OrderStatus {
        stamp: sequence.stamp.clone(),
        order_id: order.order_id.clone(),
        state: OrderStatus::PLANNED,
        reason: String::new(),
        reason_code: OrderStatus::REASON_NONE,
    }
}

/// The FAILED status of an order that cannot be planned, with why.
fn failed_status(order: &Order, error: &anyhow::Error) -> OrderStatus {
    OrderStatus {
        stamp: packing_msgs::builtin_interfaces::Time::now(),
        order_id: order.order_id.clone(),
        state: OrderStatus::FAILED,
        reason: format!("planner: {error:#}"),
        reason_code: OrderStatus::REASON_PLANNER_FAILED,
    }
}

/// Logs the `what` (status, sequence) of `order` if it could not be published.
fn log_unsent<E: std::fmt::Debug>(log: &Logger, sent: Result<(), E>, what: &str, order: &Order) {
    if let Err(e) = sent {
        error!(
            log,
            "could not publish the {what} of {:?}: {e:?}", order.order_id
        );
    }
}

/// The answer to a `/next_object` request; a refusal is logged.
fn next_object(
    planner: &RefCell<Planner>,
    log: &Logger,
    request: &NextObjectRequest,
) -> NextObjectResponse {
    let response = planner.borrow().next_object(request);
    if !response.ok {
        warn!(
            log,
            "next_object {:?}: {}", request.order_id, response.error
        );
    }
    response
}

fn run() -> anyhow::Result<()> {
    let mut cell = CellNode::start_validated("planner", &parameters(), validate)?;
    let (planner, state_dir) = restore_planner(&cell)?;
    let planner = RefCell::new(planner);
    configure(&cell, &mut planner.borrow_mut())?;

    let accepted = cell.subscribe(topics::ORDERS_ACCEPTED)?;
    let sequences = cell.advertise(topics::PACKING_SEQUENCE)?;
    let statuses = cell.advertise(topics::ORDER_STATUS)?;
    let server = cell.serve(
        topics::NEXT_OBJECT,
        service_mapping(&cell.param_str("service_mapping"))?,
    )?;
    let log = &cell.logger;
    info!(
        log,
        "ready: method {}, {} orders restored from {}",
        planner.borrow().method(),
        planner.borrow().order_count(),
        state_dir.display()
    );

    let plan_orders = accepted.async_stream().for_each(|sample| {
        match sample {
            Ok((order, _)) => match plan(&cell, &planner, &order) {
                // PLANNED goes out before the sequence: the executor starts on the sequence.
                Ok(Planned::New(sequence)) => {
                    info!(
                        log,
                        "planned {:?}: {}",
                        order.order_id,
                        sequence.objects.join(", ")
                    );
                    let status = planned_status(&order, &sequence);
                    log_unsent(log, statuses.publish(status), "status", &order);
                    log_unsent(log, sequences.publish(sequence), "sequence", &order);
                }
                Ok(Planned::Known) => {}
                Err(e) => {
                    error!(log, "cannot plan {:?}: {e:#}", order.order_id);
                    let _ = statuses.publish(failed_status(&order, &e));
                }
            },
            Err(e) => warn!(log, "dropped a malformed /orders/accepted sample: {e:?}"),
        }
        futures::future::ready(())
    });
    let answer_requests = server.receive_request_stream().for_each(|request| async {
        match request {
            Ok((id, request)) => {
                let response = next_object(&planner, log, &request);
                if let Err(e) = server.async_send_response(id, response).await {
                    error!(log, "could not answer next_object: {e:?}");
                }
            }
            Err(e) => warn!(log, "dropped a malformed /next_object request: {e:?}"),
        }
    });
    // Awake for a moment after each request: the executor's next call usually follows soon.
    let busy_poll = || Duration::from_micros(cell.param_i64("busy_poll_us").unwrap_or(0) as u64);
    run_until_shutdown_polling(
        futures::future::join(plan_orders, answer_requests),
        busy_poll,
    )?;
    log.info("shutting down");
    Ok(())
}
