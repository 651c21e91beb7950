//! Evaluation against human packing orders: cross-validation grouped by participant (or train on
//! one set, test on another), every method, every metric, and a classifier two-sample test of
//! human-likeness.
//!
//! Methods ([`Evaluated`]): `random` (a seeded shuffle), `frequency` (mean normalised position
//! in training), `greedy`, `beamN`, `beam3` (the paper's chain), `choice` (the choice model,
//! beam width 5), `choice_sample`, `choice_mean`, `choice_medoid`, `choice_consensus` (plans
//! drawn from the choice model): the baseline, then every planning [`Method`].
//!
//! Metrics, per fold (then mean +- sample sd over folds):
//! - `tau`: Kendall tau between the method's full plan and the human order; the k-th copy of an
//!   object is matched to the k-th copy, pairs of the same object are ignored; mean over scenes.
//! - `first`: the plan's first object is the human's.
//! - `top1`, `top3`: teacher forcing. At every step with at least two distinct objects left, the
//!   true prefix is given and the method ranks what remains: the searches and baselines put the
//!   first object of their plan first, then the rest by their next-step probabilities (then plan
//!   order); the choice model ranks by its next-step distribution. Pooled over steps.
//! - `loglik`: mean log-probability of the true next object over the same steps. Chain methods
//!   are smoothed as 0.95 chain + 0.05 uniform over the distinct objects left (the chain gives
//!   zero to many true steps); the choice model is mixed 0.999 / 0.001 only to stay finite for
//!   objects it never saw; `random` is uniform; `frequency` has none (`null`).
//! - `c2st`: a logistic regression on pairwise who-comes-first features (for each pair of
//!   objects: +1, -1, or 0 when not both present) is trained to tell the human orders from the
//!   method's orders of the same scenes, cross-validated by participant with the same folds; its
//!   held-out accuracy (0.5 = indistinguishable from people).

use boxed::Demonstration;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use sequence::layout::OnTable;
use sequence::Method;
use sequence::{train, Model, TrainParams};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// A method evaluated: the `random` baseline, or a planning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Evaluated {
    /// A seeded shuffle of what is left.
    Random,
    Plan(Method),
}

impl Evaluated {
    /// The report's key: `random` or the method's name.
    pub fn name(self) -> &'static str {
        match self {
            Evaluated::Random => "random",
            Evaluated::Plan(m) => m.name(),
        }
    }
}

/// Methods in report order: the two baselines, then every other planning method.
pub fn eval_methods() -> impl Iterator<Item = Evaluated> {
    let planned = Method::ALL.into_iter().filter(|&m| m != Method::Frequency);
    [Evaluated::Random, Evaluated::Plan(Method::Frequency)]
        .into_iter()
        .chain(planned.map(Evaluated::Plan))
}
/// Metric keys in report order.
pub const METRICS: [&str; 6] = ["tau", "first", "top1", "top3", "loglik", "c2st"];

#[derive(Debug, Clone, Copy)]
pub struct EvalConfig {
    pub folds: usize,
    pub params: TrainParams,
    /// Weight of the chain in the smoothed log-likelihood (0.95).
    pub chain_weight: f64,
    /// L2 penalty of the two-sample test's logistic regression.
    pub c2st_l2: f64,
    pub seed: u64,
    /// Seeds of the drawn plans the two-sample test is averaged over (cross-validation).
    pub c2st_seeds: usize,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            folds: 5,
            params: TrainParams::default(),
            chain_weight: 0.95,
            c2st_l2: 1.0,
            seed: 1,
            c2st_seeds: 8,
        }
    }
}

/// All figures: `methods[method][metric]` = per-fold values (`None` = the method cannot give it).
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    pub folds: usize,
    pub per_fold: BTreeMap<String, BTreeMap<String, Option<Vec<f64>>>>,
    /// For the drawn plans ([`SAMPLED`]): c2st per seed of the draws (each the mean over
    /// folds); their mean and sd replace the fold mean and sd in the report.
    pub per_seed: BTreeMap<String, Vec<f64>>,
}

/// Mean and sample standard deviation.
pub fn mean_sd(v: &[f64]) -> [f64; 2] {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n.max(1.0);
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    [m, var.sqrt()]
}

