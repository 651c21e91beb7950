//! FollowJointTrajectory as the simulated arm's controller serves it: a goal is checked against
//! the arm's joints and the URDF's limits, then followed at physics rate.

use cell_world::cell::ArmJoint;
use joint_trajectory::{self as trajectory, Limits, Point, State, Trajectory};

/// How far (rad or m) a first point at time 0 may be from where the joint is: MoveIt starts a
/// trajectory where the arm stands; farther is a jump no arm makes.
pub const START_TOLERANCE: f64 = 0.01;

/// Why a trajectory goal is refused or ended early: `control_msgs/action/FollowJointTrajectory`'s
/// error codes, each with what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FollowError {
    #[error("{0}")]
    InvalidGoal(String),
    #[error("{0}")]
    InvalidJoints(String),
    #[error("{0}")]
    PathToleranceViolated(String),
    #[error("{0}")]
    GoalToleranceViolated(String),
}

/// A checked goal in progress: the arm joints it moves (indices into the arm's joints, in the
/// trajectory's order), where they started, and the time followed so far.
#[derive(Debug, Clone)]
pub struct Following {
    joints: Vec<usize>,
    start: Vec<State>,
    points: Vec<Point>,
    elapsed: f64,
}

impl Following {
    /// Checks `goal` against `joints` (the arm's movable joints, fingers included: those belong
    /// to the gripper's controller) standing at `now`: every arm joint named once, and nothing
    /// else; every point with a value per joint, within the URDF's limits, at increasing times.
    pub fn new(
        joints: &[ArmJoint],
        now: &[f64],
        goal: Trajectory,
    ) -> Result<Following, FollowError> {
        let order = joint_order(joints, &goal.joint_names)?;
        check_points(joints, &order, &goal)?;
        let start: Vec<State> = order
            .iter()
            .map(|&i| State {
                position: now[i],
                velocity: 0.0,
            })
            .collect();
        if let Some(first) = goal.points.first().filter(|p| p.time <= 0.0) {
            for (k, s) in start.iter().enumerate() {
                if (first.positions[k] - s.position).abs() > START_TOLERANCE {
                    return Err(FollowError::InvalidGoal(format!(
                        "point 0 is at time 0 but {:.4} from where {} is ({:.4})",
                        (first.positions[k] - s.position).abs(),
                        goal.joint_names[k],
                        s.position
                    )));
                }
            }
        }
        Ok(Following {
            joints: order,
            start,
            points: goal.points,
            elapsed: 0.0,
        })
    }

    /// Advances `dt` s and writes the commanded positions into `q` (the arm's joints' order).
    pub fn advance(&mut self, dt: f64, q: &mut [f64]) {
        self.elapsed += dt;
        for (k, &i) in self.joints.iter().enumerate() {
            q[i] = trajectory::sample(&self.start, &self.points, k, self.elapsed).position;
        }
    }

    /// The desired state now, in the trajectory's joint order.
    pub fn desired(&self) -> Vec<State> {
        (0..self.joints.len())
            .map(|k| trajectory::sample(&self.start, &self.points, k, self.elapsed))
            .collect()
    }

    /// The arm joints it moves (indices into the arm's joints), in the trajectory's order.
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// The last point's time has passed.
    pub fn finished(&self) -> bool {
        self.points.last().is_none_or(|p| self.elapsed >= p.time)
    }

    /// Seconds followed so far.
    pub fn elapsed(&self) -> f64 {
        self.elapsed
    }
}

/// Where each of `names` is among the arm's joints; every arm joint (not a finger) named once.
fn joint_order(joints: &[ArmJoint], names: &[String]) -> Result<Vec<usize>, FollowError> {
    let arm: Vec<usize> = (0..joints.len())
        .filter(|&i| !joints[i].is_finger)
        .collect();
    let known = || {
        let names: Vec<&str> = arm.iter().map(|&i| joints[i].name.as_str()).collect();
        names.join(", ")
    };
    let mut order = Vec::with_capacity(names.len());
    for name in names {
        let Some(&i) = arm.iter().find(|&&i| joints[i].name == *name) else {
            return Err(FollowError::InvalidJoints(format!(
                "`{name}` is not a joint of this arm's controller ({})",
                known()
            )));
        };
        if order.contains(&i) {
            return Err(FollowError::InvalidJoints(format!(
                "`{name}` is named twice"
            )));
        }
        order.push(i);
    }
    if let Some(&i) = arm.iter().find(|i| !order.contains(i)) {
        return Err(FollowError::InvalidJoints(format!(
            "the goal leaves out `{}`: it must name every joint ({})",
            joints[i].name,
            known()
        )));
    }
    Ok(order)
}

/// Every point: one finite value per joint, within the joint's limits; times increasing.
fn check_points(
    joints: &[ArmJoint],
    order: &[usize],
    goal: &Trajectory,
) -> Result<(), FollowError> {
    let bad = |k: usize, why: String| Err(FollowError::InvalidGoal(format!("point {k}: {why}")));
    if goal.points.is_empty() {
        return Err(FollowError::InvalidGoal(
            "the trajectory has no points".into(),
        ));
    }
    let mut last_time = f64::NEG_INFINITY;
    for (k, p) in goal.points.iter().enumerate() {
        let n = order.len();
        if p.positions.len() != n {
            return bad(k, format!("{} positions for {n} joints", p.positions.len()));
        }
        for (what, values) in [
            ("velocities", &p.velocities),
            ("accelerations", &p.accelerations),
        ] {
            if !values.is_empty() && values.len() != n {
                return bad(k, format!("{} {what} for {n} joints", values.len()));
            }
        }
        let all = p
            .positions
            .iter()
            .chain(&p.velocities)
            .chain(&p.accelerations);
        if !p.time.is_finite() || all.clone().any(|v| !v.is_finite()) {
            return bad(k, "a value or its time is not a number".into());
        }
        if p.time < 0.0 || p.time <= last_time {
            return bad(k, format!("time {:.4} s does not increase", p.time));
        }
        last_time = p.time;
        for (slot, &i) in order.iter().enumerate() {
            let j = &joints[i];
            let limits = Limits {
                lower: j.lower,
                upper: j.upper,
                max_velocity: j.max_velocity,
            };
            let v = p.velocities.get(slot).copied();
            limits
                .check(&j.name, p.positions[slot], v)
                .or_else(|why| bad(k, why))?;
        }
    }
    Ok(())
}
