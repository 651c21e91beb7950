//! The order intake node: orders in, on `/orders` or as `/pack_order` goals; `/order_status` and
//! `/orders/accepted` out. A goal is followed to its end (`intake::goals`): feedback as the cell
//! reports its order, the result at its final status; a cancel goes out on `/orders/cancel`.

use cell_runtime::{error, info, run_until_shutdown, warn, CellNode};
use futures::{FutureExt, StreamExt};
use intake::goals::{End, Goals, Progress};
use intake::{Intake, Params, Verdict};
use packing_msgs::action::{PackOrderFeedback, PackOrderGoal, PackOrderResult};
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::Order;
use packing_msgs::topics;
use ros2_client::action::{AsyncActionServer, ExecutingGoalHandle, GoalEndStatus, NewGoalHandle};
use ros2_client::{Publisher, ServiceMapping};
use std::process::ExitCode;
use std::time::{Duration, Instant};

type Server = AsyncActionServer<PackOrderGoal, PackOrderResult, PackOrderFeedback>;
type Handle = ExecutingGoalHandle<PackOrderGoal>;

/// How long a result waits for its client to ask for it (rclpy asks at once).
const RESULT_WAIT: Duration = Duration::from_secs(5);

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
    let intake = Intake::with_memory(catalog, max_items, params.order_id_memory);

    let orders = cell.subscribe(topics::ORDERS)?;
    let statuses = cell.advertise(topics::ORDER_STATUS)?;
    let accepted = cell.advertise(topics::ORDERS_ACCEPTED)?;
    let cancels = cell.advertise(topics::ORDERS_CANCEL)?;
    let heard_statuses = cell.subscribe(topics::ORDER_STATUS)?;
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let placements = cell.subscribe(topics::PLACEMENTS)?;
    let server = cell.action_server(topics::PACK_ORDER, ServiceMapping::Enhanced)?;
    let log = &cell.logger;
    info!(
        log,
        "ready: {object_count} catalog objects, at most {max_items} items an order"
    );
    let mut admission = Admission {
        intake,
        cell: &cell,
        accepted,
        statuses,
    };

    let mut goals: Goals<Handle> = Goals::default();
    let work = async {
        let orders = orders.async_stream().fuse();
        let heard_statuses = heard_statuses.async_stream().fuse();
        let sequences = sequences.async_stream().fuse();
        let placements = placements.async_stream().fuse();
        let mut tick = StreamExt::fuse(smol::Timer::interval(Duration::from_millis(200)));
        futures::pin_mut!(orders, heard_statuses, sequences, placements);
        loop {
            let progress = futures::select! {
                sample = orders.select_next_some() => {
                    match sample {
                        Ok((order, _)) => drop(admission.admit(&order)),
                        // A sample that is not an Order (bad CDR, invalid UTF-8) has no id to answer to.
                        Err(e) => warn!(log, "dropped a malformed /orders sample: {e:?}"),
                    }
                    Vec::new()
                }
                goal = server.receive_new_goal().fuse() => {
                    match goal {
                        Ok(goal) => take_goal(&server, goal, &mut admission, &mut goals).await,
                        Err(e) => warn!(log, "dropped a malformed /pack_order goal: {e:?}"),
                    }
                    Vec::new()
                }
                request = server.receive_cancel_request().fuse() => {
                    if let Ok(request) = request {
                        cancel(&server, &request, &goals, &cancels).await;
                    }
                    Vec::new()
                }
                s = heard_statuses.select_next_some() => match s {
                    Ok((s, _)) => goals.on_status(&s, Instant::now()),
                    Err(_) => Vec::new(),
                },
                s = sequences.select_next_some() => match s {
                    Ok((s, _)) => goals.on_sequence(&s),
                    Err(_) => Vec::new(),
                },
                p = placements.select_next_some() => match p {
                    Ok((p, _)) => goals.on_placement(&p),
                    Err(_) => Vec::new(),
                },
                _ = tick.next() => goals.expired(Instant::now()),
            };
            for p in progress {
                tell(&server, p, log).await;
            }
        }
    };
    run_until_shutdown(work)?;
    log.info("shutting down");
    Ok(())
}

