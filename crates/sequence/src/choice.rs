//! The better model: a conditional-logit choice model of "what next, given what is packed and
//! what is left", built on counts (sufficient statistics) of the training orders.
//!
//! At each step the person chooses among the distinct objects still to pack, with probability
//! proportional to `exp(w . f(o))`, where the features `f(o)` are smoothed log-frequencies read
//! from count tables ([`crate::features::FEATURES`]):
//!
//! ```text
//! pair_mean  mean over the other objects j left of ln((n[o<j] + a) / (n[j<o] + a))
//! pair_sum   the same summed (how strongly o precedes everything still left)
//! pair_done  mean over the objects j packed of ln((n[j<o] + a) / (n[o<j] + a))
//! next       ln(c[last -> o] + b q(o))          the chain's transition, smoothed
//! next2      ln(c[last2 -> o] + b q(o))         two steps back
//! pos        ln((h[o][bin(x)] + g / B) / (items(o) + g))    where in the order o is packed
//! same       [o == last]     copies  ln(copies of o left)
//! rank       o's rank among what is left by mean position, in [0, 1]    first  [rank == 0]
//! rate, rate_pos, rate_packed, rate_left, rate_last    choice rates (see `ChoiceModel`)
//! rate_last_pos  rate right after the last object, in the first / second half of the order
//! pair_min   min(0, min over the others j left of ln((n[o<j] + a) / (n[j<o] + a)))
//!            (the strongest "j usually comes before o" among what is left)
//! rate_left_max  max(0, max over the others j left of o's rate given j left)
//! ```
//!
//! and the **attribute features** of what o *is*, from its catalog entry
//! ([`crate::attributes`]; all 0 for an object without one):
//!
//! ```text
//! a_volume a_mass a_height a_footprint   logs of o's volume, mass, height, base area
//! a_fragile  [o has a load limit]     a_round  [sphere or capsule]     a_can  [cylinder]
//! a_largest_left   [o has the largest volume of what is left]
//! a_heaviest_robust_left   [o is robust and the heaviest robust item left]
//! a_volume_rank    o's rank by volume among what is left, in [0, 1] (0 = largest)
//! a_crushes_left   share of the others left that o's weight would overload (their load limit)
//! a_crushes_packed [o's weight would overload an item already packed]
//! a_like_last      exp(-d^2 / 2), d = distance between o and the last object packed
//! ```
//!
//! For an object the tables know, the count features carry most of the weight; an object no
//! training order contains gets its count features from the known objects it resembles
//! ([`ChoiceModel::extended`]), and its attribute features from its own entry.
//!
//! `n[o<j]` = training orders in which o's first copy precedes j's; `c[s -> o]` = transitions;
//! `q(o)` = o's share of all items (at least one item's); `h[o][b]` = o's items at progress
//! bin b of `B` (progress `x` = objects packed / order size). Training counts the tables
//! (linear in the data) and fits
//! the few weights `w` by Newton's method on the conditional log-likelihood (convex, L2 penalty,
//! deterministic). While fitting, each training order's features are computed from the tables
//! **without that order's own counts** (leave-one-order-out), so the weights are fitted on
//! features that behave like those of an unseen order; they are read from the model restricted
//! to the order's objects, so an order costs O(its objects^2), not O(n^2). The pair and state
//! tables are [`Table`]s: arrays for a small catalog, only the cells training saw for a large
//! one (a cell never seen has its column's log). The model never gives zero probability to
//! a possible next object, and it only normalises over what is really left.
//!
//! This file holds the model, its params and [`ChoiceModel::distribution`]; its private
//! modules: `counts` (the count tables and their logs), `step_features` (one step's features),
//! `fit` (training), `logit` (the likelihood and Newton's method) and `unseen` (attributes, and
//! objects no training order contains).

mod counts;
mod fit;
mod logit;
mod step_features;
mod unseen;

use crate::attributes::{Attributes, Scale, OWN, POINT};
use crate::beam::{Ctx, Stepper};
use crate::features::D;
use crate::layout::Layout;
use crate::table::Table;
use counts::Cache;
use logit::softmax;
use serde::{Deserialize, Serialize};
use step_features::{ranks, StepView};

