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

use crate::attributes::{distance2, Attributes, Scale, OWN, POINT};
use crate::beam::{Ctx, Stepper};
use crate::layout::Layout;
use crate::table::Table;
use serde::{Deserialize, Serialize};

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

use crate::features as fx;
use crate::features::{D, LAYOUT_AT};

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

/// Logs of the smoothed tables, derived from the counts (a cell no order set holds the log of
/// an unseen cell, which depends on its column only).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cache {
    pub(crate) pair: Table<f64>,
    pub(crate) next: Table<f64>,
    pub(crate) next2: Table<f64>,
    pub(crate) pos: Vec<f64>,
    pub(crate) q: Vec<f64>,
    pub(crate) rate: Vec<f64>,
    pub(crate) rate_pos: Vec<f64>,
    pub(crate) rate_packed: Table<f64>,
    pub(crate) rate_left: Table<f64>,
    pub(crate) rate_last: Table<f64>,
    pub(crate) rate_last_pos: Table<f64>,
}

impl Cache {
    /// Before the first [`ChoiceModel::refresh`].
    fn empty() -> Cache {
        let none = || Table::new(0, 0, 0.0);
        Cache {
            pair: none(),
            next: none(),
            next2: none(),
            pos: Vec::new(),
            q: Vec::new(),
            rate: Vec::new(),
            rate_pos: Vec::new(),
            rate_packed: none(),
            rate_left: none(),
            rate_last: none(),
            rate_last_pos: none(),
        }
    }
}

#[inline]
pub(crate) fn bin_of(x: f64, bins: usize) -> usize {
    ((x * bins as f64) as usize).min(bins.saturating_sub(1))
}

/// The state of a step, as the features see it.
struct StepView<'a> {
    last: usize,
    last2: usize,
    x: f64,
    /// Distinct objects left (sorted by index) and their copies left.
    alts: &'a [(usize, u32)],
    /// Rank in [0, 1] of each alternative (same order as `alts`).
    ranks: &'a [f64],
    /// Distinct objects packed.
    packed: &'a [usize],
    /// The layout features of each alternative, when the order's layout is known.
    layout: Option<&'a [[f64; crate::layout::L]]>,
}

/// The feature rows of training steps, and where each step's rows start with the offset of
/// the object chosen.
#[derive(Default)]
struct Rows {
    feats: Vec<[f64; D]>,
    steps: Vec<(usize, usize)>,
}

/// What the attribute features of one step compare with ([`ChoiceModel::step_attributes`]).
struct StepAttributes {
    max_volume: f64,
    max_robust_mass: f64,
    volume_rank: Vec<f64>,
    min_packed_limit: f64,
}

/// Ranks of `alts` by `key`, then index, scaled to [0, 1].
fn ranks(alts: &[(usize, u32)], key: &[f64], out: &mut Vec<f64>) {
    let k = alts.len();
    out.clear();
    out.resize(k, 0.0);
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| {
        key[alts[a].0]
            .total_cmp(&key[alts[b].0])
            .then(alts[a].0.cmp(&alts[b].0))
    });
    for (r, &i) in order.iter().enumerate() {
        out[i] = if k > 1 {
            r as f64 / (k - 1) as f64
        } else {
            0.0
        };
    }
}

/// Which half of the order progress `x` is in (0 or 1).
#[inline]
fn half(x: f64) -> usize {
    (x >= 0.5) as usize
}

#[inline]
fn add(c: &mut u32, sign: i32) {
    *c = c.wrapping_add_signed(sign);
}

