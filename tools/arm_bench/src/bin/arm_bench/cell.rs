//! `--cell`: the bench flags the cell's nodes do not take, and the BoxED scenes packed through
//! the launched cell (`launch_scripts/cell.sh` in a private network namespace) instead of in
//! this process.

use super::{mesh_dir, Args};
use arm_bench::orders::BenchOrder;
use arm_bench::stats::{place_object_times, Stats};
use catalog::Catalog;
use cell_world::cell::RATE_HZ;
use placement::MAX_ABOVE_RIM;

/// The bench flags the cell's nodes take from their parameter files only: with `--cell` each must
/// keep its default, so bench and cell pack the same way.
pub(super) fn check_cell_args(args: &Args) -> anyhow::Result<()> {
    let defaults = placement::PlaceParams::default();
    let changed = [
        ("--rate", args.rate != RATE_HZ),
        ("--max-above-rim", args.max_above_rim != MAX_ABOVE_RIM),
        ("--weights", !args.weights.is_empty()),
        ("--urdf-dir", args.urdf_dir.is_some()),
        ("--no-verify", args.no_verify),
        ("--yield-to-displaced", args.yield_to_displaced),
        ("--careless", args.careless),
        ("--no-repick", args.no_repick),
        ("--settle", args.settle != defaults.settle),
        ("--drops", args.drops != defaults.verify_budget),
        ("--no-lookahead", args.no_lookahead),
        ("--svg-dir", args.svg_dir.is_some()),
    ];
    let changed: Vec<&str> = changed
        .iter()
        .filter(|(_, c)| *c)
        .map(|(f, _)| *f)
        .collect();
    if !changed.is_empty() {
        anyhow::bail!(
            "--cell packs with the nodes' own parameters: leave out {}",
            changed.join(", ")
        );
    }
    if args.policy.iter().any(|p| p != "planner") {
        anyhow::bail!("--cell packs with the cell's planner: give --policy planner");
    }
    Ok(())
}

/// Packs each BoxED scene of `orders` through the launched cell, one cell at a time: arm_sim
/// given the scene's table, its seed as the bench's, the shapes as the bench's.
pub(super) fn through_cell(
    name: &str,
    orders: &[BenchOrder],
    args: &Args,
    catalog: &Catalog,
) -> anyhow::Result<Stats> {
    use arm_bench::through_cell::{pack, LaunchedCell};
    let mut stats = Stats {
        through_cell: true,
        ..Stats::default()
    };
    for (k, order) in orders.iter().enumerate() {
        let Some(scene) = &order.scene_dir else {
            say!(
                args,
                "{name:<10} {}: not a BoxED scene, packed by the bench only",
                order.id
            );
            continue;
        };
        let seed = args.seed.wrapping_add(k as u64);
        let mut launch: Vec<String> = [
            format!("scene:={}", scene.display()),
            format!("seed:={seed}"),
            format!("send_layout:={}", args.layout),
        ]
        .into_iter()
        .flat_map(|p| ["--param".to_string(), "arm_sim".to_string(), p])
        .collect();
        if let (Some(dir), false) = (mesh_dir(args), args.primitives) {
            launch.extend(["--meshes".to_string(), dir.display().to_string()]);
        }
        let cell = LaunchedCell::start(&launch)?;
        let out = pack(&cell, &order.id, &order.items)?;
        let out = out.with_placer_times(&cell.stop());
        if args.verbose {
            say!(
                args,
                "{name:<10} {}: {} of {} in the box; /place_object {:?}: {}",
                order.id,
                out.in_box().len(),
                order.items.len(),
                out.placer,
                out.end.reason
            );
        }
        stats.add_cell(&out, &order.items, catalog);
    }
    say!(
        args,
        "{name:<10} /place_object: {}",
        place_object_times(&stats.placer_times)
    );
    Ok(stats)
}
