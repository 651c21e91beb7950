//! The learned models as one value ([`Model`]), their training ([`train`]), planning with them
//! ([`Model::plan`]) and their versioned JSON file format.
//!
//! # File format (`format: "packing-sequence-model"`, `version: 3`)
//! ```text
//! {
//!   "format": "packing-sequence-model", "version": 3,
//!   "params":   { support_threshold, beam_width, chunk, max_levels, choice: {pair_prior,
//!                 next_prior, pos_prior, rate_prior, bins, l2, max_iter} },
//!   "training": { source, sequences, participants, items },
//!   "states":   ["start", "002 masterchef can", ...],          // chain states, start first
//!   "objects":  [{ name, sequences, items, mean_position }],   // per object, sorted by name
//!   "pairs":    [{ from, to, count, support, probability }],   // the kept chain transitions
//!   "choice":   { weights: { <feature>: w },                   // see choice::FEATURES
//!                 precedes, next, next2: [{ from, to, count }],
//!                 positions: [{ name, bins }], rate_pos: [{ name, bins: [[available, chosen]] }],
//!                 rate_packed, rate_left, rate_last: [{ from, to, available, chosen }],
//!                 rate_last_pos: [first half, second half: [{ from, to, available, chosen }]] }
//! }
//! ```
//! Version 3 added `rate_last_pos` and three weights; a version-2 file still loads (the
//! table is empty and the new weights are 0, which is exactly the version-2 model).
//! `mean_position` is the mean of position / (length - 1) over the object's items (0 = packed
//! first); it orders the `frequency` baseline and the search fallback. A reader rejects another
//! `format` or a newer `version`.

use crate::beam::{self, Ctx, Search, Stepper};
use crate::chain::{count_pairs, Catalog, Chain, LevelScratch, Pair, START};
use crate::choice::{ChoiceModel, ChoiceParams};
use boxed::Demonstration;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

pub const FORMAT: &str = "packing-sequence-model";
pub const VERSION: u32 = 3;

/// Every constant of training and planning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainParams {
    /// Keep a pair when (sequences containing it) / (sequences) >= this. Paper: 0.032.
    pub support_threshold: f64,
    /// Beam width. Paper: 5.
    pub beam_width: usize,
    /// Beam-3's chunk length.
    pub chunk: usize,
    /// Deepest transition level searched.
    pub max_levels: usize,
    pub choice: ChoiceParams,
}

impl Default for TrainParams {
    fn default() -> Self {
        TrainParams {
            support_threshold: 0.032,
            beam_width: 5,
            chunk: 3,
            max_levels: 64,
            choice: ChoiceParams::default(),
        }
    }
}

/// What the model was trained on.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainingSummary {
    /// Free text, e.g. `BoxED (228 scenes)`.
    pub source: String,
    pub sequences: usize,
    pub participants: usize,
    pub items: usize,
}

/// Per-object statistics of the training set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectStats {
    pub name: String,
    /// Sequences that contain it.
    pub sequences: usize,
    /// Items (copies) in all sequences.
    pub items: usize,
    pub mean_position: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: cannot read or write: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: malformed model file: {error}")]
    Json {
        path: PathBuf,
        error: serde_json::Error,
    },
    #[error("{path}: {what}")]
    Invalid { path: PathBuf, what: String },
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("unknown method {method:?}; known: {known}")]
    UnknownMethod { method: String, known: String },
}

/// A planned rest of an order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub objects: Vec<String>,
    /// The model's probability of each step (0 for objects appended by the fallback).
    pub scores: Vec<f64>,
}

/// Everything `train` learned. (De)serialises as the file format above.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelFile", into = "ModelFile")]
pub struct Model {
    pub params: TrainParams,
    pub training: TrainingSummary,
    pub catalog: Catalog,
    pub objects: Vec<ObjectStats>,
    pub pairs: Vec<Pair>,
    pub chain: Chain,
    pub choice: ChoiceModel,
    /// Object indices by mean position, then name.
    pub fallback: Vec<usize>,
}

/// The planning methods, in the order `methods()` lists them.
pub const METHODS: [&str; 9] = [
    "greedy",
    "beamN",
    "beam3",
    "choice",
    "choice_sample",
    "choice_mean",
    "choice_medoid",
    "choice_consensus",
    "frequency",
];

