//! Training: the count tables of the training orders, and the weights fitted on feature rows
//! read from the tables without each row's own order (leave-one-order-out).

use super::logit::newton;
use super::step_features::{ranks, Rows, StepView};
use super::{ChoiceModel, ChoiceParams};
use crate::attributes::Attributes;
use crate::features::{D, LAYOUT_AT};
use crate::layout::Layout;

impl ChoiceModel {
    /// The count tables of `sequences` (object indices < n) and their logs, with `weights`
    /// given instead of fitted: what planning costs does not depend on the weights' values, so
    /// the benchmark measures catalogs too large to fit (see the crate README).
    pub fn counted(
        sequences: &[Vec<usize>],
        n: usize,
        key: &[f64],
        weights: [f64; D],
        params: &ChoiceParams,
    ) -> ChoiceModel {
        let mut m = ChoiceModel::zeros(n, params);
        m.key = key.to_vec();
        for seq in sequences {
            m.count(seq, 1);
        }
        m.weights = weights;
        m.refresh();
        m
    }

    /// Counts the tables and fits the weights on sequences of object indices (< n); `key` =
    /// mean position per object.
    pub fn fit(
        sequences: &[Vec<usize>],
        layouts: &[Option<Layout>],
        n: usize,
        key: &[f64],
        attrs: Vec<Option<Attributes>>,
        params: &ChoiceParams,
    ) -> ChoiceModel {
        let mut m = ChoiceModel::zeros(n, params);
        m.key = key.to_vec();
        m.set_attributes(attrs.clone());
        if params.max_iter == 0 {
            return m;
        }
        for seq in sequences {
            m.count(seq, 1);
        }
        m.set_attributes(attrs);
        // Features of every training step with at least two distinct objects left, from the
        // tables without the step's own order (leave-one-order-out).
        let mut rows = Rows::default();
        for (w, whole) in sequences.iter().enumerate() {
            m.count(whole, -1);
            m.rows_of(whole, layouts.get(w).and_then(Option::as_ref), &mut rows);
            m.count(whole, 1);
        }
        m.refresh();
        let Rows {
            mut feats,
            mut steps,
        } = rows;
        steps.push((feats.len(), 0));
        if layouts.iter().any(Option::is_some) {
            m.layout_weights = Some(newton(&feats, &steps, params.l2, params.max_iter));
            for f in &mut feats {
                f[LAYOUT_AT..].fill(0.0);
            }
        }
        m.weights = newton(&feats, &steps, params.l2, params.max_iter);
        m
    }

    /// Adds the feature rows of every step of `whole` (with at least two distinct objects left)
    /// to `rows`, from this model's tables: the model restricted to the order's objects (what
    /// the whole model's logs would be, for O(objects of the order^2) instead of O(n^2)).
    fn rows_of(&self, whole: &[usize], layout: Option<&Layout>, rows: &mut Rows) {
        let (q, rate) = self.shares();
        let mut objects = whole.to_vec();
        objects.sort_unstable();
        objects.dedup();
        let part = self.part(&objects, &q, &rate);
        let seq: Vec<usize> = whole
            .iter()
            .filter_map(|o| objects.binary_search(o).ok())
            .collect();
        let mut counts = vec![0u32; objects.len()];
        for &o in &seq {
            counts[o] += 1;
        }
        let layout = layout.map(|l| l.restricted(&objects));
        let (mut alts, mut rk, mut packed) = (Vec::new(), Vec::new(), Vec::new());
        let mut lf = Vec::new();
        let (mut last, mut last2): (usize, usize) = (0, 0);
        for (t, &o) in seq.iter().enumerate() {
            alts.clear();
            alts.extend(
                counts
                    .iter()
                    .enumerate()
                    .filter(|e| *e.1 > 0)
                    .map(|(o, &c)| (o, c)),
            );
            if alts.len() >= 2 {
                ranks(&alts, &part.key, &mut rk);
                if let Some(l) = &layout {
                    l.features(alts.iter().copied(), last, |j| counts[j], &mut lf);
                }
                let v = StepView {
                    last,
                    last2,
                    x: t as f64 / seq.len() as f64,
                    alts: &alts,
                    ranks: &rk,
                    packed: &packed,
                    layout: layout.as_ref().map(|_| lf.as_slice()),
                };
                let start = rows.feats.len();
                part.features(&v, &mut rows.feats);
                let chosen = alts.iter().position(|a| a.0 == o).unwrap_or(0);
                rows.steps.push((start, chosen));
            }
            counts[o] -= 1;
            if !packed.contains(&o) {
                packed.push(o);
            }
            last2 = last;
            last = o + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_object_only_one_training_order_has_leaves_the_weights_finite() {
        // Object 3 is in one order: left out with it, it has no items.
        let mut seqs: Vec<Vec<usize>> = (0..10).map(|i| vec![i % 3, (i + 1) % 3, 2]).collect();
        seqs.push(vec![3, 0, 1]);
        let m = ChoiceModel::fit(
            &seqs,
            &[],
            4,
            &[0.2, 0.5, 0.8, 0.1],
            vec![None; 4],
            &ChoiceParams::default(),
        );
        assert!(m.weights.iter().all(|w| w.is_finite()), "{:?}", m.weights);
    }
}
