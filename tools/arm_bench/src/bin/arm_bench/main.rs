//! Headless benchmarks of the arm simulation (release build):
//!
//! 1. a 20-object episode at 240 Hz: wall time and times real time (primitives, and hulls when the
//!    mesh folder exists), with the placement's physics checks on;
//! 2. step time with the arm, the box and 20 hull objects (the same episode with hulls);
//! 3. the packing outcome of N orders drawn like BoxED scenes (random objects, copies allowed, whose
//!    bounding volumes sum to 70-90% of the box) for each order policy: share of objects in the box
//!    and below the rim, of orders completed, and of fragile objects loaded beyond their limit;
//! 4. the same over real BoxED scenes, when the dataset is there: each scene's table objects as the
//!    order, laid out as on its table (mapped into the arm's reach); `--json` prints these figures
//!    as one JSON object on stdout (the tables go to stderr then). Policy `people_order` packs each
//!    scene's own order with our placer; `people` is no packing at all but the person's own
//!    placements replayed in our box ([`arm_bench::replay`]), the anchor the others are measured
//!    against.
//!
//! Orders are packed on `--jobs` threads (default 2), one world each; every order's result is the
//! same as when packed alone, so the figures do not depend on the number of threads.
//!
//! `cargo run --release -p arm_bench --bin arm_bench -- --help`

use arm_bench::orders::{draw_orders, scene_orders, BenchOrder};
use arm_bench::replay::{self, Release};
use arm_bench::speed::{pile_step_time, timed_episode};
use arm_bench::stats::{count, volume_in_box, Stats, OVERLAP};
use arm_episode::episode::{run_order, EpisodeConfig, EpisodeOutcome, NoObserver, OrderOutcome};
use arm_episode::policy;
use catalog::Catalog;
use cell_world::cell::{Layout, RATE_HZ};
use clap::Parser;
use packing_msgs::msg::OrderStatus;
use placement::MAX_ABOVE_RIM;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

