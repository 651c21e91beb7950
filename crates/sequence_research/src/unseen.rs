//! `packing eval --unseen`: objects no demonstration has shown, planned from what they are.

use crate::eval::{distinct, folds_by_participant, kendall_tau, training_part, EvalConfig};
use boxed::Demonstration;
use sequence::{Method, Model};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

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
