//! Joint trajectories as `trajectory_msgs/JointTrajectory` carries them, without DDS or physics, and the positions and
//! velocities between their points as ros2_control's joint_trajectory_controller interpolates
//! them: linear with positions only, cubic with velocities, quintic with accelerations too.

/// One waypoint: a value per joint of the trajectory (velocities and accelerations may be empty).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Point {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
    /// Seconds from the trajectory's start.
    pub time: f64,
}

/// A joint trajectory: the joints it moves and its waypoints.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<Point>,
}

/// A joint's limits, as the URDF's `<limit>` gives them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub lower: f64,
    pub upper: f64,
    /// Speed limit (rad/s or m/s).
    pub max_velocity: f64,
}

impl Limits {
    /// Whether joint `name` may be at `position` moving at `velocity` (when given); `Err` says
    /// which limit it passes.
    pub fn check(&self, name: &str, position: f64, velocity: Option<f64>) -> Result<(), String> {
        let q = position;
        if q < self.lower - 1e-9 || q > self.upper + 1e-9 {
            return Err(format!(
                "{name} at {q:.4} is past its limits [{:.4}, {:.4}]",
                self.lower, self.upper
            ));
        }
        match velocity {
            Some(v) if v.abs() > self.max_velocity + 1e-9 => Err(format!(
                "{name} at {:.4}/s is faster than its limit {:.4}/s",
                v.abs(),
                self.max_velocity
            )),
            _ => Ok(()),
        }
    }
}

/// One joint's state at a time: position and velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub position: f64,
    pub velocity: f64,
}

/// Joint `j`'s state at `t` s: from `start` (at time 0) to the first point, then between points;
/// after the last point, its position held.
pub fn sample(start: &[State], points: &[Point], j: usize, t: f64) -> State {
    let Some(last) = points.last() else {
        return State {
            velocity: 0.0,
            ..start[j]
        };
    };
    if t >= last.time {
        return State {
            position: last.positions[j],
            velocity: 0.0,
        };
    }
    let k = points.iter().position(|p| p.time > t).unwrap_or(0);
    let (from, t0) = match k {
        0 => (Knot::of_state(start[j]), 0.0),
        _ => (Knot::of(&points[k - 1], j), points[k - 1].time),
    };
    let to = Knot::of(&points[k], j);
    segment(from, to, points[k].time - t0, t - t0)
}

/// One end of a segment: position, and velocity and acceleration when given.
#[derive(Debug, Clone, Copy)]
struct Knot {
    p: f64,
    v: Option<f64>,
    a: Option<f64>,
}

impl Knot {
    fn of(point: &Point, j: usize) -> Knot {
        Knot {
            p: point.positions[j],
            v: point.velocities.get(j).copied(),
            a: point.accelerations.get(j).copied(),
        }
    }

    fn of_state(s: State) -> Knot {
        Knot {
            p: s.position,
            v: Some(s.velocity),
            a: Some(0.0),
        }
    }
}

/// The state `t` s into a segment of `span` s between two knots.
fn segment(from: Knot, to: Knot, span: f64, t: f64) -> State {
    if span <= 0.0 {
        return State {
            position: to.p,
            velocity: 0.0,
        };
    }
    let coefficients = match (from.v, to.v, from.a, to.a) {
        (Some(v0), Some(v1), Some(a0), Some(a1)) => quintic(from.p, v0, a0, to.p, v1, a1, span),
        (Some(v0), Some(v1), _, _) => cubic(from.p, v0, to.p, v1, span),
        _ => [from.p, (to.p - from.p) / span, 0.0, 0.0, 0.0, 0.0],
    };
    let position = coefficients.iter().rev().fold(0.0, |acc, c| acc * t + c);
    let velocity = coefficients
        .iter()
        .enumerate()
        .skip(1)
        .rev()
        .fold(0.0, |acc, (n, c)| acc * t + n as f64 * c);
    State { position, velocity }
}