pub(crate) use counts::bin_of;

/// Smoothing and fitting constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChoiceParams {
    /// Pseudo-count `a` of each direction of a pair.
    pub pair_prior: f64,
    /// Pseudo-count `b` of a transition row (spread by item share).
    pub next_prior: f64,
    /// Pseudo-count `g` of an object's position histogram (spread evenly over the bins).
    pub pos_prior: f64,
    /// Pseudo-count of the choice-rate tables (spread by the object's overall rate).
    pub rate_prior: f64,
    /// Progress bins `B` of the position histogram.
    pub bins: usize,
    /// L2 penalty on the weights (`0.5 * l2 * |w|^2`, log-likelihood units).
    pub l2: f64,
    /// Newton iterations; 0 skips fitting (all weights zero: uniform over what is left).
    pub max_iter: usize,
}

impl Default for ChoiceParams {
    fn default() -> Self {
        ChoiceParams {
            pair_prior: 1.0,
            next_prior: 2.0,
            pos_prior: 2.0,
            rate_prior: 5.0,
            bins: 5,
            l2: 1.0,
            max_iter: 20,
        }
    }
}

/// Count tables over a catalog of `n` objects (object `i` = chain state `i + 1`) and the fitted
/// weights.
#[derive(Debug, Clone, PartialEq)]
pub struct ChoiceModel {
    pub n: usize,
    pub params: ChoiceParams,
    /// `n x n`: `prec[o][j]` = orders in which o's first copy comes before j's.
    pub prec: Table<u32>,
    /// `(n + 1) x n`: transitions from state s (0 = start) to object o.
    pub next: Table<u32>,
    /// `(n + 1) x n`: state two steps back (0 = start / none) to object o.
    pub next2: Table<u32>,
    /// `n x bins`: items of o packed at each progress bin.
    pub pos: Vec<u32>,
    /// Items of each object.
    pub items: Vec<u32>,
    /// Choice steps (at least two distinct objects left): `[available, chosen]` counts of o
    /// per progress bin (`n x bins`), ...
    pub rate_pos: Vec<[u32; 2]>,
    /// ... with j already packed (`rate_packed[j][o]`), ...
    pub rate_packed: Table<[u32; 2]>,
    /// ... and with j (another object) still left (`rate_left[j][o]`).
    pub rate_left: Table<[u32; 2]>,
    /// ... and right after state s (`rate_last[s][o]`, s = 0: start).
    pub rate_last: Table<[u32; 2]>,
    /// ... right after state s in the first (h = 0) or second (h = 1) half of the order
    /// (`rate_last_pos[h * (n + 1) + s][o]`).
    pub rate_last_pos: Table<[u32; 2]>,
    /// The weights of orders whose layout is not known (the layout features' are 0) ...
    pub weights: [f64; D],
    /// ... and of orders whose layout is known, when the model was trained on layouts
    /// (fitted on their own, so that an order without one plans as if layouts did not exist).
    pub layout_weights: Option<[f64; D]>,
    /// Mean position of each object in training (orders `rank`).
    pub key: Vec<f64>,
    /// Each object's catalog attributes (`None`: not in the catalog; attribute features 0).
    /// Not part of the model file: set from a catalog ([`ChoiceModel::set_attributes`]).
    pub attrs: Vec<Option<Attributes>>,
    /// Standardisation of the attributes, over the objects that have them.
    pub scale: Scale,
    /// Each object's similarity point ([`Attributes::point`]).
    points: Vec<Option<[f64; POINT]>>,
    /// Each object's own attribute features ([`Attributes::own`]), computed once.
    own: Vec<Option<[f64; OWN]>>,
    cache: Cache,
}

