//! The executive's controllers over DDS: FollowJointTrajectory and GripperCommand goals, the
//! latest `/joint_states` and `/tf`.

use arm_executive::controllers::Gripped;
use arm_executive::{Controllers, Seen, Stopped};
use arm_kinematics::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use arm_kinematics::Pose;
use cell_runtime::call::within;
use joint_trajectory::Trajectory;
use packing_msgs::builtin_interfaces::Duration as RosDuration;
use packing_msgs::control_msgs::action::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
    GripperCommandFeedback, GripperCommandGoal, GripperCommandResult,
};
use packing_msgs::control_msgs::GripperCommand;
use packing_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use packing_msgs::{sensor_msgs, tf2_msgs};
use ros2_client::action::ActionClient;
use ros2_client::Subscription;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pub type ArmClient = ActionClient<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;
pub type GripClient =
    ActionClient<GripperCommandGoal, GripperCommandResult, GripperCommandFeedback>;

/// The arm's controllers and what the cell shows, over DDS.
pub struct OverDds<'a> {
    pub arm: &'a ArmClient,
    pub gripper: &'a GripClient,
    pub joint_states: &'a Subscription<sensor_msgs::JointState>,
    pub tf: &'a Subscription<tf2_msgs::TFMessage>,
    /// The arm's joints (the controller's), for a hold.
    pub joint_names: Vec<String>,
    pub timeout: Duration,
    pub stopping: &'a AtomicBool,
    pub seen: Seen,
}

impl OverDds<'_> {
    fn check_stopping(&self) -> Result<(), Stopped> {
        match self.stopping.load(Ordering::Relaxed) {
            true => Err(Stopped::Lost(
                "interrupted: the executor was asked to stop".into(),
            )),
            false => Ok(()),
        }
    }

    /// Reads what has come in: the latest joints, and the latest pose of every frame.
    fn take_in(&mut self) {
        while let Ok(Some((js, _))) = self.joint_states.take() {
            self.seen.joints = js.name.into_iter().zip(js.position).collect();
        }
        while let Ok(Some((tf, _))) = self.tf.take() {
            for t in tf.transforms {
                let pose = pose_of(&t.transform);
                match self
                    .seen
                    .frames
                    .iter_mut()
                    .find(|(id, _)| *id == t.child_frame_id)
                {
                    Some(slot) => slot.1 = pose,
                    None => self.seen.frames.push((t.child_frame_id, pose)),
                }
            }
        }
    }

    /// Waits (a little) until `/joint_states` shows the arm at `q`, after a goal that ended there.
    fn settle_on(&mut self, q: &[f64]) {
        for _ in 0..50 {
            self.take_in();
            let now = self.seen.joint_values(&self.joint_names);
            if now.is_some_and(|now| now.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-6)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

impl Controllers for OverDds<'_> {
    fn follow(&mut self, trajectory: Trajectory) -> Result<(), Stopped> {
        self.check_stopping()?;
        let end = trajectory.points.last().map(|p| p.positions.clone());
        let goal = FollowJointTrajectoryGoal {
            trajectory: JointTrajectory {
                joint_names: trajectory.joint_names,
                points: trajectory.points.iter().map(point_msg).collect(),
                ..Default::default()
            },
            ..Default::default()
        };
        let result = result_of(self.arm, goal, self.timeout, "trajectory")?;
        match result.error_code {
            FollowJointTrajectoryResult::SUCCESSFUL => {
                self.settle_on(&end.unwrap_or_default());
                Ok(())
            }
            FollowJointTrajectoryResult::PATH_TOLERANCE_VIOLATED
            | FollowJointTrajectoryResult::GOAL_TOLERANCE_VIOLATED => {
                std::thread::sleep(Duration::from_millis(50));
                self.take_in();
                Err(Stopped::Blocked(result.error_string))
            }
            _ => Err(Stopped::Refused(result.error_string)),
        }
    }

    fn grip(&mut self, position: f64, max_effort: f64) -> Result<Gripped, Stopped> {
        self.check_stopping()?;
        let goal = GripperCommandGoal {
            command: GripperCommand {
                position,
                max_effort,
            },
        };
        let r = result_of(self.gripper, goal, self.timeout, "gripper")?;
        Ok(Gripped {
            position: r.position,
            stalled: r.stalled,
            reached_goal: r.reached_goal,
        })
    }

    /// A hold: a trajectory to where the arm is (the simulated world steps while a goal runs).
    fn wait(&mut self, seconds: f64) -> Result<(), Stopped> {
        self.take_in();
        let here = self
            .seen
            .joint_values(&self.joint_names)
            .ok_or_else(|| Stopped::Lost("no joint states".into()))?;
        let hold = Trajectory {
            joint_names: self.joint_names.clone(),
            points: vec![joint_trajectory::Point {
                velocities: vec![0.0; here.len()],
                positions: here,
                accelerations: Vec::new(),
                time: seconds,
            }],
        };
        self.follow(hold)
    }

    fn see(&mut self) -> Seen {
        self.take_in();
        self.seen.clone()
    }
}

/// Sends `goal` (a `what` goal) and waits at most `timeout` for its result.
fn result_of<G, R, F>(
    client: &ActionClient<G, R, F>,
    goal: G,
    timeout: Duration,
    what: &str,
) -> Result<R, Stopped>
where
    G: ros2_client::Message + Clone + 'static,
    R: ros2_client::Message + Clone + 'static,
    F: ros2_client::Message + 'static,
{
    let result = within(timeout, async {
        let (id, answer) = client
            .async_send_goal(goal)
            .await
            .map_err(|e| format!("{e:?}"))?;
        if !answer.accepted {
            return Err(format!("the {what} goal was rejected"));
        }
        client
            .async_request_result(id)
            .await
            .map_err(|e| format!("{e:?}"))
    });
    match result {
        None => Err(Stopped::Lost(format!("no {what} result in time"))),
        Some(Err(e)) => Err(Stopped::Refused(e)),
        Some(Ok((_, r))) => Ok(r),
    }
}

fn point_msg(p: &joint_trajectory::Point) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: p.positions.clone(),
        velocities: p.velocities.clone(),
        accelerations: p.accelerations.clone(),
        effort: Vec::new(),
        time_from_start: RosDuration::from_secs_f64(p.time),
    }
}

fn pose_of(t: &packing_msgs::geometry_msgs::Transform) -> Pose {
    let (p, q) = (&t.translation, &t.rotation);
    Pose::from_parts(
        Translation3::new(p.x, p.y, p.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}
