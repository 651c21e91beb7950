//! Moving the arm: Cartesian paths for the tool-centre point, followed step by step with rapier's
//! multibody inverse kinematics.
//!
//! Each physics step, [`track`] solves the IK for the path's pose at the next step, seeded with the
//! arm's current joints (damping 0.05), moves the joints (and the fingers, to their opening) there
//! in the arm's multibody, which is not in the stepped world, and gives the TCP's kinematic body in
//! the world the new TCP pose as its next position, so the step moves a held object with it. Paths are [`Move`]s: straight lines (approach, lift, descend) or arcs around the
//! arm's base axis (transfers), so the wrist never sweeps over the base, with a smooth
//! (zero-velocity ends) time law.

use arm_kinematics::path::{self, wrap};
use cell_world::cell::Cell;
use cell_world::convert;
pub use cell_world::reach::{
    at_radius, cylindrical, max_tool_down_z, radius, reaches, tool_down, FINGER_MAX, NEAREST,
    REACH_MARGIN,
};
use rapier3d::dynamics::InverseKinematicsOption;
use rapier3d::math::{Pose, Real, Vector};
use rapier3d::prelude::JointAxesMask;

/// Joint seed for the home pose: upper arm up, forearm forward, wrist turned so the tool points
/// down (wrist 2 at -pi/2 keeps the wrist away from its singularity).
pub const HOME_SEED: [f64; 6] = [0.0, 0.0, 1.9, -0.33, -std::f64::consts::FRAC_PI_2, 0.0];
/// What a transfer arc round the base passes over: the bearing and radius (around the base
/// axis), horizontal half size and top (world z) of every object but the held one, and the held
/// one's half size.
pub struct Sweep {
    axis: Vector,
    /// (radius, bearing, half size, top) of each other object's bounding box.
    others: Vec<(f64, f64, f64, f64)>,
    /// Horizontal half size (m) of the held object's bounding box.
    held: f64,
    rim: f64,
}

impl Sweep {
    /// Every object of the cell but `held`, as they are now.
    pub fn of(cell: &Cell, held: usize) -> Sweep {
        let axis = cell.arm.mount.translation;
        let extent = |j: usize| cell.objects[j].shape.compute_aabb(&cell.shape_pose(j));
        let half = |b: &rapier3d::parry::bounding_volume::Aabb| {
            let d = b.maxs - b.mins;
            0.5 * ((d.x * d.x + d.y * d.y) as f64).sqrt()
        };
        let others = (0..cell.objects.len())
            .filter(|&j| j != held)
            .map(|j| {
                let b = extent(j);
                let (r, a, _) = cylindrical(b.center(), axis);
                (r, a, half(&b), b.maxs.z as f64)
            })
            .collect();
        Sweep {
            axis,
            others,
            held: half(&extent(held)),
            rim: cell.rim_z(),
        }
    }

    /// Highest top (world z), and at least the rim, of the objects under the arc around the
    /// base from TCP position `from` to `to`: within its radii and bearings, widened by the two
    /// objects' half sizes and 2 cm (at least 12 cm and 0.15 rad).
    pub fn top(&self, from: Vector, to: Vector) -> f64 {
        let (r0, a0, _) = cylindrical(from, self.axis);
        let (r1, a1, _) = cylindrical(to, self.axis);
        let span = wrap(a1 - a0);
        self.others
            .iter()
            .filter(|&&(r, a, half, _)| {
                let margin = (self.held + half + 0.02).max(0.12);
                let turn = (margin / r.max(0.1)).max(0.15);
                // Where along the arc the object's bearing is, in radians from its start.
                let along = wrap(a - a0) * span.signum();
                r >= r0.min(r1) - margin
                    && r <= r0.max(r1) + margin
                    && along >= -turn
                    && along <= span.abs() + turn
            })
            .fold(self.rim, |m, &(_, _, _, top)| m.max(top))
    }
}

