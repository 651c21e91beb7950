//! The `viz` node: the cell's topics over DDS in, the Foxglove WebSocket protocol out
//! (`ws://127.0.0.1:8765`, subprotocol `foxglove.sdk.v1`), raw CDR with `ros2msg` schemas.
//!
//! Like `foxglove_bridge`, the fast streams (`/tf`, `/joint_states`, `/clock`) are read from DDS
//! only while a client subscribes to them: with no client the arm's publisher has no reader to
//! feed here. The slow ones are always read; the latched among them keep their last sample for
//! clients that come later.

use bag::cdr::to_cdr;
use cell_runtime::args::resolve_name;
use cell_runtime::params::check;
use cell_runtime::{info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::stream::{LocalBoxStream, SelectAll};
use futures::{FutureExt, StreamExt};
use packing_msgs::topics::{self, Topic};
use packing_msgs::RosMessage;
use std::sync::Arc;
use std::time::Duration;
use viz::bridge::{now_nanos, set_nodelay_on_listener, Bridge, Forward};

/// How often to look whether a client wants a fast stream (or no longer does).
const DEMAND_POLL: Duration = Duration::from_millis(100);

fn main() -> std::process::ExitCode {
    cell_runtime::exit_code("viz", run())
}

/// Checks parameter values, at start and when set at run time: a bad one is refused with the
/// reason, never replaced by a default.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    match name {
        "address" => check::text(value)?
            .parse::<std::net::IpAddr>()
            .map(drop)
            .map_err(|_| "must be an IP address (127.0.0.1 keeps it on this machine)".into()),
        "port" => check::integer(value, 0..=65535).map(drop),
        "tcp_nodelay" => check::boolean(value).map(drop),
        _ => Err("is not a parameter of viz".into()),
    }
}

fn run() -> anyhow::Result<()> {
    let mut cell = CellNode::start_validated(
        "viz",
        &[
            ("address", ParamValue::String("127.0.0.1".into())),
            ("port", ParamValue::Integer(8765)),
            ("tcp_nodelay", ParamValue::Boolean(true)),
        ],
        validate,
    )?;
    let address = cell.param_str("address");
    let port = u16::try_from(cell.param_i64("port").unwrap_or(8765))
        .map_err(|_| anyhow::anyhow!("parameter `port` must be 0..65535"))?;

    let bridge = Bridge::new(foxglove::Context::get_default());
    let mut routes = vec![
        route(&cell, &bridge, topics::TF, OnDemand)?,
        route(&cell, &bridge, topics::JOINT_STATES, OnDemand)?,
        route(&cell, &bridge, topics::CLOCK, OnDemand)?,
        route(&cell, &bridge, topics::ROBOT_DESCRIPTION, Always)?,
        route(&cell, &bridge, topics::CELL_MARKERS, Always)?,
        route(&cell, &bridge, topics::ORDER_STATUS, Always)?,
        route(&cell, &bridge, topics::PACKING_SEQUENCE, Always)?,
        route(&cell, &bridge, topics::PLACEMENTS, Always)?,
        route(&cell, &bridge, topics::ORDERS_ACCEPTED, Always)?,
    ];

    let server = bridge
        .context()
        .websocket_server()
        .name(format!("packing cell {}", cell.namespace))
        .bind(address.clone(), port)
        .listener(bridge.clone())
        .start_blocking()
        .map_err(|e| anyhow::anyhow!("cannot serve WebSocket at {address}:{port}: {e}"))?;
    if cell.param_bool("tcp_nodelay").unwrap_or(true) {
        match set_nodelay_on_listener(server.port()) {
            Ok(n) if n > 0 => {}
            Ok(_) => warn!(
                cell.logger,
                "no listening socket found to set TCP_NODELAY on"
            ),
            Err(e) => warn!(cell.logger, "cannot set TCP_NODELAY: {e}"),
        }
    }

    let mut samples: SelectAll<LocalBoxStream<'static, (usize, Sample)>> = SelectAll::new();
    for (i, route) in routes.iter_mut().enumerate() {
        if route.when == Always {
            samples.push(route.open(i, &mut cell)?);
        }
    }
    info!(
        cell.logger,
        "ready: serving {} topics at ws://{address}:{} (Foxglove: open connection, subprotocol foxglove.sdk.v1)",
        routes.len(),
        server.port()
    );

    let work = async {
        let mut poll = StreamExt::fuse(smol::Timer::interval(DEMAND_POLL));
        loop {
            futures::select! {
                next = samples.select_next_some() => {
                    let (i, sample) = next;
                    match sample {
                        Ok((cdr, received)) => routes[i].out.send(cdr, received),
                        Err(e) => warn!(cell.logger, "dropped a {} sample: {e}", routes[i].name),
                    }
                }
                _ = poll.next() => {
                    for (i, route) in routes.iter_mut().enumerate() {
                        match route.reconcile() {
                            Change::Open => match route.open(i, &mut cell) {
                                Ok(stream) => samples.push(stream),
                                Err(e) => {
                                    warn!(cell.logger, "cannot subscribe to {}: {e:#}", route.name)
                                }
                            },
                            Change::Close => route.close(),
                            Change::None => {}
                        }
                    }
                }
            }
        }
    };
    run_until_shutdown(work.boxed_local())?;
    cell.logger.info("shutting down");
    drop(server.stop());
    Ok(())
}

