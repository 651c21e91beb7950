//! arm_sim as the simulated hardware (`executive:=false`): the arm's two ros2_control actions
//! served over DDS from the `arm_hardware` library, `/joint_states`, `/tf` and `/clock` as the
//! world steps.
//!
//! Real-time pacing steps the world at physics rate all the time; as-fast-as-possible pacing
//! steps it only while a goal runs, as fast as it can. A new trajectory goal replaces the one
//! under way (CANCELED, as joint_trajectory_controller does); one that is refused leaves it
//! running.

use crate::Outputs;
use arm_episode::episode::Snapshot;
use arm_hardware::{Ended, FollowError, GripResult, Point, SimArm, Trajectory};
use cell_runtime::logger::Logger;
use cell_runtime::{info, warn, CellNode};
use cell_world::cell::Cell;
use futures::future::LocalBoxFuture;
use futures::stream::FuturesUnordered;
use futures::{FutureExt, StreamExt};
use order_execution::executor::sim_time;
use packing_msgs::builtin_interfaces::Duration as RosDuration;
use packing_msgs::control_msgs::action::{
    FollowJointTrajectoryFeedback as ArmFeedback, FollowJointTrajectoryGoal as ArmGoal,
    FollowJointTrajectoryResult as ArmResult, GripperCommandFeedback as GripFeedback,
    GripperCommandGoal as GripGoal, GripperCommandResult as GripperResult,
};
use packing_msgs::topics;
use packing_msgs::trajectory_msgs::JointTrajectoryPoint;
use ros2_client::action::{AsyncActionServer, CancelHandle, ExecutingGoalHandle, GoalEndStatus};
use std::time::{Duration, Instant};

type ArmServer = AsyncActionServer<ArmGoal, ArmResult, ArmFeedback>;
type GripServer = AsyncActionServer<GripGoal, GripperResult, GripFeedback>;
/// A goal's result on its way: it goes out once the client has asked for it.
type Ending<'a> = LocalBoxFuture<'a, ()>;

/// How the world's time goes.
pub struct Pacing {
    pub real_time: bool,
    /// Physics steps between two snapshots (`/joint_states`, `/tf`, `/clock`) and feedbacks.
    pub steps_per_snapshot: u64,
}

/// Serves the arm's two actions from `sim` until shutdown.
/// `world` lays out the objects of each `/packing_sequence` on a fresh table (as someone sets an
/// order's groceries out beside a real arm).
pub fn serve(
    cell: &mut CellNode,
    out: &Outputs,
    world: impl Fn(&[String]) -> anyhow::Result<Cell>,
    pacing: Pacing,
) -> anyhow::Result<()> {
    let mapping = ros2_client::ServiceMapping::Enhanced;
    let arm = cell.action_server(topics::FOLLOW_JOINT_TRAJECTORY, mapping)?;
    let gripper = cell.action_server(topics::GRIPPER_COMMAND, mapping)?;
    let sequences = cell.subscribe(topics::PACKING_SEQUENCE)?;
    let sim = SimArm::new(world(&[])?);
    let log = &cell.logger;
    log.info("ready: the simulated hardware, serving arm_controller/follow_joint_trajectory and gripper_controller/gripper_cmd");
    let mut hw = Hardware {
        sim,
        arm: &arm,
        gripper: &gripper,
        out,
        log,
        arm_goal: None,
        grip_goal: None,
        pacing,
        start: Instant::now(),
        joint_names: Vec::new(),
    };
    hw.joint_names = hw.sim.joint_names();
    let work = async {
        let mut endings: FuturesUnordered<Ending> = FuturesUnordered::new();
        let sequences = sequences.async_stream().fuse();
        futures::pin_mut!(sequences);
        hw.snapshot();
        loop {
            futures::select! {
                s = sequences.select_next_some() => match s {
                    Ok((s, _)) => hw.lay_out(&s.order_id, &s.objects, &world),
                    Err(e) => warn!(log, "dropped a malformed /packing_sequence sample: {e:?}"),
                },
                g = arm.receive_new_goal().fuse() => match g {
                    Ok(g) => hw.arm_goal(g, &mut endings).await,
                    Err(e) => warn!(log, "dropped a malformed trajectory goal: {e:?}"),
                },
                g = gripper.receive_new_goal().fuse() => match g {
                    Ok(g) => hw.grip_goal(g, &mut endings).await,
                    Err(e) => warn!(log, "dropped a malformed gripper goal: {e:?}"),
                },
                c = arm.receive_cancel_request().fuse() => if let Ok(c) = c {
                    hw.cancel_arm(&c, &mut endings).await;
                },
                c = gripper.receive_cancel_request().fuse() => if let Ok(c) = c {
                    hw.cancel_grip(&c, &mut endings).await;
                },
                _ = endings.select_next_some() => {},
                _ = FutureExt::fuse(smol::Timer::after(hw.until_due())) => hw.run_due(&mut endings).await,
            }
        }
    };
    cell_runtime::run_until_shutdown(work)?;
    Ok(())
}

