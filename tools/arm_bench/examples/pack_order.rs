//! Packs one order and prints where everything ended (debugging the placement):
//! `cargo run --release -p arm_bench --example pack_order -- [--seed N] [--meshes DIR] [--planner]
//! item...` packs
//! the items in the given sequence (`--planner`: in the planner's default order, as the node does); `... -- --scene DIR` packs a BoxED scene's table in the planner's default
//! order (`choice_medoid`, by the planner node's own library). `PACK_ORDER_DEBUG=1` prints the
//! library's debug log (every placement, drop test and load peak); `PACK_ORDER_WEIGHTS=turn=1.0`
//! overrides placement weights.

use arm_bench::CellPlanner;
use arm_episode::episode::{run_order, EpisodeConfig, EpisodeOutcome, NoObserver};
use arm_episode::policy;
use catalog::Catalog;
use cell_world::scene::SceneTable;

fn main() {
    // `log::debug!` lines on stderr when `PACK_ORDER_DEBUG` is set.
    if std::env::var_os("PACK_ORDER_DEBUG").is_some() {
        arm_bench::stderr_log::install(log::LevelFilter::Debug, &[]);
    }
    let catalog = Catalog::builtin();
    match Request::from_env(&catalog).and_then(|r| r.pack(&catalog)) {
        Ok(out) => print_outcome(&out),
        Err(e) => eprintln!("{e}"),
    }
}

/// What the command line and `PACK_ORDER_WEIGHTS` ask for.
struct Request {
    config: EpisodeConfig,
    /// `--scene`: a BoxED scene's table, packed instead of `items`.
    scene: Option<SceneTable>,
    /// `--planner`: `items` in the planner's default order.
    planner_order: bool,
    /// The items (catalog names or what `Catalog::lookup` finds them by), in packing order.
    items: Vec<String>,
}

impl Request {
    /// The request of `PACK_ORDER_WEIGHTS` and the command line: the flags first, then the items.
    fn from_env(catalog: &Catalog) -> Result<Request, String> {
        let mut config = EpisodeConfig::default();
        // Placement weights to override, as `arm_bench --weights` takes them.
        if let Ok(w) = std::env::var("PACK_ORDER_WEIGHTS") {
            config
                .place
                .weights
                .set(&w)
                .map_err(|e| format!("PACK_ORDER_WEIGHTS: {e}"))?;
        }
        let mut args: Vec<String> = std::env::args().skip(1).collect();
        let mut scene = None;
        let mut planner_order = false;
        loop {
            match args.first().map(String::as_str) {
                Some("--seed") if args.len() > 1 => {
                    config.cell.seed = args[1].parse().unwrap_or(0);
                    args.drain(..2);
                }
                Some("--scene") if args.len() > 1 => {
                    scene = Some(
                        SceneTable::load(args[1].as_ref(), catalog).map_err(|e| e.to_string())?,
                    );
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
                    config.place.weights.set(&args[1])?;
                    args.drain(..2);
                }
                _ => break,
            }
        }
        Ok(Request {
            config,
            scene,
            planner_order,
            items: args,
        })
    }

    /// Packs the scene's table in the planner's order, or the items in the planner's order
    /// (`--planner`) or as given.
    fn pack(mut self, catalog: &Catalog) -> Result<EpisodeOutcome, String> {
        let model = sequence::Model::builtin();
        if let Some(table) = &self.scene {
            let items = table.items();
            self.config.cell.layout = table
                .layout_for(&items, catalog)
                .map_err(|e| e.to_string())?;
            return planned(&self.config, catalog, &model, &table.key, &items);
        }
        let items: Vec<String> = self
            .items
            .iter()
            .map(|a| catalog.lookup(a).map_or(a.clone(), |s| s.name.clone()))
            .collect();
        if self.planner_order {
            return planned(&self.config, catalog, &model, "debug", &items);
        }
        Ok(run_order(
            &self.config,
            catalog,
            "debug",
            &items,
            &mut policy::scripted(items.clone()),
            &mut NoObserver,
        ))
    }
}

/// Packs `items` as the cell does: in the planner's default order (`choice_medoid`, by the
/// planner node's own library, careful), `/next_object` asked before every pick.
fn planned(
    config: &EpisodeConfig,
    catalog: &Catalog,
    model: &sequence::Model,
    order_id: &str,
    items: &[String],
) -> Result<EpisodeOutcome, String> {
    let planner = CellPlanner::new(model, "choice_medoid", true, order_id, items)
        .map_err(|e| format!("{e:#}"))?;
    let mut asked = planner.asked(order_id);
    Ok(run_order(
        config,
        catalog,
        order_id,
        items,
        &mut asked,
        &mut NoObserver,
    ))
}

/// Where every object ended, the fragile ones overloaded, and how the order ended.
fn print_outcome(out: &EpisodeOutcome) {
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
