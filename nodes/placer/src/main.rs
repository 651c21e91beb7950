//! The placer node: serves `/place_object` (where and how to put an object in the box) with a
//! pool of placement workers ([`place_service::Workers`]); see the crate's README for the
//! contract. Stateless: each answer depends on its request alone.

use cell_runtime::params::defaults;
use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::StreamExt;
use packing_msgs::srv::PlaceObjectResponse;
use packing_msgs::topics;
use params::DEADLINE_S;
use place_service::{Latencies, PoolConfig, Workers};
use placement::service::Placer;
use placement::{PlaceParams, MAX_ABOVE_RIM};
use std::cell::RefCell;
use std::process::ExitCode;
use std::time::Duration;

/// An answer that took longer than this is logged.
const SLOW: Duration = Duration::from_secs(1);

mod params;

fn main() -> ExitCode {
    cell_runtime::exit_code("placer", run())
}

/// Checks parameter values, at start and when set through the parameter services.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    cell_runtime::params::validate("placer", &params::declared(), name, value)
}

fn text_param(cell: &CellNode, name: &str) -> Option<std::path::PathBuf> {
    Some(cell.param_str(name))
        .filter(|d| !d.is_empty())
        .map(Into::into)
}

/// The placer the parameters describe (read at start).
fn placer_of(cell: &CellNode) -> anyhow::Result<Placer> {
    let catalog = match cell.param_str("catalog").as_str() {
        "" => catalog::Catalog::builtin(),
        path => catalog::Catalog::load(path.as_ref())?,
    };
    let config = cell_world::cell::CellConfig {
        mesh_dir: text_param(cell, "mesh_dir"),
        urdf_dir: text_param(cell, "urdf_dir"),
        ..Default::default()
    };
    let defaults = PlaceParams::default();
    let verify_budget = cell
        .param_i64("drop_tests")
        .map_or(defaults.verify_budget, |n| n.max(0) as usize);
    let params = PlaceParams {
        max_above_rim: cell.param_f64("max_above_rim").unwrap_or(MAX_ABOVE_RIM),
        verify: verify_budget > 0,
        verify_budget,
        ..defaults
    };
    Ok(Placer::new(catalog, config, params)?)
}

/// The pool's size and deadline the parameters say (`workers` 0: one per core).
fn pool_of(cell: &CellNode) -> PoolConfig {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    PoolConfig {
        workers: match cell.param_i64("workers").unwrap_or(0) {
            n if n > 0 => n as usize,
            _ => cores,
        },
        deadline: Duration::from_secs_f64(cell.param_f64("deadline").unwrap_or(DEADLINE_S)),
    }
}

fn run() -> anyhow::Result<()> {
    let declared = params::declared();
    let mut cell = CellNode::start_validated("placer", &defaults(&declared), validate)?;
    // Built here first, so a bad catalog or URDF stops the node at start with the reason.
    let placer = placer_of(&cell)?;
    let server = cell.serve(
        topics::PLACE_OBJECT,
        cell_runtime::service_mapping(&cell.param_str("service_mapping"))?,
    )?;
    let log = &cell.logger;
    let pool = pool_of(&cell);
    info!(
        log,
        "ready: shapes {}, tops up to {:.2} m above the rim, {} drop tests a placement, {} workers and one for quick requests, {} s to answer",
        placer.shapes(),
        placer.params().max_above_rim,
        placer.params().verify_budget,
        pool.workers,
        pool.deadline.as_secs_f64()
    );
    let (catalog, config, params) = (
        placer.catalog().clone(),
        placer.config().clone(),
        placer.params().clone(),
    );
    let (workers, answers) = Workers::start(pool, move || {
        Placer::new(catalog.clone(), config.clone(), params.clone()).map_err(|e| e.to_string())
    });
    let latencies = RefCell::new(Latencies::default());
    let (workers, server, latencies) = (&workers, &server, &latencies);
    let take_requests = server
        .receive_request_stream()
        .for_each(|request| async move {
            match request {
                Ok((id, request)) => workers.take(id, request),
                Err(e) => warn!(log, "dropped a malformed /place_object request: {e:?}"),
            }
        });
    let send_answers = answers.for_each(|answer| async move {
        let response = answer.response;
        let late = response.result == PlaceObjectResponse::DEADLINE;
        latencies
            .borrow_mut()
            .record(answer.took, response.ok && late);
        if !response.ok {
            warn!(log, "place_object refused: {}", response.error);
        } else if late || answer.took > SLOW {
            let (took, computing) = (answer.took.as_secs_f64(), answer.computing.as_secs_f64());
            warn!(
                log,
                "place_object took {took:.1} s ({computing:.1} s computing): {}", response.reason
            );
        }
        if let Err(e) = server.async_send_response(answer.caller, response).await {
            error!(log, "could not answer place_object: {e:?}");
        }
    });
    run_until_shutdown(futures::future::join(take_requests, send_answers))?;
    workers.stop();
    info!(log, "shutting down; {}", latencies.borrow().summary());
    Ok(())
}
