//! Grasping: a top-down grasp across an object's narrower side, and holding it with a fixed joint
//! between the tool-centre point and the object (as the BoxED VR rig attached objects to the hand).
//!
//! The joint is made when the TCP reaches the grasp pose and removed on release; the fingers close
//! to the object's width for the picture, but do not collide (see [`cell_world::cell`]). Held with a
//! fixed joint, an object slips well under a millimetre while carried.

use crate::motion::{tool_down, FINGER_MAX};
use cell_world::cell::{Cell, CellObject};
use cell_world::convert;
pub use cell_world::reach::GRASP_DEPTH;
pub use cell_world::touch::{set_touches_nothing, set_touches_static};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::*;

/// Where to put the TCP to pick an object.
#[derive(Debug, Clone, Copy)]
pub struct GraspPlan {
    /// TCP pose in the world at the grasp.
    pub tcp: Pose,
    /// Each finger's opening (m) when closed on the object.
    pub closed: f64,
    /// Each finger's opening (m) on approach.
    pub open: f64,
}

/// Widest object side (m) the open jaws pass around with their approach margin.
pub const MAX_WIDTH: f64 = 2.0 * (FINGER_MAX - 0.015);

/// A top-down grasp of object `i` as it lies now. `current_yaw` is the tool's yaw: of the two
/// equivalent jaw orientations the nearer one is taken, so the wrist turns less.
pub fn plan(cell: &Cell, i: usize, current_yaw: f64) -> GraspPlan {
    let o = &cell.objects[i];
    let aabb = o.shape.compute_aabb(&cell.shape_pose(i));
    let (mins, maxs) = o.aabb_at(0.0);
    let (ex, ey) = ((maxs.x - mins.x) as f64, (maxs.y - mins.y) as f64);
    let theta = o.table_yaw;
    // Tool y (the jaw line) is perpendicular to the tool's yaw direction.
    let (yaw, narrow) = if ex <= ey {
        (theta - std::f64::consts::FRAC_PI_2, ex)
    } else {
        (theta, ey)
    };
    let flip = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
    };
    let yaw = if flip(yaw - current_yaw).abs() > std::f64::consts::FRAC_PI_2 {
        yaw + std::f64::consts::PI
    } else {
        yaw
    };
    let height = (aabb.maxs.z - aabb.mins.z) as f64;
    let centre = (aabb.mins + aabb.maxs) * 0.5;
    let z = aabb.maxs.z as f64 - GRASP_DEPTH.min(height / 2.0);
    GraspPlan {
        tcp: Pose::from_parts(
            Vector::new(centre.x, centre.y, z as Real),
            tool_down(flip(yaw)),
        ),
        closed: (narrow / 2.0).min(FINGER_MAX),
        open: (narrow / 2.0 + 0.015).min(FINGER_MAX),
    }
}

/// Attaches object `i` to the TCP where both are now. Returns the joint and the object's pose in
/// the TCP frame.
pub fn attach(cell: &mut Cell, i: usize) -> (ImpulseJointHandle, Pose) {
    let tcp = cell.body_pose(cell.arm.tcp_body);
    let obj = cell.object_pose(i);
    let obj_in_tcp = tcp.inv_mul(&obj);
    let joint = FixedJointBuilder::new()
        .local_frame1(obj_in_tcp)
        .local_frame2(Pose::IDENTITY);
    let h = cell
        .world
        .impulse_joints
        .insert(cell.arm.tcp_body, cell.objects[i].body, joint, true);
    set_touches_static(cell, i, false);
    (h, obj_in_tcp)
}

/// Lets go of object `i`.
pub fn release(cell: &mut Cell, i: usize, joint: ImpulseJointHandle) {
    cell.world.impulse_joints.remove(joint, true);
    set_touches_static(cell, i, true);
}

/// The object's pose in the TCP frame when held top-down in resting pose `rest` at world yaw
/// `yaw`: the TCP over the centre of its footprint, [`GRASP_DEPTH`] below its top (at most half
/// its height), the jaws across its narrower side. Of the two jaw orientations the one nearer
/// `tool_yaw` (the tool's yaw now) is taken. Also returns each finger's opening when closed.
pub fn hold_in(o: &CellObject, rest: Rotation, yaw: f64, tool_yaw: f64) -> (Pose, f64) {
    let aabb = o
        .shape
        .compute_aabb(&(Pose::from_rotation(rest) * o.shape_local));
    let (ex, ey) = (
        (aabb.maxs.x - aabb.mins.x) as f64,
        (aabb.maxs.y - aabb.mins.y) as f64,
    );
    let height = (aabb.maxs.z - aabb.mins.z) as f64;
    let centre = (aabb.mins + aabb.maxs) * 0.5;
    let (jaw, narrow) = if ex <= ey {
        (-std::f64::consts::FRAC_PI_2, ex)
    } else {
        (0.0, ey)
    };
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
    };
    let jaw = if wrap(yaw + jaw - tool_yaw).abs() > std::f64::consts::FRAC_PI_2 {
        jaw + std::f64::consts::PI
    } else {
        jaw
    };
    // In a frame at the body origin turned by `yaw`, where the body's rotation is `rest`.
    let tcp = Pose::from_parts(
        Vector::new(
            centre.x,
            centre.y,
            aabb.maxs.z - GRASP_DEPTH.min(height / 2.0) as Real,
        ),
        tool_down(jaw),
    );
    (
        tcp.inv_mul(&Pose::from_rotation(rest)),
        (narrow / 2.0).min(FINGER_MAX),
    )
}

/// Tool yaw of a TCP pose pointing down.
pub fn tool_yaw(tcp: &Pose) -> f64 {
    convert::yaw(tcp.rotation)
}

/// True when collider `c` touches something under it (contact closer than 1 mm with a normal more
/// than ~17 degrees from horizontal): the held object has landed. Side contacts with walls or
/// neighbours do not count.
pub fn rests_on_something(cell: &Cell, c: ColliderHandle) -> bool {
    cell.world.narrow_phase.contact_pairs_with(c).any(|pair| {
        pair.manifolds()
            .iter()
            .any(|m| m.data.normal.z.abs() > 0.3 && m.points.iter().any(|p| p.dist < 0.001))
    })
}