/// Trains every model on demonstrations (from the BoxED loader or from bags).
pub fn train(sequences: &[Demonstration], params: &TrainParams) -> Model {
    let catalog = Catalog::new(
        sequences
            .iter()
            .flat_map(|d| d.objects.iter().cloned())
            .collect(),
    );
    let n = catalog.len();
    let seqs: Vec<Vec<usize>> = sequences
        .iter()
        .map(|d| {
            d.objects
                .iter()
                .filter_map(|o| catalog.get(o))
                .collect::<Vec<_>>()
        })
        .filter(|s: &Vec<usize>| !s.is_empty())
        .collect();
    let kept = count_pairs(&seqs, n, params.support_threshold);
    let chain = Chain::from_weights(
        n + 1,
        &kept
            .iter()
            .map(|&(f, t, c)| (f, t, c as f64))
            .collect::<Vec<_>>(),
    );
    let name = |s: usize| {
        if s == START {
            "start".to_string()
        } else {
            catalog.names[s - 1].clone()
        }
    };
    let n_seq = seqs.len().max(1) as f64;
    let pairs = kept
        .iter()
        .map(|&(f, t, c)| Pair {
            from: name(f),
            to: name(t),
            count: c,
            support: c as f64 / n_seq,
            probability: chain.prob(f, t),
        })
        .collect();
    let mut stats: Vec<ObjectStats> = catalog
        .names
        .iter()
        .map(|nm| ObjectStats {
            name: nm.clone(),
            sequences: 0,
            items: 0,
            mean_position: 0.0,
        })
        .collect();
    for s in &seqs {
        let mut seen = BTreeSet::new();
        for (t, &o) in s.iter().enumerate() {
            let pos = if s.len() > 1 {
                t as f64 / (s.len() - 1) as f64
            } else {
                0.5
            };
            stats[o].items += 1;
            stats[o].mean_position += pos;
            if seen.insert(o) {
                stats[o].sequences += 1;
            }
        }
    }
    for st in &mut stats {
        st.mean_position /= st.items.max(1) as f64;
    }
    let key: Vec<f64> = stats.iter().map(|s| s.mean_position).collect();
    let choice = ChoiceModel::fit(&seqs, n, &key, &params.choice);
    let participants: BTreeSet<&str> = sequences.iter().map(|d| d.participant.as_str()).collect();
    let training = TrainingSummary {
        source: String::new(),
        sequences: seqs.len(),
        participants: participants.len(),
        items: seqs.iter().map(Vec::len).sum(),
    };
    let fallback = fallback_order(&stats);
    Model {
        params: *params,
        training,
        catalog,
        objects: stats,
        pairs,
        chain,
        choice,
        fallback,
    }
}

/// Orders drawn by `choice_mean` and `choice_medoid`.
pub const SAMPLES: u64 = 16;

/// A generator seeded by the planning input, so that plans stay deterministic.
fn seeded(history: &[usize], counts: &[u32], salt: u64) -> rand::rngs::StdRng {
    use rand::SeedableRng;
    let mut h: u64 = 0xcbf29ce484222325 ^ salt.wrapping_mul(0x9e3779b97f4a7c15);
    for &x in history.iter().chain(&[usize::MAX]) {
        h = (h ^ x as u64).wrapping_mul(0x100000001b3);
    }
    for &c in counts {
        h = (h ^ c as u64).wrapping_mul(0x100000001b3);
    }
    rand::rngs::StdRng::seed_from_u64(h)
}

fn fallback_order(stats: &[ObjectStats]) -> Vec<usize> {
    let mut f: Vec<usize> = (0..stats.len()).collect();
    f.sort_by(|&a, &b| {
        stats[a]
            .mean_position
            .total_cmp(&stats[b].mean_position)
            .then_with(|| stats[a].name.cmp(&stats[b].name))
    });
    f
}

/// The chain as a step model.
struct ChainStepper<'a> {
    chain: &'a Chain,
    max_levels: usize,
    scratch: LevelScratch,
}

impl Stepper for ChainStepper<'_> {
    fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        self.chain.first_level(
            ctx.last,
            ctx.remaining,
            self.max_levels,
            &mut self.scratch,
            out,
        );
    }
}

/// Fallback-order stepper: the `frequency` baseline as a degenerate search.
struct OrderStepper<'a>(&'a [usize]);

impl Stepper for OrderStepper<'_> {
    fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        out.clear();
        if let Some(&o) = self.0.iter().find(|&&o| ctx.remaining[o] > 0) {
            out.push((o, 1.0));
        }
    }
}

