//! Benchmarks of the sequence library (run with `--release`): dataset loading, training,
//! planning one 24-object order, and planning at synthetic catalog scale with peak memory.
//!
//! `cargo run --release -p sequence_research --bin sequence_bench [-- --dataset DIR] [--only PARTS]`
//!
//! `--only` runs some parts, comma-separated: `dataset` (loading and training on BoxED),
//! `orders` (one 24-object order by every method), `medoid` (the default method at catalog
//! scale), `train` (chain and choice model trained at catalog scale), `chain` (the chain's
//! methods at catalog scale). Default: all.

use boxed::dataset;
use sequence::{train, Method, Model, TrainParams};
use sequence_research::synth;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

/// Counts live heap bytes and their peak, to report the memory a plan needs.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Relaxed) + l.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Relaxed);
    }
}

#[global_allocator]
static A: Counting = Counting;

fn reset_peak() -> usize {
    let live = LIVE.load(Relaxed);
    PEAK.store(live, Relaxed);
    live
}

fn peak_since(base: usize) -> f64 {
    (PEAK.load(Relaxed).saturating_sub(base)) as f64 / 1e6
}

/// Median and minimum seconds of `runs` calls (the minimum shows the cost without
/// interference from other processes on a shared machine).
fn timed<F: FnMut()>(runs: usize, mut f: F) -> (f64, f64) {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[0])
}

fn median<F: FnMut()>(runs: usize, f: F) -> f64 {
    timed(runs, f).0
}

fn dataset_dir() -> Option<PathBuf> {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == "--dataset") {
        Some(i) => args.get(i + 1).map(PathBuf::from),
        None => boxed::dataset::default_dir(),
    }
}

/// Whether `part` is to run (see `--only` in the module doc).
fn runs(part: &str) -> bool {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == "--only") {
        Some(i) => args
            .get(i + 1)
            .is_some_and(|list| list.split(',').any(|p| p == part)),
        None => true,
    }
}

fn counts_of(model: &Model, items: &[String]) -> Vec<u32> {
    let mut c = vec![0u32; model.catalog.len()];
    for i in items {
        if let Some(k) = model.catalog.get(i) {
            c[k] += 1;
        }
    }
    c
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sequence_bench: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    println!("sequence_bench (release build expected; medians)");
    let model = if let Some(dir) = dataset_dir().filter(|_| runs("dataset")) {
        let load = |options| {
            dataset::load_dataset(&dir, options)
                .map_err(|e| format!("loading the BoxED dataset from {}: {e}", dir.display()))
        };
        let scenes = load(dataset::LoadOptions::default())?;
        let t = median(5, || {
            std::hint::black_box(load(dataset::LoadOptions::default()).ok());
        });
        println!(
            "load {} scenes without trajectories: {:.1} ms",
            scenes.len(),
            t * 1e3
        );
        load(dataset::LoadOptions { trajectories: true })?;
        let t = median(3, || {
            std::hint::black_box(load(dataset::LoadOptions { trajectories: true }).ok());
        });
        println!(
            "load {} scenes with trajectories:    {:.0} ms",
            scenes.len(),
            t * 1e3
        );
        let demos: Vec<_> = scenes.iter().map(|s| s.demonstration()).collect();
        let chain_only = TrainParams {
            choice: sequence::ChoiceParams {
                max_iter: 0,
                ..Default::default()
            },
            ..Default::default()
        };
        let t = median(11, || {
            train(&demos, &chain_only);
        });
        println!(
            "train chain only on {} scenes:       {:.2} ms",
            demos.len(),
            t * 1e3
        );
        let t = median(5, || {
            train(&demos, &TrainParams::default());
        });
        println!("train chain + choice model:          {:.1} ms", t * 1e3);
        train(&demos, &TrainParams::default())
    } else {
        println!("no dataset found (or not asked for): using the built-in model");
        Model::builtin()
    };

    if runs("orders") {
        orders(&model);
    }
    if runs("medoid") {
        medoid_at_scale();
    }
    if runs("train") {
        train_at_scale();
    }
    if runs("chain") {
        chain_at_scale();
    }
    Ok(())
}

/// One order with every object of the catalog once (24 objects), by every method.
fn orders(model: &Model) {
    let items: Vec<String> = model.catalog.names.clone();
    let counts = counts_of(model, &items);
    println!(
        "\none {}-object order: median (min) of plan_indices, median of plan with names:",
        items.len()
    );
    for m in [
        Method::Greedy,
        Method::Beam3,
        Method::BeamN,
        Method::Choice,
        Method::ChoiceMean,
        Method::ChoiceMedoid,
        Method::ChoiceConsensus,
    ] {
        let (t, tmin) = timed(5001, || {
            std::hint::black_box(model.plan_indices(m, &[], &counts, None));
        });
        let t2 = median(2001, || {
            std::hint::black_box(model.plan_with(m, &[], &items));
        });
        println!(
            "  {m:<7} {:7.1} us ({:5.1})   {:7.1} us",
            t * 1e6,
            tmin * 1e6,
            t2 * 1e6
        );
    }
    // The same order laid out in a 5-wide grid beside the box, as on BoxED's tables.
    let table: Vec<(String, [f64; 2])> = items
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let at = [-0.35 - 0.13 * (k / 5) as f64, 0.15 * (k % 5) as f64 - 0.3];
            (name.clone(), at)
        })
        .collect();
    for m in [Method::Choice, Method::ChoiceMedoid] {
        let (t, tmin) = timed(2001, || {
            std::hint::black_box(model.plan_on(m, &[], &items, &table));
        });
        // Right after, so that both see the same load.
        let (t0, t0min) = timed(2001, || {
            std::hint::black_box(model.plan_with(m, &[], &items));
        });
        println!(
            "  {m:<7} with its layout: {:7.1} us ({:5.1}), without: {:7.1} us ({:5.1})",
            t * 1e6,
            tmin * 1e6,
            t0 * 1e6,
            t0min * 1e6
        );
    }
}

