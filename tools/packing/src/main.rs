//! `packing`: the packing cell's command line. Each subcommand lives in its own module; this file
//! only parses arguments and dispatches.

use clap::{Parser, Subcommand};

mod bag;
mod cell;
mod follow;
mod keystore;
mod learn;

#[derive(Parser)]
#[command(name = "packing", version, about = "The packing cell's command line")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Learn the sequence models from demonstrations and write them to a model file.
    Train(learn::TrainArgs),
    /// Evaluate every sequencing method against human orders.
    Eval(learn::EvalArgs),
    /// Draw the learned chain.
    Chain(learn::ChainArgs),
    /// Publish an order to a running cell and follow it until it is done.
    Order(cell::OrderArgs),
    /// Ask the planner's /next_object what to pack next, given what is packed.
    Next(cell::NextArgs),
    /// Make SROS2 keystores and enclaves for a secure cell (DDS Security).
    Keystore(keystore::KeystoreArgs),
    /// Inspect or repair recorded bags (rosbag2, MCAP).
    Bag(bag::BagArgs),
    /// Bring up loopback (with multicast) in a fresh network namespace; used by the launch scripts.
    #[command(hide = true)]
    LoopbackUp,
}

fn main() -> anyhow::Result<std::process::ExitCode> {
    let ok = |result: anyhow::Result<()>| result.map(|()| std::process::ExitCode::SUCCESS);
    match Cli::parse().command {
        Command::Order(a) => cell::order(a),
        Command::Next(a) => cell::next(a),
        Command::LoopbackUp => ok(cell_runtime::netns::bring_up_loopback().map_err(Into::into)),
        Command::Bag(a) => ok(bag::run(a)),
        Command::Keystore(a) => ok(keystore::run(a)),
        Command::Train(a) => ok(learn::train(a)),
        Command::Eval(a) => ok(learn::eval(a)),
        Command::Chain(a) => ok(learn::chain(a)),
    }
}
