//! What the cell shows: the joints (`/joint_states`) and each frame's pose (`/tf`), and what
//! the executive judges from them with the catalog: where an object's bounding box is, and
//! whether it is in the box.

use arm_kinematics::nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use arm_kinematics::Pose;
use catalog::ObjectSpec;

/// The joints and frames as last seen.
#[derive(Debug, Clone, Default)]
pub struct Seen {
    /// Joint name and position (rad or m).
    pub joints: Vec<(String, f64)>,
    /// Frame id and pose in the world.
    pub frames: Vec<(String, Pose)>,
}

impl Seen {
    /// The values of `names`, in that order; `None` when one was not seen.
    pub fn joint_values(&self, names: &[String]) -> Option<Vec<f64>> {
        let value = |n: &String| self.joints.iter().find(|(j, _)| j == n).map(|(_, q)| *q);
        names.iter().map(value).collect()
    }

    /// Where frame `id` is.
    pub fn frame(&self, id: &str) -> Option<Pose> {
        self.frames.iter().find(|(f, _)| f == id).map(|(_, p)| *p)
    }
}

/// The world-aligned bounds (lowest and highest corner) of an object's catalog bounding box at
/// body pose `pose` (the box's centre, turned as the object lies).
pub fn bounds(spec: &ObjectSpec, pose: &Pose) -> (Point3<f64>, Point3<f64>) {
    let half = Vector3::from(spec.size) / 2.0;
    let r = pose.rotation.to_rotation_matrix();
    let extent = Vector3::from_fn(|i, _| (0..3).map(|j| (r[(i, j)] * half[j]).abs()).sum());
    let c = Point3::from(pose.translation.vector);
    (c - extent, c + extent)
}

/// The resting pose nearest `pose`: turned so that the body axis (+-x, +-y, +-z) nearest the
/// vertical points straight up, its yaw kept. An object settles on the table a little tilted,
/// or rolled; the placer knows it by the face it rests on.
pub fn resting(pose: &Pose) -> Pose {
    let up = Vector3::z();
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let nearest = axes
        .iter()
        .flat_map(|a| [*a, -*a])
        .map(|a| pose.rotation * a)
        .max_by(|a, b| a.dot(&up).total_cmp(&b.dot(&up)))
        .unwrap_or(up);
    let level = UnitQuaternion::rotation_between_axis(
        &Unit::new_normalize(nearest),
        &Unit::new_unchecked(up),
    )
    .unwrap_or_else(UnitQuaternion::identity);
    Pose::from_parts(pose.translation, level * pose.rotation)
}

/// The box as the robot description places it: the centre of its inner floor, and its inner
/// size (m).
#[derive(Debug, Clone, Copy)]
pub struct BoxSeen {
    pub floor: Pose,
    pub inner: [f64; 3],
}

/// How far (m) an object's bounds may pass the inner walls and still count as inside them.
pub const WALL_SLACK: f64 = 0.005;

impl BoxSeen {
    /// Whether an object at `pose` is in the box: its bounds within the inner walls (in the
    /// box's frame) and its top at most `max_above_rim` over the rim.
    pub fn holds(&self, spec: &ObjectSpec, pose: &Pose, max_above_rim: f64) -> bool {
        let (lo, hi) = bounds(spec, &(self.floor.inverse() * pose));
        let [x, y, depth] = self.inner;
        let within = |v: f64, half: f64| v.abs() <= half + WALL_SLACK;
        within(lo.x, x / 2.0)
            && within(hi.x, x / 2.0)
            && within(lo.y, y / 2.0)
            && within(hi.y, y / 2.0)
            && lo.z >= -WALL_SLACK
            && hi.z <= depth + max_above_rim
    }
}