/// A sample as CDR (with its encapsulation header) and when it came in (ns since the epoch).
type Sample = Result<(Vec<u8>, u64), String>;
type Opener = Box<dyn Fn(&mut CellNode) -> anyhow::Result<LocalBoxStream<'static, Sample>>>;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum When {
    Always,
    OnDemand,
}
use When::{Always, OnDemand};

enum Change {
    Open,
    Close,
    None,
}

/// One topic of the graph contract and its Foxglove channel.
struct Route {
    name: String,
    out: Arc<Forward>,
    when: When,
    open: Opener,
    /// Ends the open subscription's stream (dropping the DDS reader) when sent or dropped.
    stop: Option<smol::channel::Sender<()>>,
}

fn route<M: RosMessage + serde::de::DeserializeOwned + serde::Serialize>(
    cell: &CellNode,
    bridge: &Bridge,
    topic: Topic<M>,
    when: When,
) -> anyhow::Result<Route> {
    let name = resolve_name(&cell.namespace, topic.name);
    let out = bridge
        .channel(topic, &name)
        .map_err(|e| anyhow::anyhow!("cannot make a Foxglove channel for {name}: {e}"))?;
    let open: Opener = Box::new(move |cell: &mut CellNode| {
        let subscription = cell.subscribe(topic)?;
        Ok(
            futures::stream::unfold(subscription, |subscription| async move {
                let sample = subscription.async_take().await;
                let received = now_nanos();
                let sample = match sample {
                    Ok((message, _)) => to_cdr(&message)
                        .map(|cdr| (cdr, received))
                        .map_err(|e| format!("cannot write it as CDR: {e}")),
                    Err(e) => Err(format!("malformed: {e:?}")),
                };
                Some((sample, subscription))
            })
            .boxed_local(),
        )
    });
    Ok(Route {
        name,
        out,
        when,
        open,
        stop: None,
    })
}

impl Route {
    /// Subscribes; the stream's items carry `index`, and end when the route is closed.
    fn open(
        &mut self,
        index: usize,
        cell: &mut CellNode,
    ) -> anyhow::Result<LocalBoxStream<'static, (usize, Sample)>> {
        let (stop, stopped) = smol::channel::bounded::<()>(1);
        let stream = (self.open)(cell)?
            .take_until(async move {
                let _ = stopped.recv().await;
            })
            .map(move |sample| (index, sample))
            .boxed_local();
        self.stop = Some(stop);
        Ok(stream)
    }

    fn close(&mut self) {
        self.stop = None;
    }

    /// Whether an on-demand topic must be opened (a client wants it) or closed (none does).
    fn reconcile(&self) -> Change {
        let wanted = self.out.channel.has_sinks();
        match (self.when, self.stop.is_some(), wanted) {
            (OnDemand, false, true) => Change::Open,
            (OnDemand, true, false) => Change::Close,
            _ => Change::None,
        }
    }
}
