//! Commands that talk to a running cell over DDS: `packing order` sends an order as a
//! `/pack_order` goal (or publishes it on `/orders`) and follows it on `/order_status`,
//! `/packing_sequence` and `/placements` until it is done.

use crate::follow::OrderFollower;
use cell_runtime::call::{call_until_answered, CallError};
use cell_runtime::CellNode;
use packing_msgs::action::{PackOrderFeedback, PackOrderGoal, PackOrderResult};
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs::PoseArray;
use packing_msgs::msg::{Order, OrderStatus};
use packing_msgs::topics::{self, Qos};
use ros2_client::action::{ActionClient, GoalId};
use ros2_client::ServiceMapping;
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
    /// Give up after this many seconds in all (exit 2 when no final status came by then). A
    /// live order is followed to its end however quiet it is.
    #[arg(long, default_value = "300", value_parser = seconds)]
    timeout: Duration,
    /// Publish the order on `/orders` instead of sending it as a `/pack_order` goal.
    #[arg(long)]
    topic: bool,
    /// Draw the packed box (from above and from the side) into this SVG file at the end.
    #[arg(long)]
    svg: Option<std::path::PathBuf>,
    /// The catalog the cell runs with (`launch_scripts/cell.sh --catalog FILE`), for the
    /// picture's object sizes; default: the built-in one. Read before the order is sent.
    #[arg(long)]
    catalog: Option<std::path::PathBuf>,
    /// Where the items lie on the table: a JSON file `{"frame_id": "world", "positions":
    /// [[x, y, z], ...]}`, one position per item in the order given (frame `world`, or `box`:
    /// from the box's centre). The planner plans with it.
    #[arg(long)]
    layout: Option<std::path::PathBuf>,
}

/// A layout file of `packing order --layout`.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LayoutFile {
    frame_id: String,
    positions: Vec<[f64; 3]>,
}

