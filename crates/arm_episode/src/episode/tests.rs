use super::*;
use crate::policy;

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

pub(crate) fn ten_items() -> Vec<String> {
    names(&[
        "003 cracker box",
        "004 sugar box",
        "005 tomato soup can",
        "007 tuna fish can",
        "008 pudding box",
        "010 potted meat can",
        "014 lemon",
        "012 strawberry",
        "018 plum",
        "058 golf ball",
    ])
}

fn run(items: &[String], seed: u64) -> EpisodeOutcome {
    let catalog = Catalog::builtin();
    let mut config = EpisodeConfig::default();
    config.cell.seed = seed;
    let order = policy::heuristic(&catalog, items);
    run_order(
        &config,
        &catalog,
        "test",
        items,
        &mut policy::scripted(order),
        &mut NoObserver,
    )
}

#[test]
fn ten_objects_end_in_the_box_without_overload() {
    let out = run(&ten_items(), 7);
    for o in &out.objects {
        eprintln!(
            "{} in_box {} {:?} below {:?}",
            o.object, o.in_box, o.pose.position, o.fragile_below
        );
    }
    eprintln!("fragile {:?} sim {:.1}s", out.fragile, out.sim_time);
    assert_eq!(out.outcome, OrderOutcome::Done);
    assert_eq!(out.objects.len(), 10);
    assert!(out.objects.iter().all(|o| o.in_box), "not all in the box");
    assert!(
        out.violations().is_empty(),
        "overloaded: {:?}",
        out.violations()
    );
}

#[test]
fn same_order_and_seed_give_identical_poses() {
    let a = run(&ten_items(), 3);
    let b = run(&ten_items(), 3);
    assert_eq!(a.outcome, b.outcome);
    let bits = |o: &EpisodeOutcome| -> Vec<u64> {
        o.objects
            .iter()
            .flat_map(|x| {
                x.pose
                    .position
                    .iter()
                    .chain(x.pose.orientation.iter())
                    .map(|v| v.to_bits())
            })
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.steps, b.steps);
}

/// Bounding volume 21.5 l: more than the box holds even with every top at the limit
/// (0.346 x 0.228 x (0.165 + 0.10) m = 20.9 l).
pub(crate) fn impossible_items() -> Vec<String> {
    let mut items = vec!["003 cracker box".to_string(); 5];
    items.extend(vec!["021 bleach cleanser".to_string(); 2]);
    items.extend(vec!["008 pudding box".to_string(); 8]);
    items
}

#[test]
fn an_impossible_order_fails_with_the_objects_left_out_and_everything_else_packed() {
    let out = run(&impossible_items(), 1);
    let OrderOutcome::Failed(OrderFailure::BoxFull(full)) = &out.outcome else {
        panic!(
            "21.5 l of bounding boxes cannot fit a 20.9 l box: {:?}",
            out.outcome
        );
    };
    let reason = out.outcome_reason();
    assert!(reason.contains("box full"), "{reason}");
    let left: Vec<&ObjectOutcome> = out.objects.iter().filter(|o| !o.placed).collect();
    assert!(!left.is_empty());
    for o in &left {
        assert!(
            full.left_out
                .iter()
                .any(|(id, cause)| *id == o.object && cause.is_some()),
            "{} not left out with its cause: {full:?}",
            o.object
        );
        assert!(
            reason.contains(&o.object),
            "{} not named in: {reason}",
            o.object
        );
    }
    let packed: Vec<&ObjectOutcome> = out.objects.iter().filter(|o| o.placed).collect();
    assert!(packed.len() >= 3, "only {} packed: {reason}", packed.len());
    assert!(
        packed.iter().all(|o| o.in_box),
        "outside: {:?}",
        out.outside_box()
    );
    assert_eq!((full.packed, full.total), (packed.len(), 15));
    assert!(reason.contains(&format!("{} of 15 objects packed", packed.len())));
}

fn outcome_of(object: &str, in_box: bool, failure: Option<Failure>) -> ObjectOutcome {
    ObjectOutcome {
        object: object.to_string(),
        name: object.to_string(),
        pose: FramePose::IDENTITY,
        in_box,
        below_rim: in_box,
        above_rim: -0.05,
        placed: true,
        turned: false,
        fragile_below: Vec::new(),
        failure,
    }
}

