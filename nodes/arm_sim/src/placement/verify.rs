//! The physics check of a candidate place: drop the object there in a copy of the world, let it
//! settle, and see where it went.
//!
//! The copy ([`Cell::fork`]) has the episode's bodies, contacts and sleep states; the held object
//! is let go at its release pose (4 mm above its resting height, as the arm releases it) and the
//! copy runs `settle` seconds of simulated time. The episode's own world is not touched, and the
//! copy is stepped on this thread, so the check is as deterministic as the episode.

use super::{box_fit, PlaceParams};
use crate::cell::Cell;
use crate::{grasp, loads};
use rapier3d::math::{Pose, Vector};

/// What happened to a dropped object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// How far (m) it moved from the release pose, and how much it turned (rad).
    pub moved: f64,
    pub tilt: f64,
    /// It ended in the box (the success criterion with the parameters' `max_above_rim`).
    pub in_box: bool,
    /// A fragile object in the box carried more than its load limit at the end (mean of the last
    /// 0.05 s).
    pub overload: bool,
}

impl Verdict {
    pub fn accepted(&self, params: &PlaceParams) -> bool {
        self.moved < params.max_move && self.tilt < params.max_tilt && self.in_box && !self.overload
    }
}

/// Drops object `obj` (held or on the table) at body pose `pose` in a copy of the cell.
pub fn drop_test(
    cell: &Cell,
    obj: usize,
    pose: &Pose,
    placed: &[usize],
    params: &PlaceParams,
) -> Verdict {
    let mut fork = cell.fork();
    let body = fork.objects[obj].body;
    fork.world
        .impulse_joints
        .remove_joints_attached_to_rigid_body(body);
    grasp::set_touches_static(&mut fork, obj, true);
    {
        let b = &mut fork.world.bodies[body];
        b.set_position(*pose, true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
    }
    let steps = ((params.settle / fork.dt).ceil() as usize).max(1);
    let window = ((0.05 / fork.dt).ceil() as usize).clamp(1, steps);
    let fragile: Vec<(usize, f64)> = placed
        .iter()
        .filter_map(|&f| fork.objects[f].spec.load_limit.map(|l| (f, l)))
        .collect();
    let mut load = vec![0.0; fragile.len()];
    for k in 0..steps {
        fork.world.step();
        if k + window >= steps {
            for (sum, (f, _)) in load.iter_mut().zip(&fragile) {
                *sum += loads::load_on(&fork, *f);
            }
        }
    }
    let end = fork.object_pose(obj);
    // A ball that rolls a little has not tipped over.
    let round = fork.objects[obj].spec.shape == catalog::Shape::Sphere;
    Verdict {
        moved: (end.translation - pose.translation).length() as f64,
        tilt: if round {
            0.0
        } else {
            end.rotation.angle_between(pose.rotation) as f64
        },
        in_box: box_fit(&fork, obj).in_box(params.max_above_rim),
        overload: load
            .iter()
            .zip(&fragile)
            .any(|(sum, (_, limit))| sum / window as f64 > *limit),
    }
}