/// The world and the goals it serves.
struct Hardware<'a> {
    sim: SimArm,
    arm: &'a ArmServer,
    gripper: &'a GripServer,
    out: &'a Outputs,
    log: &'a Logger,
    arm_goal: Option<ExecutingGoalHandle<ArmGoal>>,
    grip_goal: Option<ExecutingGoalHandle<GripGoal>>,
    pacing: Pacing,
    start: Instant,
    joint_names: Vec<String>,
}

impl<'a> Hardware<'a> {
    /// A trajectory goal: accepted, then followed in place of the one under way, or ended at
    /// once with why it cannot be followed.
    async fn arm_goal(
        &mut self,
        new: ros2_client::action::NewGoalHandle<ArmGoal>,
        endings: &mut FuturesUnordered<Ending<'a>>,
    ) {
        let Some(goal) = self.arm.get_new_goal(new.clone()) else {
            return;
        };
        let Some(handle) = start(self.arm.accept_goal(new).await.ok(), self.arm).await else {
            return warn!(self.log, "could not accept a trajectory goal");
        };
        match self.sim.follow(trajectory_of(&goal)) {
            Ok(()) => {
                if let Some(old) = self.arm_goal.replace(handle) {
                    let why = "Current goal cancelled due to new incoming action.";
                    let result = arm_result(ArmResult::INVALID_GOAL, why);
                    endings.push(end(self.arm, old, GoalEndStatus::Canceled, result));
                }
            }
            Err(e) => {
                warn!(self.log, "trajectory goal refused: {e}");
                endings.push(end(
                    self.arm,
                    handle,
                    GoalEndStatus::Aborted,
                    follow_result(Err(e)),
                ));
            }
        }
    }

    /// A gripper goal: accepted and started in place of the one under way.
    async fn grip_goal(
        &mut self,
        new: ros2_client::action::NewGoalHandle<GripGoal>,
        endings: &mut FuturesUnordered<Ending<'a>>,
    ) {
        let Some(goal) = self.gripper.get_new_goal(new.clone()) else {
            return;
        };
        let Some(handle) = start(self.gripper.accept_goal(new).await.ok(), self.gripper).await
        else {
            return warn!(self.log, "could not accept a gripper goal");
        };
        self.sim
            .grip(goal.command.position, goal.command.max_effort);
        if let Some(old) = self.grip_goal.replace(handle) {
            let result = self.grip_now();
            endings.push(end(self.gripper, old, GoalEndStatus::Canceled, result));
        }
    }

    /// A cancel of the trajectory under way stops the arm where it is.
    async fn cancel_arm(
        &mut self,
        request: &CancelHandle,
        endings: &mut FuturesUnordered<Ending<'a>>,
    ) {
        if let Some(goal) = canceled(self.arm, request, &mut self.arm_goal).await {
            self.sim.stop();
            let why = "canceled: the arm stopped where it was";
            let result = arm_result(ArmResult::SUCCESSFUL, why);
            endings.push(end(self.arm, goal, GoalEndStatus::Canceled, result));
        }
    }

    /// A cancel of the gripper command under way stops the fingers where they are.
    async fn cancel_grip(
        &mut self,
        request: &CancelHandle,
        endings: &mut FuturesUnordered<Ending<'a>>,
    ) {
        if let Some(goal) = canceled(self.gripper, request, &mut self.grip_goal).await {
            self.sim.stop_gripping();
            let result = self.grip_now();
            endings.push(end(self.gripper, goal, GoalEndStatus::Canceled, result));
        }
    }

    /// How long until the next snapshot is due: as fast as possible while a goal runs, else
    /// a while (nothing moves).
    fn until_due(&self) -> Duration {
        let busy = self.arm_goal.is_some() || self.grip_goal.is_some();
        if !self.pacing.real_time {
            return if busy {
                Duration::ZERO
            } else {
                Duration::from_millis(100)
            };
        }
        let due = (self.sim.cell.steps + self.pacing.steps_per_snapshot) as f64 * self.sim.cell.dt;
        Duration::from_secs_f64(due).saturating_sub(self.start.elapsed())
    }