#[derive(Parser)]
#[command(
    about = "Benchmarks of the arm simulation: episode speed, step time, packing outcome by order policy"
)]
struct Args {
    /// BoxED mesh folder for the hull benchmarks (default: $BOXED_MESHES, else
    /// shared/boxed/meshes in this folder or one above it).
    #[arg(long)]
    meshes: Option<PathBuf>,
    /// Number of drawn orders for the packing outcome (0: none).
    #[arg(long, default_value_t = 50)]
    orders: usize,
    /// Order policies to compare: random; heuristic (large first, fragile last); beam3 (the
    /// paper's, from the `sequence` crate's built-in model); planner (the planner's default,
    /// choice_medoid, from the same model); both planned by the planner node's own library and asked
    /// after every placement as /next_object is; executor (the planner's order packed by the
    /// executor node's library through the simulated hardware's controllers, seeing only joints
    /// and frames);
    /// people_order (each BoxED scene's own order, packed by our placer, scenes only); people
    /// (each scene's own placements replayed in our box, no arm, scenes only).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "random,heuristic,beam3,planner,people_order,people"
    )]
    policy: Vec<String>,
    /// Seed of the order draw and the table layouts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Physics rate (Hz).
    #[arg(long, default_value_t = RATE_HZ)]
    rate: f64,
    /// Skip the speed benchmarks (1, 2).
    #[arg(long)]
    skip_speed: bool,
    /// Skip the packing outcome (3, 4).
    #[arg(long)]
    skip_packing: bool,
    /// BoxED dataset folder for the packing run over real scenes (default: $BOXED_DATASET, else
    /// ../shared/boxed/Dataset); skipped when absent.
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Number of BoxED scenes to pack (spread evenly over the dataset; 0: none).
    #[arg(long, default_value_t = 50)]
    scenes: usize,
    /// Threads packing orders in parallel (one world each).
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// How far (m) a top may stand above the rim.
    #[arg(long, default_value_t = MAX_ABOVE_RIM)]
    max_above_rim: f64,
    /// Placement weights to override, `name=value,...` (gap, base, top, above, far, side,
    /// support, turn, waste, area, bump, people, pose, roll).
    #[arg(long, default_value = "")]
    weights: String,
    /// Pack the BoxED scenes with the catalog primitives (default: the convex hulls of the
    /// meshes, `--meshes`, for every policy; the drawn orders always use primitives).
    #[arg(long)]
    primitives: bool,
    /// A folder with `arm.urdf` and `cell.urdf` to use instead of the built-in ones (another
    /// cell layout).
    #[arg(long)]
    urdf_dir: Option<PathBuf>,
    /// No physics checks of candidate places.
    #[arg(long)]
    no_verify: bool,
    /// Let an object whose every place takes the last place of another still on the table yield
    /// its turn to that one.
    #[arg(long)]
    yield_to_displaced: bool,
    /// Plan beam3 and planner orders as learned from people, without the planner node's careful
    /// step (each fragile object after whatever would crush it, `sequence::careful`).
    #[arg(long)]
    careless: bool,
    /// Leave packed objects that were knocked out onto the table where they fell, or left
    /// sticking out of the box, as they lie (default: the arm packs each again, twice at most).
    #[arg(long)]
    no_repick: bool,
    /// Simulated settling time (s) of a drop test.
    #[arg(long, default_value_t = placement::PlaceParams::default().settle)]
    settle: f64,
    /// Most drop tests a placement makes.
    #[arg(long, default_value_t = placement::PlaceParams::default().verify_budget)]
    drops: usize,
    /// No lookahead: the best candidates in score order only, even where one takes the last
    /// place of an object still on the table.
    #[arg(long)]
    no_lookahead: bool,
    /// Print the scene figures as one JSON object on stdout (the tables go to stderr).
    #[arg(long)]
    json: bool,
    /// Print every order's outcome (objects in the box, box volume filled, reason).
    #[arg(long)]
    verbose: bool,
    /// Print why objects are not in the box: counts per cause (the check that stopped an object
    /// left out, or when a placed one left the box), and per object and cause.
    #[arg(long)]
    why: bool,
    /// Draw every packed box into this folder (`<policy>_<order>.svg`: from above and from the
    /// side, coloured by packing order, with the rim and what was left out).
    #[arg(long)]
    svg_dir: Option<PathBuf>,
    /// Pack the other BoxED scenes: every scene that `--scenes` does not pick (the development set
    /// is the `--scenes 50` pick; these were never tuned on).
    #[arg(long)]
    held_out: bool,
    /// The planner is told where the objects were set down (arm_sim's `send_layout:=true`).
    #[arg(long)]
    layout: bool,
    /// Pack only the BoxED scenes with these keys (`p19_s1,p25_s2`), of those `--scenes` picks.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Print the arm simulation's log records up to this level on stderr (`debug`: every
    /// placement's candidates and drop tests).
    #[arg(long)]
    log: Option<log::Level>,
    /// Pack the BoxED scenes through the launched cell instead (policy `planner` only): for each
    /// scene `launch_scripts/cell.sh` starts the nodes in a private network namespace, with the
    /// scene's table, the planner told the layout, and the same shapes; the order goes to
    /// `/orders` and the figures come from `/order_status` and `/placements` (those these do not
    /// carry, such as heights over the rim, are null in the JSON).
    #[arg(long)]
    cell: bool,
}

/// Prints to stdout, or to stderr when stdout carries the JSON.
macro_rules! say {
    ($args:expr, $($t:tt)*) => {
        if $args.json { eprintln!($($t)*) } else { println!($($t)*) }
    };
}

mod cell;

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.cell {
        cell::check_cell_args(&args)?;
        arm_bench::through_cell::enter_private_network()?;
    }
    if let Some(level) = args.log {
        // The arm simulation's own records.
        let targets = &["arm_episode", "placement", "arm_motion", "cell_world"];
        arm_bench::stderr_log::install(level.to_level_filter(), targets);
    }
    let catalog = Catalog::builtin();
    let meshes = mesh_dir(&args);
    let config = episode_config(&args)?;
    if !args.skip_speed {
        speed(&args, &config, &catalog, meshes.as_deref());
    }
    let mut json = None;
    if !args.skip_packing {
        if args.orders > 0 {
            drawn_orders_outcome(&args, &config, &catalog)?;
        }
        json = scenes_outcome(&args, &config, &catalog, meshes.as_deref())?;
    }
    if args.json {
        print_json(json);
    }
    Ok(())
}

/// The episode the flags describe (the cell, the placement, the arm's repicks).
fn episode_config(args: &Args) -> anyhow::Result<EpisodeConfig> {
    let mut config = EpisodeConfig::default();
    config.cell.dt = 1.0 / args.rate;
    config.cell.seed = args.seed;
    config.cell.urdf_dir = args.urdf_dir.clone();
    config.place.max_above_rim = args.max_above_rim;
    config.place.verify = !args.no_verify;
    config.place.verify_budget = args.drops;
    config.place.settle = args.settle;
    config.repick_fallen = !args.no_repick;
    config.send_layout = args.layout;
    config.place.lookahead = !args.no_lookahead;
    config.place.yield_to_displaced = args.yield_to_displaced;
    config
        .place
        .weights
        .set(&args.weights)
        .map_err(anyhow::Error::msg)?;
    Ok(config)
}