impl EvalReport {
    /// `{"folds": K, "methods": {"beam3": {"tau": [mean, sd], ...}, ...}}`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut methods = serde_json::Map::new();
        for m in eval_methods().map(Evaluated::name) {
            let mut o = serde_json::Map::new();
            if self.per_fold.contains_key(m) {
                for k in METRICS {
                    let v = match self.values(m, k) {
                        Some(v) => serde_json::json!(mean_sd(&v)),
                        None => serde_json::Value::Null,
                    };
                    o.insert(k.to_string(), v);
                }
                if let Some(seeds) = self.per_seed.get(m) {
                    o.insert("c2st_seeds".into(), serde_json::json!(seeds.len()));
                }
            }
            methods.insert(m.to_string(), serde_json::Value::Object(o));
        }
        serde_json::json!({ "folds": self.folds, "methods": methods })
    }

    /// The values a metric's mean and sd are taken over: the folds, or for the c2st of drawn
    /// plans the seeds.
    fn values(&self, method: &str, metric: &str) -> Option<Vec<f64>> {
        if metric == "c2st" {
            if let Some(v) = self.per_seed.get(method) {
                return Some(v.clone());
            }
        }
        self.per_fold.get(method)?.get(metric).cloned().flatten()
    }

    /// A fixed-width table, mean +- sd over folds (c2st of drawn plans: over seeds).
    pub fn table(&self) -> String {
        let mut s = format!("{:<10}", "method");
        for k in METRICS {
            s += &format!(" {k:>15}");
        }
        s += "\n";
        for m in eval_methods().map(Evaluated::name) {
            if !self.per_fold.contains_key(m) {
                continue;
            }
            s += &format!("{m:<10}");
            for k in METRICS {
                match self.values(m, k) {
                    Some(v) => {
                        let [mean, sd] = mean_sd(&v);
                        s += &format!(" {:>15}", format!("{mean:.3} +- {sd:.3}"));
                    }
                    None => s += &format!(" {:>15}", "-"),
                }
            }
            s += "\n";
        }
        s
    }
}

/// The demonstrations outside fold `f` (`fold[i]` is demonstration i's fold): what a model of
/// that fold is trained on.
fn training_part(demos: &[Demonstration], fold: &[usize], f: usize) -> Vec<Demonstration> {
    demos
        .iter()
        .zip(fold)
        .filter(|(_, &g)| g != f)
        .map(|(d, _)| d.clone())
        .collect()
}

/// Fold of each demonstration: participants sorted by number of scenes (most first, then name)
/// go one by one to the fold with fewest scenes so far (lowest index on ties).
pub fn folds_by_participant(demos: &[Demonstration], k: usize) -> Vec<usize> {
    let k = k.max(1);
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for d in demos {
        *counts.entry(d.participant.as_str()).or_insert(0) += 1;
    }
    let mut people: Vec<(&str, usize)> = counts.into_iter().collect();
    people.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    let mut size = vec![0usize; k];
    let mut fold_of: HashMap<&str, usize> = HashMap::new();
    for (p, c) in people {
        let f = (0..k).min_by_key(|&f| (size[f], f)).unwrap_or(0);
        size[f] += c;
        fold_of.insert(p, f);
    }
    demos
        .iter()
        .map(|d| fold_of[d.participant.as_str()])
        .collect()
}

/// Kendall tau between a predicted and a true order of the same items (copies matched in
/// order, pairs of the same object ignored). `None` when no pair of different objects exists.
pub fn kendall_tau(pred: &[String], truth: &[String]) -> Option<f64> {
    let mut pos: HashMap<(&str, usize), usize> = HashMap::new();
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (i, o) in pred.iter().enumerate() {
        let k = seen.entry(o.as_str()).or_insert(0);
        pos.insert((o.as_str(), *k), i);
        *k += 1;
    }
    seen.clear();
    let mut items: Vec<(&str, usize)> = Vec::with_capacity(truth.len());
    for o in truth {
        let k = seen.entry(o.as_str()).or_insert(0);
        items.push((o.as_str(), pos.get(&(o.as_str(), *k)).copied()?));
        *k += 1;
    }
    let (mut c, mut d) = (0i64, 0i64);
    for i in 0..items.len() {
        for j in i + 1..items.len() {
            if items[i].0 == items[j].0 {
                continue;
            }
            if items[i].1 < items[j].1 {
                c += 1;
            } else {
                d += 1;
            }
        }
    }
    (c + d > 0).then(|| (c - d) as f64 / (c + d) as f64)
}