/// Polynomial coefficients (constant first) of the cubic through two positions and velocities.
fn cubic(p0: f64, v0: f64, p1: f64, v1: f64, t: f64) -> [f64; 6] {
    let d = p1 - p0;
    let c2 = (3.0 * d - (2.0 * v0 + v1) * t) / (t * t);
    let c3 = (-2.0 * d + (v0 + v1) * t) / (t * t * t);
    [p0, v0, c2, c3, 0.0, 0.0]
}

/// Polynomial coefficients (constant first) of the quintic through two positions, velocities
/// and accelerations.
fn quintic(p0: f64, v0: f64, a0: f64, p1: f64, v1: f64, a1: f64, t: f64) -> [f64; 6] {
    let (t2, t3) = (t * t, t * t * t);
    let (t4, t5) = (t3 * t, t3 * t2);
    let d = p1 - p0;
    let c3 = (20.0 * d - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t2) / (2.0 * t3);
    let c4 = (-30.0 * d + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t2) / (2.0 * t4);
    let c5 = (12.0 * d - 6.0 * (v1 + v0) * t - (a0 - a1) * t2) / (2.0 * t5);
    [p0, v0, a0 / 2.0, c3, c4, c5]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(p: f64, v: Option<f64>, a: Option<f64>, time: f64) -> Point {
        Point {
            positions: vec![p],
            velocities: v.into_iter().collect(),
            accelerations: a.into_iter().collect(),
            time,
        }
    }

    const REST: [State; 1] = [State {
        position: 0.0,
        velocity: 0.0,
    }];

    #[test]
    fn positions_only_are_joined_by_straight_lines() {
        let points = [point(1.0, None, None, 2.0), point(3.0, None, None, 3.0)];
        let s = sample(&REST, &points, 0, 1.0);
        assert!((s.position - 0.5).abs() < 1e-12 && (s.velocity - 0.5).abs() < 1e-12);
        let s = sample(&REST, &points, 0, 2.5);
        assert!((s.position - 2.0).abs() < 1e-12 && (s.velocity - 2.0).abs() < 1e-12);
    }

    #[test]
    fn velocities_give_a_cubic_that_meets_every_point_at_its_speed() {
        let points = [
            point(1.0, Some(0.5), None, 2.0),
            point(2.0, Some(0.0), None, 4.0),
        ];
        let s = sample(&REST, &points, 0, 2.0 - 1e-9);
        assert!((s.position - 1.0).abs() < 1e-6 && (s.velocity - 0.5).abs() < 1e-6);
        let s = sample(&REST, &points, 0, 4.0 - 1e-9);
        assert!((s.position - 2.0).abs() < 1e-6 && s.velocity.abs() < 1e-6);
        // It starts from rest.
        assert!(sample(&REST, &points, 0, 1e-9).velocity.abs() < 1e-6);
    }

    #[test]
    fn accelerations_give_a_quintic_with_those_ends() {
        let to = point(1.0, Some(0.0), Some(0.0), 1.0);
        let ends = segment(Knot::of_state(REST[0]), Knot::of(&to, 0), 1.0, 0.5);
        // The minimum-jerk profile: half way at mid time, at its top speed 15/8.
        assert!((ends.position - 0.5).abs() < 1e-12, "{ends:?}");
        assert!((ends.velocity - 1.875).abs() < 1e-12, "{ends:?}");
    }

    #[test]
    fn a_joint_past_its_position_or_speed_limit_is_named() {
        let limits = Limits {
            lower: -1.0,
            upper: 1.0,
            max_velocity: 2.0,
        };
        assert_eq!(limits.check("elbow", 0.5, Some(-1.5)), Ok(()));
        assert!(limits
            .check("elbow", 1.2, None)
            .is_err_and(|e| e.contains("elbow at 1.2")));
        assert!(limits
            .check("elbow", 0.0, Some(2.5))
            .is_err_and(|e| e.contains("faster")));
    }

    #[test]
    fn after_the_last_point_its_position_is_held() {
        let points = [point(1.0, None, None, 1.0)];
        let s = sample(&REST, &points, 0, 7.0);
        assert_eq!((s.position, s.velocity), (1.0, 0.0));
    }
}