/// The order's layout from `path` (none without one), checked as intake will check it.
fn read_layout(path: Option<&std::path::Path>, items: usize) -> anyhow::Result<PoseArray> {
    let Some(path) = path else {
        return Ok(PoseArray::default());
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot read the layout: {e}", path.display()))?;
    let file: LayoutFile = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a layout file: {e}", path.display()))?;
    let layout = packing_msgs::layout_of(&file.frame_id, file.positions);
    if let Some(problem) = packing_msgs::layout_problem(&layout, items) {
        anyhow::bail!("{}: {problem}", path.display());
    }
    Ok(layout)
}

/// Seconds as a duration: a positive, finite number (not `-1`, `nan` or `inf`).
fn seconds(text: &str) -> Result<Duration, String> {
    let value: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if value.is_finite() && value > 0.0 && value < 1e9 {
        Ok(Duration::from_secs_f64(value))
    } else {
        Err(format!(
            "`{text}`: seconds must be a positive, finite number"
        ))
    }
}

/// The operator's enclave in the cell's policy (config/security/policy.xml).
pub const CLIENT_ENCLAVE: &str = "/packing_cell/client";

pub fn peer(namespace: &str) -> anyhow::Result<CellNode> {
    let name = format!("packing_cli_{}", std::process::id());
    CellNode::start_with_args(
        &name,
        &[],
        [
            "--ros-args".into(),
            "-r".into(),
            format!("__ns:={namespace}"),
            // Used only when ROS_SECURITY_ENABLE=true (ROS_SECURITY_ENCLAVE_OVERRIDE wins).
            "--enclave".into(),
            CLIENT_ENCLAVE.into(),
        ],
    )
}

pub fn order(args: OrderArgs) -> anyhow::Result<std::process::ExitCode> {
    // A bad catalog is found before anything is sent.
    let catalog = match &args.catalog {
        Some(path) => catalog::Catalog::load(path)?,
        None => catalog::Catalog::builtin(),
    };
    let mut cell = peer(&args.namespace)?;
    let statuses = cell.subscribe(topics::ORDER_STATUS)?;
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let placements = cell.subscribe(topics::PLACEMENTS.with_qos(Qos::Latched(200)))?;
    let id = args
        .id
        .unwrap_or_else(|| format!("order-{}", Time::now().as_nanos() / 1_000_000));
    let deadline = Instant::now() + args.timeout;
    let discovery = args.timeout.min(Duration::from_secs(30));
    let order = Order {
        layout: read_layout(args.layout.as_deref(), args.items.len())?,
        stamp: Time::now(),
        order_id: id.clone(),
        items: args.items,
    };
    let order_items = order.items.len();
    let mut goal = if args.topic {
        publish(&mut cell, &args.namespace, order, discovery)?;
        None
    } else {
        Some(Goal::send(&mut cell, &args.namespace, order, discovery)?)
    };

    let mut follow = OrderFollower::new(&id, order_items);
    // Once the final status is in, the placements still on their way get this long.
    let mut ended: Option<Instant> = None;
    while !follow.complete() && Instant::now() < deadline {
        if let Some(goal) = &mut goal {
            goal.poll();
        }
        while let Ok(Some((status, _))) = statuses.take() {
            follow.status(status);
        }
        while let Ok(Some((sequence, _))) = sequences.take() {
            follow.sequence(sequence);
        }
        while let Ok(Some((placement, _))) = placements.take() {
            follow.placement(placement);
        }
        for line in follow.lines(false) {
            println!("{line}");
        }
        if follow.final_state().is_some() {
            let since = *ended.get_or_insert_with(Instant::now);
            if since.elapsed() > PLACEMENTS_GRACE {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    for line in follow.lines(true) {
        println!("{line}");
    }
    if let Some(path) = &args.svg {
        let picture = box_picture::packed_box(&id, &catalog, follow.placements());
        std::fs::write(path, picture)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        println!("drew the packed box in {}", path.display());
    }
    Ok(exit_code(follow.final_state(), &id, args.timeout))
}

/// Publishes the order on `/orders` once intake listens.
fn publish(
    cell: &mut CellNode,
    namespace: &str,
    order: Order,
    discovery: Duration,
) -> anyhow::Result<()> {
    let orders = cell.advertise(topics::ORDERS.with_qos(Qos::Reliable(10)))?;
    let matched = smol::block_on(cell_runtime::matched::subscriber(
        &cell.node, &orders, discovery,
    ));
    if !matched {
        anyhow::bail!(
            "no intake node listens on {} (is the cell running?)",
            cell_runtime::args::resolve_name(namespace, topics::ORDERS.name)
        );
    }
    println!("order {}: {} items", order.order_id, order.items.len());
    orders
        .publish(order)
        .map_err(|e| anyhow::anyhow!("cannot publish the order: {e:?}"))
}

/// An order sent as a `/pack_order` goal. What happens to it is followed on the cell's topics
/// like any order; the goal's result is asked for, as an action client does, once accepted.
struct Goal {
    client: ActionClient<PackOrderGoal, PackOrderResult, PackOrderFeedback>,
    stage: GoalStage,
}

enum GoalStage {
    Sent(ros2_client::RmwRequestId, GoalId),
    Asked(ros2_client::RmwRequestId),
    Over,
}

impl Goal {
    fn send(
        cell: &mut CellNode,
        namespace: &str,
        order: Order,
        discovery: Duration,
    ) -> anyhow::Result<Goal> {
        let client = cell.action_client(topics::PACK_ORDER, ServiceMapping::Enhanced)?;
        let matched = smol::block_on(cell_runtime::matched::server(
            &cell.node,
            client.goal_client(),
            discovery,
        ));
        if !matched {
            anyhow::bail!(
                "no intake node serves {} (is the cell running?)",
                cell_runtime::args::resolve_name(namespace, topics::PACK_ORDER.name)
            );
        }
        println!("order {}: {} items", order.order_id, order.items.len());
        let goal = PackOrderGoal {
            layout: order.layout,
            order_id: order.order_id,
            items: order.items,
        };
        let (request, goal_id) = client
            .send_goal(goal)
            .map_err(|e| anyhow::anyhow!("cannot send the goal: {e:?}"))?;
        Ok(Goal {
            client,
            stage: GoalStage::Sent(request, goal_id),
        })
    }

    /// Moves the goal on: once accepted, its result is asked for (and then taken when it comes).
    fn poll(&mut self) {
        self.stage = match std::mem::replace(&mut self.stage, GoalStage::Over) {
            GoalStage::Sent(request, goal_id) => match self.client.receive_goal_response(request) {
                Ok(Some(answer)) if answer.accepted => match self.client.request_result(goal_id) {
                    Ok(asked) => GoalStage::Asked(asked),
                    Err(_) => GoalStage::Over,
                },
                // Refused: /order_status says why.
                Ok(Some(_)) | Err(_) => GoalStage::Over,
                Ok(None) => GoalStage::Sent(request, goal_id),
            },
            GoalStage::Asked(asked) => match self.client.receive_result(asked) {
                Ok(None) => GoalStage::Asked(asked),
                _ => GoalStage::Over,
            },
            GoalStage::Over => GoalStage::Over,
        };
    }
}

/// How long (s) `packing order` waits for placements after the final status.
const PLACEMENTS_GRACE: Duration = Duration::from_secs(2);

/// 0 only for DONE; 1 for an order that ended otherwise (REJECTED, FAILED); 2 when no final
/// status came within `timeout`.
fn exit_code(state: Option<u8>, id: &str, timeout: Duration) -> std::process::ExitCode {
    match state {
        Some(OrderStatus::DONE) => std::process::ExitCode::SUCCESS,
        Some(_) => std::process::ExitCode::from(1),
        None => {
            eprintln!(
                "no final status for {id} within {} s",
                timeout.as_secs_f64()
            );
            std::process::ExitCode::from(2)
        }
    }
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
    #[arg(long, default_value = "10", value_parser = seconds)]
    timeout: Duration,
}

/// `packing next ORDER_ID [PLACED...]`: calls `/next_object` and prints the answer.
pub fn next(args: NextArgs) -> anyhow::Result<std::process::ExitCode> {
    use packing_msgs::srv::NextObjectRequest;
    let mut cell = peer(&args.namespace)?;
    let client = cell.client_of(
        topics::NEXT_OBJECT,
        cell_runtime::service_mapping(&args.service_mapping)?,
    )?;
    let timeout = args.timeout;
    let request = NextObjectRequest {
        layout: Default::default(),
        order_id: args.order_id,
        placed: args.placed,
    };
    // The answer depends only on the request, so a request lost to discovery is sent again.
    let answer = match call_until_answered(&client, &cell.node, &request, timeout, timeout) {
        Ok(answer) => answer,
        Err(CallError::Timeout(_)) => anyhow::bail!(
            "no answer from /next_object within {} s (is the planner running?)",
            timeout.as_secs_f64()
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