impl Model {
    /// The default model: `config/model.json`, trained on the shared BoxED scenes, embedded.
    pub fn builtin() -> Model {
        serde_json::from_str(include_str!("../../../config/model.json"))
            .expect("config/model.json is a valid model (checked by a unit test)")
    }

    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|error| ModelError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_json(&text).map_err(|e| match e {
            ModelError::Json { error, .. } => ModelError::Json {
                path: path.to_path_buf(),
                error,
            },
            other => other,
        })
    }

    /// Parses a model file's text (errors carry an empty path).
    pub fn from_json(text: &str) -> Result<Model, ModelError> {
        serde_json::from_str(text).map_err(|error| ModelError::Json {
            path: PathBuf::new(),
            error,
        })
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        std::fs::write(path, self.to_json()).map_err(|error| ModelError::Io {
            path: path.to_path_buf(),
            error,
        })
    }

    pub fn methods(&self) -> Vec<String> {
        METHODS.iter().map(|m| m.to_string()).collect()
    }

    fn check_method(method: &str) -> Result<(), PlanError> {
        if METHODS.contains(&method) {
            Ok(())
        } else {
            Err(PlanError::UnknownMethod {
                method: method.to_string(),
                known: METHODS.join(", "),
            })
        }
    }

    /// (history states, remaining counts, unknown remaining names in input order).
    fn encode(
        &self,
        placed: &[String],
        remaining: &[String],
    ) -> (Vec<usize>, Vec<u32>, Vec<String>) {
        let history = placed
            .iter()
            .map(|p| self.catalog.get(p).map_or(START, |i| i + 1))
            .collect();
        let mut counts = vec![0u32; self.catalog.len()];
        let mut unknown = Vec::new();
        for r in remaining {
            match self.catalog.get(r) {
                Some(i) => counts[i] += 1,
                None => unknown.push(r.clone()),
            }
        }
        (history, counts, unknown)
    }

    /// Plans the rest of an order. `placed` = what is already in the box, in order (may be
    /// empty); `remaining` = items still to pack (canonical names, repeats = copies).
    /// Deterministic; `plan(m, &[], items)` is the full plan; for `beam3` the chunk position
    /// continues from `placed.len()`. Objects the model never saw are appended last, in the
    /// order given, with score 0.
    pub fn plan(
        &self,
        method: &str,
        placed: &[String],
        remaining: &[String],
    ) -> Result<Plan, PlanError> {
        Self::check_method(method)?;
        let (history, counts, unknown) = self.encode(placed, remaining);
        let (idx, scores) = self.plan_indices(method, &history, &counts);
        let mut objects: Vec<String> = idx.iter().map(|&i| self.catalog.names[i].clone()).collect();
        let mut scores = scores;
        for u in unknown {
            objects.push(u);
            scores.push(0.0);
        }
        Ok(Plan { objects, scores })
    }

    /// [`Model::plan`] on catalog indices.
    pub fn plan_indices(
        &self,
        method: &str,
        history: &[usize],
        counts: &[u32],
    ) -> (Vec<usize>, Vec<f64>) {
        let w = self.params.beam_width;
        match method {
            "choice_sample" => {
                return self.sample_order(history, counts, &mut seeded(history, counts, 0))
            }
            "choice_mean" => return self.mode_then(history, counts, Model::mean_order),
            "choice_medoid" => return self.mode_then(history, counts, Model::medoid_order),
            "choice_consensus" => return self.mode_then(history, counts, Model::consensus_order),
            _ => {}
        }
        let (search, mut stepper): (Search, Box<dyn Stepper + '_>) = match method {
            "greedy" | "beamN" | "beam3" => (
                Search {
                    width: if method == "greedy" { 1 } else { w },
                    chunk: (method == "beam3").then_some(self.params.chunk),
                },
                Box::new(ChainStepper {
                    chain: &self.chain,
                    max_levels: self.params.max_levels,
                    scratch: LevelScratch::default(),
                }),
            ),
            "choice" => (
                Search {
                    width: w,
                    chunk: None,
                },
                Box::new(&self.choice),
            ),
            _ => (
                Search {
                    width: 1,
                    chunk: None,
                },
                Box::new(OrderStepper(&self.fallback)),
            ),
        };
        beam::plan(stepper.as_mut(), search, history, counts, &self.fallback)
    }

    /// One order drawn from the choice model (the rest after `history`).
    fn sample_order(
        &self,
        history: &[usize],
        counts: &[u32],
        rng: &mut rand::rngs::StdRng,
    ) -> (Vec<usize>, Vec<f64>) {
        use rand::Rng;
        self.walk_choice(history, counts, |dist| {
            let mut r = rng.random::<f64>();
            let mut k = 0;
            while k + 1 < dist.len() && r >= dist[k].1 {
                r -= dist[k].1;
                k += 1;
            }
            Some(k)
        })
    }

    /// The choice model's probability of each step of `seq` (the rest after `history`), so that
    /// plans made by sorting samples still carry the model's probabilities.
    fn choice_scores(&self, history: &[usize], counts: &[u32], seq: &[usize]) -> Vec<f64> {
        let mut next = seq.iter();
        let (_, probs) = self.walk_choice(history, counts, |dist| {
            let o = *next.next()?;
            dist.iter().position(|&(d, _)| d == o)
        });
        let mut probs = probs;
        probs.resize(seq.len(), 0.0);
        probs
    }

    /// Walks the choice model from `history`: at each step `pick` chooses an index into the
    /// distribution over what is left (None stops). Returns the objects and their probabilities.
    fn walk_choice(
        &self,
        history: &[usize],
        counts: &[u32],
        mut pick: impl FnMut(&[(usize, f64)]) -> Option<usize>,
    ) -> (Vec<usize>, Vec<f64>) {
        let n = counts.len();
        let mut packed = vec![0u32; n];
        for &h in history {
            if h != START && h - 1 < n {
                packed[h - 1] += 1;
            }
        }
        let left: usize = counts.iter().map(|&c| c as usize).sum();
        let total = history.len() + left;
        let mut rem = counts.to_vec();
        let mut last = history.last().copied().unwrap_or(START);
        let mut last2 = if history.len() >= 2 {
            history[history.len() - 2]
        } else {
            START
        };
        let (mut seq, mut probs) = (Vec::with_capacity(left), Vec::with_capacity(left));
        let mut dist = Vec::new();
        for t in 0..left {
            let ctx = Ctx {
                last,
                last2,
                placed: history.len() + t,
                total,
                remaining: &rem,
                start_remaining: counts,
                start_packed: &packed,
            };
            self.choice.distribution(&ctx, &mut dist);
            let Some(k) = (if dist.is_empty() { None } else { pick(&dist) }) else {
                break;
            };
            let (o, p) = dist[k];
            seq.push(o);
            probs.push(p);
            rem[o] -= 1;
            last2 = last;
            last = o + 1;
        }
        (seq, probs)
    }

    fn samples(&self, history: &[usize], counts: &[u32]) -> Vec<Vec<usize>> {
        (0..SAMPLES)
            .map(|i| {
                self.sample_order(history, counts, &mut seeded(history, counts, i))
                    .0
            })
            .collect()
    }

    /// Items sorted by their mean position over samples (k-th copy to k-th copy).
    fn mean_order(&self, history: &[usize], counts: &[u32]) -> (Vec<usize>, Vec<f64>) {
        let samples = self.samples(history, counts);
        let mut sum: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for s in &samples {
            let mut seen = vec![0usize; counts.len()];
            for (t, &o) in s.iter().enumerate() {
                *sum.entry((o, seen[o])).or_insert(0.0) += t as f64;
                seen[o] += 1;
            }
        }
        let mut items: Vec<((usize, usize), f64)> = sum.into_iter().collect();
        items.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let seq: Vec<usize> = items.iter().map(|e| e.0 .0).collect();
        let probs = self.choice_scores(history, counts, &seq);
        (seq, probs)
    }

    /// The sample that agrees most with the others on who comes first.
    /// The most likely next object, then `rest` after it (so the plan starts where the choice
    /// model is most sure).
    fn mode_then(
        &self,
        history: &[usize],
        counts: &[u32],
        rest: fn(&Model, &[usize], &[u32]) -> (Vec<usize>, Vec<f64>),
    ) -> (Vec<usize>, Vec<f64>) {
        if counts.iter().filter(|&&c| c > 0).count() >= 2 {
            if let Some(d) = self.next_indices("choice", history, counts) {
                let o = d[0].0;
                let mut h = history.to_vec();
                h.push(o + 1);
                let mut c = counts.to_vec();
                c[o] -= 1;
                let (mut seq, mut probs) = rest(self, &h, &c);
                seq.insert(0, o);
                probs.insert(0, d[0].1);
                return (seq, probs);
            }
        }
        rest(self, history, counts)
    }

    /// The order that agrees with the most training orders on who comes first (a Kemeny order,
    /// found by moving one object at a time from the frequency order while that gains
    /// agreement), copies kept together. Best for Kendall tau; easy to tell from people, who
    /// disagree with each other on many pairs.
    fn consensus_order(&self, history: &[usize], counts: &[u32]) -> (Vec<usize>, Vec<f64>) {
        let mut objs: Vec<usize> = self
            .fallback
            .iter()
            .copied()
            .filter(|&o| counts.get(o).is_some_and(|&k| k > 0))
            .collect();
        loop {
            let mut best = (1e-12, 0, 0);
            for from in 0..objs.len() {
                let x = objs[from];
                let mut gain = 0.0;
                for to in (0..from).rev() {
                    gain += self.choice.lead(x, objs[to]);
                    if gain > best.0 {
                        best = (gain, from, to);
                    }
                }
                gain = 0.0;
                for to in from + 1..objs.len() {
                    gain += self.choice.lead(objs[to], x);
                    if gain > best.0 {
                        best = (gain, from, to);
                    }
                }
            }
            if best.0 <= 1e-12 {
                break;
            }
            let x = objs.remove(best.1);
            objs.insert(best.2, x);
        }
        let seq: Vec<usize> = objs
            .iter()
            .flat_map(|&o| std::iter::repeat_n(o, counts[o] as usize))
            .collect();
        let probs = self.choice_scores(history, counts, &seq);
        (seq, probs)
    }

    fn medoid_order(&self, history: &[usize], counts: &[u32]) -> (Vec<usize>, Vec<f64>) {
        let samples = self.samples(history, counts);
        let n = counts.len();
        let firsts: Vec<Vec<usize>> = samples
            .iter()
            .map(|s| {
                let mut f = vec![usize::MAX; n];
                for (t, &o) in s.iter().enumerate() {
                    if f[o] == usize::MAX {
                        f[o] = t;
                    }
                }
                f
            })
            .collect();
        let objs: Vec<usize> = (0..n).filter(|&o| counts[o] > 0).collect();
        let mut m = vec![0.0; n * n];
        for f in &firsts {
            for &i in &objs {
                for &j in &objs {
                    if f[i] < f[j] {
                        m[i * n + j] += 1.0;
                    }
                }
            }
        }
        let mut best = (f64::NEG_INFINITY, 0);
        for (k, f) in firsts.iter().enumerate() {
            let mut score = 0.0;
            for &i in &objs {
                for &j in &objs {
                    if f[i] < f[j] {
                        score += m[i * n + j];
                    }
                }
            }
            if score > best.0 {
                best = (score, k);
            }
        }
        let seq = samples.into_iter().nth(best.1).unwrap_or_default();
        let probs = self.choice_scores(history, counts, &seq);
        (seq, probs)
    }

    /// The method's probabilities for the next object (distinct objects left, best first, ties
    /// by name), or `None` for a method without probabilities (`frequency`). For the chain
    /// methods these are the first level's probabilities renormalised over what is left (empty
    /// when no level reaches anything left); Beam-3 starts from `start` at a chunk boundary.
    pub fn next(
        &self,
        method: &str,
        placed: &[String],
        remaining: &[String],
    ) -> Result<Option<Vec<(String, f64)>>, PlanError> {
        Self::check_method(method)?;
        let (history, counts, _) = self.encode(placed, remaining);
        Ok(self.next_indices(method, &history, &counts).map(|d| {
            d.into_iter()
                .map(|(o, p)| (self.catalog.names[o].clone(), p))
                .collect()
        }))
    }

    /// [`Model::next`] on catalog indices.
    pub fn next_indices(
        &self,
        method: &str,
        history: &[usize],
        counts: &[u32],
    ) -> Option<Vec<(usize, f64)>> {
        let total = history.len() + counts.iter().map(|&c| c as usize).sum::<usize>();
        let mut last = history.last().copied().unwrap_or(START);
        let last2 = if history.len() >= 2 {
            history[history.len() - 2]
        } else {
            START
        };
        if method == "beam3" && history.len() % self.params.chunk.max(1) == 0 {
            last = START;
        }
        let mut packed = vec![0u32; counts.len()];
        for &h in history {
            if h != START && h - 1 < packed.len() {
                packed[h - 1] += 1;
            }
        }
        let ctx = Ctx {
            last,
            last2,
            placed: history.len(),
            total,
            remaining: counts,
            start_remaining: counts,
            start_packed: &packed,
        };
        let mut out = Vec::new();
        match method {
            "greedy" | "beamN" | "beam3" => {
                self.chain.first_level(
                    last,
                    counts,
                    self.params.max_levels,
                    &mut LevelScratch::default(),
                    &mut out,
                );
                let z: f64 = out.iter().map(|e| e.1).sum();
                out.iter_mut().for_each(|e| e.1 /= z);
            }
            m if m.starts_with("choice") => self.choice.distribution(&ctx, &mut out),
            _ => return None,
        }
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        Some(out)
    }
}