/// Adds `sign` times `[available, chosen]` to a choice-rate cell.
#[inline]
fn add_rate(e: &mut [u32; 2], sign: i32, available: u32, chosen: u32) {
    e[0] = e[0].wrapping_add_signed(sign * available as i32);
    e[1] = e[1].wrapping_add_signed(sign * chosen as i32);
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

    /// Adds (`sign` = 1) or takes out (-1) one order's counts. The choice rates given another
    /// object packed or left are counted from first and last positions, O(objects^2) per order
    /// instead of O(steps x objects^2); the order's objects are indexed locally, so an order
    /// costs nothing per object of the catalog.
    fn count(&mut self, seq: &[usize], sign: i32) {
        let n = self.n;
        let bins = self.params.bins.max(1);
        let mut present = seq.to_vec();
        present.sort_unstable();
        present.dedup();
        let k = present.len();
        // Per local object (index into `present`).
        let local: Vec<usize> = seq
            .iter()
            .filter_map(|o| present.binary_search(o).ok())
            .collect();
        let mut first = vec![usize::MAX; k];
        let mut last_at = vec![0usize; k];
        let mut left = vec![0u32; k];
        for (t, &l) in local.iter().enumerate() {
            left[l] += 1;
            last_at[l] = t;
            if first[l] == usize::MAX {
                first[l] = t;
            }
        }
        for (lo, &o) in present.iter().enumerate() {
            for (lj, &j) in present.iter().enumerate() {
                if first[lo] < first[lj] {
                    add(self.prec.get_mut(o, j), sign);
                }
            }
        }
        let (mut last, mut last2) = (0, 0);
        let len = seq.len() as f64;
        for (t, (&o, &lo)) in seq.iter().zip(&local).enumerate() {
            let b = bin_of(t as f64 / len, bins);
            add(self.next.get_mut(last, o), sign);
            add(self.next2.get_mut(last2, o), sign);
            add(&mut self.pos[o * bins + b], sign);
            add(&mut self.items[o], sign);
            let alts = left.iter().filter(|&&c| c > 0).count();
            if alts >= 2 {
                let h = half(t as f64 / len);
                for (&a, _) in present.iter().zip(&left).filter(|e| *e.1 > 0) {
                    let chosen = (a == o) as u32;
                    add_rate(&mut self.rate_pos[a * bins + b], sign, 1, chosen);
                    add_rate(self.rate_last.get_mut(last, a), sign, 1, chosen);
                    add_rate(
                        self.rate_last_pos.get_mut(h * (n + 1) + last, a),
                        sign,
                        1,
                        chosen,
                    );
                }
            }
            left[lo] -= 1;
            last2 = last;
            last = o + 1;
        }
        // A choice step is one with two objects left: up to the second-largest last position.
        let mut lasts = last_at.clone();
        lasts.sort_unstable();
        let Some(&choice_end) = lasts.len().checked_sub(2).and_then(|i| lasts.get(i)) else {
            return;
        };
        // Where each object's copies are.
        let mut at: Vec<Vec<usize>> = vec![Vec::new(); k];
        for (t, &l) in local.iter().enumerate() {
            at[l].push(t);
        }
        for (ia, &a) in present.iter().enumerate() {
            for (ij, &j) in present.iter().enumerate() {
                // Rate of a given j still left: steps up to both lasts (at most choice_end).
                if j != a {
                    let available = last_at[ia].min(last_at[ij]) + 1;
                    let chosen = at[ia].iter().filter(|&&t| t <= last_at[ij]).count();
                    add_rate(
                        self.rate_left.get_mut(j, a),
                        sign,
                        available as u32,
                        chosen as u32,
                    );
                }
                // Rate of a given j packed: steps after j's first copy, a left, a choice.
                let end = last_at[ia].min(choice_end);
                if end > first[ij] {
                    let chosen = at[ia]
                        .iter()
                        .filter(|&&t| t > first[ij] && t <= choice_end)
                        .count();
                    add_rate(
                        self.rate_packed.get_mut(j, a),
                        sign,
                        (end - first[ij]) as u32,
                        chosen as u32,
                    );
                }
            }
        }
    }

    /// Overall share of items and the smoothed choice rate of each object.
    fn shares(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let bins = self.params.bins.max(1);
        let total: f64 = self.items.iter().map(|&c| c as f64).sum::<f64>().max(1.0);
        // An object no order in the tables has (left out with the only order that has it)
        // counts as one item, so that its transitions are rare, not impossible (ln 0).
        let q = self
            .items
            .iter()
            .map(|&c| c.max(1) as f64 / total)
            .collect();
        let (mut av, mut ch) = (0.0, 0.0);
        for e in &self.rate_pos {
            av += e[0] as f64;
            ch += e[1] as f64;
        }
        let rho = if av > 0.0 { ch / av } else { 0.5 };
        let g = self.params.rate_prior;
        let rate = (0..n)
            .map(|o| {
                let (mut a, mut c) = (0.0, 0.0);
                for e in &self.rate_pos[o * bins..(o + 1) * bins] {
                    a += e[0] as f64;
                    c += e[1] as f64;
                }
                (c + g * rho) / (a + g)
            })
            .collect();
        (q, rate)
    }

    #[inline]
    fn rate_log(&self, e: [u32; 2], rate: f64) -> f64 {
        let g = self.params.rate_prior;
        ((e[1] as f64 + g * rate) / (e[0] as f64 + g) / rate).ln()
    }

    /// How much more often o's first copy came before j's than after, smoothed like `pair_mean`,
    /// in (-1, 1): `tanh` of half the pair log-odds.
    pub fn lead(&self, o: usize, j: usize) -> f64 {
        (self.cache.pair.get(o, j) / 2.0).tanh()
    }

    /// Recomputes the log tables after the counts or the params changed.
    pub fn refresh(&mut self) {
        let (q, rate) = self.shares();
        self.refresh_with(q, rate);
    }

    /// [`ChoiceModel::refresh`] with the item shares and choice rates given (those of a larger
    /// model when this one is a part of it, [`ChoiceModel::part`]).
    fn refresh_with(&mut self, q: Vec<f64>, rate: Vec<f64>) {
        let n = self.n;
        let p = self.params;
        let bins = p.bins.max(1);
        let pair_log =
            |x: u32, y: u32| ((x as f64 + p.pair_prior) / (y as f64 + p.pair_prior)).ln();
        let mut pair = Table::new(n, n, pair_log(0, 0));
        for (o, j, c) in self.prec.cells() {
            let back = self.prec.get(j, o);
            pair.set(o, j, pair_log(c, back));
            pair.set(j, o, pair_log(back, c));
        }
        let next_log = |t: &Table<u32>| -> Table<f64> {
            let log = |c: u32, o: usize| (c as f64 + p.next_prior * q[o]).ln();
            let mut out = Table::with_absent(t.rows(), n, (0..n).map(|o| log(0, o)).collect());
            for (s, o, c) in t.cells() {
                out.set(s, o, log(c, o));
            }
            out
        };
        let next = next_log(&self.next);
        let next2 = next_log(&self.next2);
        let mut pos = vec![0.0; n * bins];
        let mut rate_pos = vec![0.0; n * bins];
        for o in 0..n {
            for b in 0..bins {
                pos[o * bins + b] = ((self.pos[o * bins + b] as f64 + p.pos_prior / bins as f64)
                    / (self.items[o] as f64 + p.pos_prior))
                    .ln();
                rate_pos[o * bins + b] = self.rate_log(self.rate_pos[o * bins + b], rate[o]);
            }
        }
        let rate_logs = |t: &Table<[u32; 2]>| -> Table<f64> {
            let absent = (0..n).map(|o| self.rate_log([0, 0], rate[o])).collect();
            let mut out = Table::with_absent(t.rows(), n, absent);
            for (r, o, e) in t.cells() {
                out.set(r, o, self.rate_log(e, rate[o]));
            }
            out
        };
        self.cache = Cache {
            rate_last_pos: rate_logs(&self.rate_last_pos),
            pair,
            next,
            next2,
            pos,
            rate: rate.iter().map(|r| r.ln()).collect(),
            rate_pos,
            rate_packed: rate_logs(&self.rate_packed),
            rate_left: rate_logs(&self.rate_left),
            rate_last: rate_logs(&self.rate_last),
            q,
        };
    }

    /// This model restricted to `objects` (ascending; object `i` of the part is `objects[i]`),
    /// its logs computed with this model's item shares and choice rates: the same values this
    /// model's logs have for those objects, for O(objects^2) work.
    fn part(&self, objects: &[usize], q: &[f64], rate: &[f64]) -> ChoiceModel {
        let k = objects.len();
        let bins = self.params.bins.max(1);
        let state = |s: usize| if s == 0 { 0 } else { objects[s - 1] + 1 };
        let mut m = ChoiceModel::zeros(k, &self.params);
        for (a, &ga) in objects.iter().enumerate() {
            m.items[a] = self.items[ga];
            m.pos[a * bins..(a + 1) * bins].copy_from_slice(&self.pos[ga * bins..(ga + 1) * bins]);
            m.rate_pos[a * bins..(a + 1) * bins]
                .copy_from_slice(&self.rate_pos[ga * bins..(ga + 1) * bins]);
            for (b, &gb) in objects.iter().enumerate() {
                m.prec.set(a, b, self.prec.get(ga, gb));
                m.rate_packed.set(a, b, self.rate_packed.get(ga, gb));
                m.rate_left.set(a, b, self.rate_left.get(ga, gb));
            }
        }
        for s in 0..=k {
            for (o, &go) in objects.iter().enumerate() {
                m.next.set(s, o, self.next.get(state(s), go));
                m.next2.set(s, o, self.next2.get(state(s), go));
                m.rate_last.set(s, o, self.rate_last.get(state(s), go));
                for h in 0..2 {
                    let e = self.rate_last_pos.get(h * (self.n + 1) + state(s), go);
                    m.rate_last_pos.set(h * (k + 1) + s, o, e);
                }
            }
        }
        m.key = objects.iter().map(|&g| self.key[g]).collect();
        m.attrs = objects.iter().map(|&g| self.attrs[g]).collect();
        m.points = objects.iter().map(|&g| self.points[g]).collect();
        m.own = objects.iter().map(|&g| self.own[g]).collect();
        m.scale = self.scale;
        m.refresh_with(
            objects.iter().map(|&g| q[g]).collect(),
            objects.iter().map(|&g| rate[g]).collect(),
        );
        m
    }

    /// Features of every alternative (into `out`), from the cached log tables.
    fn features(&self, v: &StepView, out: &mut Vec<[f64; D]>) {
        let n = self.n;
        let c = &self.cache;
        let bins = self.params.bins.max(1);
        let b = bin_of(v.x, bins);
        let k = v.alts.len();
        let np = v.packed.len().max(1) as f64;
        let at = self.step_attributes(v);
        for (i, &(o, left)) in v.alts.iter().enumerate() {
            let (mut s, mut rl) = (0.0, 0.0);
            let (mut pmin, mut rlmax) = (0.0f64, 0.0f64);
            for &(j, _) in v.alts {
                if j != o {
                    let (pair, rate_left) = (c.pair.get(o, j), c.rate_left.get(j, o));
                    s += pair;
                    rl += rate_left;
                    pmin = pmin.min(pair);
                    rlmax = rlmax.max(rate_left);
                }
            }
            let (mut done, mut rp) = (0.0, 0.0);
            for &j in v.packed {
                done += c.pair.get(j, o);
                rp += c.rate_packed.get(j, o);
            }
            let km = (k.max(2) - 1) as f64;
            let mut f = [0.0; D];
            f[fx::PAIR_MEAN] = s / km;
            f[fx::PAIR_SUM] = s;
            f[fx::PAIR_DONE] = done / np;
            f[fx::NEXT] = c.next.get(v.last, o);
            f[fx::NEXT2] = c.next2.get(v.last2, o);
            f[fx::POS] = c.pos[o * bins + b];
            f[fx::SAME] = (o + 1 == v.last) as u8 as f64;
            f[fx::COPIES] = (left as f64).ln();
            f[fx::RANK] = v.ranks[i];
            f[fx::FIRST] = (v.ranks[i] == 0.0) as u8 as f64;
            f[fx::RATE] = c.rate[o];
            f[fx::RATE_POS] = c.rate_pos[o * bins + b];
            f[fx::RATE_PACKED] = rp / np;
            f[fx::RATE_LEFT] = rl / km;
            f[fx::RATE_LAST] = c.rate_last.get(v.last, o);
            f[fx::RATE_LAST_POS] = c.rate_last_pos.get(half(v.x) * (n + 1) + v.last, o);
            f[fx::PAIR_MIN] = pmin;
            f[fx::RATE_LEFT_MAX] = rlmax;
            if let Some(l) = v.layout {
                f[LAYOUT_AT..].copy_from_slice(&l[i]);
            }
            if let Some(a) = &self.attrs[o] {
                let last = v
                    .last
                    .checked_sub(1)
                    .and_then(|l| self.points.get(l))
                    .copied()
                    .flatten();
                let crushes_left = v
                    .alts
                    .iter()
                    .filter(|&&(j, _)| j != o && self.attrs[j].is_some_and(|b| a.crushes(&b)))
                    .count();
                let own = self.own(o).unwrap_or_else(|| a.own());
                f[fx::A_VOLUME..fx::A_VOLUME + OWN].copy_from_slice(&own);
                f[fx::A_LARGEST_LEFT] = (a.volume >= at.max_volume) as u8 as f64;
                f[fx::A_HEAVIEST_ROBUST_LEFT] =
                    (!a.fragile() && a.mass >= at.max_robust_mass) as u8 as f64;
                f[fx::A_VOLUME_RANK] = at.volume_rank[i];
                f[fx::A_CRUSHES_LEFT] = crushes_left as f64 / km;
                f[fx::A_CRUSHES_PACKED] = (a.weight() > at.min_packed_limit) as u8 as f64;
                f[fx::A_LIKE_LAST] = match (last, self.points[o]) {
                    (Some(l), Some(p)) => (-distance2(&l, &p) / 2.0).exp(),
                    _ => 0.0,
                };
            }
            out.push(f);
        }
    }

    /// What the attribute features compare with at a step: the largest volume and the heaviest
    /// robust mass left, each alternative's volume rank, the smallest load limit packed.
    fn step_attributes(&self, v: &StepView) -> StepAttributes {
        let mut at = StepAttributes {
            max_volume: f64::INFINITY,
            max_robust_mass: f64::INFINITY,
            volume_rank: vec![0.0; v.alts.len()],
            min_packed_limit: f64::INFINITY,
        };
        let with: Vec<(usize, Attributes)> = v
            .alts
            .iter()
            .enumerate()
            .filter_map(|(i, &(o, _))| self.attrs[o].map(|a| (i, a)))
            .collect();
        if with.is_empty() {
            return at;
        }
        at.max_volume = with.iter().map(|e| e.1.volume).fold(f64::MIN, f64::max);
        at.max_robust_mass = with
            .iter()
            .filter(|e| !e.1.fragile())
            .map(|e| e.1.mass)
            .fold(
                f64::INFINITY,
                |m, x| if m.is_infinite() { x } else { m.max(x) },
            );
        let mut by: Vec<(usize, f64)> = with.iter().map(|e| (e.0, e.1.volume)).collect();
        by.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let k = by.len();
        for (r, &(i, _)) in by.iter().enumerate() {
            at.volume_rank[i] = if k > 1 {
                r as f64 / (k - 1) as f64
            } else {
                0.0
            };
        }
        at.min_packed_limit = v
            .packed
            .iter()
            .filter_map(|&j| {
                self.attrs
                    .get(j)
                    .copied()
                    .flatten()
                    .and_then(|a| a.load_limit)
            })
            .fold(f64::INFINITY, f64::min);
        at
    }

    /// The log tables the features read.
    pub(crate) fn cache(&self) -> &Cache {
        &self.cache
    }

    /// Object `o`'s similarity point, if it has attributes.
    pub(crate) fn point(&self, o: usize) -> Option<[f64; POINT]> {
        self.points.get(o).copied().flatten()
    }

    /// Sets each object's attributes (`None` where the catalog has no entry) and the scale
    /// of the similarity points, over the objects that have attributes.
    pub fn set_attributes(&mut self, attrs: Vec<Option<Attributes>>) {
        self.attrs = attrs;
        self.attrs.resize(self.n, None);
        // Over the trained objects (those with items), so that adding unseen ones later
        // ([`ChoiceModel::extended`]) moves no point.
        let trained = || {
            self.attrs
                .iter()
                .zip(&self.items)
                .filter(|e| *e.1 > 0)
                .filter_map(|e| e.0.as_ref())
        };
        self.scale = if trained().next().is_some() {
            Scale::of(trained())
        } else {
            Scale::of(self.attrs.iter().flatten())
        };
        self.derive_points();
    }

    /// Each object's similarity point and own attribute features, from its attributes.
    fn derive_points(&mut self) {
        let scale = self.scale;
        self.points = self
            .attrs
            .iter()
            .map(|a| a.map(|a| a.point(&scale)))
            .collect();
        self.own = self.attrs.iter().map(|a| a.map(|a| a.own())).collect();
    }

    /// Object `o`'s own attribute features ([`Attributes::own`]), if it has attributes.
    pub(crate) fn own(&self, o: usize) -> Option<[f64; OWN]> {
        let attrs = || self.attrs.get(o).copied().flatten();
        self.own
            .get(o)
            .copied()
            .flatten()
            .or_else(|| attrs().map(|a| a.own()))
    }

    /// The same model over `n + unseen.len()` objects: object `n + u` is `unseen[u]`, an object
    /// no training order contains, with those attributes. Its count features are borrowed from
    /// the known objects it resembles ([`Attributes::neighbours`]): every log table's row and
    /// column of it is the neighbours' rows and columns, averaged with their weights (its mean
    /// position likewise). The count tables get zero rows for it, so the result plans but is
    /// not for counting more orders into (or saving: the borrowed tables are not in the file).
    /// An unseen object with no neighbour (no known object has attributes) gets neutral tables.
    pub fn extended(&self, unseen: &[Attributes]) -> ChoiceModel {
        let n = self.n;
        let m = n + unseen.len();
        let bins = self.params.bins.max(1);
        // Neighbours among the trained objects only.
        let known: Vec<Option<[f64; POINT]>> = self
            .points
            .iter()
            .zip(&self.items)
            .map(|(p, &c)| p.filter(|_| c > 0))
            .collect();
        // Each object of the extended model as a mixture of known objects.
        let mix: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|o| vec![(o, 1.0)])
            .chain(unseen.iter().map(|a| a.neighbours(&known, &self.scale)))
            .collect();
        let smix = |s: usize| -> Vec<(usize, f64)> {
            if s == 0 {
                vec![(0, 1.0)]
            } else {
                mix[s - 1].iter().map(|&(o, w)| (o + 1, w)).collect()
            }
        };
        // t: old table of `blocks` blocks of rows (objects, or states when `states`).
        let ext = |t: &Table<f64>, blocks: usize, states: bool| -> Table<f64> {
            let (rows_old, rows_new) = if states { (n + 1, m + 1) } else { (n, m) };
            let mut out = Table::new(blocks * rows_new, m, 0.0);
            for b in 0..blocks {
                for r in 0..rows_new {
                    let rm = if states { smix(r) } else { mix[r].clone() };
                    for (c, cm) in mix.iter().enumerate() {
                        let mut v = 0.0;
                        for &(ro, wr) in &rm {
                            for &(co, wc) in cm {
                                v += wr * wc * t.get(b * rows_old + ro, co);
                            }
                        }
                        out.set(b * rows_new + r, c, v);
                    }
                }
            }
            out
        };
        let per_object = |t: &[f64], width: usize| -> Vec<f64> {
            let mut out = vec![0.0; m * width];
            for (o, mx) in mix.iter().enumerate() {
                for &(k, w) in mx {
                    for b in 0..width {
                        out[o * width + b] += w * t[k * width + b];
                    }
                }
            }
            out
        };
        let c = &self.cache;
        let mut e = ChoiceModel::zeros(m, &self.params);
        e.weights = self.weights;
        e.layout_weights = self.layout_weights;
        e.key = per_object(&self.key, 1);
        let mut attrs = self.attrs.clone();
        attrs.extend(unseen.iter().map(|&a| Some(a)));
        e.attrs = attrs;
        e.scale = self.scale;
        e.derive_points();
        // Copy the known counts (restrided) so that the known part of the file stays the same.
        for o in 0..n {
            e.items[o] = self.items[o];
            e.pos[o * bins..(o + 1) * bins].copy_from_slice(&self.pos[o * bins..(o + 1) * bins]);
            e.rate_pos[o * bins..(o + 1) * bins]
                .copy_from_slice(&self.rate_pos[o * bins..(o + 1) * bins]);
        }
        for (o, j, c) in self.prec.cells() {
            e.prec.set(o, j, c);
        }
        for (t, out) in [
            (&self.rate_packed, &mut e.rate_packed),
            (&self.rate_left, &mut e.rate_left),
            (&self.rate_last, &mut e.rate_last),
        ] {
            for (r, o, c) in t.cells() {
                out.set(r, o, c);
            }
        }
        for (t, out) in [(&self.next, &mut e.next), (&self.next2, &mut e.next2)] {
            for (s, o, c) in t.cells() {
                out.set(s, o, c);
            }
        }
        for (r, o, c) in self.rate_last_pos.cells() {
            let (h, s) = (r / (n + 1), r % (n + 1));
            e.rate_last_pos.set(h * (m + 1) + s, o, c);
        }
        e.cache = Cache {
            pair: ext(&c.pair, 1, false),
            next: ext(&c.next, 1, true),
            next2: ext(&c.next2, 1, true),
            pos: per_object(&c.pos, bins),
            q: per_object(&c.q, 1),
            rate: per_object(&c.rate, 1),
            rate_pos: per_object(&c.rate_pos, bins),
            rate_packed: ext(&c.rate_packed, 1, false),
            rate_left: ext(&c.rate_left, 1, false),
            rate_last: ext(&c.rate_last, 1, true),
            rate_last_pos: ext(&c.rate_last_pos, 2, true),
        };
        // An object's pair log-odds with itself is 0, also for a borrowed one.
        for o in n..m {
            e.cache.pair.set(o, o, 0.0);
        }
        e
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

    /// The weights of an order with (`true`) or without a known layout.
    pub fn weights_for(&self, laid_out: bool) -> &[f64; D] {
        match (laid_out, &self.layout_weights) {
            (true, Some(w)) => w,
            _ => &self.weights,
        }
    }
}

