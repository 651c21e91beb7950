//! Everything trained, as one value ([`Model`]), and the training that makes it ([`train`]):
//! the paper's chain (kept pairs, normalised), per-object statistics (mean position, which
//! orders the `frequency` baseline and the search fallback) and the choice model's tables and
//! weights.
//!
//! Planning with a model is in [`crate::plan`] (the plans drawn from the choice model in the
//! private module `choice_plans`); its file format in [`crate::format`](mod@crate::format).

use crate::attributes::Attributes;
use crate::chain::{count_pairs, Catalog, Chain, Pair, START};
use crate::choice::{ChoiceModel, ChoiceParams};
use crate::layout::Layout;
use boxed::Demonstration;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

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

/// Everything `train` learned. Read and written as the model file by [`crate::format`].
#[derive(Debug, Clone, PartialEq)]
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
    /// How the drawn plans draw (not in the model file; the default is the planner's).
    pub sampling: Sampling,
}

/// How the `choice_*` plans draw orders from the choice model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// Mixed into the seed of every draw (0: the planner's plans). Evaluation varies it to
    /// measure how much a figure of sampled plans depends on the draws.
    pub seed: u64,
    /// Draws come from p^(1 / temperature), renormalised (1: the model's own distribution;
    /// lower: closer to the mode). Scores stay the model's probabilities.
    pub temperature: f64,
    /// Orders drawn by `choice_mean` and `choice_medoid`.
    pub draws: usize,
}

impl Sampling {
    /// Orders drawn by `choice_mean` and `choice_medoid` by default (the planner's).
    pub const DRAWS: usize = 16;
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            seed: 0,
            temperature: 1.0,
            draws: Sampling::DRAWS,
        }
    }
}

/// Trains every model on demonstrations (from the BoxED loader or from bags), with the
/// attributes of the built-in catalog ([`train_with_catalog`]).
pub fn train(sequences: &[Demonstration], params: &TrainParams) -> Model {
    train_with_catalog(sequences, params, &catalog::Catalog::builtin())
}

/// [`train`] with the attributes (size, mass, shape, load limit) of `products`; objects it
/// does not list get none (their attribute features are 0).
pub fn train_with_catalog(
    sequences: &[Demonstration],
    params: &TrainParams,
    products: &catalog::Catalog,
) -> Model {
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
    let layouts: Vec<Option<Layout>> = sequences
        .iter()
        .map(|d| Layout::of_table(&catalog, &d.table))
        .collect();
    let choice = ChoiceModel::fit(
        &seqs,
        &layouts,
        n,
        &key,
        Attributes::of_names(&catalog.names, products),
        &params.choice,
    );
    let participants: BTreeSet<&str> = sequences.iter().map(|d| d.participant.as_str()).collect();
    let training = TrainingSummary {
        source: String::new(),
        sequences: seqs.len(),
        participants: participants.len(),
        items: seqs.iter().map(Vec::len).sum(),
    };
    Model::assemble(*params, training, catalog, stats, pairs, chain, choice)
}

impl Model {
    /// A model of what was learned (by [`train`], or read from a model file): plans fall back
    /// on the objects by mean position, and draw as the planner does.
    pub(crate) fn assemble(
        params: TrainParams,
        training: TrainingSummary,
        catalog: Catalog,
        objects: Vec<ObjectStats>,
        pairs: Vec<Pair>,
        chain: Chain,
        choice: ChoiceModel,
    ) -> Model {
        let fallback = fallback_order(&objects);
        Model {
            params,
            training,
            catalog,
            objects,
            pairs,
            chain,
            choice,
            fallback,
            sampling: Sampling::default(),
        }
    }

    /// Takes the attributes of the objects it knows from `products` (the catalog the cell
    /// runs with), and adds every product it never saw in training, planned from its
    /// attributes: its count-table behaviour is borrowed from the known objects it resembles
    /// ([`ChoiceModel::extended`]); it is indexed after the trained objects, and its mean
    /// position (for `frequency` and the search fallback) is borrowed the same way. Such a
    /// model plans; it is not meant to be saved (the borrowed tables are not in the file).
    pub fn with_catalog(&self, products: &catalog::Catalog) -> Model {
        let mut m = self.clone();
        m.choice
            .set_attributes(Attributes::of_names(&m.catalog.names, products));
        let unseen: Vec<&catalog::ObjectSpec> = products
            .objects
            .iter()
            .filter(|o| m.catalog.get(&o.name).is_none())
            .collect();
        if unseen.is_empty() {
            return m;
        }
        let attrs: Vec<Attributes> = unseen.iter().map(|o| Attributes::from_spec(o)).collect();
        m.choice = m.choice.extended(&attrs);
        let n = m.catalog.len();
        let mut names = m.catalog.names.clone();
        names.extend(unseen.iter().map(|o| o.name.clone()));
        m.catalog = Catalog::appended(names);
        for (u, o) in unseen.iter().enumerate() {
            m.objects.push(ObjectStats {
                name: o.name.clone(),
                sequences: 0,
                items: 0,
                mean_position: m.choice.key[n + u],
            });
        }
        m.chain = Chain::from_weights(
            m.catalog.len() + 1,
            &(0..m.chain.n_states)
                .flat_map(|s| {
                    let c = &m.chain;
                    (c.row[s]..c.row[s + 1]).map(move |k| (s, c.to[k] as usize, c.p[k]))
                })
                .collect::<Vec<_>>(),
        );
        m.fallback = fallback_order(&m.objects);
        m
    }
}