/// Speed limits of the time law: the executor's (`arm_kinematics`), the same moves.
pub use arm_kinematics::Speeds;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathKind {
    Line,
    /// Cylindrical interpolation (radius, bearing, height) around the vertical axis through `axis`.
    Arc {
        axis: Vector,
    },
}

/// One tool-centre-point move.
#[derive(Debug, Clone)]
pub struct Move {
    pub from: Pose,
    pub to: Pose,
    pub kind: PathKind,
    pub duration: f64,
}

impl Move {
    pub fn new(from: Pose, to: Pose, kind: PathKind, speeds: Speeds) -> Move {
        // Length of the path, and how far the base turns along it.
        let (length, turn) = match kind {
            PathKind::Line => ((to.translation - from.translation).length() as f64, 0.0),
            PathKind::Arc { axis } => {
                let ends = (
                    cylindrical(from.translation, axis),
                    cylindrical(to.translation, axis),
                );
                path::arc_length(ends.0, ends.1)
            }
        };
        let angle = from.rotation.angle_between(to.rotation) as f64;
        Move {
            from,
            to,
            kind,
            duration: path::duration(length, angle, turn, speeds),
        }
    }

    /// Pose at time `t` from the start (clamped to the ends).
    pub fn at(&self, t: f64) -> Pose {
        let s = path::time_law(t / self.duration);
        let rotation = self.from.rotation.slerp(self.to.rotation, s as Real);
        let translation = match self.kind {
            PathKind::Line => self.from.translation.lerp(self.to.translation, s as Real),
            PathKind::Arc { axis } => {
                let (r0, a0, z0) = cylindrical(self.from.translation, axis);
                let (r1, a1, z1) = cylindrical(self.to.translation, axis);
                let r = r0 + (r1 - r0) * s;
                let a = a0 + wrap(a1 - a0) * s;
                let z = z0 + (z1 - z0) * s;
                Vector::new(
                    axis.x + (r * a.cos()) as Real,
                    axis.y + (r * a.sin()) as Real,
                    z as Real,
                )
            }
        };
        Pose::from_parts(translation, rotation)
    }
}

fn ik_options() -> InverseKinematicsOption {
    InverseKinematicsOption {
        damping: 0.05,
        max_iters: 12,
        constrained_axes: JointAxesMask::all(),
        epsilon_linear: 1.0e-5,
        epsilon_angular: 1.0e-4,
    }
}

/// Pose of the tool-centre point in the world.
pub fn tcp_pose(cell: &Cell) -> Pose {
    cell.body_pose(cell.arm.tcp_body)
}

/// Current joint values, in the order of `cell.arm.joints`.
pub fn joint_positions(cell: &Cell) -> Vec<f64> {
    let mb = cell.arm.multibody();
    cell.arm
        .joints
        .iter()
        .map(|j| {
            mb.link(j.link_id)
                .map_or(0.0, |l| l.joint.coords()[j.coord] as f64)
        })
        .collect()
}

/// Moves the arm's joints by `disp` (generalized coordinates) and the TCP body in the world after
/// them: there at once (`jump`), else by the coming physics step, so a held object gets the TCP's
/// velocity. Returns the new TCP pose.
fn displace(cell: &mut Cell, disp: &[Real], jump: bool) -> Pose {
    let (mb, bodies) = cell.arm.multibody_mut();
    mb.apply_displacements(disp);
    mb.forward_kinematics(bodies, false);
    let tcp = cell.arm.link_pose(cell.arm.tcp_link);
    let body = &mut cell.world.bodies[cell.arm.tcp_body];
    if jump {
        body.set_position(tcp, true);
    } else {
        body.set_next_kinematic_position(tcp);
    }
    tcp
}

/// Sets the joints directly (no physics step), e.g. for the initial pose; `q` in `arm.joints` order.
pub fn set_joint_positions(cell: &mut Cell, q: &[f64]) {
    let disp = displacement_to(cell, q);
    displace(cell, disp.as_slice(), true);
}