// ---- file format -------------------------------------------------------------------------------

#[derive(Serialize, Deserialize)]
struct ModelFile {
    format: String,
    version: u32,
    params: TrainParams,
    training: TrainingSummary,
    states: Vec<String>,
    objects: Vec<ObjectStats>,
    pairs: Vec<Pair>,
    choice: ChoiceFile,
}

#[derive(Serialize, Deserialize)]
struct ChoiceFile {
    /// One weight per feature (see `choice::FEATURES`).
    weights: BTreeMap<String, f64>,
    /// Orders in which `from`'s first copy precedes `to`'s (non-zero counts only).
    precedes: Vec<Count>,
    /// Transitions `from -> to` (`from` may be `start`).
    next: Vec<Count>,
    /// `from` two steps before `to` (`start` = none).
    next2: Vec<Count>,
    /// Per object, its items at each progress bin.
    positions: Vec<Positions>,
    /// Choice steps: per object and progress bin, `[available, chosen]`.
    rate_pos: Vec<RatePos>,
    /// Choice steps with `from` already packed: `to` available / chosen.
    rate_packed: Vec<Rate>,
    /// Choice steps with `from` still left: `to` available / chosen.
    rate_left: Vec<Rate>,
    /// Choice steps right after `from` (`start` first): `to` available / chosen.
    rate_last: Vec<Rate>,
    /// As `rate_last`, in the first and the second half of the order (version 3).
    #[serde(default)]
    rate_last_pos: Vec<Vec<Rate>>,
}

