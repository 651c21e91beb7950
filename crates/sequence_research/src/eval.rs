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

use crate::c2st::c2st;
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
pub(crate) fn training_part(
    demos: &[Demonstration],
    fold: &[usize],
    f: usize,
) -> Vec<Demonstration> {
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

pub(crate) fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

pub(crate) fn distinct(v: &[String]) -> Vec<String> {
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Object names from string literals.
    pub(crate) fn s(v: &[&str]) -> Vec<String> {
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
}
