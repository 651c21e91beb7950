//! `train`, `eval` and `chain`: the sequence-learning subcommands, thin wrappers over the
//! `sequence` library.

use anyhow::{bail, Context, Result};
use boxed::{dataset, Demonstration};
use sequence::{Model, TrainParams};
use sequence_research::{eval, frontier, svg, unseen};
use std::path::{Path, PathBuf};

/// The dataset folder: `--dataset`, else [`dataset::default_dir`].
pub fn dataset_dir(arg: Option<&Path>) -> Result<PathBuf> {
    match arg {
        Some(d) => Ok(d.to_path_buf()),
        None => dataset::default_dir().context(
            "no BoxED dataset: give --dataset DIR or set BOXED_DATASET (looked for \
             shared/boxed/Dataset in this folder and the folders above it)",
        ),
    }
}

fn load(dir: &Path) -> Result<Vec<Demonstration>> {
    dataset::load_demonstrations(dir)
        .with_context(|| format!("loading the BoxED dataset from {}", dir.display()))
}

#[derive(clap::Args)]
pub struct TrainArgs {
    /// BoxED dataset folder.
    #[arg(long, conflicts_with = "bags")]
    dataset: Option<PathBuf>,
    /// Folder of recorded bags (rebuilt from /demo/scene and /demo/place).
    #[arg(long)]
    bags: Option<PathBuf>,
    /// Model file to write (JSON).
    #[arg(long)]
    out: PathBuf,
    /// Pair support threshold.
    #[arg(long, default_value_t = 0.032)]
    support: f64,
}

pub fn train(a: TrainArgs) -> Result<()> {
    let (demos, source) = if let Some(b) = &a.bags {
        let demos = crate::bag::demonstrations_from_bags(b)?;
        let n = demos.len();
        (demos, format!("bags ({n} scenes)"))
    } else {
        let dir = dataset_dir(a.dataset.as_deref())?;
        let demos = load(&dir)?;
        let n = demos.len();
        (demos, format!("BoxED ({n} scenes)"))
    };
    let params = TrainParams {
        support_threshold: a.support,
        ..TrainParams::default()
    };
    let mut model = sequence::train(&demos, &params);
    model.training.source = source;
    model
        .save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    eprintln!(
        "trained on {} sequences from {} participants: {} objects, {} pairs kept; wrote {}",
        model.training.sequences,
        model.training.participants,
        model.catalog.len(),
        model.pairs.len(),
        a.out.display()
    );
    Ok(())
}

#[derive(clap::Args)]
pub struct EvalArgs {
    /// BoxED dataset folder (training, and testing unless --test-dataset).
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Folds of the cross-validation grouped by participant.
    #[arg(long, default_value_t = 5)]
    folds: usize,
    /// Train on --dataset, test on this folder.
    #[arg(long)]
    test_dataset: Option<PathBuf>,
    /// Print all figures as one JSON object.
    #[arg(long)]
    json: bool,
    /// Objects no demonstration has shown: each object in turn is taken out of training and
    /// planned from its catalog entry (rows known / attributes / appended).
    #[arg(long, conflicts_with = "test_dataset")]
    unseen: bool,
    /// Catalog of the objects' attributes (default: the built-in one).
    #[arg(long)]
    catalog: Option<PathBuf>,
    /// Tau against c2st for the drawn plans (temperatures, medoid of k draws), c2st over
    /// --c2st-seeds seeds.
    #[arg(long, conflicts_with_all = ["test_dataset", "unseen"])]
    frontier: bool,
    /// Seeds of the drawn plans that their c2st is averaged over.
    #[arg(long, default_value_t = 8)]
    c2st_seeds: usize,
    /// Train and plan as if no scene said where its objects lay on the table.
    #[arg(long)]
    no_layout: bool,
}

pub fn eval(a: EvalArgs) -> Result<()> {
    let mut demos = load(&dataset_dir(a.dataset.as_deref())?)?;
    if a.no_layout {
        demos.iter_mut().for_each(|d| d.table.clear());
    }
    let cfg = eval::EvalConfig {
        folds: a.folds,
        c2st_seeds: a.c2st_seeds.max(1),
        ..eval::EvalConfig::default()
    };
    if a.frontier {
        let points = frontier::frontier(&demos, &cfg);
        if a.json {
            println!("{}", serde_json::json!({ "frontier": points }));
        } else {
            println!(
                "{:<14} {:>11} {:>5} {:>15} {:>15}",
                "method", "temperature", "draws", "tau (folds)", "c2st (seeds)"
            );
            for p in &points {
                println!(
                    "{:<14} {:>11} {:>5} {:>15} {:>15}",
                    p.method,
                    p.temperature,
                    p.draws,
                    format!("{:.3} +- {:.3}", p.tau[0], p.tau[1]),
                    format!("{:.3} +- {:.3}", p.c2st[0], p.c2st[1])
                );
            }
        }
        return Ok(());
    }
    if a.folds < 2 && a.test_dataset.is_none() {
        bail!("--folds must be at least 2");
    }
    if a.unseen {
        let products = match &a.catalog {
            Some(p) => catalog::Catalog::load(p)?,
            None => catalog::Catalog::builtin(),
        };
        let report = unseen::unseen(&demos, &cfg, &products, sequence::Method::ChoiceMedoid);
        if a.json {
            println!("{}", report.to_json());
        } else {
            print!("{}", report.table());
        }
        return Ok(());
    }
    let report = match &a.test_dataset {
        Some(t) => eval::train_test(&demos, &load(t)?, &cfg),
        None => {
            if a.folds < 2 {
                bail!("--folds must be at least 2");
            }
            eval::cross_validate(&demos, &cfg)
        }
    };
    if a.json {
        println!("{}", report.to_json());
    } else {
        match &a.test_dataset {
            Some(t) => println!(
                "trained on {} scenes, tested on {}; mean +- sd",
                demos.len(),
                t.display()
            ),
            None => println!(
                "{} scenes, {}-fold cross-validation by participant; mean +- sd over folds \
                 (c2st of choice_sample / _mean / _medoid: over {} seeds of the draws)",
                demos.len(),
                report.folds,
                cfg.c2st_seeds
            ),
        }
        print!("{}", report.table());
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct ChainArgs {
    /// SVG file to write.
    #[arg(long)]
    svg: PathBuf,
    /// Model file (default: the built-in model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Leave out arrows below this probability.
    #[arg(long, default_value_t = 0.1)]
    min_prob: f64,
}

pub fn chain(a: ChainArgs) -> Result<()> {
    let model = match &a.model {
        Some(p) => Model::load(p)?,
        None => Model::builtin(),
    };
    let text = svg::chain_svg(
        &model,
        &svg::SvgOptions {
            min_prob: a.min_prob,
            ..Default::default()
        },
    );
    std::fs::write(&a.svg, text).with_context(|| format!("writing {}", a.svg.display()))?;
    eprintln!("wrote {}", a.svg.display());
    Ok(())
}