/// Moves the joints to `q` (`arm.joints` order) by the coming physics step, as a joint position
/// controller commands them: a held object gets the TCP's velocity. Returns the new TCP pose.
pub fn drive_joints(cell: &mut Cell, q: &[f64]) -> Pose {
    let disp = displacement_to(cell, q);
    displace(cell, disp.as_slice(), false)
}

/// The generalized displacement from the joints now to `q` (`arm.joints` order).
fn displacement_to(cell: &Cell, q: &[f64]) -> rapier3d::na::DVector<Real> {
    let current = joint_positions(cell);
    let mut disp = convert::dvector_zeros(cell.arm.multibody().ndofs());
    for (j, (target, now)) in cell.arm.joints.iter().zip(q.iter().zip(current)) {
        disp[j.dof] = (target - now) as Real;
    }
    disp
}

/// Solves the IK for `target` from the current joints and jumps there (no physics step).
/// Returns the remaining position error (m).
pub fn jump_to(cell: &mut Cell, target: &Pose, rounds: usize) -> f64 {
    let (fingers, tcp) = (cell.arm.finger_links(), cell.arm.tcp_link);
    for _ in 0..rounds {
        let (mb, bodies) = cell.arm.multibody_mut();
        let disp = ik_displacement(mb, bodies, tcp, &fingers, target);
        displace(cell, disp.as_slice(), true);
    }
    (tcp_pose(cell).translation - target.translation).length() as f64
}

/// One damped IK solve for the tool-centre point from the current joints, the fingers held still:
/// the joint displacement that reaches `target`.
fn ik_displacement(
    mb: &rapier3d::dynamics::Multibody,
    bodies: &rapier3d::dynamics::RigidBodySet,
    tcp_link: usize,
    fingers: &[usize],
    target: &Pose,
) -> rapier3d::na::DVector<Real> {
    let mut disp = convert::dvector_zeros(mb.ndofs());
    mb.inverse_kinematics(
        bodies,
        tcp_link,
        &ik_options(),
        target,
        |l| !fingers.contains(&l.link_id()),
        &mut disp,
    );
    disp
}

/// Puts the arm in its home pose (tool down, above the table in front of the base). Returns the pose.
pub fn go_home(cell: &mut Cell) -> Pose {
    let mut q = HOME_SEED.to_vec();
    q.extend([0.04, 0.04]);
    set_joint_positions(cell, &q);
    let home = home_pose(cell);
    jump_to(cell, &home, 60);
    home
}

/// The home tool pose: 0.35 m in front of the base, 0.3 m above the table, tool down.
pub fn home_pose(cell: &Cell) -> Pose {
    let m = cell.arm.mount.translation;
    Pose::from_parts(m + Vector::new(0.35, 0.0, 0.30), tool_down(0.0))
}