fn softmax(u: &mut [f64]) {
    let max = u.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut z = 0.0;
    for p in u.iter_mut() {
        *p = (*p - max).exp();
        z += *p;
    }
    for p in u.iter_mut() {
        *p /= z;
    }
}

/// Penalised negative log-likelihood, gradient and Hessian of the conditional logit.
fn nll(
    feats: &[[f64; D]],
    steps: &[(usize, usize)],
    w: &[f64; D],
    l2: f64,
    grad: Option<(&mut [f64; D], &mut [[f64; D]; D])>,
) -> f64 {
    let mut f = 0.5 * l2 * w.iter().map(|x| x * x).sum::<f64>();
    let mut gh = grad;
    if let Some((g, h)) = gh.as_mut() {
        for i in 0..D {
            g[i] = l2 * w[i];
            h[i] = [0.0; D];
            h[i][i] = l2;
        }
    }
    let mut p = Vec::new();
    for s in steps.windows(2) {
        let (a, chosen) = s[0];
        let block = &feats[a..s[1].0];
        p.clear();
        p.extend(
            block
                .iter()
                .map(|x| x.iter().zip(w).map(|(a, b)| a * b).sum::<f64>()),
        );
        softmax(&mut p);
        f -= p[chosen].max(1e-300).ln();
        if let Some((g, h)) = gh.as_mut() {
            let mut mean = [0.0; D];
            for (x, &pk) in block.iter().zip(&p) {
                for i in 0..D {
                    mean[i] += pk * x[i];
                }
            }
            for i in 0..D {
                g[i] += mean[i] - block[chosen][i];
            }
            for (x, &pk) in block.iter().zip(&p) {
                for i in 0..D {
                    let di = pk * (x[i] - mean[i]);
                    for j in i..D {
                        h[i][j] += di * (x[j] - mean[j]);
                    }
                }
            }
        }
    }
    if let Some((_, h)) = gh.as_mut() {
        for i in 0..D {
            for j in 0..i {
                h[i][j] = h[j][i];
            }
        }
    }
    f
}