#[derive(Default)]
struct Acc {
    tau: Vec<f64>,
    first: Vec<f64>,
    top1: Vec<f64>,
    top3: Vec<f64>,
    loglik: Vec<f64>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn distinct(v: &[String]) -> Vec<String> {
    let mut seen = BTreeSet::new();
    v.iter()
        .filter(|o| seen.insert(o.as_str()))
        .cloned()
        .collect()
}

/// One method's plan and next-step scores, by name.
fn plan_of(
    model: &Model,
    method: Evaluated,
    (placed, remaining, table): (&[String], &[String], &[OnTable]),
    rng: &mut rand::rngs::StdRng,
) -> Vec<String> {
    match method {
        Evaluated::Random => {
            let mut r = remaining.to_vec();
            r.shuffle(rng);
            r
        }
        Evaluated::Plan(m) => model.plan_on(m, placed, remaining, table).objects,
    }
}

/// Evaluates every method trained on `train_set` against `test_set`; appends the generated full
/// plans (for the two-sample test) to `generated` in test order.
fn evaluate_split(
    model: &Model,
    test_set: &[Demonstration],
    cfg: &EvalConfig,
    fold: usize,
    generated: &mut BTreeMap<String, Vec<Vec<String>>>,
) -> BTreeMap<String, Acc> {
    let mut out: BTreeMap<String, Acc> = BTreeMap::new();
    for method in eval_methods() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(cfg.seed ^ ((fold as u64) << 32));
        let name = method.name();
        let acc = out.entry(name.to_string()).or_default();
        let chainy = matches!(method, Evaluated::Plan(m) if m.uses_chain());
        let choicy = matches!(method, Evaluated::Plan(m) if m.uses_choice());
        for d in test_set {
            let truth = &d.objects;
            let full = plan_of(model, method, (&[], truth, &d.table), &mut rng);
            if let Some(t) = kendall_tau(&full, truth) {
                acc.tau.push(t);
            }
            acc.first.push((full.first() == truth.first()) as u8 as f64);
            generated.entry(name.to_string()).or_default().push(full);
            for t in 0..truth.len() {
                let placed = &truth[..t];
                let remaining = &truth[t..];
                let alts = distinct(remaining);
                if alts.len() < 2 {
                    continue;
                }
                let rest = plan_of(model, method, (placed, remaining, &d.table), &mut rng);
                let dist: Option<Vec<(String, f64)>> = match method {
                    Evaluated::Random => Some(
                        alts.iter()
                            .map(|a| (a.clone(), 1.0 / alts.len() as f64))
                            .collect(),
                    ),
                    Evaluated::Plan(m) => model.next_on(m, placed, remaining, &d.table),
                };
                let mut ranking: Vec<String> = Vec::with_capacity(alts.len());
                let push = |o: &String, r: &mut Vec<String>| {
                    if !r.contains(o) {
                        r.push(o.clone());
                    }
                };
                // A choice model answers "what next" with its distribution; the searches (and
                // the baselines) with the first object of their plan.
                if !choicy {
                    if let Some(first) = rest.first() {
                        push(first, &mut ranking);
                    }
                }
                if method != Evaluated::Random {
                    if let Some(dist) = &dist {
                        for (o, _) in dist {
                            push(o, &mut ranking);
                        }
                    }
                }
                for o in &rest {
                    push(o, &mut ranking);
                }
                let truth_next = &truth[t];
                acc.top1
                    .push((ranking.first() == Some(truth_next)) as u8 as f64);
                acc.top3
                    .push(ranking.iter().take(3).any(|o| o == truth_next) as u8 as f64);
                if let Some(dist) = &dist {
                    let p = dist
                        .iter()
                        .find(|(o, _)| o == truth_next)
                        .map_or(0.0, |e| e.1);
                    let u = 1.0 / alts.len() as f64;
                    let w = if chainy {
                        cfg.chain_weight
                    } else if method == Evaluated::Random {
                        1.0
                    } else {
                        0.999
                    };
                    acc.loglik.push((w * p + (1.0 - w) * u).ln());
                }
            }
        }
    }
    out
}

fn pair_features(order: &[String], index: &HashMap<&str, usize>, n: usize) -> Vec<f64> {
    let mut first = vec![usize::MAX; n];
    for (t, o) in order.iter().enumerate() {
        if let Some(&i) = index.get(o.as_str()) {
            if first[i] == usize::MAX {
                first[i] = t;
            }
        }
    }
    let mut f = Vec::with_capacity(n * (n - 1) / 2 + 1);
    f.push(1.0);
    for i in 0..n {
        for j in i + 1..n {
            f.push(if first[i] == usize::MAX || first[j] == usize::MAX {
                0.0
            } else if first[i] < first[j] {
                1.0
            } else {
                -1.0
            });
        }
    }
    f
}

