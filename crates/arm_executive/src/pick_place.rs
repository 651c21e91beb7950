//! Packing one object through the controllers, where the placer's answer says.

use crate::controllers::{Controllers, Stopped};
use crate::seen::resting;
use arm_kinematics::nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use arm_kinematics::{Kinematics, KinematicsError, Move, PathKind, Pose, Speeds};
use packing_msgs::geometry_msgs;
use packing_msgs::srv::PlaceObjectResponse;

/// Why an object could not be packed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PickPlaceError {
    /// No joints reach a pose of the way, or a controller refused a trajectory.
    #[error("cannot reach {what}: {why}")]
    Unreachable { what: String, why: String },
    /// The arm stopped on the way: what it holds pressed on something.
    #[error("the arm stopped: {0}")]
    Blocked(String),
    /// What it held was pressed on something on the way and let go there.
    #[error("let go on the way: {0}")]
    Dropped(String),
    /// The gripper closed on nothing.
    #[error("the gripper closed on nothing at {0}")]
    NotGrasped(String),
    /// The answer has no approach (three TCP waypoints) to carry it in by.
    #[error("the placer's answer has no approach")]
    NoApproach,
    /// A controller did not answer, or the node is stopping.
    #[error("{0}")]
    Lost(String),
}

/// Force (N) the gripper closes with.
pub const GRIP_EFFORT: f64 = 20.0;
/// How much wider (m) than the object each finger opens to go round it.
const JAW_MARGIN: f64 = 0.015;
/// Widest finger opening (m).
const FINGER_MAX: f64 = 0.075;
/// How far in towards the base (m from its axis) the arm turns round with what it carries.
pub const TURN_RADIUS: f64 = 0.36;

/// How the executive moves the arm.
pub struct PickPlace<'a> {
    pub kinematics: &'a Kinematics,
    pub speeds: Speeds,
    /// Points a second of the trajectories it sends.
    pub rate_hz: f64,
}