/// Benchmarks 1 and 2: the 20-object episode with primitives and, when there are meshes, with
/// hulls; the step time with hulls.
fn speed(args: &Args, config: &EpisodeConfig, catalog: &Catalog, meshes: Option<&Path>) {
    let items = arm_episode::policy::twenty_small_items();
    say!(args, "== 20-object episode at {} Hz ==", args.rate);
    let prim = timed_episode(config, catalog, &items);
    report_speed(args, "primitives", &prim);
    let Some(dir) = meshes else {
        say!(
            args,
            "hulls: no mesh folder (pass --meshes DIR); step time measured with primitives only"
        );
        return;
    };
    let mut hull_config = config.clone();
    hull_config.cell.mesh_dir = Some(dir.to_path_buf());
    let hull = timed_episode(&hull_config, catalog, &items);
    report_speed(args, "hulls", &hull);
    say!(args, "== step time, arm + box + 20 hull objects ==");
    say!(
        args,
        "episode: mean step {:.1} us over {} steps (whole step: IK, physics, load monitor, placement searches and drops)",
        hull.1 * 1e6 / hull.0.steps as f64,
        hull.0.steps
    );
    let (physics, pile) = pile_step_time(&hull_config, catalog, &items);
    say!(
        args,
        "pile: mean physics step {:.1} us over 2400 steps with 20 hulls dropped into the box ({pile} resting in it at the end); hulls from {}",
        physics * 1e6,
        dir.display()
    );
}

/// Benchmark 3: the packing outcome of `--orders` orders drawn like BoxED scenes.
fn drawn_orders_outcome(
    args: &Args,
    config: &EpisodeConfig,
    catalog: &Catalog,
) -> anyhow::Result<()> {
    let orders: Vec<BenchOrder> = draw_orders(catalog, args.orders, args.seed)
        .into_iter()
        .enumerate()
        .map(|(k, items)| BenchOrder {
            id: format!("o{k}"),
            items,
            layout: Layout::Auto,
            table: None,
            scene_dir: None,
            people: None,
            scene: None,
        })
        .collect();
    let title = format!(
        "{} orders like BoxED scenes (70-90% of the box volume",
        orders.len()
    );
    packing_outcome(args, config, catalog, &title, &orders)?;
    Ok(())
}

/// The number of BoxED scenes packed, and each policy's name and totals over them.
type SceneFigures = (usize, Vec<(String, Stats)>);

/// Benchmark 4: the packing outcome of the BoxED scenes, when the dataset is there and
/// `--scenes` is not 0; the number of scenes and each policy's totals, for `--json`.
fn scenes_outcome(
    args: &Args,
    config: &EpisodeConfig,
    catalog: &Catalog,
    meshes: Option<&Path>,
) -> anyhow::Result<Option<SceneFigures>> {
    let Some(dir) = args.dataset.clone().or_else(boxed::dataset::default_dir) else {
        say!(
            args,
            "== BoxED scenes: skipped, no dataset (pass --dataset DIR or set BOXED_DATASET) =="
        );
        return Ok(None);
    };
    if args.scenes == 0 {
        return Ok(None);
    }
    let mut orders = scene_orders(&dir, args.scenes, args.held_out, catalog)?;
    if !args.only.is_empty() {
        orders.retain(|o| args.only.contains(&o.id));
    }
    // Real shapes: with the catalog's boxes people's own placements score 92.5%,
    // with the hulls 98.0% (the people replay).
    let mut config = config.clone();
    match (meshes, args.primitives) {
        (Some(dir), false) => config.cell.mesh_dir = Some(dir.to_path_buf()),
        (None, false) => say!(
            args,
            "no BoxED meshes (pass --meshes DIR): the scenes are packed with the catalog primitives"
        ),
        (_, true) => {}
    }
    let title = format!(
        "{} BoxED scenes from {} (their tables mapped into reach",
        orders.len(),
        dir.display()
    );
    let figures = packing_outcome(args, &config, catalog, &title, &orders)?;
    Ok(Some((orders.len(), figures)))
}