/// Commands one physics step of tracking: solves the IK for `target` (the path pose at the end of
/// the coming step) seeded from the current joints, moves the joints there, and the TCP body in
/// the world by the coming step. `finger` is each finger's target opening (m), clamped to the
/// URDF range. Returns the position error the IK could not remove (m).
pub fn track(cell: &mut Cell, target: &Pose, finger: f64) -> f64 {
    let q = joint_positions(cell);
    let (fingers, tcp) = (cell.arm.finger_links(), cell.arm.tcp_link);
    let (mb, bodies) = cell.arm.multibody_mut();
    let ik = ik_displacement(mb, bodies, tcp, &fingers, target);
    let finger = finger.clamp(0.0, FINGER_MAX);
    let mut disp = convert::dvector_zeros(ik.len());
    for (j, now) in cell.arm.joints.iter().zip(q) {
        disp[j.dof] = if j.is_finger {
            (finger - now) as Real
        } else {
            ik[j.dof]
        };
    }
    let mut reached = displace(cell, disp.as_slice(), false);
    // Near a singularity one damped solve falls behind the path: a few more from where it got.
    for _ in 0..3 {
        if ((reached.translation - target.translation).length() as f64) < 1e-3 {
            break;
        }
        let (mb, bodies) = cell.arm.multibody_mut();
        let mut more = ik_displacement(mb, bodies, tcp, &fingers, target);
        for j in cell.arm.joints.iter().filter(|j| j.is_finger) {
            more[j.dof] = 0.0;
        }
        reached = displace(cell, more.as_slice(), false);
    }
    (reached.translation - target.translation).length() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use cell_world::cell::CellConfig;

    #[test]
    fn a_transfer_arc_passes_over_what_stands_between_its_ends_and_not_beside() {
        let catalog = catalog::Catalog::builtin();
        let items = ["007 tuna fish can", "021 bleach cleanser"].map(String::from);
        let mut cell = Cell::new(&CellConfig::default(), &catalog, &items).expect("cell");
        let axis = cell.arm.mount.translation;
        let at =
            |r: f64, a: f64| axis + Vector::new((r * a.cos()) as Real, (r * a.sin()) as Real, 0.0);
        // The bleach cleanser stands on the table 0.5 m from the base at bearing 0.6 rad.
        let (mins, maxs) = cell.objects[1].aabb_at(0.0);
        let mut p = at(0.5, 0.6);
        p.z = cell.table_top() as Real - mins.z;
        let pose = Pose::from_parts(p, cell.objects[1].rest);
        cell.world.bodies[cell.objects[1].body].set_position(pose, true);
        cell.world.step();
        let top = cell.table_top() + (maxs.z - mins.z) as f64;
        let sweep = Sweep::of(&cell, 0);
        // From bearing 1.2 to 0 it passes over it; from 1.6 to 1.2, or over the far side of
        // the base, it does not.
        assert!((sweep.top(at(0.5, 1.2), at(0.5, 0.0)) - top).abs() < 0.005);
        assert_eq!(sweep.top(at(0.5, 1.6), at(0.5, 1.2)), cell.rim_z());
        assert_eq!(sweep.top(at(0.5, -0.2), at(0.5, -1.0)), cell.rim_z());
    }

    #[test]
    fn the_tcp_body_in_the_world_follows_the_arm_model_with_its_velocity() {
        let catalog = catalog::Catalog::builtin();
        let mut cell = Cell::new(&CellConfig::default(), &catalog, &[]).expect("cell");
        let home = go_home(&mut cell);
        let tcp = cell.arm.tcp_link;
        assert_eq!(tcp_pose(&cell), cell.arm.link_pose(tcp));
        let to = Pose::from_parts(
            home.translation + Vector::new(0.1, 0.1, -0.1),
            tool_down(0.5),
        );
        let mv = Move::new(home, to, PathKind::Line, Speeds::default());
        let dt = cell.dt;
        for k in 1..=(mv.duration / dt).ceil() as usize {
            let before = tcp_pose(&cell);
            let err = track(&mut cell, &mv.at(k as f64 * dt), 0.02);
            assert!(err < 1e-3, "step {k}: the IK is {err} m off the path");
            cell.step();
            let after = tcp_pose(&cell);
            assert_eq!(after, cell.arm.link_pose(tcp), "step {k}");
            let linvel = cell.world.bodies[cell.arm.tcp_body].linvel();
            let expected = (after.translation - before.translation) / dt as Real;
            assert!(
                (linvel - expected).length() < 1e-3,
                "step {k}: {linvel} vs {expected}"
            );
        }
        let q = joint_positions(&cell);
        assert!(
            (q[6] - 0.02).abs() < 1e-6 && (q[7] - 0.02).abs() < 1e-6,
            "fingers {q:?}"
        );
        assert!((tcp_pose(&cell).translation - to.translation).length() < 1e-3);
    }
}