impl ChoiceModel {
    pub fn zeros(n: usize, params: &ChoiceParams) -> ChoiceModel {
        let bins = params.bins.max(1);
        let mut m = ChoiceModel {
            n,
            params: *params,
            prec: Table::new(n, n, 0),
            next: Table::new(n + 1, n, 0),
            next2: Table::new(n + 1, n, 0),
            pos: vec![0; n * bins],
            items: vec![0; n],
            rate_pos: vec![[0; 2]; n * bins],
            rate_packed: Table::new(n, n, [0; 2]),
            rate_left: Table::new(n, n, [0; 2]),
            rate_last: Table::new(n + 1, n, [0; 2]),
            rate_last_pos: Table::new(2 * (n + 1), n, [0; 2]),
            weights: [0.0; D],
            layout_weights: None,
            key: vec![0.5; n],
            attrs: vec![None; n],
            scale: Scale::default(),
            points: vec![None; n],
            own: vec![None; n],
            cache: Cache::empty(),
        };
        m.refresh();
        m
    }

    /// The next-object distribution over distinct objects with `remaining > 0`, sorted by index.
    /// `layout`: where the order's objects lie, when known.
    pub fn distribution(&self, ctx: &Ctx, layout: Option<&Layout>, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let x = if ctx.total > 0 {
            ctx.placed as f64 / ctx.total as f64
        } else {
            0.0
        };
        let alts: Vec<(usize, u32)> = ctx
            .remaining
            .iter()
            .enumerate()
            .take(self.n)
            .filter(|e| *e.1 > 0)
            .map(|(o, &c)| (o, c))
            .collect();
        let mut rk = Vec::with_capacity(alts.len());
        ranks(&alts, &self.key, &mut rk);
        let packed: Vec<usize> = (0..self.n).filter(|&j| ctx.packed(j) > 0).collect();
        let mut lf = Vec::new();
        if let Some(layout) = layout {
            let left_of = |o: usize| ctx.remaining.get(o).copied().unwrap_or(0);
            layout.features(alts.iter().copied(), ctx.last, left_of, &mut lf);
        }
        let v = StepView {
            last: ctx.last,
            last2: ctx.last2,
            x,
            alts: &alts,
            ranks: &rk,
            packed: &packed,
            layout: layout.map(|_| lf.as_slice()),
        };
        let mut fs = Vec::with_capacity(alts.len());
        self.features(&v, &mut fs);
        let w = self.weights_for(layout.is_some());
        let mut us: Vec<f64> = fs
            .iter()
            .map(|f| f.iter().zip(w).map(|(a, b)| a * b).sum())
            .collect();
        softmax(&mut us);
        out.extend(alts.iter().zip(&us).map(|(a, &p)| (a.0, p)));
    }

    /// The weights of an order with (`true`) or without a known layout.
    pub fn weights_for(&self, laid_out: bool) -> &[f64; D] {
        match (laid_out, &self.layout_weights) {
            (true, Some(w)) => w,
            _ => &self.weights,
        }
    }
}

/// The choice model as the step model of a search through one order (with its layout, when
/// known).
pub struct LaidOut<'a> {
    pub model: &'a ChoiceModel,
    pub layout: Option<&'a Layout>,
}

impl Stepper for LaidOut<'_> {
    fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        self.model.distribution(ctx, self.layout, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learns_a_fixed_order_and_copies_together() {
        // Always 2 then 0 then 1, with copies of 0 adjacent.
        let seqs: Vec<Vec<usize>> = (0..30)
            .map(|i| {
                if i % 2 == 0 {
                    vec![2, 0, 0, 1]
                } else {
                    vec![2, 0, 1]
                }
            })
            .collect();
        let m = ChoiceModel::fit(
            &seqs,
            &[],
            3,
            &[0.5, 1.0, 0.0],
            vec![None; 3],
            &ChoiceParams::default(),
        );
        let mut out = Vec::new();
        let rem = [2, 1, 1];
        let ctx = Ctx {
            last: 0,
            last2: 0,
            placed: 0,
            total: 4,
            remaining: &rem,
            start_remaining: &[],
            start_packed: &[],
        };
        m.distribution(&ctx, None, &mut out);
        assert!((out.iter().map(|e| e.1).sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(out[2].1 > 0.9, "{out:?}");
        let rem = [1, 1, 0];
        let ctx = Ctx {
            last: 1,
            last2: 3,
            placed: 2,
            total: 4,
            remaining: &rem,
            start_remaining: &[],
            start_packed: &[],
        };
        m.distribution(&ctx, None, &mut out);
        assert!(out[0].1 > 0.8, "{out:?}");
    }
}