/// The scene figures as one JSON object on stdout (`--json`): `{"scenes": 0, "policies": {}}`
/// when no scenes were packed.
fn print_json(json: Option<SceneFigures>) {
    let (scenes, figures) = json.unwrap_or((0, Vec::new()));
    let policies: serde_json::Map<String, serde_json::Value> = figures
        .iter()
        .map(|(name, s)| (name.clone(), s.json()))
        .collect();
    println!(
        "{}",
        serde_json::json!({ "scenes": scenes, "policies": policies })
    );
}

/// The BoxED mesh folder: `--meshes`, else `$BOXED_MESHES` or `shared/boxed/meshes` above here.
fn mesh_dir(args: &Args) -> Option<PathBuf> {
    args.meshes
        .clone()
        .or_else(boxed::dataset::default_meshes_dir)
        .filter(|d| d.is_dir())
}

/// Packs every order with policy `name`, `args.jobs` at a time, one world each: the outcomes in
/// order.
fn pack_all(
    name: &str,
    orders: &[BenchOrder],
    args: &Args,
    config: &EpisodeConfig,
    catalog: &Catalog,
    model: Option<&sequence::Model>,
) -> anyhow::Result<Vec<(usize, Packed)>> {
    let jobs = args.jobs.max(1);
    let next = AtomicUsize::new(0);
    let outs: Vec<(usize, Result<Packed, String>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..jobs)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(order) = orders.get(k) else { break };
                        if let Some(out) = pack_one(name, k, order, args, config, catalog, model) {
                            done.push((k, out));
                        }
                    }
                    done
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_default())
            .collect()
    });
    let mut outs: Vec<(usize, Packed)> = outs
        .into_iter()
        .map(|(k, r)| {
            r.map(|p| (k, p))
                .map_err(|e| anyhow::anyhow!("{name} on {}: {e}", orders[k].id))
        })
        .collect::<anyhow::Result<_>>()?;
    outs.sort_by_key(|(k, _)| *k);
    Ok(outs)
}

/// Draws every packed box of policy `name` into `dir`.
fn draw_boxes(
    dir: &Path,
    name: &str,
    orders: &[BenchOrder],
    outs: &[(usize, Packed)],
    catalog: &Catalog,
    max_above_rim: f64,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    for (k, (out, _)) in outs {
        let id = &orders[*k].id;
        let placements = order_execution::executor::placement_results(out, max_above_rim);
        let picture = box_picture::packed_box(id, catalog, &placements);
        let file: String = format!("{name}_{id}.svg")
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || ".-_".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        std::fs::write(dir.join(file), picture)?;
    }
    Ok(())
}

/// One order's outcome, for `--verbose`: the releases that start inside another object (the
/// people replay), the share in the box, and where each placed object that left the box is.
fn say_order(
    args: &Args,
    name: &str,
    id: &str,
    out: &EpisodeOutcome,
    releases: &[Release],
    catalog: &Catalog,
) {
    for r in releases.iter().filter(|r| r.depth >= OVERLAP) {
        say!(
            args,
            "  {name} {}: {} released {:.1} mm into {} ({:.1} mm where the others were released)",
            id,
            r.object,
            r.depth * 1000.0,
            r.with,
            r.depth_at_release * 1000.0
        );
    }
    let (in_box, below) = out.in_box_count();
    let filled = volume_in_box(out, catalog);
    say!(
        args,
        "  {name} {}: {in_box}/{} in box ({below} below the rim), {:.0}% filled, {:?}, poses {:016x}",
        id,
        out.objects.len(),
        100.0 * filled / catalog.box_spec.volume(),
        out.outcome,
        out.poses_digest()
    );
    for o in out.objects.iter().filter(|o| o.placed && !o.in_box) {
        let p = &o.pose.position;
        say!(
            args,
            "    {}: {}, its top {:+.3} m over the rim, at ({:.3}, {:.3}, {:.3})",
            o.object,
            o.failure
                .as_ref()
                .map_or("not in the box".to_string(), |f| f.to_string()),
            o.above_rim,
            p[0],
            p[1],
            p[2]
        );
    }
}

