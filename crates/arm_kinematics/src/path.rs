//! Cartesian moves of the tool-centre point as joint trajectories: the pose along a straight
//! line or an arc round the base on a smooth time law (zero speed at both ends), solved by the
//! IK at a fixed rate, each point with the joints' velocities, checked against the URDF's limits.

use crate::kinematics::{Kinematics, KinematicsError};
use crate::nalgebra::{Translation3, UnitQuaternion, Vector3};
use crate::Pose;
use joint_trajectory::{Limits, Point, Trajectory};

/// Speed limits of the time law.
#[derive(Debug, Clone, Copy)]
pub struct Speeds {
    /// Tool-centre-point speed (m/s), on average over a move.
    pub linear: f64,
    /// Tool rotation and base turn (rad/s), on average.
    pub angular: f64,
}

impl Default for Speeds {
    fn default() -> Self {
        Speeds {
            linear: 0.5,
            angular: 1.5,
        }
    }
}

/// The TCP's way from one pose to another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathKind {
    Line,
    /// Radius, bearing and height interpolated round the vertical axis through `axis`.
    Arc {
        axis: Vector3<f64>,
    },
}

/// One move of the TCP and how long it takes.
#[derive(Debug, Clone)]
pub struct Move {
    pub from: Pose,
    pub to: Pose,
    pub kind: PathKind,
    pub duration: f64,
}

/// Shortest move (s).
const MIN_DURATION: f64 = 0.15;
/// How far (rad) a joint may move between two points: farther is a jump of the IK (another
/// solution branch), not a path.
const MAX_STEP: f64 = 0.2;

impl Move {
    /// The move from `from` to `to` at `speeds`: as long as its length or its turn needs.
    pub fn new(from: Pose, to: Pose, kind: PathKind, speeds: Speeds) -> Move {
        let (length, turn) = match kind {
            PathKind::Line => {
                let d = to.translation.vector - from.translation.vector;
                (d.norm(), 0.0)
            }
            PathKind::Arc { axis } => arc_length(cylindrical(&from, axis), cylindrical(&to, axis)),
        };
        let angle = from.rotation.angle_to(&to.rotation);
        Move {
            from,
            to,
            kind,
            duration: duration(length, angle, turn, speeds),
        }
    }

    /// The TCP's pose `t` s into the move (clamped to its ends).
    pub fn at(&self, t: f64) -> Pose {
        let s = time_law(t / self.duration);
        let rotation = self.from.rotation.slerp(&self.to.rotation, s);
        let (p0, p1) = (self.from.translation.vector, self.to.translation.vector);
        let position = match self.kind {
            PathKind::Line => p0.lerp(&p1, s),
            PathKind::Arc { axis } => {
                let (r0, a0, z0) = cylindrical(&self.from, axis);
                let (r1, a1, z1) = cylindrical(&self.to, axis);
                let (r, a) = (r0 + (r1 - r0) * s, a0 + wrap(a1 - a0) * s);
                Vector3::new(
                    axis.x + r * a.cos(),
                    axis.y + r * a.sin(),
                    z0 + (z1 - z0) * s,
                )
            }
        };
        Pose::from_parts(Translation3::from(position), rotation)
    }

    /// The joint trajectory that follows this move from joints `start` (where the TCP is at
    /// `from`): a point every `1 / rate_hz` s and at the end, each with velocities (zero at the
    /// end), within every joint's position and speed limits (the whole move slowed down where
    /// a joint would be too fast).
    pub fn trajectory(
        &self,
        kinematics: &Kinematics,
        start: &[f64],
        rate_hz: f64,
    ) -> Result<Trajectory, KinematicsError> {
        let steps = (self.duration * rate_hz).ceil().max(1.0) as usize;
        let dt = self.duration / steps as f64;
        let mut q = vec![start.to_vec()];
        for k in 1..=steps {
            let next = kinematics.solve(&self.at(k as f64 * dt), &q[k - 1])?;
            check_step(kinematics, &q[k - 1], &next)?;
            q.push(next);
        }
        // Slowed down as a whole where a joint would be faster than its limit: the same way.
        let dt = dt * speed_ratio(kinematics, &q, dt).max(1.0);
        let points = (1..=steps)
            .map(|k| Point {
                velocities: velocity(&q, k, dt),
                positions: q[k].clone(),
                accelerations: Vec::new(),
                time: k as f64 * dt,
            })
            .collect::<Vec<_>>();
        for p in &points {
            within_limits(kinematics, p)?;
        }
        Ok(Trajectory {
            joint_names: kinematics.joint_names(),
            points,
        })
    }
}

