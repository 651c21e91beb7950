//! Packs one order and prints where everything ended (debugging the placement):
//! `cargo run --release -p arm_bench --example pack_order -- [--seed N] [--meshes DIR] [--planner]
//! item...` packs
//! the items in the given sequence (`--planner`: in the planner's default order, as the node does); `... -- --scene DIR` packs a BoxED scene's table in the planner's default
//! order (`choice_medoid`, by the planner node's own library). `PACK_ORDER_DEBUG=1` prints the
//! library's debug log (every placement, drop test and load peak); `PACK_ORDER_WEIGHTS=turn=1.0`
//! overrides placement weights.

use arm_bench::CellPlanner;
use arm_episode::episode::{run_order, EpisodeConfig, NoObserver};
use arm_episode::policy;
use catalog::Catalog;
use cell_world::scene::SceneTable;

/// Prints `log::debug!` lines to stderr when `PACK_ORDER_DEBUG` is set.
struct Stderr;

impl log::Log for Stderr {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        eprintln!("{}", record.args());
    }
    fn flush(&self) {}
}

fn main() {
    if std::env::var_os("PACK_ORDER_DEBUG").is_some() {
        let _ = log::set_logger(&Stderr);
        log::set_max_level(log::LevelFilter::Debug);
    }
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = EpisodeConfig::default();
    // Placement weights to override, as `arm_bench --weights` takes them.
    if let Ok(w) = std::env::var("PACK_ORDER_WEIGHTS") {
        if let Err(e) = config.place.weights.set(&w) {
            eprintln!("PACK_ORDER_WEIGHTS: {e}");
            return;
        }
    }
    let catalog = Catalog::builtin();
    let mut scene = None;
    let mut planner_order = false;
    loop {
        match args.first().map(String::as_str) {
            Some("--seed") if args.len() > 1 => {
                config.cell.seed = args[1].parse().unwrap_or(0);
                args.drain(..2);
            }
            Some("--scene") if args.len() > 1 => {
                match SceneTable::load(args[1].as_ref(), &catalog) {
                    Ok(t) => scene = Some(t),
                    Err(e) => {
                        eprintln!("{e}");
                        return;
                    }
                }
                args.drain(..2);
            }
            Some("--meshes") if args.len() > 1 => {
                config.cell.mesh_dir = Some(args[1].clone().into());
                args.drain(..2);
            }
            Some("--planner") => {
                planner_order = true;
                args.drain(..1);
            }
            Some("--weights") if args.len() > 1 => {
                if let Err(e) = config.place.weights.set(&args[1]) {
                    eprintln!("{e}");
                    return;
                }
                args.drain(..2);
            }
            _ => break,
        }
    }
    let model = sequence::Model::builtin();
    let out = if let Some(table) = scene {
        let items = table.items();
        match table.layout_for(&items, &catalog) {
            Ok(layout) => config.cell.layout = layout,
            Err(e) => {
                eprintln!("{e}");
                return;
            }
        }
        let planner = match CellPlanner::new(&model, "choice_medoid", true, &table.key, &items) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("{e:#}");
                return;
            }
        };
        let mut asked = planner.asked(&table.key);
        run_order(
            &config,
            &catalog,
            &table.key,
            &items,
            &mut asked,
            &mut NoObserver,
        )
    } else {
        let items: Vec<String> = args
            .iter()
            .map(|a| catalog.lookup(a).map_or(a.clone(), |s| s.name.clone()))
            .collect();
        if planner_order {
            let planner = match CellPlanner::new(&model, "choice_medoid", true, "debug", &items) {
                Ok(p) => p,
                Err(e) => {
                    eprintln!("{e:#}");
                    return;
                }
            };
            let mut asked = planner.asked("debug");
            run_order(
                &config,
                &catalog,
                "debug",
                &items,
                &mut asked,
                &mut NoObserver,
            )
        } else {
            run_order(
                &config,
                &catalog,
                "debug",
                &items,
                &mut policy::scripted(items.clone()),
                &mut NoObserver,
            )
        }
    };
    for o in &out.objects {
        println!(
            "{:<24} placed {:<5} in_box {:<5} turned {:<5} top {:+.3} m over the rim, at {:.3?} q {:.2?}",
            o.object, o.placed, o.in_box, o.turned, o.above_rim, o.pose.position, o.pose.orientation
        );
    }
    for f in out.violations() {
        println!(
            "overloaded: {} {:.1} N on a limit of {:.1} N",
            f.object, f.peak_load, f.limit
        );
    }
    println!("{:?} ({:.1} s simulated)", out.outcome, out.sim_time);
}
