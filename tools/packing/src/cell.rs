//! Commands that talk to a running cell over DDS: `packing order` publishes an order and follows
//! it on `/order_status`, `/packing_sequence` and `/placements` until it is done.

use cell_runtime::call::{call_until_answered, CallError};
use cell_runtime::CellNode;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{Order, OrderStatus};
use packing_msgs::topics::{self, Qos};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct OrderArgs {
    /// Items to pack, as catalog names (`sugar box`, `004 sugar box`); repeat a name for copies.
    #[arg(required = true)]
    items: Vec<String>,
    /// The order's id (default: a new one from the clock).
    #[arg(long)]
    id: Option<String>,
    /// The cell's namespace, as its nodes were started with `-r __ns:=`.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// Give up after this many seconds in all.
    #[arg(long, default_value_t = 300.0)]
    timeout: f64,
    /// Stop following once nothing new has happened for this many seconds.
    #[arg(long, default_value_t = 5.0)]
    idle: f64,
}

/// The terminal states: nothing more will happen to the order.
fn is_final(state: u8) -> bool {
    matches!(
        state,
        OrderStatus::REJECTED | OrderStatus::DONE | OrderStatus::FAILED
    )
}

pub fn state_name(state: u8) -> &'static str {
    match state {
        OrderStatus::ACCEPTED => "ACCEPTED",
        OrderStatus::REJECTED => "REJECTED",
        OrderStatus::PLANNED => "PLANNED",
        OrderStatus::EXECUTING => "EXECUTING",
        OrderStatus::DONE => "DONE",
        OrderStatus::FAILED => "FAILED",
        _ => "UNKNOWN",
    }
}

pub fn peer(namespace: &str) -> anyhow::Result<CellNode> {
    let name = format!("packing_cli_{}", std::process::id());
    CellNode::start_with_args(
        &name,
        &[],
        [
            "--ros-args".into(),
            "-r".into(),
            format!("__ns:={namespace}"),
        ],
    )
}

pub fn order(args: OrderArgs) -> anyhow::Result<std::process::ExitCode> {
    let mut cell = peer(&args.namespace)?;
    let orders = cell.advertise(topics::ORDERS.with_qos(Qos::Reliable(10)))?;
    let statuses = cell.subscribe(topics::ORDER_STATUS)?;
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let placements = cell.subscribe(topics::PLACEMENTS.with_qos(Qos::Reliable(200)))?;
    let id = args
        .id
        .unwrap_or_else(|| format!("order-{}", Time::now().as_nanos() / 1_000_000));
    let deadline = Instant::now() + Duration::from_secs_f64(args.timeout);

    let matched = smol::block_on(smol::future::or(
        async {
            orders.wait_for_subscription(&cell.node).await;
            true
        },
        async {
            smol::Timer::after(Duration::from_secs_f64(args.timeout.min(10.0))).await;
            false
        },
    ));
    if !matched {
        anyhow::bail!(
            "no intake node listens on {} (is the cell running?)",
            cell_runtime::args::resolve_name(&args.namespace, topics::ORDERS.name)
        );
    }
    let order = Order {
        stamp: Time::now(),
        order_id: id.clone(),
        items: args.items,
    };
    println!("order {id}: {} items", order.items.len());
    orders
        .publish(order)
        .map_err(|e| anyhow::anyhow!("cannot publish the order: {e:?}"))?;

    let mut last_event = Instant::now();
    let mut final_state = None;
    let mut heard = false;
    while final_state.is_none() && Instant::now() < deadline {
        let mut progressed = false;
        while let Ok(Some((status, _))) = statuses.take() {
            if status.order_id == id {
                let reason = if status.reason.is_empty() {
                    String::new()
                } else {
                    format!(": {}", status.reason)
                };
                println!("status {}{reason}", state_name(status.state));
                heard = true;
                progressed = true;
                if is_final(status.state) {
                    final_state = Some(status.state);
                }
            }
        }
        while let Ok(Some((sequence, _))) = sequences.take() {
            if sequence.order_id == id {
                let steps: Vec<String> = sequence
                    .objects
                    .iter()
                    .zip(sequence.scores.iter().chain(std::iter::repeat(&f64::NAN)))
                    .map(|(o, p)| format!("{o} ({p:.2})"))
                    .collect();
                println!("sequence {}: {}", sequence.method, steps.join(", "));
                progressed = true;
            }
        }
        while let Ok(Some((placement, _))) = placements.take() {
            if placement.order_id == id {
                let p = &placement.pose.position;
                let place = if placement.in_box {
                    "in the box"
                } else {
                    "NOT in the box"
                };
                let note = if placement.note.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", placement.note)
                };
                println!(
                    "placed {} {}: ({:.3}, {:.3}, {:.3}) {place}{note}",
                    placement.index + 1,
                    placement.object,
                    p.x,
                    p.y,
                    p.z
                );
                progressed = true;
            }
        }
        if progressed {
            last_event = Instant::now();
        } else if heard && last_event.elapsed().as_secs_f64() > args.idle {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(match final_state {
        Some(OrderStatus::REJECTED) | Some(OrderStatus::FAILED) => std::process::ExitCode::from(1),
        _ if !heard => {
            eprintln!("no status for {id} within {} s", args.timeout);
            std::process::ExitCode::from(2)
        }
        _ => std::process::ExitCode::SUCCESS,
    })
}

#[derive(clap::Args)]
pub struct NextArgs {
    /// The order to ask about.
    order_id: String,
    /// What has been packed so far, in order.
    placed: Vec<String>,
    #[arg(long, default_value = "/")]
    namespace: String,
    /// Service mapping of the planner: enhanced (Fast DDS style) or cyclone.
    #[arg(long, default_value = "enhanced")]
    service_mapping: String,
    #[arg(long, default_value_t = 10.0)]
    timeout: f64,
}

/// `packing next ORDER_ID [PLACED...]`: calls `/next_object` and prints the answer.
pub fn next(args: NextArgs) -> anyhow::Result<std::process::ExitCode> {
    use packing_msgs::srv::NextObjectRequest;
    let mut cell = peer(&args.namespace)?;
    let client = cell.client_of(
        topics::NEXT_OBJECT,
        cell_runtime::service_mapping(&args.service_mapping)?,
    )?;
    let timeout = Duration::from_secs_f64(args.timeout);
    let request = NextObjectRequest {
        order_id: args.order_id,
        placed: args.placed,
    };
    // The answer depends only on the request, so a request lost to discovery is sent again.
    let answer = match call_until_answered(&client, &cell.node, &request, timeout, timeout) {
        Ok(answer) => answer,
        Err(CallError::Timeout(_)) => anyhow::bail!(
            "no answer from /next_object within {} s (is the planner running?)",
            args.timeout
        ),
        Err(e) => anyhow::bail!("/next_object {e}"),
    };
    if !answer.ok {
        println!("error: {}", answer.error);
        return Ok(std::process::ExitCode::from(1));
    }
    if answer.done {
        println!("done: nothing left to pack");
    } else {
        println!("next: {}", answer.object);
        println!("then: {}", answer.remaining.join(", "));
    }
    Ok(std::process::ExitCode::SUCCESS)
}