/// L2-regularised logistic regression (the intercept is not penalised). Returns weights.
pub fn logistic_regression(x: &[Vec<f64>], y: &[f64], l2: f64) -> Vec<f64> {
    let d = x.first().map_or(0, Vec::len);
    crate::optim::lbfgs(
        |w, g| {
            g.iter_mut().for_each(|v| *v = 0.0);
            let mut loss = 0.0;
            for (xi, &yi) in x.iter().zip(y) {
                let z: f64 = xi.iter().zip(w).map(|(a, b)| a * b).sum();
                // log(1 + exp(-s z)) with s = +-1
                let s = if yi > 0.5 { 1.0 } else { -1.0 };
                let m = -s * z;
                loss += if m > 0.0 {
                    m + (-m).exp().ln_1p()
                } else {
                    m.exp().ln_1p()
                };
                let sig = 1.0 / (1.0 + (-m).exp());
                for (gj, xj) in g.iter_mut().zip(xi) {
                    *gj += -s * sig * xj;
                }
            }
            for j in 1..d {
                loss += 0.5 * l2 * w[j] * w[j];
                g[j] += l2 * w[j];
            }
            loss
        },
        vec![0.0; d],
        200,
        1e-8,
    )
}

/// Held-out accuracy per fold of telling `real[i]` from `fake[i]` (same scenes, fold `fold[i]`).
pub fn c2st(
    real: &[Vec<String>],
    fake: &[Vec<String>],
    fold: &[usize],
    k: usize,
    l2: f64,
) -> Vec<f64> {
    let names: BTreeSet<&str> = real.iter().flatten().map(String::as_str).collect();
    let index: HashMap<&str, usize> = names.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let n = index.len();
    let fr: Vec<Vec<f64>> = real.iter().map(|o| pair_features(o, &index, n)).collect();
    let ff: Vec<Vec<f64>> = fake.iter().map(|o| pair_features(o, &index, n)).collect();
    let mut acc = Vec::new();
    for f in 0..k {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for i in 0..real.len() {
            if fold[i] != f {
                x.push(fr[i].clone());
                y.push(1.0);
                x.push(ff[i].clone());
                y.push(0.0);
            }
        }
        if x.is_empty() {
            continue;
        }
        let w = logistic_regression(&x, &y, l2);
        // Counted in halves: a tie (z == 0, e.g. identical orders) is half right.
        let (mut halves, mut total) = (0usize, 0usize);
        for i in (0..real.len()).filter(|&i| fold[i] == f) {
            for (feat, label) in [(&fr[i], true), (&ff[i], false)] {
                let z: f64 = feat.iter().zip(&w).map(|(a, b)| a * b).sum();
                halves += if z == 0.0 {
                    1
                } else {
                    2 * ((z > 0.0) == label) as usize
                };
                total += 1;
            }
        }
        if total > 0 {
            acc.push(halves as f64 / (2 * total) as f64);
        }
    }
    acc
}

fn finish(
    per_fold: &mut BTreeMap<String, BTreeMap<String, Option<Vec<f64>>>>,
    folds: &[BTreeMap<String, Acc>],
) {
    for m in eval_methods().map(Evaluated::name) {
        let e = per_fold.entry(m.to_string()).or_default();
        let col = |f: &dyn Fn(&Acc) -> &Vec<f64>| -> Option<Vec<f64>> {
            let v: Vec<f64> = folds
                .iter()
                .filter_map(|fa| fa.get(m))
                .filter(|a| !f(a).is_empty())
                .map(|a| mean(f(a)))
                .collect();
            (!v.is_empty()).then_some(v)
        };
        e.insert("tau".into(), col(&|a| &a.tau));
        e.insert("first".into(), col(&|a| &a.first));
        e.insert("top1".into(), col(&|a| &a.top1));
        e.insert("top3".into(), col(&|a| &a.top3));
        e.insert("loglik".into(), col(&|a| &a.loglik));
    }
}