/// A policy's line of shares, its failures and, with `--why`, why objects are not in the box.
fn say_policy(args: &Args, name: &str, stats: &Stats, catalog: &Catalog) {
    say!(
        args,
        "{:<10} {:>7.1}% {:>9.1}% {:>10.1}% {:>7.1}% {:>9.1}% {:>6.1}% {:>12.1}% {:>14.1}% {:>9.1}",
        name,
        100.0 * stats.in_box as f64 / stats.objects.max(1) as f64,
        100.0 * stats.below_rim as f64 / stats.objects.max(1) as f64,
        100.0 * stats.volume_in_box / (stats.orders.max(1) as f64 * catalog.box_spec.volume()),
        100.0 * stats.utility / stats.orders.max(1) as f64,
        100.0 * stats.complete as f64 / stats.orders.max(1) as f64,
        100.0 * stats.done as f64 / stats.orders.max(1) as f64,
        100.0 * stats.fragile_over as f64 / stats.fragile.max(1) as f64,
        100.0 * stats.orders_over as f64 / stats.orders.max(1) as f64,
        stats.wall_s
    );
    let mut reasons: Vec<(String, usize)> = Vec::new();
    for (code, reason) in &stats.reasons {
        let key = match *code {
            OrderStatus::REASON_BOX_FULL => "box full",
            OrderStatus::REASON_ARM_FAILED => "the arm failed",
            OrderStatus::REASON_OUTSIDE_THE_BOX => "objects outside the box",
            _ => reason,
        };
        count(&mut reasons, key.to_string());
    }
    if !reasons.is_empty() {
        let text: Vec<String> = reasons.iter().map(|(k, n)| format!("{k}: {n}")).collect();
        say!(args, "{:<10} failures: {}", "", text.join(", "));
    }
    if args.why {
        let mut text: Vec<String> = stats
            .causes
            .iter()
            .map(|(k, n)| format!("{k}: {n}"))
            .collect();
        text.sort();
        say!(args, "{:<10} not in the box: {}", "", text.join(", "));
        let mut by_object = stats.by_object.clone();
        by_object.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        for ((object, cause), n) in by_object {
            say!(args, "{:<10}   {n:>3} {object}: {cause}", "");
        }
        if !stats.overloaded.is_empty() {
            say!(
                args,
                "{:<10} overloaded (peak/limit): {}",
                "",
                stats.overloaded.join(", ")
            );
        }
        if stats.releases > 0 {
            say!(
                args,
                "{:<10} releases starting {:.0} mm or more inside an object or a wall: {} of {}; against the others where they were released: {} (deepest {:.1} mm: {})",
                "",
                OVERLAP * 1000.0,
                stats.overlapping,
                stats.releases,
                stats.overlapping_at_release,
                stats.worst_start.0 * 1000.0,
                stats.worst_start.1
            );
        }
    }
}

/// An order's outcome, and for the people replay its releases.
type Packed = (EpisodeOutcome, Vec<Release>);

/// Packs one order with one policy (`None`: the policy does not apply to it; `Err`: the people
/// replay refused the scene's data).
fn pack_one(
    name: &str,
    k: usize,
    order: &BenchOrder,
    args: &Args,
    config: &EpisodeConfig,
    catalog: &Catalog,
    model: Option<&sequence::Model>,
) -> Option<Result<Packed, String>> {
    let items = &order.items;
    let mut cfg = config.clone();
    cfg.cell.seed = args.seed.wrapping_add(k as u64);
    cfg.cell.layout = order.layout.clone();
    if name == "people" {
        let scene = order.scene.as_ref()?;
        let meshes = mesh_dir(args);
        return Some(
            replay::replay_scene(&cfg, catalog, scene, items, meshes.as_deref())
                .map(|r| (r.outcome, r.releases))
                .map_err(|e| e.to_string()),
        );
    }
    if name == "beam3" || name == "planner" || name == "executor" {
        return Some(pack_planned(name, order, args, &mut cfg, catalog, model?));
    }
    let mut planner: Box<dyn arm_episode::NextObject> = match name {
        "random" => Box::new(policy::scripted(policy::random(
            items,
            args.seed.wrapping_mul(31).wrapping_add(k as u64),
        ))),
        "heuristic" => Box::new(policy::scripted(policy::heuristic(catalog, items))),
        "people_order" => Box::new(policy::scripted(order.people.clone()?)),
        _ => return None,
    };
    let out = run_order(
        &cfg,
        catalog,
        &order.id,
        items,
        planner.as_mut(),
        &mut NoObserver,
    );
    Some(Ok((out, Vec::new())))
}

