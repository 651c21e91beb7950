//! Packs one order in the given sequence and prints where everything ended (debugging the
//! placement heuristic): `cargo run --release -p arm_sim --example pack_order -- [--seed N] item...`
//! (items in packing order; `ARM_SIM_DEBUG=1` prints every placement's height map).

use arm_sim::episode::{run_order, EpisodeConfig, NoObserver};
use arm_sim::policy;
use catalog::Catalog;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = EpisodeConfig::default();
    if args.first().map(String::as_str) == Some("--seed") && args.len() > 1 {
        config.cell.seed = args[1].parse().unwrap_or(0);
        args.drain(..2);
    }
    let catalog = Catalog::builtin();
    let items: Vec<String> = args
        .iter()
        .map(|a| catalog.lookup(a).map_or(a.clone(), |s| s.name.clone()))
        .collect();
    let out = run_order(
        &config,
        &catalog,
        "debug",
        &items,
        policy::scripted(items.clone()),
        &mut NoObserver,
    );
    for o in &out.objects {
        println!(
            "{:<24} placed {:<5} in_box {:<5} {:?}",
            o.object, o.placed, o.in_box, o.pose.position
        );
    }
    println!("{:?} ({:.1} s simulated)", out.outcome, out.sim_time);
}