/// k-fold cross-validation grouped by participant.
pub fn cross_validate(demos: &[Demonstration], cfg: &EvalConfig) -> EvalReport {
    let k = cfg.folds.max(2);
    let fold = folds_by_participant(demos, k);
    let mut folds = Vec::new();
    let mut models = Vec::new();
    // generated[method][i] for demos in original order
    let mut generated: BTreeMap<String, Vec<Option<Vec<String>>>> = BTreeMap::new();
    for f in 0..k {
        let train_set = training_part(demos, &fold, f);
        let test_idx: Vec<usize> = (0..demos.len()).filter(|&i| fold[i] == f).collect();
        let test_set: Vec<Demonstration> = test_idx.iter().map(|&i| demos[i].clone()).collect();
        let mut gen = BTreeMap::new();
        let model = train(&train_set, &cfg.params);
        folds.push(evaluate_split(&model, &test_set, cfg, f, &mut gen));
        models.push(model);
        for (m, orders) in gen {
            let slot = generated
                .entry(m)
                .or_insert_with(|| vec![None; demos.len()]);
            for (&i, o) in test_idx.iter().zip(orders) {
                slot[i] = Some(o);
            }
        }
    }
    let mut per_fold = BTreeMap::new();
    finish(&mut per_fold, &folds);
    let real: Vec<Vec<String>> = demos.iter().map(|d| d.objects.clone()).collect();
    let mut seed0: BTreeMap<String, f64> = BTreeMap::new();
    for (m, orders) in generated {
        let fake: Vec<Vec<String>> = orders.into_iter().map(Option::unwrap_or_default).collect();
        let acc = c2st(&real, &fake, &fold, k, cfg.c2st_l2);
        seed0.insert(m.clone(), mean(&acc));
        per_fold
            .entry(m)
            .or_insert_with(BTreeMap::new)
            .insert("c2st".into(), Some(acc));
    }
    // The sampled plans again with other seeds: c2st per seed (mean over folds).
    let mut per_seed = BTreeMap::new();
    for method in SAMPLED {
        let plans = |seed: u64| -> Vec<Vec<String>> {
            (0..demos.len())
                .map(|i| {
                    let mut m = models[fold[i]].clone();
                    m.sampling.seed = seed;
                    m.plan_on(method, &[], &demos[i].objects, &demos[i].table)
                        .objects
                })
                .collect()
        };
        let values: Vec<f64> = (0..cfg.c2st_seeds.max(1) as u64)
            .map(|seed| match (seed, seed0.get(method.name())) {
                (0, Some(&c)) => c,
                _ => mean(&c2st(&real, &plans(seed), &fold, k, cfg.c2st_l2)),
            })
            .collect();
        per_seed.insert(method.name().to_string(), values);
    }
    EvalReport {
        folds: k,
        per_fold,
        per_seed,
    }
}

/// The methods whose plans are drawn (their c2st is reported over seeds).
pub const SAMPLED: [Method; 3] = [
    Method::ChoiceSample,
    Method::ChoiceMean,
    Method::ChoiceMedoid,
];

/// One point of [`frontier`]: a way of drawing plans, its tau and c2st.
#[derive(Debug, Clone, Serialize)]
pub struct FrontierPoint {
    pub method: String,
    pub temperature: f64,
    pub draws: usize,
    /// Mean and sd over folds (seed 0).
    pub tau: [f64; 2],
    /// Mean and sd over seeds (each the mean over folds).
    pub c2st: [f64; 2],
}

/// Tau against c2st for the drawn plans: one sample at several temperatures, the medoid of
/// several numbers of draws (and at a lower temperature), each over `cfg.c2st_seeds` seeds.
pub fn frontier(demos: &[Demonstration], cfg: &EvalConfig) -> Vec<FrontierPoint> {
    let k = cfg.folds.max(2);
    let fold = folds_by_participant(demos, k);
    let models: Vec<Model> = (0..k)
        .map(|f| {
            let train_set = training_part(demos, &fold, f);
            train(&train_set, &cfg.params)
        })
        .collect();
    let real: Vec<Vec<String>> = demos.iter().map(|d| d.objects.clone()).collect();
    let mut points = Vec::new();
    let configs: Vec<(Method, f64, usize)> = [0.5, 0.7, 1.0, 1.5]
        .iter()
        .map(|&t| (Method::ChoiceSample, t, 1))
        .chain([4, 16, 64].iter().map(|&d| (Method::ChoiceMedoid, 1.0, d)))
        .chain([
            (Method::ChoiceMedoid, 0.7, 16),
            (Method::ChoiceMedoid, 0.5, 16),
        ])
        .collect();
    for (method, temperature, draws) in configs {
        let mut taus = vec![Vec::new(); k];
        let mut c2sts = Vec::new();
        for seed in 0..cfg.c2st_seeds.max(1) as u64 {
            let fake: Vec<Vec<String>> = (0..demos.len())
                .map(|i| {
                    let mut m = models[fold[i]].clone();
                    m.sampling = sequence::Sampling {
                        seed,
                        temperature,
                        draws,
                    };
                    let d = &demos[i];
                    let plan = m.plan_on(method, &[], &d.objects, &d.table).objects;
                    if seed == 0 {
                        if let Some(t) = kendall_tau(&plan, &demos[i].objects) {
                            taus[fold[i]].push(t);
                        }
                    }
                    plan
                })
                .collect();
            c2sts.push(mean(&c2st(&real, &fake, &fold, k, cfg.c2st_l2)));
        }
        let fold_tau: Vec<f64> = taus.iter().map(|t| mean(t)).collect();
        points.push(FrontierPoint {
            method: method.to_string(),
            temperature,
            draws,
            tau: mean_sd(&fold_tau),
            c2st: mean_sd(&c2sts),
        });
    }
    points
}

