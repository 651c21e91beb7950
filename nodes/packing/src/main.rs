//! `packing`: the packing cell's command line. Each subcommand lives in its own module; this file
//! only parses arguments and dispatches.

use clap::{Parser, Subcommand};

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
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Train(a) => learn::train(a),
        Command::Eval(a) => learn::eval(a),
        Command::Chain(a) => learn::chain(a),
    }
}