#[test]
fn an_order_is_done_only_when_every_object_is_in_the_box() {
    let packed = [
        outcome_of("apple #1", true, None),
        outcome_of("pear #1", true, None),
    ];
    assert_eq!(honest(OrderOutcome::Done, &packed), OrderOutcome::Done);
    let pushed = Failure::PushedOut("bread #1".into());
    let one_out = [
        outcome_of("apple #1", true, None),
        outcome_of("pear #1", false, Some(pushed)),
    ];
    let OrderOutcome::Failed(reason) = honest(OrderOutcome::Done, &one_out) else {
        panic!("a pear outside the box is not done");
    };
    assert_eq!(
        reason,
        OrderFailure::OutsideTheBox(
            "1 of 2 objects in the box; outside: pear #1 (pushed out while bread #1 was packed)"
                .into()
        )
    );
    let failed = OrderOutcome::Failed(OrderFailure::Arm("cannot reach".into()));
    assert_eq!(honest(failed.clone(), &one_out), failed);
}

fn upright(o: &ObjectOutcome) -> bool {
    let q = convert::pose(&o.pose).rotation;
    (q * Vector::Z).z.abs() > 0.99
}

#[test]
fn tall_items_stand_upright_above_the_rim_and_count_as_in_the_box() {
    let items = names(&[
        "021 bleach cleanser",
        "003 cracker box",
        "006 mustard bottle",
    ]);
    // No regrasps: everything goes in as it stands on the table, upright. The bleach goes
    // first: after the cracker box, which stands against the arm's wall, no place the arm
    // carries a standing bleach to is left, and it lies down.
    let catalog = Catalog::builtin();
    let mut config = EpisodeConfig::default();
    config.cell.seed = 2;
    config.place.weights.turn = 1.0;
    let order = items.clone();
    let out = run_order(
        &config,
        &catalog,
        "tall",
        &items,
        &mut policy::scripted(order),
        &mut NoObserver,
    );
    assert_eq!(out.outcome, OrderOutcome::Done);
    let Some(bleach) = out.objects.iter().find(|o| o.name == "021 bleach cleanser") else {
        panic!("no bleach in {:?}", out.objects);
    };
    assert!(bleach.in_box && upright(bleach), "{bleach:?}");
    // 25.1 cm tall in a 16.5 cm box: in the box, not below the rim.
    assert!((bleach.above_rim - 0.086).abs() < 0.01, "{bleach:?}");
    assert!(!bleach.below_rim);
    assert_eq!(out.in_box_count().0, 3);
}

#[test]
fn a_regrasp_turns_the_object_smoothly_on_tf_and_costs_five_seconds() {
    // Make every other resting pose cheaper, so the soup can goes in lying on its side.
    let catalog = Catalog::builtin();
    let items = names(&["005 tomato soup can"]);
    let mut config = EpisodeConfig::default();
    config.place.weights.turn = -1.0;
    let mut poses = Vec::new();
    let mut obs = |s: &Snapshot| {
        if let Some((_, p)) = s.frames.iter().find(|(id, _)| id.starts_with("005")) {
            poses.push(convert::pose(p).rotation);
        }
    };
    let out = run_order(
        &config,
        &catalog,
        "turn",
        &items,
        &mut policy::scripted(items.clone()),
        &mut obs,
    );
    assert_eq!(out.outcome, OrderOutcome::Done);
    let can = &out.objects[0];
    assert!(can.turned && can.in_box && !upright(can), "{can:?}");
    assert!(out.sim_time > REGRASP_TIME + 2.0, "{}", out.sim_time);
    // At 50 Hz no frame jumps: the turn is spread over the 5 s.
    let jump = poses
        .windows(2)
        .map(|w| w[0].angle_between(w[1]))
        .fold(0.0, f32::max);
    assert!(jump < 0.05, "largest turn between frames {jump} rad");
}

#[test]
fn unknown_and_unavailable_items_fail_without_panicking() {
    let catalog = Catalog::builtin();
    let config = EpisodeConfig::default();
    let out = run_order(
        &config,
        &catalog,
        "x",
        &names(&["004 sugar box", "999 anvil"]),
        &mut policy::scripted(vec![]),
        &mut NoObserver,
    );
    assert!(
        matches!(&out.outcome, OrderOutcome::Failed(OrderFailure::InvalidOrder(r)) if r.contains("999 anvil")),
        "{:?}",
        out.outcome
    );
    let items = names(&["004 sugar box"]);
    let mut ask = |_: &[String]| -> Result<Option<String>, String> { Ok(Some("013 apple".into())) };
    let out = run_order(&config, &catalog, "y", &items, &mut ask, &mut NoObserver);
    assert!(
        matches!(&out.outcome, OrderOutcome::Failed(OrderFailure::Planner(r)) if r.contains("none is left")),
        "{:?}",
        out.outcome
    );
    let mut fail = |_: &[String]| -> Result<Option<String>, String> { Err("planner down".into()) };
    let out = run_order(&config, &catalog, "z", &items, &mut fail, &mut NoObserver);
    assert!(
        matches!(&out.outcome, OrderOutcome::Failed(OrderFailure::Planner(r)) if r.contains("planner down")),
        "{:?}",
        out.outcome
    );
}

