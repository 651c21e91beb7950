//! The placer node: serves `/place_object` (where and how to put an object in the box) with the
//! placement library; see the crate's README for the contract. Stateless: each answer depends on
//! its request alone.

use cell_runtime::params::check;
use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::StreamExt;
use packing_msgs::topics;
use placement::service::Placer;
use placement::PlaceParams;
use std::process::ExitCode;

fn main() -> ExitCode {
    cell_runtime::exit_code("placer", run())
}

/// Checks parameter values, at start and when set through the parameter services.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    match name {
        "catalog" | "mesh_dir" | "urdf_dir" => check::text(value).map(drop),
        "service_mapping" => check::one_of(value, &["enhanced", "cyclone"]).map(drop),
        "max_above_rim" => check::number(value, 0.0..=0.5).map(drop),
        "drop_tests" => check::integer(value, 0..=1000).map(drop),
        _ => Err("is not a parameter of placer".into()),
    }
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
        max_above_rim: cell.param_f64("max_above_rim").unwrap_or(0.10),
        verify: verify_budget > 0,
        verify_budget,
        ..defaults
    };
    Ok(Placer::new(catalog, config, params)?)
}

fn run() -> anyhow::Result<()> {
    let text = |s: &str| ParamValue::String(s.into());
    let mut cell = CellNode::start_validated(
        "placer",
        &[
            ("catalog", text("")),
            ("mesh_dir", text("")),
            ("urdf_dir", text("")),
            ("service_mapping", text("enhanced")),
            ("max_above_rim", ParamValue::Double(0.10)),
            (
                "drop_tests",
                ParamValue::Integer(PlaceParams::default().verify_budget as i64),
            ),
        ],
        validate,
    )?;
    let placer = placer_of(&cell)?;
    let server = cell.serve(
        topics::PLACE_OBJECT,
        cell_runtime::service_mapping(&cell.param_str("service_mapping"))?,
    )?;
    let log = &cell.logger;
    info!(
        log,
        "ready: shapes from {}, tops up to {:.2} m above the rim, {} drop tests a placement",
        match cell.param_str("mesh_dir") {
            d if d.is_empty() => "the catalog's primitives".to_string(),
            d => d,
        },
        placer.params().max_above_rim,
        placer.params().verify_budget
    );
    let answer_requests = server.receive_request_stream().for_each(|request| async {
        match request {
            Ok((id, request)) => {
                let response = placer::respond(&placer, &request);
                if !response.ok {
                    warn!(log, "place_object {:?}: {}", request.object, response.error);
                }
                if let Err(e) = server.async_send_response(id, response).await {
                    error!(log, "could not answer place_object: {e:?}");
                }
            }
            Err(e) => warn!(log, "dropped a malformed /place_object request: {e:?}"),
        }
    });
    run_until_shutdown(answer_requests)?;
    log.info("shutting down");
    Ok(())
}