/// How much faster than its speed limit the fastest joint goes with samples `q` `dt` apart
/// (with 2% to spare).
fn speed_ratio(kinematics: &Kinematics, q: &[Vec<f64>], dt: f64) -> f64 {
    let limits: Vec<f64> = kinematics.joints().iter().map(|j| j.max_velocity).collect();
    (1..q.len())
        .flat_map(|k| velocity(q, k, dt).into_iter().zip(limits.clone()))
        .map(|(v, limit)| 1.02 * v.abs() / limit)
        .fold(0.0, f64::max)
}

/// A move of the joints themselves from `from` to `to`, on the same smooth time law, each joint
/// at most half its speed limit on average: a point every `1 / rate_hz` s with velocities.
pub fn joint_move(kinematics: &Kinematics, from: &[f64], to: &[f64], rate_hz: f64) -> Trajectory {
    let joints = kinematics.joints();
    let duration = from
        .iter()
        .zip(to)
        .zip(joints)
        .map(|((a, b), j)| (b - a).abs() / (0.5 * j.max_velocity))
        .fold(MIN_DURATION, f64::max);
    let steps = (duration * rate_hz).ceil().max(1.0) as usize;
    let dt = duration / steps as f64;
    let q: Vec<Vec<f64>> = (0..=steps)
        .map(|k| {
            let s = time_law(k as f64 / steps as f64);
            from.iter().zip(to).map(|(a, b)| a + (b - a) * s).collect()
        })
        .collect();
    Trajectory {
        joint_names: kinematics.joint_names(),
        points: (1..=steps)
            .map(|k| Point {
                velocities: velocity(&q, k, dt),
                positions: q[k].clone(),
                accelerations: Vec::new(),
                time: k as f64 * dt,
            })
            .collect(),
    }
}

/// The joints' velocities at sample `k` of `q` (`dt` apart): central differences, zero at the
/// last sample (the move ends at rest).
fn velocity(q: &[Vec<f64>], k: usize, dt: f64) -> Vec<f64> {
    match q.get(k + 1) {
        None => vec![0.0; q[k].len()],
        Some(next) => next
            .iter()
            .zip(&q[k - 1])
            .map(|(a, b)| (a - b) / (2.0 * dt))
            .collect(),
    }
}

fn check_step(kinematics: &Kinematics, from: &[f64], to: &[f64]) -> Result<(), KinematicsError> {
    for ((a, b), j) in from.iter().zip(to).zip(kinematics.joints()) {
        if (a - b).abs() > MAX_STEP {
            return Err(KinematicsError::NoSolution(format!(
                "{} would jump {:.2} rad between two points of the path",
                j.name,
                (a - b).abs()
            )));
        }
    }
    Ok(())
}

fn within_limits(kinematics: &Kinematics, p: &Point) -> Result<(), KinematicsError> {
    let joints = kinematics.joints().iter();
    for ((j, q), v) in joints.zip(&p.positions).zip(&p.velocities) {
        let limits = Limits {
            lower: j.lower,
            upper: j.upper,
            max_velocity: j.max_velocity,
        };
        limits
            .check(&j.name, *q, Some(*v))
            .map_err(|why| KinematicsError::NoSolution(format!("{why} at {:.3} s", p.time)))?;
    }
    Ok(())
}

/// The length (m) of an arc round the base from `(r0, a0, z0)` to `(r1, a1, z1)` (radius,
/// bearing, height), and how far (rad) the base turns along it.
pub fn arc_length((r0, a0, z0): (f64, f64, f64), (r1, a1, z1): (f64, f64, f64)) -> (f64, f64) {
    let da = wrap(a1 - a0);
    let length = ((r1 - r0).powi(2) + (0.5 * (r0 + r1) * da).powi(2) + (z1 - z0).powi(2)).sqrt();
    (length, da.abs())
}

/// How long (s) a move of `length` m that turns the tool by `angle` and the base by `turn` rad
/// takes at `speeds`: near the base a short arc turns the base far, so its turn is limited like
/// the tool's.
pub fn duration(length: f64, angle: f64, turn: f64, speeds: Speeds) -> f64 {
    (length / speeds.linear)
        .max(angle.max(turn) / speeds.angular)
        .max(MIN_DURATION)
}

/// The share of a move done at the share `s` of its time: smooth, at rest at both ends.
pub fn time_law(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Radius, bearing and height of `p`'s position round the vertical axis through `axis`.
fn cylindrical(p: &Pose, axis: Vector3<f64>) -> (f64, f64, f64) {
    let d = p.translation.vector - axis;
    (
        (d.x * d.x + d.y * d.y).sqrt(),
        d.y.atan2(d.x),
        p.translation.z,
    )
}

/// An angle (rad) in [-pi, pi).
pub fn wrap(a: f64) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    (a + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI
}

/// The TCP pointing straight down with the jaws across bearing `yaw` (as the grasps want it).
pub fn tool_down(yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(0.0, 0.0, yaw)
        * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
}
