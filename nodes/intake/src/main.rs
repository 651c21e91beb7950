//! The order intake node: `/orders` in; `/order_status` and `/orders/accepted` out.

use cell_runtime::{error, info, run_until_shutdown, warn, CellNode};
use futures::StreamExt;
use intake::{Intake, Params, Verdict};
use packing_msgs::topics;
use std::process::ExitCode;

fn main() -> ExitCode {
    cell_runtime::exit_code("intake", run())
}

fn run() -> anyhow::Result<()> {
    let mut cell = CellNode::start_validated("intake", &Params::defaults(), Params::validate)?;
    let params = Params::read(|name| cell.param(name)).map_err(anyhow::Error::msg)?;
    let catalog = match params.catalog.as_str() {
        "" => catalog::Catalog::builtin(),
        path => catalog::Catalog::load(path.as_ref())?,
    };
    let object_count = catalog.objects.len();
    let max_items = params.max_items;
    let mut intake = Intake::with_memory(catalog, max_items, params.order_id_memory);

    let orders = cell.subscribe(topics::ORDERS)?;
    let statuses = cell.advertise(topics::ORDER_STATUS)?;
    let accepted = cell.advertise(topics::ORDERS_ACCEPTED)?;
    let log = &cell.logger;
    info!(
        log,
        "ready: {object_count} catalog objects, at most {max_items} items an order"
    );

    let work = orders.async_stream().for_each(|sample| {
        match sample {
            Ok((order, _)) => {
                // Set at run time, max_items and order_id_memory_s apply from the next order.
                if let Ok(p) = Params::read(|name| cell.param(name)) {
                    intake.configure(p.max_items, p.order_id_memory);
                }
                let verdict = intake.handle(&order);
                let id = intake::shown(&order.order_id);
                match &verdict {
                    Verdict::Accepted(canonical) => {
                        info!(log, "accepted {id}: {} items", canonical.items.len());
                        if let Err(e) = accepted.publish(canonical.clone()) {
                            error!(log, "could not republish {id}: {e:?}");
                        }
                    }
                    Verdict::Rejected(reason) => warn!(log, "rejected {id}: {reason}"),
                }
                if let Err(e) = statuses.publish(verdict.status(&order.order_id)) {
                    error!(log, "could not publish the status of {id}: {e:?}");
                }
            }
            // A sample that is not an Order (bad CDR, invalid UTF-8) has no id to answer to.
            Err(e) => warn!(log, "dropped a malformed /orders sample: {e:?}"),
        }
        futures::future::ready(())
    });
    run_until_shutdown(work)?;
    log.info("shutting down");
    Ok(())
}