/// Train on one set, test on another (one fold; the two-sample test is cross-validated by
/// participant within the test set with `cfg.folds` folds).
pub fn train_test(
    train_set: &[Demonstration],
    test_set: &[Demonstration],
    cfg: &EvalConfig,
) -> EvalReport {
    let mut generated = BTreeMap::new();
    let model = train(train_set, &cfg.params);
    let acc = evaluate_split(&model, test_set, cfg, 0, &mut generated);
    let mut per_fold = BTreeMap::new();
    finish(&mut per_fold, &[acc]);
    let k = cfg.folds.max(2);
    let fold = folds_by_participant(test_set, k);
    let real: Vec<Vec<String>> = test_set.iter().map(|d| d.objects.clone()).collect();
    for (m, fake) in generated {
        let acc = c2st(&real, &fake, &fold, k, cfg.c2st_l2);
        let [mean, _] = mean_sd(&acc);
        per_fold
            .entry(m)
            .or_insert_with(BTreeMap::new)
            .insert("c2st".into(), Some(vec![mean]));
    }
    EvalReport {
        folds: 1,
        per_fold,
        per_seed: BTreeMap::new(),
    }
}

/// The rows of [`unseen`]: how an object is planned.
pub const UNSEEN_ROWS: [&str; 3] = ["known", "attributes", "appended"];

/// Figures of one row of [`unseen`]: means over every (object, test scene that contains it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct UnseenFigures {
    /// Kendall tau of the full plan against the person's order.
    pub tau: f64,
    /// Teacher-forced top-1 over the scene's steps with two or more distinct objects left.
    pub top1: f64,
    /// Mean |position of X in the plan - in the person's order| / order length (k-th copy to
    /// k-th copy).
    pub position_error: f64,
}

/// `packing eval --unseen`: objects planned from what they are, not from demonstrations.
#[derive(Debug, Clone, Serialize)]
pub struct UnseenReport {
    /// Objects X evaluated (each in every fold).
    pub objects: usize,
    pub folds: usize,
    /// Planning method of the plans (the planner's default).
    pub method: String,
    /// (object, test scene) cases pooled per row.
    pub cases: usize,
    pub known: UnseenFigures,
    pub attributes: UnseenFigures,
    pub appended: UnseenFigures,
    /// Per object: [known, attributes, appended] position error.
    pub per_object: BTreeMap<String, [f64; 3]>,
}

impl UnseenReport {
    /// `{"objects": 24, "known": {"tau", "top1", "position_error"}, "attributes": {...},
    /// "appended": {...}}`.
    pub fn to_json(&self) -> serde_json::Value {
        let row = |f: &UnseenFigures| serde_json::json!({"tau": f.tau, "top1": f.top1, "position_error": f.position_error});
        serde_json::json!({
            "objects": self.objects,
            "known": row(&self.known),
            "attributes": row(&self.attributes),
            "appended": row(&self.appended),
        })
    }

    /// Share of the gap from `appended` to `known` that `attributes` recovers, per metric
    /// (tau, top1, position_error).
    pub fn recovered(&self) -> [f64; 3] {
        let r = |k: f64, a: f64, p: f64| {
            if (k - p).abs() > 1e-12 {
                (a - p) / (k - p)
            } else {
                1.0
            }
        };
        [
            r(self.known.tau, self.attributes.tau, self.appended.tau),
            r(self.known.top1, self.attributes.top1, self.appended.top1),
            r(
                self.known.position_error,
                self.attributes.position_error,
                self.appended.position_error,
            ),
        ]
    }

    /// A table: the three rows, the share recovered, and each object's position errors.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{} objects x {} folds, {} (object, scene) cases, method {}\n{:<11} {:>7} {:>7} {:>15}\n",
            self.objects, self.folds, self.cases, self.method, "row", "tau", "top1", "position_error"
        );
        for (name, f) in UNSEEN_ROWS
            .iter()
            .zip([&self.known, &self.attributes, &self.appended])
        {
            s += &format!(
                "{name:<11} {:>7.3} {:>7.3} {:>15.3}\n",
                f.tau, f.top1, f.position_error
            );
        }
        let [t, p, e] = self.recovered();
        s += &format!(
            "attributes recover {:.0}% of the appended -> known gap in tau, {:.0}% in top-1, {:.0}% in position error\n",
            100.0 * t,
            100.0 * p,
            100.0 * e
        );
        s += &format!(
            "{:<24} {:>7} {:>10} {:>8}\n",
            "position error of", "known", "attributes", "appended"
        );
        for (o, [k, a, p]) in &self.per_object {
            s += &format!("{o:<24} {k:>7.3} {a:>10.3} {p:>8.3}\n");
        }
        s
    }
}