    /// Steps the world to the next snapshot (real time: to where the wall clock is), ending the
    /// goals that end on the way.
    async fn run_due(&mut self, endings: &mut FuturesUnordered<Ending<'a>>) {
        let busy = self.arm_goal.is_some() || self.grip_goal.is_some();
        let target = match self.pacing.real_time {
            true => (self.start.elapsed().as_secs_f64() / self.sim.cell.dt) as u64,
            false if busy => self.sim.cell.steps + self.pacing.steps_per_snapshot,
            false => return,
        };
        let mut any_ended = false;
        while self.sim.cell.steps < target {
            for ended in self.sim.step() {
                self.ended(ended, endings);
                any_ended = true;
            }
            if self
                .sim
                .cell
                .steps
                .is_multiple_of(self.pacing.steps_per_snapshot)
            {
                self.snapshot();
                self.feedback().await;
            }
            if any_ended && !self.pacing.real_time && !self.busy() {
                break;
            }
        }
        // Where a goal ended, before its result goes out: a client reads the joints there.
        if any_ended {
            self.snapshot();
        }
    }

    fn busy(&self) -> bool {
        self.arm_goal.is_some() || self.grip_goal.is_some()
    }

    /// A fresh table with `objects` laid out (not while a goal runs: the arm is in use).
    fn lay_out(
        &mut self,
        order_id: &str,
        objects: &[String],
        world: &impl Fn(&[String]) -> anyhow::Result<Cell>,
    ) {
        if self.busy() {
            return warn!(self.log, "not laying out {order_id}: a goal is running");
        }
        match world(objects) {
            Ok(cell) => {
                self.sim = SimArm::new(cell);
                info!(self.log, "laid out {order_id}: {} objects", objects.len());
                self.snapshot();
            }
            Err(e) => warn!(self.log, "cannot lay out {order_id}: {e:#}"),
        }
    }

    fn ended(&mut self, ended: Ended, endings: &mut FuturesUnordered<Ending<'a>>) {
        match ended {
            Ended::Follow(outcome) => {
                let Some(goal) = self.arm_goal.take() else {
                    return;
                };
                let status = match outcome {
                    Ok(()) => GoalEndStatus::Succeeded,
                    Err(_) => GoalEndStatus::Aborted,
                };
                endings.push(end(self.arm, goal, status, follow_result(outcome)));
            }
            Ended::Grip(r) => {
                let Some(goal) = self.grip_goal.take() else {
                    return;
                };
                endings.push(end(
                    self.gripper,
                    goal,
                    GoalEndStatus::Succeeded,
                    grip_result(r),
                ));
            }
        }
    }

    /// `/clock`, `/joint_states` (with velocities) and `/tf` now.
    fn snapshot(&self) {
        let frames = self.sim.cell.frames();
        let snapshot = Snapshot {
            time: self.sim.cell.time,
            joint_names: &self.joint_names,
            joint_positions: self.sim.positions(),
            frames: &frames,
        };
        self.out.snapshot(
            &snapshot,
            sim_time(self.sim.cell.time),
            self.sim.velocities(),
        );
    }

    /// Feedback for the goals under way.
    async fn feedback(&self) {
        if let (Some(goal), Some(f)) = (&self.arm_goal, self.sim.following()) {
            let desired = f.desired();
            let at = |k: usize| self.sim.positions()[f.joints()[k]];
            let mut feedback = ArmFeedback {
                joint_names: f
                    .joints()
                    .iter()
                    .map(|&i| self.joint_names[i].clone())
                    .collect(),
                desired: point(
                    desired.iter().map(|s| (s.position, s.velocity)),
                    f.elapsed(),
                ),
                actual: point(
                    (0..desired.len()).map(|k| (at(k), self.sim.velocities()[f.joints()[k]])),
                    f.elapsed(),
                ),
                error: point(
                    desired
                        .iter()
                        .enumerate()
                        .map(|(k, s)| (s.position - at(k), 0.0)),
                    f.elapsed(),
                ),
                ..Default::default()
            };
            feedback.header.stamp = sim_time(self.sim.cell.time);
            drop(self.arm.publish_feedback(goal.clone(), feedback).await);
        }
        if let Some(goal) = &self.grip_goal {
            let r = self.grip_now();
            let feedback = GripFeedback {
                position: r.position,
                effort: r.effort,
                stalled: r.stalled,
                reached_goal: r.reached_goal,
            };
            drop(self.gripper.publish_feedback(goal.clone(), feedback).await);
        }
    }

