//! The simulated arm as its controllers see it: joint positions commanded every physics step
//! from the trajectory being followed and the gripper command, the world stepped after them.

use crate::follow::{FollowError, Following};
use crate::gripper::{self, GripResult, Gripping};
use arm_motion::{grasp, motion};
use cell_world::cell::{Cell, GRAVITY};
use cell_world::loads::LoadMonitor;
use joint_trajectory::Trajectory;
use rapier3d::prelude::ImpulseJointHandle;

/// Most force (N) beyond its own weight a held object may be pushed up with before the arm
/// stops: a force-limited arm, as a wrist sensor gives it.
pub const PRESS_LIMIT: f64 = 1.0;

/// What a physics step ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ended {
    /// The trajectory: followed to its end, or stopped.
    Follow(Result<(), FollowError>),
    Grip(GripResult),
}

/// The arm, its gripper and the world they move in.
pub struct SimArm {
    pub cell: Cell,
    pub monitor: LoadMonitor,
    /// Commanded (and, the arm being stiff, actual) joint positions and velocities, in
    /// `cell.arm.joints` order.
    q: Vec<f64>,
    velocity: Vec<f64>,
    follow: Option<Following>,
    grip: Option<Gripping>,
    /// The object the fingers hold, and its joint to the TCP.
    held: Option<(usize, ImpulseJointHandle)>,
}

impl SimArm {
    /// The arm at home over `cell`'s table.
    pub fn new(mut cell: Cell) -> SimArm {
        motion::go_home(&mut cell);
        let q = motion::joint_positions(&cell);
        SimArm {
            monitor: LoadMonitor::new(&cell),
            velocity: vec![0.0; q.len()],
            q,
            cell,
            follow: None,
            grip: None,
            held: None,
        }
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.cell
            .arm
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    pub fn positions(&self) -> &[f64] {
        &self.q
    }

    pub fn velocities(&self) -> &[f64] {
        &self.velocity
    }

    /// The object held, if any.
    pub fn held(&self) -> Option<usize> {
        self.held.map(|(i, _)| i)
    }

    /// Starts following `goal` from where the arm is, in place of any trajectory under way.
    pub fn follow(&mut self, goal: Trajectory) -> Result<(), FollowError> {
        self.follow = Some(Following::new(&self.cell.arm.joints, &self.q, goal)?);
        Ok(())
    }

    /// The trajectory under way.
    pub fn following(&self) -> Option<&Following> {
        self.follow.as_ref()
    }

    /// Stops the arm where it is (a cancel).
    pub fn stop(&mut self) {
        self.follow = None;
    }

    /// Starts moving the fingers to `position` (each finger's opening, m, clamped to the URDF's
    /// range), in place of any gripper command under way. Opening lets go of what they hold.
    pub fn grip(&mut self, position: f64, max_effort: f64) {
        let (lower, upper) = self.finger_range();
        let target = position.clamp(lower, upper);
        if target > self.finger() {
            self.let_go();
        }
        self.grip = Some(Gripping { target, max_effort });
    }

    /// Stops the fingers where they are.
    pub fn stop_gripping(&mut self) {
        self.grip = None;
    }

    /// One physics step: the joints move to where the trajectory and the gripper command them,
    /// then the world steps. Returns what ended.
    pub fn step(&mut self) -> Vec<Ended> {
        let dt = self.cell.dt;
        let mut q = self.q.clone();
        if let Some(f) = &mut self.follow {
            f.advance(dt, &mut q);
        }
        let mut ended = Vec::new();
        if let Some(g) = self.grip {
            let finger = self.close_fingers(g, dt, &mut ended);
            for (slot, j) in q.iter_mut().zip(&self.cell.arm.joints) {
                if j.is_finger {
                    *slot = finger;
                }
            }
        }
        motion::drive_joints(&mut self.cell, &q);
        self.cell.step();
        self.monitor.update(&self.cell);
        for ((v, new), old) in self.velocity.iter_mut().zip(&q).zip(&self.q) {
            *v = (new - old) / dt;
        }
        self.q = q;
        if let Some(end) = self.trajectory_end() {
            self.follow = None;
            ended.push(Ended::Follow(end));
        }
        ended
    }

    /// The fingers' opening after this step of `g`; a stall or arrival ends the command.
    fn close_fingers(&mut self, g: Gripping, dt: f64, ended: &mut Vec<Ended>) -> f64 {
        let speed = self.finger_speed();
        let now = self.finger();
        let mut next = g.advance(now, speed * dt);
        let closing = next < now;
        let mut stalled = closing && self.held.is_some();
        if closing && self.held.is_none() {
            if let Some((i, contact)) = gripper::between_the_jaws(&self.cell, now, None) {
                if next <= contact {
                    next = contact;
                    let (joint, _) = grasp::attach(&mut self.cell, i);
                    self.held = Some((i, joint));
                    stalled = true;
                }
            }
        }
        if stalled {
            next = now.max(next);
        }
        if stalled || (next - g.target).abs() <= gripper::REACHED {
            self.grip = None;
            ended.push(Ended::Grip(g.result(next, stalled)));
        }
        next
    }

    /// The trajectory's end this step: followed to the last point, or stopped by what the held
    /// object is pushed against.
    fn trajectory_end(&self) -> Option<Result<(), FollowError>> {
        let f = self.follow.as_ref()?;
        if let Some((i, _)) = self.held {
            let weight = self.cell.objects[i].spec.mass * GRAVITY;
            let push = upward_push(&self.cell, i);
            if push > weight + PRESS_LIMIT {
                return Some(Err(FollowError::PathToleranceViolated(format!(
                    "stopped after {:.3} s: the held {} is pushed up with {push:.1} N (its weight {weight:.1} N)",
                    f.elapsed(),
                    self.cell.objects[i].id
                ))));
            }
        }
        f.finished().then_some(Ok(()))
    }

    fn let_go(&mut self) {
        if let Some((i, joint)) = self.held.take() {
            grasp::release(&mut self.cell, i, joint);
        }
    }

    /// Each finger's opening now (m).
    pub fn finger(&self) -> f64 {
        let fingers = self.cell.arm.joints.iter().zip(&self.q);
        fingers
            .filter(|(j, _)| j.is_finger)
            .map(|(_, q)| *q)
            .next()
            .unwrap_or(0.0)
    }

    fn finger_range(&self) -> (f64, f64) {
        let finger = self.cell.arm.joints.iter().find(|j| j.is_finger);
        finger.map_or((0.0, 0.0), |j| (j.lower, j.upper))
    }

    fn finger_speed(&self) -> f64 {
        let finger = self.cell.arm.joints.iter().find(|j| j.is_finger);
        finger.map_or(0.0, |j| j.max_velocity)
    }
}

/// The net upward force (N) of the contacts on object `i`.
fn upward_push(cell: &Cell, i: usize) -> f64 {
    let c = cell.objects[i].collider;
    let pairs = cell.world.narrow_phase.contact_pairs_with(c);
    pairs
        .filter(|pair| pair.has_any_active_contact())
        .map(|pair| {
            // total_impulse() pushes collider2 along the normal out of collider1.
            let on_2 = pair.total_impulse();
            let on_i = if pair.collider2 == c { on_2 } else { -on_2 };
            on_i.z as f64 / cell.dt
        })
        .sum()
}

#[cfg(test)]
mod tests;