/// Object indices by mean position in training, then name: the `frequency` order and the
/// search fallback.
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::method::Method;

    pub(crate) fn demo(p: &str, objs: &[&str]) -> Demonstration {
        Demonstration {
            participant: p.into(),
            scene: format!("{p}_s1"),
            objects: objs.iter().map(|s| s.to_string()).collect(),
            table: Vec::new(),
        }
    }

    pub(crate) fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// Four orders of box, can and plum (one with two cans).
    pub(crate) fn toy() -> Model {
        let demos = vec![
            demo("p1", &["box", "can", "can", "plum"]),
            demo("p2", &["box", "can", "plum"]),
            demo("p3", &["box", "plum", "can"]),
            demo("p4", &["can", "box", "plum"]),
        ];
        train(&demos, &TrainParams::default())
    }

    /// The built-in catalog with a product no demonstration has shown.
    pub(crate) fn catalog_with(line: &str) -> catalog::Catalog {
        catalog::Catalog::from_yaml(&format!("{}  - {line}\n", catalog::BUILTIN_YAML), "test")
            .unwrap()
    }

    #[test]
    fn an_unseen_heavy_product_is_planned_from_its_attributes_not_appended_last() {
        let products = catalog_with(
            "{ name: 200 flour bag, size: [0.16, 0.10, 0.24], mass: 2.0, shape: box }",
        );
        let base = Model::builtin();
        let m = base.with_catalog(&products);
        assert_eq!(m.catalog.len(), base.catalog.len() + 1);
        assert_eq!(
            m.catalog.get("003 cracker box"),
            base.catalog.get("003 cracker box")
        );
        let items = strings(&[
            "101 bread",
            "018 plum",
            "200 flour bag",
            "100 half egg carton",
            "013 apple",
        ]);
        for method in [
            Method::ChoiceMedoid,
            Method::Choice,
            Method::ChoiceConsensus,
        ] {
            let plan = m.plan_with(method, &[], &items);
            let at = |o: &str| plan.objects.iter().position(|x| x == o).unwrap();
            assert!(
                at("200 flour bag") < at("101 bread"),
                "{method}: {:?}",
                plan.objects
            );
            assert!(
                at("200 flour bag") < at("100 half egg carton"),
                "{method}: {:?}",
                plan.objects
            );
            assert!(
                plan.scores.iter().all(|&p| p > 0.0),
                "{method}: {:?}",
                plan.scores
            );
            assert_eq!(
                plan,
                m.plan_with(method, &[], &items),
                "{method}: deterministic"
            );
        }
        // Without the catalog entry it is appended last, as before.
        let plan = base.plan_with(Method::ChoiceMedoid, &[], &items);
        assert_eq!(
            plan.objects.last().map(String::as_str),
            Some("200 flour bag")
        );
        // Known objects plan as before.
        let known = strings(&["101 bread", "003 cracker box", "013 apple", "004 sugar box"]);
        for &method in m.methods() {
            assert_eq!(
                m.plan_with(method, &[], &known).objects,
                base.plan_with(method, &[], &known).objects,
                "{method}"
            );
        }
        // A catalog with nothing new changes nothing; attaching twice is the same as once.
        assert_eq!(base.with_catalog(&catalog::Catalog::builtin()), base);
        assert_eq!(m.with_catalog(&products), m);
    }

    #[test]
    fn training_counts_sequences_items_and_the_kept_pairs() {
        let m = toy();
        assert_eq!(m.training.sequences, 4);
        assert_eq!(m.training.items, 13);
        assert!(m
            .pairs
            .iter()
            .any(|p| p.from == "start" && p.to == "box" && p.count == 3));
    }
}