#[test]
fn an_unreachable_place_fails_with_a_reason() {
    // Put the only object far out of reach on the table.
    let catalog = Catalog::builtin();
    let mut config = EpisodeConfig::default();
    config.cell.layout = cell_world::cell::Layout::Given(vec![([0.85, 0.45], 0.0)]);
    let items = names(&["007 tuna fish can"]);
    let out = run_order(
        &config,
        &catalog,
        "far",
        &items,
        &mut policy::scripted(items.clone()),
        &mut NoObserver,
    );
    assert!(
        matches!(&out.outcome, OrderOutcome::Failed(OrderFailure::Arm(r)) if r.contains("cannot reach")),
        "{:?}",
        out.outcome
    );
}

#[test]
fn the_observer_sees_joint_states_and_frames_at_the_default_observe_hz() {
    let catalog = Catalog::builtin();
    let items = names(&["007 tuna fish can"]);
    let mut times = Vec::new();
    let mut frames = 0;
    let mut obs = |s: &Snapshot| {
        times.push(s.time);
        frames = s.frames.len();
        assert_eq!(s.joint_names.len(), s.joint_positions.len());
    };
    let out = run_order(
        &EpisodeConfig::default(),
        &catalog,
        "o",
        &items,
        &mut policy::scripted(items.clone()),
        &mut obs,
    );
    assert_eq!(out.outcome, OrderOutcome::Done);
    let rate = (times.len() - 1) as f64 / (times.last().unwrap() - times[0]);
    assert!((rate - OBSERVE_HZ).abs() < 1.0, "rate {rate}");
    assert!(frames > 2 + 12, "frames {frames}");
}

/// Told of each placed object once, in packing order, as it settles: before the next is
/// placed, the last at the end; what it is told is what the order ends with.
#[test]
fn the_observer_is_told_each_object_as_it_settles() {
    struct Settled {
        told: Vec<(usize, String, bool, f64)>,
        time: f64,
    }
    impl Observer for Settled {
        fn observe(&mut self, s: &Snapshot) {
            self.time = s.time;
        }
        fn settled(&mut self, index: usize, o: &ObjectOutcome) {
            self.told.push((index, o.name.clone(), o.in_box, self.time));
        }
    }
    let items = names(&["007 tuna fish can", "058 golf ball", "013 apple"]);
    let mut seen = Settled {
        told: Vec::new(),
        time: 0.0,
    };
    let out = run_order(
        &EpisodeConfig::default(),
        &Catalog::builtin(),
        "o",
        &items,
        &mut policy::scripted(items.clone()),
        &mut seen,
    );
    assert_eq!(out.outcome, OrderOutcome::Done);
    let told: Vec<(usize, &str, bool)> = seen
        .told
        .iter()
        .map(|(k, name, in_box, _)| (*k, name.as_str(), *in_box))
        .collect();
    let ended: Vec<(usize, &str, bool)> = out
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| (k, o.name.as_str(), o.in_box))
        .collect();
    assert_eq!(told, ended);
    assert!(seen.told[0].3 < seen.told[1].3 && seen.told[1].3 < seen.told[2].3);
    assert!(
        seen.told[1].3 < out.sim_time - 1.0,
        "told while the order ran"
    );
}

mod straighten_tests {
    use super::*;

    /// Runs `check` on a run that has packed a bleach bottle (object 0).
    fn with_a_packed_bleach(check: impl FnOnce(&mut Run, f64)) {
        let catalog = Catalog::builtin();
        let config = EpisodeConfig::default();
        let items = vec!["021 bleach cleanser".to_string()];
        let cell = Cell::new(&config.cell, &catalog, &items).expect("cell");
        let mut placer = Placer::new(catalog.clone(), config.cell.clone(), config.place.clone())
            .expect("placer");
        let mut observer = NoObserver;
        let mut run = Run::new(&config, cell, &mut placer, &mut observer);
        assert_eq!(run.try_pack(0, false), Ok(Attempt::Packed));
        check(&mut run, config.place.max_above_rim);
    }

    /// A bleach bottle packed, then laid across the box on both long walls' tops (out of the
    /// box, over it): taken out and packed again, it ends in the box.
    #[test]
    fn an_object_left_across_the_walls_is_packed_again() {
        with_a_packed_bleach(|run, max_above_rim| {
            lay_across_the_walls(&mut run.cell, 0);
            run.wait(1.0);
            assert!(
                run.sticks_out_within_reach(0),
                "{:?}",
                box_fit::box_fit(&run.cell, 0)
            );
            // Still rocking, it would be taken all the same.
            let body = run.cell.objects[0].body;
            run.cell.world.bodies[body].set_angvel(Vector::new(0.0, 1.0, 0.0), true);
            assert!(run.sticks_out_within_reach(0));
            run.cell.world.bodies[body].set_angvel(Vector::ZERO, true);
            run.straighten().expect("the arm follows its paths");
            assert_eq!(run.repicked, vec![0], "taken out once");
            assert!(box_fit::in_box(&run.cell, 0, max_above_rim));
            assert_eq!(run.placed, vec![0]);
        });
    }