    /// The gripper's state now, as a result of a command that has not ended.
    fn grip_now(&self) -> GripperResult {
        grip_result(GripResult {
            position: self.sim.finger(),
            effort: 0.0,
            stalled: false,
            reached_goal: false,
        })
    }
}

/// An accepted goal, executing.
async fn start<G, R, F>(
    accepted: Option<ros2_client::action::AcceptedGoalHandle<G>>,
    server: &AsyncActionServer<G, R, F>,
) -> Option<ExecutingGoalHandle<G>>
where
    G: ros2_client::Message + Clone + 'static,
    R: ros2_client::Message + Clone + 'static,
    F: ros2_client::Message + 'static,
{
    server.start_executing_goal(accepted?).await.ok()
}

/// Answers a cancel request: the goal under way, taken, when the request names it.
async fn canceled<G, R, F>(
    server: &AsyncActionServer<G, R, F>,
    request: &CancelHandle,
    under_way: &mut Option<ExecutingGoalHandle<G>>,
) -> Option<ExecutingGoalHandle<G>>
where
    G: ros2_client::Message + Clone + 'static,
    R: ros2_client::Message + Clone + 'static,
    F: ros2_client::Message + 'static,
{
    let goal = under_way.take_if(|g| request.goals().any(|id| id == g.goal_id()));
    let ids: Vec<_> = goal.iter().map(|g| g.goal_id()).collect();
    let _ = server
        .respond_to_cancel_requests(request, ids.into_iter())
        .await;
    goal
}

/// A goal's end: its result, sent when the client asks for it.
fn end<'a, G, R, F>(
    server: &'a AsyncActionServer<G, R, F>,
    goal: ExecutingGoalHandle<G>,
    status: GoalEndStatus,
    result: R,
) -> Ending<'a>
where
    G: ros2_client::Message + Clone + 'static,
    R: ros2_client::Message + Clone + 'static,
    F: ros2_client::Message + 'static,
{
    async move {
        drop(server.send_result_response(goal, status, result).await);
    }
    .boxed_local()
}

/// The goal's joint trajectory in the library's terms (the multi-DOF part and the tolerances
/// aside: the simulated arm is where it is commanded).
fn trajectory_of(goal: &ArmGoal) -> Trajectory {
    let t = &goal.trajectory;
    Trajectory {
        joint_names: t.joint_names.clone(),
        points: t
            .points
            .iter()
            .map(|p| Point {
                positions: p.positions.clone(),
                velocities: p.velocities.clone(),
                accelerations: p.accelerations.clone(),
                time: p.time_from_start.as_secs_f64(),
            })
            .collect(),
    }
}

fn point(values: impl Iterator<Item = (f64, f64)>, time: f64) -> JointTrajectoryPoint {
    let (positions, velocities) = values.unzip();
    JointTrajectoryPoint {
        positions,
        velocities,
        time_from_start: RosDuration::from_secs_f64(time),
        ..Default::default()
    }
}

fn arm_result(error_code: i32, why: &str) -> ArmResult {
    ArmResult {
        error_code,
        error_string: why.to_string(),
    }
}

/// FollowJointTrajectory's result for how a trajectory ended.
fn follow_result(outcome: Result<(), FollowError>) -> ArmResult {
    let code = match &outcome {
        Ok(()) => ArmResult::SUCCESSFUL,
        Err(FollowError::InvalidGoal(_)) => ArmResult::INVALID_GOAL,
        Err(FollowError::InvalidJoints(_)) => ArmResult::INVALID_JOINTS,
        Err(FollowError::PathToleranceViolated(_)) => ArmResult::PATH_TOLERANCE_VIOLATED,
        Err(FollowError::GoalToleranceViolated(_)) => ArmResult::GOAL_TOLERANCE_VIOLATED,
    };
    arm_result(
        code,
        &outcome.err().map(|e| e.to_string()).unwrap_or_default(),
    )
}

fn grip_result(r: GripResult) -> GripperResult {
    GripperResult {
        position: r.position,
        effort: r.effort,
        stalled: r.stalled,
        reached_goal: r.reached_goal,
    }
}