/// Packs one order as the cell does: planned by the planner node's own library (`beam3` or the
/// default `choice_medoid`), its published sequence laid out on the table in that order as
/// arm_sim lays it out, and `/next_object` asked before every pick.
fn pack_planned(
    name: &str,
    order: &BenchOrder,
    args: &Args,
    cfg: &mut EpisodeConfig,
    catalog: &Catalog,
    model: &sequence::Model,
) -> Result<Packed, String> {
    let method = if name == "beam3" {
        "beam3"
    } else {
        "choice_medoid"
    };
    let planner =
        arm_bench::CellPlanner::new(model, method, !args.careless, &order.id, &order.items)
            .map_err(|e| format!("cannot plan {}: {e:#}", order.id))?;
    let items = planner.sequence().to_vec();
    if let Some(table) = &order.table {
        cfg.cell.layout = table
            .layout_for(&items, catalog)
            .map_err(|e| e.to_string())?;
    }
    if name == "executor" {
        let out = arm_bench::executive::pack(&order.id, &items, cfg, catalog, &planner)?;
        return Ok((out, Vec::new()));
    }
    let out = run_order(
        cfg,
        catalog,
        &order.id,
        &items,
        &mut planner.asked(&order.id),
        &mut NoObserver,
    );
    Ok((out, Vec::new()))
}

/// Packs every order with every policy and prints one line of shares per policy; returns each
/// policy's totals.
fn packing_outcome(
    args: &Args,
    config: &EpisodeConfig,
    catalog: &Catalog,
    title: &str,
    orders: &[BenchOrder],
) -> anyhow::Result<Vec<(String, Stats)>> {
    let mean_items =
        orders.iter().map(|o| o.items.len()).sum::<usize>() as f64 / orders.len().max(1) as f64;
    let jobs = args.jobs.max(1);
    say!(
        args,
        "== packing outcome: {title}, {mean_items:.1} objects on average); {jobs} orders packed in parallel, one world each =="
    );
    say!(
        args,
        "{:<10} {:>8} {:>10} {:>11} {:>8} {:>10} {:>7} {:>13} {:>15} {:>9}",
        "policy",
        "in box",
        "below rim",
        "box filled",
        "utility",
        "completed",
        "done",
        "fragile over",
        "orders w/ over",
        "wall s"
    );
    let model = args
        .policy
        .iter()
        .any(|p| p == "beam3" || p == "planner" || p == "executor")
        .then(sequence::Model::builtin);
    let mut figures = Vec::new();
    const POLICIES: [&str; 7] = [
        "random",
        "heuristic",
        "beam3",
        "planner",
        "executor",
        "people_order",
        "people",
    ];
    for name in &args.policy {
        if !POLICIES.contains(&name.as_str()) {
            anyhow::bail!("unknown policy `{name}` ({})", POLICIES.join(", "));
        }
        if name.starts_with("people") && orders.iter().any(|o| o.scene.is_none()) {
            say!(args, "{name:<10} (only BoxED scenes have people's orders)");
            continue;
        }
        let start = Instant::now();
        if args.cell {
            let mut stats = cell::through_cell(name, orders, args, catalog)?;
            stats.wall_s = start.elapsed().as_secs_f64();
            say_policy(args, name, &stats, catalog);
            figures.push((name.clone(), stats));
            continue;
        }
        let outs = pack_all(name, orders, args, config, catalog, model.as_ref())?;
        if let Some(dir) = &args.svg_dir {
            draw_boxes(dir, name, orders, &outs, catalog, args.max_above_rim)?;
        }
        let mut stats = Stats::default();
        for (k, (out, releases)) in &outs {
            stats.add_releases(releases);
            if args.verbose {
                say_order(args, name, &orders[*k].id, out, releases, catalog);
            }
            stats.add(out, catalog);
        }
        stats.wall_s = start.elapsed().as_secs_f64();
        say_policy(args, name, &stats, catalog);
        figures.push((name.clone(), stats));
    }
    Ok(figures)
}

fn report_speed(args: &Args, what: &str, (out, wall): &(EpisodeOutcome, f64)) {
    let in_box = out.objects.iter().filter(|o| o.in_box).count();
    let outside = out.outside_box();
    say!(
        args,
        "{what}: {:.1} s simulated in {:.2} s wall = {:.1}x real time ({} steps, {:.1} us/step); {} of {} objects in the box{}, {}",
        out.sim_time,
        wall,
        out.sim_time / wall,
        out.steps,
        wall * 1e6 / out.steps as f64,
        in_box,
        out.objects.len(),
        if outside.is_empty() { String::new() } else { format!(" (outside: {})", outside.join(", ")) },
        match &out.outcome {
            OrderOutcome::Done => "done".to_string(),
            OrderOutcome::Failed(r) => format!("failed: {r}"),
        }
    );
}
