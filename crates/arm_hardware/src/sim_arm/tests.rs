use super::*;
use cell_world::cell::CellConfig;
use joint_trajectory::Point;
use rapier3d::math::{Pose, Real, Vector};

fn arm_with(items: &[&str]) -> SimArm {
    let items: Vec<String> = items.iter().map(|s| s.to_string()).collect();
    let cell = Cell::new(&CellConfig::default(), &catalog::Catalog::builtin(), &items);
    SimArm::new(cell.expect("a cell"))
}

/// The arm joints (not the fingers) of `sim`, and their values in `q`.
fn arm_joints(sim: &SimArm, q: &[f64]) -> (Vec<String>, Vec<f64>) {
    let joints = sim.cell.arm.joints.iter().zip(q);
    joints
        .filter(|(j, _)| !j.is_finger)
        .map(|(j, q)| (j.name.clone(), *q))
        .unzip()
}

/// A trajectory from where `sim` stands to `to` (arm joints) in `secs`, at rest at both ends.
fn to(sim: &SimArm, to: &[f64], secs: f64) -> Trajectory {
    let (names, _) = arm_joints(sim, sim.positions());
    Trajectory {
        points: vec![Point {
            positions: to.to_vec(),
            velocities: vec![0.0; to.len()],
            accelerations: Vec::new(),
            time: secs,
        }],
        joint_names: names,
    }
}

/// The arm joints that put the TCP at `tcp`, from an IK solve in a copy of the cell.
fn joints_at(sim: &SimArm, tcp: &Pose) -> Vec<f64> {
    let mut copy = sim.cell.fork();
    motion::jump_to(&mut copy, tcp, 60);
    arm_joints(sim, &motion::joint_positions(&copy)).1
}

/// Steps `secs` of simulated time.
fn pass(sim: &mut SimArm, secs: f64) {
    for _ in 0..(secs / sim.cell.dt) as usize {
        sim.step();
    }
}

/// Steps until something ends (at most `secs` of simulated time).
fn run(sim: &mut SimArm, secs: f64) -> Vec<Ended> {
    for _ in 0..(secs / sim.cell.dt) as usize {
        let ended = sim.step();
        if !ended.is_empty() {
            return ended;
        }
    }
    Vec::new()
}

#[test]
fn a_trajectory_is_followed_to_its_last_point() {
    let mut sim = arm_with(&[]);
    let (_, mut goal) = arm_joints(&sim, sim.positions());
    goal[0] += 0.5;
    goal[2] -= 0.3;
    sim.follow(to(&sim, &goal, 1.0)).expect("a valid goal");
    assert_eq!(run(&mut sim, 2.0), vec![Ended::Follow(Ok(()))]);
    let (_, reached) = arm_joints(&sim, sim.positions());
    for (r, g) in reached.iter().zip(&goal) {
        assert!((r - g).abs() < 1e-9, "{reached:?} is not {goal:?}");
    }
    assert!(sim.following().is_none());
}

#[test]
fn bad_goals_are_refused_with_the_controllers_error_codes() {
    let mut sim = arm_with(&[]);
    let (_, here) = arm_joints(&sim, sim.positions());
    let mut wrong = to(&sim, &here, 1.0);
    wrong.joint_names[1] = "shoulder".into();
    assert!(
        matches!(sim.follow(wrong), Err(FollowError::InvalidJoints(m)) if m.contains("`shoulder`"))
    );
    let mut fingers = to(&sim, &here, 1.0);
    fingers.joint_names[5] = "left_finger_joint".into();
    assert!(matches!(
        sim.follow(fingers),
        Err(FollowError::InvalidJoints(_))
    ));
    let mut past = here.clone();
    past[2] = 3.5;
    assert!(
        matches!(sim.follow(to(&sim, &past, 1.0)), Err(FollowError::InvalidGoal(m)) if m.contains("elbow_joint"))
    );
    let mut twice = to(&sim, &here, 1.0);
    twice.points.push(twice.points[0].clone());
    assert!(
        matches!(sim.follow(twice), Err(FollowError::InvalidGoal(m)) if m.contains("does not increase"))
    );
    let mut jump = here.clone();
    jump[0] += 1.0;
    assert!(matches!(
        sim.follow(to(&sim, &jump, 0.0)),
        Err(FollowError::InvalidGoal(_))
    ));
    assert!(sim.following().is_none(), "a refused goal moves nothing");
}

#[test]
fn a_stop_leaves_the_arm_where_it_is() {
    let mut sim = arm_with(&[]);
    let (_, mut goal) = arm_joints(&sim, sim.positions());
    goal[0] += 1.0;
    sim.follow(to(&sim, &goal, 2.0)).expect("a valid goal");
    for _ in 0..120 {
        sim.step();
    }
    sim.stop();
    let stopped = sim.positions().to_vec();
    assert!(
        stopped[0] > goal[0] - 0.9 && stopped[0] < goal[0] - 0.1,
        "{stopped:?}"
    );
    assert!(run(&mut sim, 1.0).is_empty());
    assert_eq!(sim.positions(), &stopped[..]);
}

