//! GripperCommand as the simulated parallel gripper serves it: both fingers move to the
//! commanded opening at the URDF's speed and stop on the first object between the jaws, which
//! is then held.

use cell_world::cell::Cell;
use rapier3d::math::{Real, Vector};
use rapier3d::prelude::Ray;

/// How near (m) the fingers must come to the commanded opening to have reached it.
pub const REACHED: f64 = 1e-4;

/// What `control_msgs/action/GripperCommand`'s result says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripResult {
    /// Each finger's opening (m) at the end.
    pub position: f64,
    /// Force (N) the fingers press with: the command's `max_effort` when they closed on
    /// something, else 0.
    pub effort: f64,
    /// They stopped on an object before the commanded opening.
    pub stalled: bool,
    pub reached_goal: bool,
}

/// A gripper command in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gripping {
    /// Commanded opening (m) of each finger, within the URDF's range.
    pub target: f64,
    pub max_effort: f64,
}

impl Gripping {
    /// The finger opening after `step` m more towards the target from `now`.
    pub fn advance(&self, now: f64, step: f64) -> f64 {
        now + (self.target - now).clamp(-step, step)
    }

    /// The result with the fingers at `position`, `stalled` on an object or not.
    pub fn result(&self, position: f64, stalled: bool) -> GripResult {
        GripResult {
            position,
            effort: if stalled { self.max_effort } else { 0.0 },
            stalled,
            reached_goal: (position - self.target).abs() <= REACHED,
        }
    }
}

/// The first object the closing jaws meet, and the finger opening (m) where they meet it: of
/// the objects between the finger pads now open `opening` (each finger) at the TCP, the one a
/// pad reaches first.
pub fn between_the_jaws(cell: &Cell, opening: f64, except: Option<usize>) -> Option<(usize, f64)> {
    let tcp = cell.body_pose(cell.arm.tcp_body);
    let jaw = tcp.rotation * Vector::Y;
    let pad = |side: Real| tcp.translation + jaw * (side * opening as Real);
    let rays = [Ray::new(pad(1.0), -jaw), Ray::new(pad(-1.0), jaw)];
    let span = 2.0 * opening as Real;
    (0..cell.objects.len())
        .filter(|&i| Some(i) != except)
        .filter_map(|i| {
            let (shape, pose) = (&cell.objects[i].shape, cell.shape_pose(i));
            let hits: Vec<Real> = rays
                .iter()
                .filter_map(|ray| shape.cast_ray(&pose, ray, span, true))
                .collect();
            // Both pads see it: it lies between them, not beside one.
            let first = (hits.len() == 2).then(|| hits[0].min(hits[1]))?;
            Some((i, (opening - first as f64).max(0.0)))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
}
