//! The speed benchmarks: a whole episode timed, and physics steps with a pile of objects.

use arm_episode::episode::{run_order, EpisodeConfig, EpisodeOutcome, NoObserver};
use arm_episode::policy;
use catalog::Catalog;
use cell_world::cell::Layout;
use std::time::Instant;

/// Physics step time (s) with the arm and 20 objects dropped in a heap into the box: 10 s at the
/// configured rate, timing `world.step()` alone. Returns it and how many objects rest in the box.
pub fn pile_step_time(config: &EpisodeConfig, catalog: &Catalog, items: &[String]) -> (f64, usize) {
    use cell_world::cell::Cell;
    use rapier3d::math::{Pose, Real, Vector};
    let mut cfg = config.cell.clone();
    cfg.layout = Layout::Auto;
    let mut cell = Cell::new(&cfg, catalog, items).expect("the bench items fit on the table");
    arm_motion::motion::go_home(&mut cell);
    let b = cell.box_frame.translation;
    for i in 0..cell.objects.len() {
        let (col, row, layer) = (i % 3, (i / 3) % 2, i / 6);
        let p = Vector::new(
            -0.1 + 0.1 * col as Real,
            -0.05 + 0.1 * row as Real,
            0.06 + 0.09 * layer as Real,
        );
        let rot = cell.objects[i].rest;
        cell.world.bodies[cell.objects[i].body].set_position(Pose::from_parts(b + p, rot), true);
    }
    let steps = 2400;
    let start = Instant::now();
    for _ in 0..steps {
        cell.world.step();
    }
    let per_step = start.elapsed().as_secs_f64() / steps as f64;
    let in_box = (0..cell.objects.len())
        .filter(|&i| cell_world::box_fit::in_box(&cell, i, config.place.max_above_rim))
        .count();
    (per_step, in_box)
}

pub fn timed_episode(
    config: &EpisodeConfig,
    catalog: &Catalog,
    items: &[String],
) -> (EpisodeOutcome, f64) {
    let order = policy::heuristic(catalog, items);
    let start = Instant::now();
    let out = run_order(
        config,
        catalog,
        "bench",
        items,
        &mut policy::scripted(order),
        &mut NoObserver,
    );
    (out, start.elapsed().as_secs_f64())
}
