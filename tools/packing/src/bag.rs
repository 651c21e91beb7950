//! `packing bag info DIR` and `packing bag repair DIR`: thin wrappers over the `bag` library.
//! Also the bag side of `packing train --bags DIR`.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct BagArgs {
    #[command(subcommand)]
    command: BagCommand,
}

#[derive(clap::Subcommand)]
enum BagCommand {
    /// Print what a bag holds: files, time span, topics with types and counts, compression.
    Info {
        /// A bag directory (or a folder of bags: each is shown).
        dir: PathBuf,
    },
    /// Restore the MCAP summary and metadata.yaml of a bag whose recorder was killed.
    Repair {
        /// A bag directory (or a folder of bags: each is repaired).
        dir: PathBuf,
    },
}

pub fn run(a: BagArgs) -> Result<()> {
    match a.command {
        BagCommand::Info { dir } => {
            for b in bags(&dir)? {
                let info =
                    bag::info::info(&b).with_context(|| format!("reading {}", b.display()))?;
                println!("Bag: {}\n{info}", b.display());
            }
        }
        BagCommand::Repair { dir } => {
            for b in bags(&dir)? {
                let report = bag::repair::repair(&b)
                    .with_context(|| format!("repairing {}", b.display()))?;
                println!("Bag: {}\n{report}", b.display());
            }
        }
    }
    Ok(())
}

fn bags(dir: &Path) -> Result<Vec<PathBuf>> {
    let found = bag::reader::find_bags(dir)?;
    anyhow::ensure!(
        !found.is_empty(),
        "{}: no bag here (no metadata.yaml or .mcap file)",
        dir.display()
    );
    Ok(found)
}

/// The demonstrations recorded in the bags under `dir`.
pub fn demonstrations_from_bags(dir: &Path) -> Result<Vec<boxed::Demonstration>> {
    bag::demonstrations_from_bags(dir)
        .with_context(|| format!("reading demonstrations from the bags in {}", dir.display()))
}