    #[test]
    fn an_object_is_put_in_again_at_most_twice() {
        with_a_packed_bleach(|run, max_above_rim| {
            for times in 1..=REPICKS + 1 {
                lay_across_the_walls(&mut run.cell, 0);
                run.wait(1.0);
                run.straighten().expect("the arm follows its paths");
                let in_box = box_fit::in_box(&run.cell, 0, max_above_rim);
                assert_eq!(in_box, times <= REPICKS, "laid across {times} times");
            }
            assert_eq!(run.repicked, vec![0; REPICKS]);
        });
    }

    /// Lays object `i` on its side across the box's width, its bottom 2 mm over the rim.
    fn lay_across_the_walls(cell: &mut Cell, i: usize) {
        let across =
            cell.box_frame.rotation * Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2);
        let body = cell.objects[i].body;
        cell.world.bodies[body].set_position(Pose::from_parts(Vector::ZERO, across), true);
        let aabb = cell.objects[i].shape.compute_aabb(&cell.shape_pose(i));
        let centre = cell.box_frame.translation;
        let shift = Vector::new(
            centre.x - (aabb.mins.x + aabb.maxs.x) * 0.5,
            centre.y - (aabb.mins.y + aabb.maxs.y) * 0.5,
            cell.rim_z() as Real + 0.002 - aabb.mins.z,
        );
        let b = &mut cell.world.bodies[body];
        b.set_position(Pose::from_parts(shift, across), true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
    }
}

#[cfg(test)]
mod descent_tests {
    use super::*;

    /// A can lowered onto its place meets a lemon hanging 6 cm over it (as a pile that moved
    /// since the plan would put one there): the arm goes back up and lowers it onto another
    /// place, not onto the lemon.
    #[test]
    fn blocked_high_above_its_place_the_arm_goes_back_up_and_takes_another() {
        let catalog = Catalog::builtin();
        let config = EpisodeConfig::default();
        let items = ["005 tomato soup can", "014 lemon"]
            .map(String::from)
            .to_vec();
        let cell = Cell::new(&config.cell, &catalog, &items).expect("cell");
        let mut placer = Placer::new(catalog.clone(), config.cell.clone(), config.place.clone())
            .expect("placer");
        let mut observer = NoObserver;
        let mut run = Run::new(&config, cell, &mut placer, &mut observer);
        let picked = run.pick_up(0, "can").expect("picked");
        let first = run.place(0, false).expect("placer").expect("a place");
        // The lemon's bottom 6 cm over the can's top at its place.
        let can_top = first.pose.translation.z + run.cell.objects[0].aabb_at(0.0).1.z;
        let lemon_z = can_top + 0.06 - run.cell.objects[1].aabb_at(0.0).0.z;
        let over = Vector::new(first.pose.translation.x, first.pose.translation.y, lemon_z);
        let b = &mut run.cell.world.bodies[run.cell.objects[1].body];
        b.set_body_type(RigidBodyType::Fixed, true);
        b.set_translation(over, true);
        let (taken, _, _) = run
            .lower_onto(0, first.clone(), picked.obj_in_tcp, "can")
            .expect("the arm follows its paths");
        let apart = (taken.pose.translation - first.pose.translation).length();
        assert!(apart > 0.02, "let go {apart:.3} m from the blocked place");
        assert!(run
            .fell_from
            .iter()
            .any(|&(o, p)| o == 0 && p == first.pose));
    }
}

#[cfg(test)]
mod hull_tests {
    use super::*;

    /// 20 objects as convex hulls of the BoxED meshes (skipped when the meshes are absent): all end
    /// in the box. Guards against hulls sinking into the floor (rapier's contact recycling).
    #[test]
    fn twenty_hull_objects_end_in_the_box() {
        let Some(dir) = boxed::dataset::default_meshes_dir() else {
            eprintln!("skipped: no BoxED meshes (BOXED_MESHES, or shared/boxed/meshes above here)");
            return;
        };
        let catalog = Catalog::builtin();
        let mut config = EpisodeConfig::default();
        config.cell.seed = 1;
        config.cell.mesh_dir = Some(dir);
        let items = crate::policy::twenty_small_items();
        let order = crate::policy::heuristic(&catalog, &items);
        let out = run_order(
            &config,
            &catalog,
            "hulls",
            &items,
            &mut crate::policy::scripted(order),
            &mut NoObserver,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let outside = out.outside_box();
        assert!(outside.is_empty(), "outside the box: {outside:?}");
    }
}
