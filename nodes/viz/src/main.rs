//! The `viz` node: the cell's topics over DDS in, the Foxglove WebSocket protocol out
//! (`ws://127.0.0.1:8765`, subprotocol `foxglove.sdk.v1`), raw CDR with `ros2msg` schemas.

use bag::cdr::to_cdr;
use cell_runtime::args::resolve_name;
use cell_runtime::logger::Logger;
use cell_runtime::{info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::{FutureExt, StreamExt};
use packing_msgs::topics::{self, Topic};
use packing_msgs::RosMessage;
use ros2_client::Subscription;
use std::process::ExitCode;
use std::sync::Arc;
use viz::bridge::{now_nanos, set_nodelay_on_listener, Bridge, Forward};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("[viz] ERROR {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<()> {
    let mut cell = CellNode::start(
        "viz",
        &[
            ("address", ParamValue::String("127.0.0.1".into())),
            ("port", ParamValue::Integer(8765)),
            ("tcp_nodelay", ParamValue::Boolean(true)),
        ],
    )?;
    let address = cell.param_str("address");
    let port = u16::try_from(cell.param_i64("port").unwrap_or(8765))
        .map_err(|_| anyhow::anyhow!("parameter `port` must be 0..65535"))?;

    let bridge = Bridge::new(foxglove::Context::get_default());
    let tf = bridged(&mut cell, &bridge, topics::TF)?;
    let joints = bridged(&mut cell, &bridge, topics::JOINT_STATES)?;
    let clock = bridged(&mut cell, &bridge, topics::CLOCK)?;
    let description = bridged(&mut cell, &bridge, topics::ROBOT_DESCRIPTION)?;
    let markers = bridged(&mut cell, &bridge, topics::CELL_MARKERS)?;
    let statuses = bridged(&mut cell, &bridge, topics::ORDER_STATUS)?;
    let sequences = bridged(&mut cell, &bridge, topics::PACKING_SEQUENCE)?;
    let placements = bridged(&mut cell, &bridge, topics::PLACEMENTS)?;
    let accepted = bridged(&mut cell, &bridge, topics::ORDERS_ACCEPTED)?;

    let server = bridge
        .context()
        .websocket_server()
        .name(format!("packing cell {}", cell.namespace))
        .bind(address.clone(), port)
        .listener(bridge.clone())
        .start_blocking()
        .map_err(|e| anyhow::anyhow!("cannot serve WebSocket at {address}:{port}: {e}"))?;
    let log = &cell.logger;
    if cell.param_bool("tcp_nodelay").unwrap_or(true) {
        match set_nodelay_on_listener(server.port()) {
            Ok(n) if n > 0 => {}
            Ok(_) => warn!(log, "no listening socket found to set TCP_NODELAY on"),
            Err(e) => warn!(log, "cannot set TCP_NODELAY: {e}"),
        }
    }
    info!(
        log,
        "ready: serving 9 topics at ws://{address}:{} (Foxglove: open connection, subprotocol foxglove.sdk.v1)",
        server.port()
    );

    let work = futures::future::join_all([
        tf.run(log).boxed_local(),
        joints.run(log).boxed_local(),
        clock.run(log).boxed_local(),
        description.run(log).boxed_local(),
        markers.run(log).boxed_local(),
        statuses.run(log).boxed_local(),
        sequences.run(log).boxed_local(),
        placements.run(log).boxed_local(),
        accepted.run(log).boxed_local(),
    ]);
    run_until_shutdown(work)?;
    log.info("shutting down");
    drop(server.stop());
    Ok(())
}

/// One topic of the graph contract, read from DDS and served as a Foxglove channel.
struct Bridged<M> {
    subscription: Subscription<M>,
    out: Arc<Forward>,
}

fn bridged<M: RosMessage + serde::de::DeserializeOwned + serde::Serialize>(
    cell: &mut CellNode,
    bridge: &Bridge,
    topic: Topic<M>,
) -> anyhow::Result<Bridged<M>> {
    let name = resolve_name(&cell.namespace, topic.name);
    let out = bridge
        .channel(topic, &name)
        .map_err(|e| anyhow::anyhow!("cannot make a Foxglove channel for {name}: {e}"))?;
    Ok(Bridged {
        subscription: cell.subscribe(topic)?,
        out,
    })
}

impl<M: RosMessage + serde::de::DeserializeOwned + serde::Serialize> Bridged<M> {
    /// Forwards every sample, stamped with when it came in, until the subscription ends.
    async fn run(self, log: &Logger) {
        let topic = self.out.channel.topic().to_string();
        let stream = self.subscription.async_stream();
        futures::pin_mut!(stream);
        while let Some(sample) = stream.next().await {
            let received = now_nanos();
            if !self.out.wanted() {
                continue;
            }
            match sample.map(|(message, _)| to_cdr(&message)) {
                Ok(Ok(cdr)) => self.out.send(cdr, received),
                Ok(Err(e)) => warn!(log, "cannot write a {topic} sample as CDR: {e}"),
                Err(e) => warn!(log, "dropped a malformed {topic} sample: {e:?}"),
            }
        }
    }
}