#[derive(Serialize, Deserialize)]
struct RatePos {
    name: String,
    bins: Vec<[u32; 2]>,
}

#[derive(Serialize, Deserialize)]
struct Rate {
    from: String,
    to: String,
    available: u32,
    chosen: u32,
}

#[derive(Serialize, Deserialize)]
struct Count {
    from: String,
    to: String,
    count: u32,
}

#[derive(Serialize, Deserialize)]
struct Positions {
    name: String,
    bins: Vec<u32>,
}

fn round(x: f64) -> f64 {
    // Nine significant digits keep the file readable and diffs small.
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let s = format!("{x:.8e}");
    s.parse().unwrap_or(x)
}

impl From<Model> for ModelFile {
    fn from(m: Model) -> ModelFile {
        let n = m.catalog.len();
        let state_name = |s: usize| {
            if s == START {
                "start".to_string()
            } else {
                m.catalog.names[s - 1].clone()
            }
        };
        let table = |t: &[u32], rows: usize, from: &dyn Fn(usize) -> String| {
            let mut out = Vec::new();
            for r in 0..rows {
                for o in 0..n {
                    let c = t[r * n + o];
                    if c > 0 {
                        out.push(Count {
                            from: from(r),
                            to: m.catalog.names[o].clone(),
                            count: c,
                        });
                    }
                }
            }
            out
        };
        let c = &m.choice;
        let bins = c.params.bins.max(1);
        let rates = |t: &[[u32; 2]], rows: usize, from: &dyn Fn(usize) -> String| {
            let mut out = Vec::new();
            for r in 0..rows {
                for o in 0..n {
                    let [available, chosen] = t[r * n + o];
                    if available > 0 {
                        out.push(Rate {
                            from: from(r),
                            to: m.catalog.names[o].clone(),
                            available,
                            chosen,
                        });
                    }
                }
            }
            out
        };
        let choice = ChoiceFile {
            weights: crate::choice::FEATURES
                .iter()
                .zip(c.weights)
                .map(|(k, v)| (k.to_string(), round(v)))
                .collect(),
            precedes: table(&c.prec, n, &|r| m.catalog.names[r].clone()),
            next: table(&c.next, n + 1, &state_name),
            next2: table(&c.next2, n + 1, &state_name),
            positions: (0..n)
                .map(|o| Positions {
                    name: m.catalog.names[o].clone(),
                    bins: c.pos[o * bins..(o + 1) * bins].to_vec(),
                })
                .collect(),
            rate_pos: (0..n)
                .map(|o| RatePos {
                    name: m.catalog.names[o].clone(),
                    bins: c.rate_pos[o * bins..(o + 1) * bins].to_vec(),
                })
                .collect(),
            rate_packed: rates(&c.rate_packed, n, &|r| m.catalog.names[r].clone()),
            rate_left: rates(&c.rate_left, n, &|r| m.catalog.names[r].clone()),
            rate_last: rates(&c.rate_last, n + 1, &state_name),
            rate_last_pos: c
                .rate_last_pos
                .chunks((n + 1) * n)
                .map(|t| rates(t, n + 1, &state_name))
                .collect(),
        };
        ModelFile {
            format: FORMAT.into(),
            version: VERSION,
            params: m.params,
            training: m.training.clone(),
            states: (0..=n).map(state_name).collect(),
            objects: m
                .objects
                .iter()
                .map(|o| ObjectStats {
                    mean_position: round(o.mean_position),
                    ..o.clone()
                })
                .collect(),
            pairs: m
                .pairs
                .iter()
                .map(|p| Pair {
                    support: round(p.support),
                    probability: round(p.probability),
                    ..p.clone()
                })
                .collect(),
            choice,
        }
    }
}

