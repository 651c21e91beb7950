//! The `cell_description` node, like `robot_state_publisher` for the cell: `/robot_description`
//! (latched) once, and `/cell_markers` (latched) whenever the scene changes, from
//! `/packing_sequence`, `/order_status`, `/placements` and `/tf`. Both are sent again when a new
//! subscriber matches, so a volatile reader that joins late (the recorder) gets them too.

use cell_runtime::params::check;
use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::StreamExt;
use packing_msgs::std_msgs;
use packing_msgs::topics;
use std::process::ExitCode;
use std::time::Duration;
use viz::scene::{Input, Scene};

/// How often to look for new subscribers of the description and the markers.
const MATCH_POLL: Duration = Duration::from_millis(250);

/// What the node's loop reacts to.
enum Event {
    Scene(Box<Input>),
    Poll,
}

fn main() -> ExitCode {
    cell_runtime::exit_code("cell_description", run())
}

/// Every parameter is a path ("" = built in); anything else is refused with the reason.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    match name {
        "urdf" | "catalog" | "mesh_dir" => check::text(value).map(drop),
        _ => Err("is not a parameter of cell_description".into()),
    }
}

fn run() -> anyhow::Result<()> {
    let mut cell = CellNode::start_validated(
        "cell_description",
        &[
            ("urdf", ParamValue::String(String::new())),
            ("catalog", ParamValue::String(String::new())),
            ("mesh_dir", ParamValue::String(String::new())),
        ],
        validate,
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
    let mesh_dir = cell.param_str("mesh_dir");
    if !mesh_dir.is_empty() {
        let (with_meshes, count) = scene.with_meshes(mesh_dir.as_ref());
        scene = with_meshes;
        info!(
            cell.logger,
            "{count} objects drawn as hulls of the meshes in {mesh_dir}"
        );
    }

    let description = cell.advertise(topics::ROBOT_DESCRIPTION)?;
    let markers = cell.advertise(topics::CELL_MARKERS)?;
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let statuses = cell.subscribe(topics::ORDER_STATUS)?;
    let placements = cell.subscribe(topics::PLACEMENTS)?;
    let tf = cell.subscribe(topics::TF)?;
    let log = &cell.logger;

    let length = urdf.len();
    let urdf = std_msgs::String { data: urdf };
    description
        .publish(urdf.clone())
        .map_err(|e| anyhow::anyhow!("cannot publish /robot_description: {e:?}"))?;
    markers
        .publish(scene.markers())
        .map_err(|e| anyhow::anyhow!("cannot publish the markers: {e:?}"))?;
    info!(
        log,
        "ready: robot description ({length} bytes) and scene markers published"
    );

    let scene_inputs = futures::stream::select_all([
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
    ])
    .map(|input| input.map(|i| Event::Scene(Box::new(i))));
    let polls = smol::Timer::interval(MATCH_POLL).map(|_| Ok(Event::Poll));
    let events = futures::stream::select(scene_inputs, polls);
    let mut matched = (0, 0);
    let work = events.for_each(|event| {
        match event {
            Ok(Event::Scene(input)) => {
                if let Some(array) = scene.handle(*input) {
                    if let Err(e) = markers.publish(array) {
                        error!(log, "could not publish the markers: {e:?}");
                    }
                }
            }
            Ok(Event::Poll) => {
                let now = (
                    description.get_subscription_count(&cell.node),
                    markers.get_subscription_count(&cell.node),
                );
                if now.0 > matched.0 {
                    if let Err(e) = description.publish(urdf.clone()) {
                        error!(log, "could not publish /robot_description again: {e:?}");
                    }
                }
                if now.1 > matched.1 {
                    if let Err(e) = markers.publish(scene.markers()) {
                        error!(log, "could not publish the markers again: {e:?}");
                    }
                }
                matched = now;
            }
            Err(e) => warn!(log, "dropped a malformed sample: {e:?}"),
        }
        futures::future::ready(())
    });
    run_until_shutdown(work)?;
    log.info("shutting down");
    Ok(())
}