/// One way in for both kinds of order: checked, answered on `/order_status`, passed on.
struct Admission<'a> {
    intake: Intake,
    cell: &'a CellNode,
    accepted: Publisher<Order>,
    statuses: Publisher<packing_msgs::msg::OrderStatus>,
}

impl Admission<'_> {
    fn admit(&mut self, order: &Order) -> Verdict {
        let log = &self.cell.logger;
        // Set at run time, max_items and order_id_memory_s apply from the next order.
        if let Ok(p) = Params::read(|name| self.cell.param(name)) {
            self.intake.configure(p.max_items, p.order_id_memory);
        }
        let verdict = self.intake.handle(order);
        let id = intake::shown(&order.order_id);
        match &verdict {
            Verdict::Accepted(canonical) => {
                info!(log, "accepted {id}: {} items", canonical.items.len());
                if let Err(e) = self.accepted.publish(canonical.clone()) {
                    error!(log, "could not republish {id}: {e:?}");
                }
            }
            Verdict::Rejected(reason) => warn!(log, "rejected {id}: {reason}"),
        }
        if let Err(e) = self.statuses.publish(verdict.status(&order.order_id)) {
            error!(log, "could not publish the status of {id}: {e:?}");
        }
        verdict
    }
}

/// A new goal: admitted as an order is (and followed), or refused.
async fn take_goal(
    server: &Server,
    goal: NewGoalHandle<PackOrderGoal>,
    admission: &mut Admission<'_>,
    goals: &mut Goals<Handle>,
) {
    let Some(order) = server.get_new_goal(goal.clone()).map(order_of) else {
        return;
    };
    match admission.admit(&order) {
        Verdict::Accepted(canonical) => match accept(server, goal).await {
            Some(handle) => goals.follow(handle, &canonical),
            None => {
                let log = &admission.cell.logger;
                error!(log, "could not accept the goal of {}", order.order_id);
            }
        },
        Verdict::Rejected(_) => drop(server.reject_goal(goal).await),
    }
}

/// A goal as the order it asks for.
fn order_of(goal: PackOrderGoal) -> Order {
    Order {
        layout: goal.layout,
        stamp: Time::now(),
        order_id: goal.order_id,
        items: goal.items,
    }
}

async fn accept(server: &Server, goal: NewGoalHandle<PackOrderGoal>) -> Option<Handle> {
    let accepted = server.accept_goal(goal).await.ok()?;
    server.start_executing_goal(accepted).await.ok()
}

/// Cancels the orders of the goals asked for that are being followed: the arm stops after the
/// object in hand, and the goal ends when the order's CANCELED status comes.
async fn cancel(
    server: &Server,
    request: &ros2_client::action::CancelHandle,
    goals: &Goals<Handle>,
    cancels: &Publisher<Order>,
) {
    let mut canceling = Vec::new();
    for goal_id in request.goals() {
        if let Some(order_id) = goals.order_of(|h| h.goal_id() == goal_id) {
            let stop = Order {
                layout: Default::default(),
                stamp: Time::now(),
                order_id: order_id.to_string(),
                items: Vec::new(),
            };
            if cancels.publish(stop).is_ok() {
                canceling.push(goal_id);
            }
        }
    }
    let _ = server
        .respond_to_cancel_requests(request, canceling.into_iter())
        .await;
}

async fn tell(server: &Server, progress: Progress<Handle>, log: &cell_runtime::logger::Logger) {
    match progress {
        Progress::Feedback(handle, feedback) => {
            if let Err(e) = server.publish_feedback(handle, feedback).await {
                warn!(log, "could not send /pack_order feedback: {e:?}");
            }
        }
        Progress::Finished(handle, end, result) => {
            let status = match end {
                End::Succeeded => GoalEndStatus::Succeeded,
                End::Canceled => GoalEndStatus::Canceled,
                End::Aborted => GoalEndStatus::Aborted,
            };
            let sent = server.send_result_response(handle, status, result);
            let waited = FutureExt::map(smol::Timer::after(RESULT_WAIT), drop);
            futures::pin_mut!(sent);
            if let futures::future::Either::Right(_) = futures::future::select(sent, waited).await {
                warn!(
                    log,
                    "no client asked for a /pack_order result within {RESULT_WAIT:?}"
                );
            }
        }
    }
}