impl PickPlace<'_> {
    /// Packs the object lying at body pose `pose` (world, as it rests) where `answer` (a
    /// placement in the world frame, no regrasp) puts it: `what` is its frame on `/tf`; the TCP
    /// carries it at least as high as `clear` (world z) where it reaches that high. A grasp that closes on nothing ends
    /// with the gripper open, above where it was; one pressed on something on the way is let go
    /// there.
    pub fn pack(
        &self,
        arm: &mut dyn Controllers,
        pose: &Pose,
        answer: &PlaceObjectResponse,
        what: &str,
        clear: f64,
    ) -> Result<(), PickPlaceError> {
        let [turn, above, release] = match answer.approach.as_slice() {
            [a, b, c] => [pose_of(a), pose_of(b), pose_of(c)],
            _ => return Err(PickPlaceError::NoApproach),
        };
        self.unwind(arm, what)?;
        let mut grasp = pose * pose_of(&answer.grasp);
        let (mut turn, mut above, mut release) = (turn, above, release);
        // Of the two ways the jaws close on it, the one the wrist turns less to; held so, it
        // is let go so too.
        let here = self.tcp(arm, what)?;
        if yaw_between(&here, &grasp).abs() > std::f64::consts::FRAC_PI_2 {
            for p in [&mut grasp, &mut turn, &mut above, &mut release] {
                *p *= UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::PI);
            }
        }
        let open = (answer.finger_opening + JAW_MARGIN).min(FINGER_MAX);
        let low = above.translation.z.max(turn.translation.z);
        // Over everything, where the arm reaches that high above the object.
        let q = self.joints(arm, what)?;
        let reaches = |z: f64| self.kinematics.solve(&raised(&grasp, z), &q).is_ok();
        let carry = if clear > low && reaches(clear) {
            clear
        } else {
            low
        };
        self.grip(arm, open, what)?;
        self.go(arm, raised(&here, carry), PathKind::Line, what)?;
        self.go(arm, raised(&grasp, carry), self.arc(), what)?;
        // Where it lies now (the arm passing by may have rolled it): the grasp follows it.
        if let Some(now) = arm.see().frame(what) {
            let moved = resting(&now) * pose.inverse();
            grasp = moved * grasp;
        }
        self.go(arm, raised(&grasp, carry), PathKind::Line, what)?;
        self.go(arm, grasp, PathKind::Line, what)?;
        if !self.grip(arm, 0.0, what)?.stalled {
            self.grip(arm, open, what)?;
            self.go(arm, raised(&grasp, carry), PathKind::Line, what)?;
            return Err(PickPlaceError::NotGrasped(what.to_string()));
        }
        // Pressed on something on the way (a neighbour it brushed): let go there.
        let way = [
            (raised(&grasp, carry), PathKind::Line),
            (self.drawn_in(&raised(&grasp, carry)), PathKind::Line),
            (turn, self.arc()),
            (above, PathKind::Line),
        ];
        for (to, kind) in way {
            if let Err(PickPlaceError::Blocked(why)) = self.go(arm, to, kind, what) {
                self.grip(arm, open, what)?;
                return Err(PickPlaceError::Dropped(why));
            }
        }
        // Stopped on what is below (a pile that moved since the plan): let go there.
        match self.go(arm, release, PathKind::Line, what) {
            Ok(()) | Err(PickPlaceError::Blocked(_)) => {}
            Err(PickPlaceError::Lost(e)) => return Err(PickPlaceError::Lost(e)),
            Err(e) => {
                self.grip(arm, open, what)?;
                return Err(PickPlaceError::Dropped(e.to_string()));
            }
        }
        self.grip(arm, open, what)?;
        // Back out, as far as the arm gets: the next move starts from where it is.
        let here = self.tcp(arm, what)?;
        for (to, kind) in [
            (raised(&here, above.translation.z), PathKind::Line),
            (turn, PathKind::Line),
        ] {
            if let Err(PickPlaceError::Lost(e)) = self.go(arm, to, kind, what) {
                return Err(PickPlaceError::Lost(e));
            }
        }
        Ok(())
    }

    /// Turns each joint wound more than half a turn past zero back by a whole turn, where its
    /// limits allow: the same pose, and room to turn on (a wrist that followed one grasp after
    /// another would reach its limit).
    fn unwind(&self, arm: &mut dyn Controllers, what: &str) -> Result<(), PickPlaceError> {
        let q = self.joints(arm, what)?;
        let tau = 2.0 * std::f64::consts::PI;
        let back: Vec<f64> = q
            .iter()
            .zip(self.kinematics.joints())
            .map(|(&v, j)| match v {
                v if v > tau / 2.0 && v - tau >= j.lower => v - tau,
                v if v < -tau / 2.0 && v + tau <= j.upper => v + tau,
                v => v,
            })
            .collect();
        if back == q {
            return Ok(());
        }
        let trajectory = arm_kinematics::path::joint_move(self.kinematics, &q, &back, self.rate_hz);
        arm.follow(trajectory).map_err(|e| match e {
            Stopped::Lost(e) => PickPlaceError::Lost(e),
            e => PickPlaceError::Unreachable {
                what: format!("the wrist unwound before {what}"),
                why: e.to_string(),
            },
        })
    }

    /// Moves the TCP from where it is to `to` along `kind`.
    fn go(
        &self,
        arm: &mut dyn Controllers,
        to: Pose,
        kind: PathKind,
        what: &str,
    ) -> Result<(), PickPlaceError> {
        let q = self.joints(arm, what)?;
        let from = self.kinematics.tcp(&q).map_err(|e| unreachable(what, e))?;
        let mv = Move::new(from, to, kind, self.speeds);
        let trajectory = mv
            .trajectory(self.kinematics, &q, self.rate_hz)
            .map_err(|e| unreachable(what, e))?;
        arm.follow(trajectory).map_err(|e| match e {
            Stopped::Lost(e) => PickPlaceError::Lost(e),
            Stopped::Blocked(e) => PickPlaceError::Blocked(e),
            Stopped::Refused(why) => PickPlaceError::Unreachable {
                what: what.to_string(),
                why,
            },
        })
    }

    fn grip(
        &self,
        arm: &mut dyn Controllers,
        position: f64,
        what: &str,
    ) -> Result<crate::controllers::Gripped, PickPlaceError> {
        arm.grip(position, GRIP_EFFORT).map_err(|e| match e {
            Stopped::Lost(e) => PickPlaceError::Lost(e),
            e => PickPlaceError::Unreachable {
                what: format!("the gripper at {what}"),
                why: e.to_string(),
            },
        })
    }

    /// The arm's joints as `/joint_states` last showed them.
    fn joints(&self, arm: &mut dyn Controllers, what: &str) -> Result<Vec<f64>, PickPlaceError> {
        let names = self.kinematics.joint_names();
        arm.see()
            .joint_values(&names)
            .ok_or_else(|| PickPlaceError::Lost(format!("no joint states before {what}")))
    }

    fn tcp(&self, arm: &mut dyn Controllers, what: &str) -> Result<Pose, PickPlaceError> {
        let q = self.joints(arm, what)?;
        self.kinematics.tcp(&q).map_err(|e| unreachable(what, e))
    }

    /// An arc round the arm's base.
    fn arc(&self) -> PathKind {
        PathKind::Arc {
            axis: self.kinematics.mount().translation.vector,
        }
    }

    /// `p` drawn in towards the base to [`TURN_RADIUS`] on its bearing, at its height.
    fn drawn_in(&self, p: &Pose) -> Pose {
        let axis: Vector3<f64> = self.kinematics.mount().translation.vector;
        let d = p.translation.vector - axis;
        let r = (d.x * d.x + d.y * d.y).sqrt().max(1e-9);
        let scale = TURN_RADIUS.min(r) / r;
        let at = Vector3::new(axis.x + d.x * scale, axis.y + d.y * scale, p.translation.z);
        Pose::from_parts(Translation3::from(at), p.rotation)
    }
}

fn unreachable(what: &str, e: KinematicsError) -> PickPlaceError {
    PickPlaceError::Unreachable {
        what: what.to_string(),
        why: e.to_string(),
    }
}

/// How far (rad) the tool turns about the vertical from `a` to `b` (both pointing down).
fn yaw_between(a: &Pose, b: &Pose) -> f64 {
    let yaw = |p: &Pose| {
        let x = p.rotation * Vector3::x();
        x.y.atan2(x.x)
    };
    arm_kinematics::path::wrap(yaw(b) - yaw(a))
}

/// `p` at world height `z` (never lower than it is).
fn raised(p: &Pose, z: f64) -> Pose {
    let mut out = *p;
    out.translation.z = z.max(p.translation.z);
    out
}

/// A pose message as a pose.
pub fn pose_of(p: &geometry_msgs::Pose) -> Pose {
    let (t, q) = (&p.position, &p.orientation);
    Pose::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}