#[test]
fn the_gripper_closes_on_nothing_to_its_goal() {
    let mut sim = arm_with(&[]);
    sim.grip(0.0, 20.0);
    let ended = run(&mut sim, 1.0);
    let Some(Ended::Grip(r)) = ended.first() else {
        panic!("{ended:?}");
    };
    assert!(
        r.reached_goal && !r.stalled && r.position.abs() < 1e-9,
        "{r:?}"
    );
    assert_eq!(sim.held(), None);
}

#[test]
fn the_gripper_stalls_on_an_object_holds_it_and_lets_go_when_opened() {
    let mut sim = arm_with(&["005 tomato soup can"]);
    let plan = grasp::plan(&sim.cell, 0, 0.0);
    sim.grip(plan.open, 20.0);
    run(&mut sim, 1.0);
    let above = Pose::from_parts(
        plan.tcp.translation + Vector::new(0.0, 0.0, 0.1),
        plan.tcp.rotation,
    );
    for (tcp, secs) in [(above, 2.0), (plan.tcp, 1.0)] {
        let q = joints_at(&sim, &tcp);
        sim.follow(to(&sim, &q, secs)).expect("a valid goal");
        assert_eq!(run(&mut sim, secs + 1.0), vec![Ended::Follow(Ok(()))]);
    }
    sim.grip(0.0, 20.0);
    let ended = run(&mut sim, 1.0);
    let Some(Ended::Grip(r)) = ended.first() else {
        panic!("{ended:?}");
    };
    assert!(r.stalled && !r.reached_goal && r.effort == 20.0, "{r:?}");
    assert!(
        (r.position - plan.closed).abs() < 0.005,
        "{r:?} vs {plan:?}"
    );
    assert_eq!(sim.held(), Some(0));
    let z0 = sim.cell.object_pose(0).translation.z;
    let q = joints_at(&sim, &above);
    sim.follow(to(&sim, &q, 1.0)).expect("a valid goal");
    run(&mut sim, 2.0);
    let lifted = sim.cell.object_pose(0).translation.z - z0;
    assert!((lifted - 0.1).abs() < 0.005, "lifted {lifted} m");
    sim.grip(plan.open, 20.0);
    assert_eq!(sim.held(), None);
    pass(&mut sim, 2.0);
    assert!(
        sim.cell.object_pose(0).translation.z < z0 + 0.01,
        "it fell back down"
    );
}

/// Moves the TCP through each of `poses` in turn, `secs` each; what ended the last move.
fn move_through(sim: &mut SimArm, poses: &[Pose], secs: f64) -> Vec<Ended> {
    let mut ended = Vec::new();
    for tcp in poses {
        let q = joints_at(sim, tcp);
        sim.follow(to(sim, &q, secs)).expect("a valid goal");
        ended = run(sim, secs + 1.0);
    }
    ended
}

fn raised(p: &Pose, dz: f64) -> Pose {
    Pose::from_parts(
        p.translation + Vector::new(0.0, 0.0, dz as Real),
        p.rotation,
    )
}

#[test]
fn a_held_object_pushed_down_on_another_stops_the_arm() {
    let mut sim = arm_with(&["005 tomato soup can", "003 cracker box"]);
    let plan = grasp::plan(&sim.cell, 0, 0.0);
    sim.grip(plan.open, 20.0);
    run(&mut sim, 1.0);
    move_through(&mut sim, &[raised(&plan.tcp, 0.1), plan.tcp], 1.0);
    sim.grip(0.0, 20.0);
    run(&mut sim, 1.0);
    assert_eq!(sim.held(), Some(0));
    // The can's bottom 5 cm into the top of the cracker box.
    let bottom = |sim: &SimArm, i: usize| {
        sim.cell.objects[i]
            .shape
            .compute_aabb(&sim.cell.shape_pose(i))
    };
    let tcp_over_bottom = plan.tcp.translation.z - bottom(&sim, 0).mins.z;
    let top = bottom(&sim, 1);
    let centre = (top.mins + top.maxs) * 0.5;
    let z = top.maxs.z + tcp_over_bottom - 0.05;
    let into = Pose::from_parts(Vector::new(centre.x, centre.y, z), plan.tcp.rotation);
    move_through(
        &mut sim,
        &[raised(&plan.tcp, 0.35), raised(&into, 0.1)],
        2.0,
    );
    let ended = move_through(&mut sim, &[into], 1.0);
    assert!(
        matches!(&ended[..], [Ended::Follow(Err(FollowError::PathToleranceViolated(m)))] if m.contains("tomato")),
        "{ended:?}"
    );
    let tcp = motion::tcp_pose(&sim.cell).translation.z;
    assert!(
        tcp > into.translation.z + 0.04,
        "it stopped at once ({tcp} vs {})",
        into.translation.z
    );
}