/// Solves `h x = g` (symmetric positive definite) by Cholesky.
fn solve(h: &[[f64; D]; D], g: &[f64; D]) -> [f64; D] {
    let mut l = [[0.0; D]; D];
    for i in 0..D {
        for j in 0..=i {
            let mut s = h[i][j];
            for (a, b) in l[i][..j].iter().zip(&l[j][..j]) {
                s -= a * b;
            }
            if i == j {
                l[i][i] = s.max(1e-12).sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; D];
    for i in 0..D {
        let mut s = g[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0; D];
    for i in (0..D).rev() {
        let mut s = y[i];
        for k in i + 1..D {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// Newton's method with backtracking on the convex penalised likelihood.
fn newton(feats: &[[f64; D]], steps: &[(usize, usize)], l2: f64, max_iter: usize) -> [f64; D] {
    let mut w = [0.0; D];
    let mut g = [0.0; D];
    let mut h = [[0.0; D]; D];
    let mut f = nll(feats, steps, &w, l2, Some((&mut g, &mut h)));
    for _ in 0..max_iter {
        let d = solve(&h, &g);
        let decrement: f64 = d.iter().zip(&g).map(|(a, b)| a * b).sum();
        if decrement < 1e-9 * (1.0 + f.abs()) {
            break;
        }
        let mut t = 1.0;
        loop {
            let mut wn = w;
            for i in 0..D {
                wn[i] -= t * d[i];
            }
            let fnew = nll(feats, steps, &wn, l2, None);
            if fnew <= f - 1e-4 * t * decrement || t < 1e-6 {
                w = wn;
                break;
            }
            t *= 0.5;
        }
        f = nll(feats, steps, &w, l2, Some((&mut g, &mut h)));
    }
    w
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

    /// The choice-rate tables given j packed / left, counted step by step (the definition).
    fn rates_by_steps(seq: &[usize], n: usize) -> (Vec<[u32; 2]>, Vec<[u32; 2]>) {
        let (mut packed_t, mut left_t) = (vec![[0; 2]; n * n], vec![[0; 2]; n * n]);
        let mut left = vec![0u32; n];
        seq.iter().for_each(|&o| left[o] += 1);
        let mut packed: Vec<usize> = Vec::new();
        for &o in seq {
            let alive: Vec<usize> = (0..n).filter(|&a| left[a] > 0).collect();
            if alive.len() >= 2 {
                for &a in &alive {
                    let chosen = (a == o) as u32;
                    for &j in &packed {
                        add_rate(&mut packed_t[j * n + a], 1, 1, chosen);
                    }
                    for &j in alive.iter().filter(|&&j| j != a) {
                        add_rate(&mut left_t[j * n + a], 1, 1, chosen);
                    }
                }
            }
            left[o] -= 1;
            if !packed.contains(&o) {
                packed.push(o);
            }
        }
        (packed_t, left_t)
    }

    #[test]
    fn rates_counted_from_first_and_last_positions_are_those_of_every_step() {
        let orders = [
            vec![2, 0, 0, 1, 3, 1, 4],
            vec![4, 4, 4],
            vec![1, 3, 3, 0, 2, 2, 4, 0],
            vec![0],
        ];
        for seq in orders {
            let mut m = ChoiceModel::zeros(5, &ChoiceParams::default());
            m.count(&seq, 1);
            let (packed, left) = rates_by_steps(&seq, 5);
            for j in 0..5 {
                for a in 0..5 {
                    assert_eq!(
                        m.rate_packed.get(j, a),
                        packed[j * 5 + a],
                        "{seq:?} {j} {a}"
                    );
                    assert_eq!(m.rate_left.get(j, a), left[j * 5 + a], "{seq:?} {j} {a}");
                }
            }
            m.count(&seq, -1);
            assert!(m.rate_packed.cells().iter().all(|e| e.2 == [0, 0]));
        }
    }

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