/// Position of each copy of `x` in `order`, as a fraction of its length.
fn positions_of(order: &[String], x: &str) -> Vec<f64> {
    let len = order.len().max(1) as f64;
    order
        .iter()
        .enumerate()
        .filter(|(_, o)| *o == x)
        .map(|(i, _)| i as f64 / len)
        .collect()
}

#[derive(Default, Clone, Copy)]
struct Sums {
    tau: (f64, usize),
    top1: (f64, usize),
    err: (f64, usize),
}

impl Sums {
    fn figures(&self) -> UnseenFigures {
        let m = |(s, n): (f64, usize)| s / n.max(1) as f64;
        UnseenFigures {
            tau: m(self.tau),
            top1: m(self.top1),
            position_error: m(self.err),
        }
    }
}

/// Scores one model's plans of the test scenes that contain `x` into `sums` (and the position
/// errors of `x` into `err`).
fn score_unseen(
    model: &Model,
    method: Method,
    x: &str,
    scenes: &[&Demonstration],
    sums: &mut Sums,
    err: &mut (f64, usize),
) {
    for d in scenes {
        let truth = &d.objects;
        let plan = model.plan_with(method, &[], truth).objects;
        if let Some(t) = kendall_tau(&plan, truth) {
            sums.tau.0 += t;
            sums.tau.1 += 1;
        }
        let (p, q) = (positions_of(&plan, x), positions_of(truth, x));
        let e = p.iter().zip(&q).map(|(a, b)| (a - b).abs()).sum::<f64>() / q.len().max(1) as f64;
        sums.err.0 += e;
        sums.err.1 += 1;
        err.0 += e;
        err.1 += 1;
        for t in 0..truth.len() {
            let (placed, remaining) = truth.split_at(t);
            if distinct(remaining).len() < 2 {
                continue;
            }
            let top = model
                .next_with(Method::Choice, placed, remaining)
                .and_then(|d| d.first().map(|e| e.0.clone()));
            sums.top1.0 += (top.as_ref() == Some(&truth[t])) as u8 as f64;
            sums.top1.1 += 1;
        }
    }
}