/// The default method on synthetic catalogs.
fn medoid_at_scale() {
    println!(
        "\nthe default method ({}) at catalog scale: choice tables counted from 2,000 synthetic \
         orders, the built-in model's weights (not fitted at these sizes):",
        Method::ChoiceMedoid
    );
    println!(
        "  {:>7} {:>6} {:>10} {:>12} {:>10} {:>10}",
        "objects", "order", "count s", "medoid ms", "min ms", "peak MB"
    );
    let weights = Model::builtin().choice.weights;
    for &(objects, order) in &[(100, 25), (100, 100), (1000, 25), (1000, 100)] {
        let demos = synth::demonstrations(objects, 2000, order, 8, 7);
        let params = counted_only();
        let mut m = train(&demos, &params);
        let seqs: Vec<Vec<usize>> = demos
            .iter()
            .map(|d| d.objects.iter().filter_map(|o| m.catalog.get(o)).collect())
            .collect();
        let s = Instant::now();
        m.choice = sequence::choice::ChoiceModel::counted(
            &seqs,
            m.catalog.len(),
            &m.choice.key,
            weights,
            &params.choice,
        );
        let count_s = s.elapsed().as_secs_f64();
        let test = synth::demonstrations(objects, 1, order, 8, 99);
        let counts = counts_of(&m, &test[0].objects);
        let base = reset_peak();
        let (t, tmin) = timed(101, || {
            std::hint::black_box(m.plan_indices(Method::ChoiceMedoid, &[], &counts, None));
        });
        println!(
            "  {:>7} {:>6} {:>10.2} {:>12.3} {:>10.3} {:>10.2}",
            objects,
            order,
            count_s,
            t * 1e3,
            tmin * 1e3,
            peak_since(base)
        );
    }
}

/// Training the chain and the choice model (counted and fitted) on synthetic catalogs.
fn train_at_scale() {
    println!(
        "\ntrain chain + choice model (counted and fitted) on 2,000 synthetic orders \
         (support 0.005):"
    );
    println!(
        "  {:>7} {:>6} {:>9} {:>10} {:>14}",
        "objects", "order", "train s", "peak MB", "choice cells"
    );
    for &(objects, order) in &[(1000, 25), (10000, 25), (10000, 50)] {
        let demos = synth::demonstrations(objects, 2000, order, 8, 7);
        let params = TrainParams {
            support_threshold: 0.005,
            ..Default::default()
        };
        let base = reset_peak();
        let s = Instant::now();
        let m = train(&demos, &params);
        let secs = s.elapsed().as_secs_f64();
        let c = &m.choice;
        let cells = c.prec.stored()
            + c.next.stored()
            + c.next2.stored()
            + c.rate_packed.stored()
            + c.rate_left.stored()
            + c.rate_last.stored()
            + c.rate_last_pos.stored();
        println!(
            "  {:>7} {:>6} {:>9.2} {:>10.0} {:>14}",
            objects,
            order,
            secs,
            peak_since(base),
            cells
        );
    }
}

/// The chain's methods on synthetic catalogs.
fn chain_at_scale() {
    println!("\nsynthetic catalogs (random-walk demonstrations, 8 successors; support 0.005):");
    println!(
        "  {:>7} {:>6} {:>6} {:>9} {:>10} {:>10} {:>10} {:>10} {:>11}",
        "objects",
        "order",
        "pairs",
        "train ms",
        "beam3 ms",
        "beamN ms",
        "greedy ms",
        "peak MB",
        "dense10 MB"
    );
    for &(objects, order) in &[
        (100, 25),
        (100, 100),
        (1000, 25),
        (1000, 100),
        (1000, 400),
        (3000, 100),
        (10000, 100),
    ] {
        let demos = synth::demonstrations(objects, 2000, order, 8, 7);
        let params = counted_only();
        let s = Instant::now();
        let m = train(&demos, &params);
        let train_ms = s.elapsed().as_secs_f64() * 1e3;
        let test = synth::demonstrations(objects, 1, order, 8, 99);
        let counts = counts_of(&m, &test[0].objects);
        let base = reset_peak();
        let mut times = Vec::new();
        for meth in [Method::Beam3, Method::BeamN, Method::Greedy] {
            times.push(median(21, || {
                std::hint::black_box(m.plan_indices(meth, &[], &counts, None));
            }));
        }
        let peak = peak_since(base);
        let states = (objects + 1) as f64;
        println!(
            "  {:>7} {:>6} {:>6} {:>9.0} {:>10.3} {:>10.3} {:>10.3} {:>10.2} {:>11.0}",
            objects,
            order,
            m.pairs.len(),
            train_ms,
            times[0] * 1e3,
            times[1] * 1e3,
            times[2] * 1e3,
            peak,
            10.0 * states * states * 8.0 / 1e6
        );
    }
    println!(
        "(peak MB = heap allocated while planning, beyond the model itself; dense10 MB = what"
    );
    println!(" precomputing 10 transition levels for every state would take)");
}

/// Training at catalog scale: the chain and the choice model's counts, its weights not fitted.
fn counted_only() -> TrainParams {
    TrainParams {
        support_threshold: 0.005,
        choice: sequence::ChoiceParams {
            max_iter: 0,
            ..Default::default()
        },
        ..Default::default()
    }
}
