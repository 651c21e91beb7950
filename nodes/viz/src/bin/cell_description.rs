//! The `cell_description` node, like `robot_state_publisher` for the cell: `/robot_description`
//! (latched) once, and `/cell_markers` (latched) whenever the scene changes, from
//! `/packing_sequence`, `/order_status`, `/placements` and `/tf`.

use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::StreamExt;
use packing_msgs::std_msgs;
use packing_msgs::topics;
use std::process::ExitCode;
use viz::scene::{Input, Scene};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("[cell_description] ERROR {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<()> {
    let mut cell = CellNode::start(
        "cell_description",
        &[
            ("urdf", ParamValue::String(String::new())),
            ("catalog", ParamValue::String(String::new())),
        ],
    )?;
    let urdf = match cell.param_str("urdf").as_str() {
        "" => viz::description::robot_description().map_err(anyhow::Error::msg)?,
        path => std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read the URDF {path}: {e}"))?,
    };
    let catalog = match cell.param_str("catalog").as_str() {
        "" => catalog::Catalog::builtin(),
        path => catalog::Catalog::load(path.as_ref())?,
    };
    let mut scene = Scene::new(catalog);

    let description = cell.advertise(topics::ROBOT_DESCRIPTION)?;
    let markers = cell.advertise(topics::CELL_MARKERS)?;
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let statuses = cell.subscribe(topics::ORDER_STATUS)?;
    let placements = cell.subscribe(topics::PLACEMENTS)?;
    let tf = cell.subscribe(topics::TF)?;
    let log = &cell.logger;

    let length = urdf.len();
    description
        .publish(std_msgs::String { data: urdf })
        .map_err(|e| anyhow::anyhow!("cannot publish /robot_description: {e:?}"))?;
    markers
        .publish(scene.markers())
        .map_err(|e| anyhow::anyhow!("cannot publish the markers: {e:?}"))?;
    info!(
        log,
        "ready: robot description ({length} bytes) and scene markers published"
    );

    let inputs = futures::stream::select_all([
        sequences
            .async_stream()
            .map(|s| s.map(|(m, _)| Input::Sequence(m)))
            .boxed_local(),
        statuses
            .async_stream()
            .map(|s| s.map(|(m, _)| Input::Status(m)))
            .boxed_local(),
        placements
            .async_stream()
            .map(|s| s.map(|(m, _)| Input::Placement(m)))
            .boxed_local(),
        tf.async_stream()
            .map(|s| s.map(|(m, _)| Input::Tf(m)))
            .boxed_local(),
    ]);
    let work = inputs.for_each(|input| {
        match input {
            Ok(input) => {
                if let Some(array) = scene.handle(input) {
                    if let Err(e) = markers.publish(array) {
                        error!(log, "could not publish the markers: {e:?}");
                    }
                }
            }
            Err(e) => warn!(log, "dropped a malformed sample: {e:?}"),
        }
        futures::future::ready(())
    });
    run_until_shutdown(work)?;
    log.info("shutting down");
    Ok(())
}
