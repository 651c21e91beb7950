//! The arm's reach with the tool pointing down, and the gripper's sizes: what the layout, the
//! placement and the motion all ask (from the UR5 link lengths of `urdf/arm.urdf`).

use rapier3d::math::{Pose, Real, Rotation, Vector};

/// Where the arm's base stands (the cell's mount pose): all reach needs of a cell.
pub trait Mount {
    fn mount(&self) -> Pose;
}

impl<T: Mount + ?Sized> Mount for &T {
    fn mount(&self) -> Pose {
        (**self).mount()
    }
}

/// How deep (m) the finger tips reach below the object's top at most.
pub const GRASP_DEPTH: f64 = 0.03;

/// Widest finger opening (m, each finger; the URDF limit).
pub const FINGER_MAX: f64 = 0.075;

/// Tool orientation pointing straight down with the jaws closing along `yaw` + 90 degrees
/// (tool y axis at bearing `yaw` + pi/2 ... i.e. the jaw line is perpendicular to `yaw`).
pub fn tool_down(yaw: f64) -> Rotation {
    Rotation::from_rotation_z(yaw as Real) * Rotation::from_rotation_x(std::f32::consts::PI)
}

/// The arm's reach with the tool pointing down, from `urdf/arm.urdf` (UR5 link lengths): the
/// shoulder's height over the base, the wrist's sideways offset from the arm's plane, how far the
/// first wrist joint is above the TCP, and the longest shoulder-to-wrist distance (upper arm plus
/// forearm, less 2 cm so the elbow is never straight).
const SHOULDER_Z: f64 = 0.089159;
const WRIST_OFFSET: f64 = 0.13585 - 0.1197 + 0.093;
const WRIST_ABOVE_TCP: f64 = 0.09465 + 0.0823 + 0.14;
const REACH: f64 = 0.425 + 0.39225 - 0.02;

/// How far (m) below the highest TCP height [`max_tool_down_z`] gives the arm is sent at most, so
/// its targets stay inside the reach rather than on its edge.
pub const REACH_MARGIN: f64 = 0.005;

/// Highest world z the TCP reaches pointing down at horizontal distance `r` (m) from the base
/// axis; `None` when out of reach at any height.
pub fn max_tool_down_z(cell: &impl Mount, r: f64) -> Option<f64> {
    let planar = r * r - WRIST_OFFSET * WRIST_OFFSET;
    let rise = REACH * REACH - planar.max(0.0);
    (rise >= 0.0)
        .then(|| cell.mount().translation.z as f64 + SHOULDER_Z + rise.sqrt() - WRIST_ABOVE_TCP)
}

/// Horizontal distance (m) of world position `p` from the base axis.
pub fn radius(cell: &impl Mount, p: Vector) -> f64 {
    cylindrical(p, cell.mount().translation).0
}

/// True when the TCP can point down at world position `p`.
pub fn reaches(cell: &impl Mount, p: Vector) -> bool {
    max_tool_down_z(cell, radius(cell, p)).is_some_and(|z| p.z as f64 <= z)
}

/// Distance (m) from the base axis at which the arm turns round the base between the table and
/// the box: in front of the base the table is kept free, the arm reaches high, and the wrist
/// stays clear of the base axis (nearer in, some tool yaws put it there and the IK loses the
/// path).
pub const TURN_RADIUS: f64 = 0.36;

/// Nearest (m) the TCP is drawn in to the base axis (to reach higher).
pub const NEAREST: f64 = 0.28;

/// The point at horizontal distance `r` from the vertical axis through `axis`, on `p`'s bearing,
/// at height `z`.
pub fn at_radius(axis: Vector, p: Vector, r: f64, z: Real) -> Vector {
    let (_, a, _) = cylindrical(p, axis);
    Vector::new(
        axis.x + (r * a.cos()) as Real,
        axis.y + (r * a.sin()) as Real,
        z,
    )
}

/// Radius, bearing and height of `p` around the vertical axis through `axis`.
pub fn cylindrical(p: Vector, axis: Vector) -> (f64, f64, f64) {
    let d = p - axis;
    (
        ((d.x * d.x + d.y * d.y) as f64).sqrt(),
        (d.y as f64).atan2(d.x as f64),
        p.z as f64,
    )
}