/// For each object X and each fold (grouped by participant): X is taken out of the training
/// orders (the model never sees its name) and, in the test scenes that contain X, planned
/// three ways with `method`: `known` (trained normally), `attributes` (X added from its entry in
/// `products`, [`Model::with_catalog`]), `appended` (X appended last, as a model does with a
/// name it never saw). Objects without a catalog entry are skipped.
pub fn unseen(
    demos: &[Demonstration],
    cfg: &EvalConfig,
    products: &catalog::Catalog,
    method: Method,
) -> UnseenReport {
    let k = cfg.folds.max(2);
    let fold = folds_by_participant(demos, k);
    let objects: BTreeSet<&str> = demos
        .iter()
        .flat_map(|d| d.objects.iter().map(String::as_str))
        .filter(|o| products.get(o).is_some())
        .collect();
    let mut rows = [Sums::default(); 3];
    let mut per: BTreeMap<String, [(f64, usize); 3]> = BTreeMap::new();
    let mut cases = 0;
    for f in 0..k {
        let train_set = training_part(demos, &fold, f);
        let known = sequence::train_with_catalog(&train_set, &cfg.params, products);
        for &x in &objects {
            let scenes: Vec<&Demonstration> = demos
                .iter()
                .zip(&fold)
                .filter(|(d, &g)| g == f && d.objects.iter().any(|o| o == x))
                .map(|(d, _)| d)
                .collect();
            if scenes.is_empty() {
                continue;
            }
            cases += scenes.len();
            let without: Vec<Demonstration> = train_set
                .iter()
                .map(|d| Demonstration {
                    objects: d.objects.iter().filter(|o| *o != x).cloned().collect(),
                    ..d.clone()
                })
                .filter(|d| !d.objects.is_empty())
                .collect();
            let appended = sequence::train_with_catalog(&without, &cfg.params, products);
            let attributes = appended.with_catalog(products);
            let e = per.entry(x.to_string()).or_default();
            for (r, model) in [&known, &attributes, &appended].into_iter().enumerate() {
                score_unseen(model, method, x, &scenes, &mut rows[r], &mut e[r]);
            }
        }
    }
    UnseenReport {
        objects: objects.len(),
        folds: k,
        method: method.to_string(),
        cases,
        known: rows[0].figures(),
        attributes: rows[1].figures(),
        appended: rows[2].figures(),
        per_object: per
            .into_iter()
            .map(|(o, e)| (o, e.map(|(s, n)| s / n.max(1) as f64)))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn kendall_tau_matches_copies_and_ignores_same_object_pairs() {
        let truth = s(&["a", "b", "b", "c"]);
        assert_eq!(kendall_tau(&truth, &truth), Some(1.0));
        let rev: Vec<String> = truth.iter().rev().cloned().collect();
        assert_eq!(kendall_tau(&rev, &truth), Some(-1.0));
        // Swapping the two copies changes nothing.
        assert_eq!(
            kendall_tau(&s(&["a", "b", "b", "c"]), &s(&["a", "b", "b", "c"])),
            Some(1.0)
        );
        // a,c,b,b vs a,b,b,c: pairs (b,c) x2 discordant of 5 -> (3-2)/5
        assert_eq!(kendall_tau(&s(&["a", "c", "b", "b"]), &truth), Some(0.2));
        assert_eq!(kendall_tau(&s(&["b", "b"]), &s(&["b", "b"])), None);
    }

    #[test]
    fn folds_keep_participants_together_and_balance() {
        let demos: Vec<Demonstration> = (0..20)
            .map(|i| Demonstration {
                participant: format!("p{}", i % 7),
                scene: format!("{i}"),
                objects: s(&["a", "b"]),
                table: Vec::new(),
            })
            .collect();
        let f = folds_by_participant(&demos, 3);
        for i in 0..20 {
            for j in 0..20 {
                if demos[i].participant == demos[j].participant {
                    assert_eq!(f[i], f[j]);
                }
            }
        }
        let sizes: Vec<usize> = (0..3)
            .map(|k| f.iter().filter(|&&x| x == k).count())
            .collect();
        assert!(sizes.iter().all(|&c| (5..=8).contains(&c)), "{sizes:?}");
    }

    #[test]
    fn cross_validation_reports_every_method_and_metric() {
        let demos = crate::synth::demonstrations(8, 60, 10, 2, 3);
        let mut cfg = EvalConfig {
            folds: 3,
            ..EvalConfig::default()
        };
        cfg.params.choice.max_iter = 50;
        let r = cross_validate(&demos, &cfg);
        let j = r.to_json();
        assert_eq!(j["folds"], 3);
        for m in eval_methods().map(Evaluated::name) {
            for k in METRICS {
                let v = &j["methods"][m][k];
                if m == "frequency" && k == "loglik" {
                    assert!(v.is_null());
                } else {
                    assert_eq!(v.as_array().map(Vec::len), Some(2), "{m} {k}: {v}");
                }
            }
        }
        // The walks have structure: the chain and the choice model beat random.
        let tau = |m: &str| j["methods"][m]["top1"][0].as_f64().unwrap();
        assert!(tau("choice") > tau("random") && tau("greedy") > tau("random"));
        assert!(r.table().lines().count() == 1 + eval_methods().count());
        let t = train_test(&demos[..40], &demos[40..], &cfg).to_json();
        assert_eq!(t["folds"], 1);
        // The drawn plans' c2st is over seeds; the others' over folds.
        assert_eq!(j["methods"]["choice_medoid"]["c2st_seeds"], 8);
        assert!(j["methods"]["beam3"]["c2st_seeds"].is_null());
        assert_eq!(r.per_seed["choice_sample"].len(), 8);
    }

    #[test]
    fn the_frontier_has_a_point_per_way_of_drawing_and_the_sharper_draws_agree_more() {
        let demos = crate::synth::demonstrations(8, 60, 10, 2, 3);
        let cfg = EvalConfig {
            folds: 3,
            c2st_seeds: 2,
            ..EvalConfig::default()
        };
        let points = frontier(&demos, &cfg);
        assert_eq!(points.len(), 9);
        let tau = |m: &str, t: f64, d: usize| {
            points
                .iter()
                .find(|p| p.method == m && p.temperature == t && p.draws == d)
                .map(|p| p.tau[0])
                .unwrap()
        };
        assert!(tau("choice_sample", 0.5, 1) > tau("choice_sample", 1.5, 1));
        assert!(points.iter().all(|p| (0.0..=1.0).contains(&p.c2st[0])));
    }

    #[test]
    fn c2st_tells_reversed_orders_apart_but_not_copies() {
        let real: Vec<Vec<String>> = (0..40)
            .map(|i| {
                if i % 2 == 0 {
                    s(&["a", "b", "c", "d"])
                } else {
                    s(&["b", "a", "c", "d"])
                }
            })
            .collect();
        let fold: Vec<usize> = (0..40).map(|i| i % 4).collect();
        let rev: Vec<Vec<String>> = real
            .iter()
            .map(|o| o.iter().rev().cloned().collect())
            .collect();
        let acc = c2st(&real, &rev, &fold, 4, 1.0);
        assert!(mean_sd(&acc)[0] > 0.95, "{acc:?}");
        let acc = c2st(&real, &real, &fold, 4, 1.0);
        assert!((mean_sd(&acc)[0] - 0.5).abs() < 1e-9, "{acc:?}");
    }
}
