//! The kinematics against the simulated arm's own (rapier's multibody, from the same URDF).

use super::*;
use arm_hardware::{Ended, SimArm};
use cell_world::cell::{Cell, CellConfig};
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};

fn sim() -> SimArm {
    let cell = Cell::new(&CellConfig::default(), &catalog::Catalog::builtin(), &[]);
    SimArm::new(cell.expect("the built-in cell"))
}

/// The arm joints of the simulated arm now (its fingers left out).
fn arm_q(sim: &SimArm) -> Vec<f64> {
    let joints = sim.cell.arm.joints.iter().zip(sim.positions());
    joints
        .filter(|(j, _)| !j.is_finger)
        .map(|(_, q)| *q)
        .collect()
}

/// The simulated arm's TCP pose, as this crate's.
fn rapier_tcp(sim: &SimArm) -> Pose {
    let p = arm_motion::motion::tcp_pose(&sim.cell);
    let (t, r) = (p.translation, p.rotation);
    let rotation = Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64);
    Pose::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(rotation),
    )
}

fn apart(a: &Pose, b: &Pose) -> (f64, f64) {
    let d = (a.translation.vector - b.translation.vector).norm();
    (d, a.rotation.angle_to(&b.rotation))
}

#[test]
fn the_tcp_is_where_the_simulated_arm_puts_it() {
    let kinematics = Kinematics::builtin().expect("the built-in URDF");
    assert_eq!(kinematics.joints().len(), 6);
    assert_eq!(kinematics.joints()[0].name, "shoulder_pan_joint");
    assert!(kinematics.joints().iter().all(|j| j.max_velocity > 3.0));
    let mut sim = sim();
    let home = arm_q(&sim);
    let (d, a) = apart(&kinematics.tcp(&home).expect("6 joints"), &rapier_tcp(&sim));
    assert!(d < 1e-4 && a < 1e-3, "home: {d} m, {a} rad apart");
    let mut goal = home.clone();
    for (k, dq) in [0.4, -0.3, 0.5, 0.2, -0.6, 0.9].iter().enumerate() {
        goal[k] += dq;
    }
    let traj = joint_trajectory::Trajectory {
        joint_names: kinematics.joint_names(),
        points: vec![joint_trajectory::Point {
            positions: goal.clone(),
            time: 1.0,
            ..Default::default()
        }],
    };
    sim.follow(traj).expect("a valid goal");
    while sim.step().is_empty() {}
    let (d, a) = apart(&kinematics.tcp(&goal).unwrap(), &rapier_tcp(&sim));
    assert!(d < 1e-4 && a < 1e-3, "moved: {d} m, {a} rad apart");
}

#[test]
fn the_ik_finds_joints_for_a_pose_near_where_the_arm_is() {
    let kinematics = Kinematics::builtin().expect("the built-in URDF");
    let home = arm_q(&sim());
    let from = kinematics.tcp(&home).unwrap();
    let target = Pose::from_parts(
        Translation3::from(from.translation.vector + Vector3::new(0.05, -0.1, -0.1)),
        path::tool_down(0.7),
    );
    let q = kinematics.solve(&target, &home).expect("a solution");
    let (d, a) = apart(&kinematics.tcp(&q).unwrap(), &target);
    assert!(d < 1e-4 && a < 1e-3, "{d} m, {a} rad off");
}

/// Follows `mv` from where `sim` stands: the worst distance (m) of the simulated TCP from the
/// move's pose at each step, and how far it ended from the move's end.
fn follow(sim: &mut SimArm, kinematics: &Kinematics, mv: &Move) -> (f64, f64) {
    let traj = mv
        .trajectory(kinematics, &arm_q(sim), 50.0)
        .expect("a trajectory");
    assert!(traj.points.windows(2).all(|w| w[1].time > w[0].time));
    assert!(traj.points.iter().all(|p| p.velocities.len() == 6));
    sim.follow(traj).expect("a valid goal");
    let (mut worst, mut t) = (0.0_f64, 0.0);
    loop {
        let ended = sim.step();
        t += sim.cell.dt;
        worst = worst.max(apart(&rapier_tcp(sim), &mv.at(t)).0);
        if let Some(e) = ended.first() {
            assert_eq!(e, &Ended::Follow(Ok(())));
            return (worst, apart(&rapier_tcp(sim), &mv.to).0);
        }
    }
}

#[test]
fn a_line_and_an_arc_are_followed_by_the_simulated_arm_within_a_millimetre() {
    let kinematics = Kinematics::builtin().expect("the built-in URDF");
    let mut sim = sim();
    let home = kinematics.tcp(&arm_q(&sim)).unwrap();
    let down = Pose::from_parts(
        Translation3::from(home.translation.vector + Vector3::new(0.1, 0.05, -0.15)),
        home.rotation,
    );
    let line = Move::new(home, down, PathKind::Line, Speeds::default());
    let (worst, end) = follow(&mut sim, &kinematics, &line);
    assert!(
        worst < 1e-3 && end < 5e-4,
        "line: {worst} m off the way, {end} m from its end"
    );
    let mount = sim.cell.arm.mount.translation;
    let axis = Vector3::new(mount.x as f64, mount.y as f64, mount.z as f64);
    let turned = Pose::from_parts(
        Translation3::from(
            UnitQuaternion::from_euler_angles(0.0, 0.0, 1.2) * (down.translation.vector - axis)
                + axis,
        ),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 1.2) * down.rotation,
    );
    let arc = Move::new(down, turned, PathKind::Arc { axis }, Speeds::default());
    let (worst, end) = follow(&mut sim, &kinematics, &arc);
    assert!(
        worst < 1e-3 && end < 5e-4,
        "arc: {worst} m off the way, {end} m from its end"
    );
}