impl TryFrom<ModelFile> for Model {
    type Error = String;
    fn try_from(f: ModelFile) -> Result<Model, String> {
        if f.format != FORMAT {
            return Err(format!("format is {:?}, expected {FORMAT:?}", f.format));
        }
        if f.version > VERSION {
            return Err(format!(
                "version {} is newer than this reader ({VERSION})",
                f.version
            ));
        }
        if f.states.first().map(String::as_str) != Some("start") {
            return Err("states must begin with \"start\"".into());
        }
        let catalog = Catalog::new(f.states[1..].to_vec());
        if catalog.len() + 1 != f.states.len() {
            return Err("states repeat a name".into());
        }
        let n = catalog.len();
        let state = |name: &str, what: &str| -> Result<usize, String> {
            if name == "start" {
                Ok(START)
            } else {
                catalog
                    .get(name)
                    .map(|i| i + 1)
                    .ok_or_else(|| format!("{what}: {name:?} is not a state"))
            }
        };
        let object = |name: &str, what: &str| -> Result<usize, String> {
            catalog
                .get(name)
                .ok_or_else(|| format!("{what}: {name:?} is not an object"))
        };
        let mut weights = Vec::with_capacity(f.pairs.len());
        for p in &f.pairs {
            let from = state(&p.from, "pairs")?;
            let to = state(&p.to, "pairs")?;
            if to == START || !(p.probability.is_finite() && p.probability >= 0.0) {
                return Err(format!("pairs: {} -> {} is invalid", p.from, p.to));
            }
            weights.push((from, to, p.probability));
        }
        let chain = Chain::from_weights(n + 1, &weights);
        let mut choice = ChoiceModel::zeros(n, &f.params.choice);
        let bins = f.params.choice.bins.max(1);
        for (i, k) in crate::choice::FEATURES.iter().enumerate() {
            choice.weights[i] = f.choice.weights.get(*k).copied().unwrap_or(0.0);
        }
        for c in &f.choice.precedes {
            let a = object(&c.from, "choice.precedes")?;
            let b = object(&c.to, "choice.precedes")?;
            choice.prec[a * n + b] = c.count;
        }
        for (t, what) in [
            (&f.choice.next, "choice.next"),
            (&f.choice.next2, "choice.next2"),
        ] {
            for c in t {
                let s = state(&c.from, what)?;
                let o = object(&c.to, what)?;
                if what == "choice.next" {
                    choice.next[s * n + o] = c.count;
                } else {
                    choice.next2[s * n + o] = c.count;
                }
            }
        }
        for p in &f.choice.positions {
            let o = object(&p.name, "choice.positions")?;
            if p.bins.len() != bins {
                return Err(format!(
                    "choice.positions: {:?} has {} bins, params say {bins}",
                    p.name,
                    p.bins.len()
                ));
            }
            choice.pos[o * bins..(o + 1) * bins].copy_from_slice(&p.bins);
            choice.items[o] = p.bins.iter().sum();
        }
        for p in &f.choice.rate_pos {
            let o = object(&p.name, "choice.rate_pos")?;
            if p.bins.len() != bins {
                return Err(format!(
                    "choice.rate_pos: {:?} has {} bins",
                    p.name,
                    p.bins.len()
                ));
            }
            choice.rate_pos[o * bins..(o + 1) * bins].copy_from_slice(&p.bins);
        }
        for (t, what) in [
            (&f.choice.rate_packed, "choice.rate_packed"),
            (&f.choice.rate_left, "choice.rate_left"),
        ] {
            for r in t {
                let a = object(&r.from, what)?;
                let b = object(&r.to, what)?;
                let e = [r.available, r.chosen];
                if what == "choice.rate_packed" {
                    choice.rate_packed[a * n + b] = e;
                } else {
                    choice.rate_left[a * n + b] = e;
                }
            }
        }
        for r in &f.choice.rate_last {
            let s = state(&r.from, "choice.rate_last")?;
            let o = object(&r.to, "choice.rate_last")?;
            choice.rate_last[s * n + o] = [r.available, r.chosen];
        }
        if f.choice.rate_last_pos.len() > 2 {
            return Err("choice.rate_last_pos: more than two halves".into());
        }
        for (h, t) in f.choice.rate_last_pos.iter().enumerate() {
            for r in t {
                let s = state(&r.from, "choice.rate_last_pos")?;
                let o = object(&r.to, "choice.rate_last_pos")?;
                choice.rate_last_pos[(h * (n + 1) + s) * n + o] = [r.available, r.chosen];
            }
        }
        let mut objects = vec![None; n];
        for o in f.objects {
            let i = object(&o.name, "objects")?;
            objects[i] = Some(o);
        }
        let objects: Vec<ObjectStats> = objects
            .into_iter()
            .enumerate()
            .map(|(i, o)| {
                o.unwrap_or(ObjectStats {
                    name: catalog.names[i].clone(),
                    sequences: 0,
                    items: 0,
                    mean_position: 0.5,
                })
            })
            .collect();
        choice.key = objects.iter().map(|o| o.mean_position).collect();
        choice.refresh();
        let fallback = fallback_order(&objects);
        Ok(Model {
            params: f.params,
            training: f.training,
            catalog,
            objects,
            pairs: f.pairs,
            chain,
            choice,
            fallback,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo(p: &str, objs: &[&str]) -> Demonstration {
        Demonstration {
            participant: p.into(),
            scene: format!("{p}_s1"),
            objects: objs.iter().map(|s| s.to_string()).collect(),
        }
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    fn toy() -> Model {
        let demos = vec![
            demo("p1", &["box", "can", "can", "plum"]),
            demo("p2", &["box", "can", "plum"]),
            demo("p3", &["box", "plum", "can"]),
            demo("p4", &["can", "box", "plum"]),
        ];
        train(&demos, &TrainParams::default())
    }

    #[test]
    fn trains_plans_and_round_trips() {
        let m = toy();
        assert_eq!(m.training.sequences, 4);
        assert_eq!(m.training.items, 13);
        assert!(m
            .pairs
            .iter()
            .any(|p| p.from == "start" && p.to == "box" && p.count == 3));
        for method in m.methods() {
            let p = m
                .plan(
                    &method,
                    &[],
                    &strings(&["plum", "can", "box", "can", "mystery"]),
                )
                .unwrap();
            assert_eq!(p.objects.len(), 5, "{method}");
            assert_eq!(p.objects[4], "mystery");
            let mut sorted = p.objects.clone();
            sorted.sort();
            assert_eq!(sorted, strings(&["box", "can", "can", "mystery", "plum"]));
            assert_eq!(p.scores.len(), 5);
        }
        let p = m
            .plan("beamN", &[], &strings(&["plum", "can", "box"]))
            .unwrap();
        // box (0.75), plum (0.5), can (1.0) beats box, can (0.5), plum (0.5).
        assert_eq!(p.objects, strings(&["box", "plum", "can"]));
        let rest = m
            .plan("beam3", &strings(&["box"]), &strings(&["plum", "can"]))
            .unwrap();
        assert_eq!(rest.objects, strings(&["plum", "can"]));
        assert!(matches!(
            m.plan("nope", &[], &[]),
            Err(PlanError::UnknownMethod { .. })
        ));
        let text = m.to_json();
        let back = Model::from_json(&text).unwrap();
        assert_eq!(back.to_json(), text);
        assert_eq!(
            back.plan("choice", &[], &strings(&["plum", "can", "box"]))
                .unwrap()
                .objects,
            m.plan("choice", &[], &strings(&["plum", "can", "box"]))
                .unwrap()
                .objects
        );
        let next = m
            .next("greedy", &strings(&["box"]), &strings(&["plum", "can"]))
            .unwrap()
            .unwrap();
        assert!((next.iter().map(|e| e.1).sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(m
            .next("frequency", &[], &strings(&["can"]))
            .unwrap()
            .is_none());
    }

    #[test]
    fn reads_version_2_files() {
        // A version-2 file has no `rate_last_pos` and no weights for the version-3 features:
        // it loads, and those weights are 0.
        let mut v: serde_json::Value = serde_json::from_str(&toy().to_json()).unwrap();
        v["version"] = 2.into();
        let c = v["choice"].as_object_mut().unwrap();
        c.remove("rate_last_pos");
        let w = c["weights"].as_object_mut().unwrap();
        for k in ["rate_last_pos", "pair_min", "rate_left_max"] {
            w.remove(k);
        }
        let m = Model::from_json(&v.to_string()).unwrap();
        let d = crate::choice::D;
        assert!(m.choice.weights[d - 3..].iter().all(|&x| x == 0.0));
        assert!(m.choice.rate_last_pos.iter().all(|e| *e == [0, 0]));
    }

    #[test]
    fn rejects_other_formats_and_bad_names() {
        let text = toy().to_json();
        let e = Model::from_json(&text.replace(FORMAT, "other")).unwrap_err();
        assert!(e.to_string().contains("format"), "{e}");
        let e = Model::from_json(&text.replace("\"version\": 3", "\"version\": 99")).unwrap_err();
        assert!(e.to_string().contains("newer"), "{e}");
        let e =
            Model::from_json(&text.replacen("\"to\": \"can\"", "\"to\": \"pear\"", 1)).unwrap_err();
        assert!(e.to_string().contains("pear"), "{e}");
        let dir = std::env::temp_dir().join(format!("seq_model_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.json");
        std::fs::write(&path, "{").unwrap();
        let e = Model::load(&path).unwrap_err();
        assert!(e.to_string().contains("m.json"), "{e}");
        toy().save(&path).unwrap();
        assert_eq!(Model::load(&path).unwrap().to_json(), text);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn choice_plans_carry_the_model_probability_of_every_step() {
        let m = Model::builtin();
        let items: Vec<String> = [
            "003 cracker box",
            "004 sugar box",
            "013 apple",
            "013 apple",
            "101 bread",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for method in [
            "choice",
            "choice_sample",
            "choice_mean",
            "choice_medoid",
            "choice_consensus",
        ] {
            let plan = m.plan(method, &[], &items).unwrap();
            assert_eq!(plan.scores.len(), items.len(), "{method}");
            assert!(
                plan.scores.iter().all(|p| *p > 0.0 && *p <= 1.0),
                "{method}: {:?}",
                plan.scores
            );
        }
    }

    #[test]
    fn consensus_follows_the_majority_of_pairs_with_copies_together() {
        let m = toy();
        let items = strings(&["plum", "can", "box", "can"]);
        let plan = m.plan("choice_consensus", &[], &items).unwrap();
        assert_eq!(plan.objects, strings(&["box", "can", "can", "plum"]));
        // After a deviation, the consensus of what is left.
        let rest = m
            .plan(
                "choice_consensus",
                &strings(&["plum"]),
                &strings(&["can", "box"]),
            )
            .unwrap();
        assert_eq!(rest.objects, strings(&["box", "can"]));
    }

    #[test]
    fn builtin_model_loads() {
        let m = Model::builtin();
        assert_eq!(m.methods().len(), METHODS.len());
    }
}
