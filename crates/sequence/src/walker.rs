//! The choice model's distribution, step after step along one order, in O(objects left) per
//! step: what the plans drawn from the choice model ([`crate::choice_plans`]) walk.
//!
//! [`ChoiceModel::distribution`] recomputes every feature from the tables at each step, which
//! costs O(left^2) (the pair features sum over what is left). A [`Walker`] is built once per
//! plan for the order's objects: it gathers their rows of the log tables into small local
//! tables (already multiplied by the weights and summed where features only depend on the last
//! objects or the progress bin), and then keeps the sums over what is left and what is packed up
//! to date as objects are taken (a sum loses one term when an object's last copy goes; the
//! minimum and maximum of `pair_min` and `rate_left_max` are recomputed only when the object
//! that held them goes, from each object's list of the others sorted by value). Each step is
//! then one pass over what is left. It gives the same
//! distribution as [`ChoiceModel::distribution`] (up to rounding; a test checks 1e-9), in the
//! same order (by object index).

use crate::attributes::{distance2, Attributes, POINT};
use crate::choice::{bin_of, ChoiceModel};
use crate::features::{self as w, D, LAYOUT_AT};
use crate::layout::{Layout, L};

/// What a walk keeps per local object (one place, so one step reads one line per object).
#[derive(Clone, Copy, Default)]
struct Slot {
    /// Copies left.
    left: u32,
    /// Objects left before it by mean position (then index); by volume (attributes only).
    before: u32,
    before_volume: u32,
    /// Where in its sorted lists ([`Walker::lows`], [`Walker::highs`]) the first object still
    /// left is: it holds the minimum / maximum.
    low_at: u32,
    high_at: u32,
    /// The others left that hold the minimum / maximum (`NONE` if no one).
    low_j: u32,
    high_j: u32,
    packed: bool,
    /// Sum over the other objects left of the pair log-odds (`pair_sum`) ...
    pair_left: f64,
    /// ... and of the weighted terms divided by (left - 1): pair_mean, rate_left,
    /// a_crushes_left.
    per_left: f64,
    /// Sum over the objects packed of the weighted terms divided by their number:
    /// pair_done, rate_packed.
    per_packed: f64,
    /// min(0, min pair log-odds over the others left), max(0, max rate given j left).
    pair_min: f64,
    rate_left_max: f64,
}

#[inline]
fn when(c: bool, w: f64) -> f64 {
    if c {
        w
    } else {
        0.0
    }
}

/// No local object (in [`Slot::low_j`], [`Slot::high_j`]).
const NONE: u32 = u32::MAX;

/// In one of an object's sorted lists of the others (`(j, value)`, the extreme first), the
/// first from `at` on still left: where it is, who, its value (0 when none is left).
fn first_left(list: &[(u32, f64)], mut at: usize, s: &[Slot]) -> (u32, u32, f64) {
    while at < list.len() && s[list[at].0 as usize].left == 0 {
        at += 1;
    }
    let (j, v) = list.get(at).copied().unwrap_or((NONE, 0.0));
    (at as u32, j, v)
}

/// Where a walk stands.
#[derive(Clone, Default)]
struct State {
    /// Local state of the last / second-to-last object (0 = start, else local index + 1).
    last: usize,
    last2: usize,
    /// Objects placed in the whole order so far.
    placed: usize,
    /// Local objects with copies left, ascending.
    alive: Vec<usize>,
    /// Per local object.
    s: Vec<Slot>,
    n_packed: usize,
    /// Objects left that have attributes.
    with_attrs: usize,
    /// The largest volume and robust mass of what is left ([`Walker::attribute_maxes`]).
    max_volume: f64,
    max_robust: f64,
    min_packed_limit: f64,
}

/// One plan's walker: see the module doc.
pub(crate) struct Walker<'a> {
    /// The model's weights for this order (with or without its layout).
    weights: &'a [f64; D],
    /// Local object -> model object index (ascending).
    global: Vec<usize>,
    k: usize,
    total: usize,
    bins: usize,
    /// `[half][last state][o]`: the terms that never change (rate, the object's own
    /// attributes) plus next, same, rate_last, rate_last_pos, a_like_last, weighted (the first
    /// sum of the utility, done once here).
    by_last: Vec<f64>,
    /// `[last2 state][o]`: next2, weighted.
    by_last2: Vec<f64>,
    /// `[bin][o]`: pos, rate_pos, weighted.
    by_bin: Vec<f64>,
    /// Local `k x k` tables: `[j][o]`: what o's sums over what is left hold of j (one line per
    /// j, read when j goes).
    with_left: Vec<WithLeft>,
    /// `[j][o]`: w.pair_done pair[j][o] + w.rate_packed rate_packed[j][o].
    per_packed: Vec<f64>,
    /// w.copies ln(copies), for each number of copies up to the most in the order.
    ln: Vec<f64>,
    /// Per o (from `list_at[o]` to `list_at[o + 1]`): the others j with a negative pair
    /// log-odds, most negative first (`lows`), and with a positive rate given j left, largest
    /// first (`highs`), each with its value.
    lows: Vec<(u32, f64)>,
    lows_at: Vec<usize>,
    highs: Vec<(u32, f64)>,
    highs_at: Vec<usize>,
    /// Per local object, what the comparisons read of its attributes.
    lattr: Vec<LocalAttr>,
    start: State,
    now: State,
    utility: Vec<f64>,
    /// Where the order's objects lie, when known.
    layout: Option<WalkLayout>,
    /// The distribution at `start`, once computed (every draw begins with it).
    start_dist: Vec<(usize, f64)>,
    start_known: bool,
    at_start: bool,
}

/// An order's layout as a walk reads it (local indices), and the layout features of the step
/// at hand (recomputed each step: the hand and the next copies move).
struct WalkLayout {
    layout: Layout,
    features: Vec<[f64; L]>,
}

impl WalkLayout {
    fn new(layout: Layout) -> WalkLayout {
        WalkLayout {
            layout,
            features: Vec::new(),
        }
    }

    /// The features of the objects left in `st`.
    fn step(&mut self, st: &State) {
        let alts = st.alive.iter().map(|&o| (o, st.s[o].left));
        let left_of = |o: usize| st.s[o].left;
        self.layout
            .features(alts, st.last, left_of, &mut self.features);
    }
}

/// `a_like_last` of each local object after each other (symmetric: the distance is), from their
/// points in the similarity space.
fn alike(points: &[Option<[f64; POINT]>]) -> Vec<f64> {
    let k = points.len();
    let mut like = vec![0.0; k * k];
    for l in 0..k {
        for o in l + 1..k {
            if let (Some(p), Some(q)) = (points[l], points[o]) {
                let v = (-distance2(&p, &q) / 2.0).exp();
                like[l * k + o] = v;
                like[o * k + l] = v;
            }
        }
        if let Some(p) = points[l] {
            like[l * k + l] = (-distance2(&p, &p) / 2.0).exp();
        }
    }
    like
}

/// For each object o, the others j whose `table[o * k + j]` is `kept`, sorted by `order` of
/// the value (then j), and where each object's list starts and ends.
fn sorted_others(
    table: &[f64],
    k: usize,
    kept: impl Fn(f64) -> bool,
    order: impl Fn(f64, f64) -> std::cmp::Ordering,
) -> (Vec<(u32, f64)>, Vec<usize>) {
    let (mut lists, mut at) = (Vec::new(), vec![0]);
    let mut list: Vec<(f64, usize)> = Vec::with_capacity(k);
    for o in 0..k {
        list.clear();
        list.extend(
            (0..k)
                .filter(|&j| j != o && kept(table[o * k + j]))
                .map(|j| (table[o * k + j], j)),
        );
        list.sort_unstable_by(|a, b| order(a.0, b.0).then(a.1.cmp(&b.1)));
        lists.extend(list.iter().map(|e| (e.1 as u32, e.0)));
        at.push(lists.len());
    }
    (lists, at)
}

/// The terms of object o's sums over what is left that another object j adds (see
/// [`Walker::with_left`]).
#[derive(Clone, Copy, Default)]
struct WithLeft {
    /// pair log-odds of o before j.
    pair: f64,
    /// w.pair_mean pair + w.rate_left (rate of o given j left) + w.a_crushes_left [o crushes j]
    /// (a term of the sum over what is left, before dividing by its size).
    per_left: f64,
    /// 1 if j ranks before o by mean position (then index) / by volume.
    ahead: u32,
    ahead_volume: u32,
}

/// An object's attributes as the walker's comparisons read them.
#[derive(Clone, Copy)]
struct LocalAttr {
    has: bool,
    volume: f64,
    /// Its mass if robust, -infinity if fragile.
    robust_mass: f64,
    weight: f64,
    /// Its load limit, infinite if robust.
    load_limit: f64,
}

impl LocalAttr {
    fn of(a: &Option<Attributes>) -> LocalAttr {
        match a {
            Some(a) => LocalAttr {
                has: true,
                volume: a.volume,
                robust_mass: if a.fragile() {
                    f64::NEG_INFINITY
                } else {
                    a.mass
                },
                weight: a.weight(),
                load_limit: a.load_limit.unwrap_or(f64::INFINITY),
            },
            None => LocalAttr {
                has: false,
                volume: 0.0,
                robust_mass: f64::NEG_INFINITY,
                weight: 0.0,
                load_limit: f64::INFINITY,
            },
        }
    }
}

impl ChoiceModel {
    /// The weighted terms that depend on the last object (state s, 0 = start; per half of the
    /// order) and on the one before it, for each local object: `by_last[(h * (k + 1) + s) * k +
    /// o]` (with the object's own fixed terms) and `by_last2[s * k + o]`.
    fn by_last(
        &self,
        global: &[usize],
        wt: &[f64; D],
        fixed: &[f64],
        like: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let (n, k, c) = (self.n, global.len(), self.cache());
        let gstate = |s: usize| if s == 0 { 0 } else { global[s - 1] + 1 };
        let mut by_last = vec![0.0; 2 * (k + 1) * k];
        let mut by_last2 = vec![0.0; (k + 1) * k];
        for s in 0..=k {
            let gs = gstate(s);
            for o in 0..k {
                let go = global[o];
                let like = s.checked_sub(1).map_or(0.0, |l| like[l * k + o]);
                let base = wt[w::NEXT] * c.next.get(gs, go)
                    + wt[w::SAME] * ((s == o + 1) as u8 as f64)
                    + wt[w::RATE_LAST] * c.rate_last.get(gs, go)
                    + wt[w::A_LIKE_LAST] * like;
                for h in 0..2 {
                    by_last[(h * (k + 1) + s) * k + o] = fixed[o]
                        + (base + wt[w::RATE_LAST_POS] * c.rate_last_pos.get(h * (n + 1) + gs, go));
                }
                by_last2[s * k + o] = wt[w::NEXT2] * c.next2.get(gs, go);
            }
        }
        (by_last, by_last2)
    }

    /// A walker for the rest of an order after `history` (states), with `counts` left.
    pub(crate) fn walker(
        &self,
        history: &[usize],
        counts: &[u32],
        layout: Option<&Layout>,
    ) -> Walker<'_> {
        let global = self.order_objects(history, counts);
        let k = global.len();
        let wt = self.weights_for(layout.is_some());
        let attrs: Vec<_> = global.iter().map(|&g| self.attrs[g]).collect();
        let points: Vec<_> = global.iter().map(|&g| self.point(g)).collect();
        let fixed = self.fixed_terms(&global, wt);
        let (by_last, by_last2) = self.by_last(&global, wt, &fixed, &alike(&points));
        let (pair, rate_left, per_packed) = self.pair_tables(&global, wt);
        let key: Vec<f64> = global.iter().map(|&g| self.key[g]).collect();
        let lattr: Vec<LocalAttr> = attrs.iter().map(LocalAttr::of).collect();
        let with_left = WithLeft::table(wt, &pair, &rate_left, &key, &lattr);
        let (lows, lows_at) = sorted_others(&pair, k, |v| v < 0.0, |a, b| a.total_cmp(&b));
        let (highs, highs_at) = sorted_others(&rate_left, k, |v| v > 0.0, |a, b| b.total_cmp(&a));
        let max_copies = counts.iter().copied().max().unwrap_or(0) as usize;
        let ln = (0..=max_copies)
            .map(|c| wt[w::COPIES] * (c.max(1) as f64).ln())
            .collect();
        let layout = layout.map(|l| WalkLayout::new(l.restricted(&global)));
        let mut wk = Walker {
            weights: wt,
            total: history.len() + counts.iter().map(|&c| c as usize).sum::<usize>(),
            bins: self.params.bins.max(1),
            by_bin: self.by_bin(&global, wt),
            global,
            k,
            by_last,
            by_last2,
            with_left,
            per_packed,
            ln,
            lows,
            lows_at,
            highs,
            highs_at,
            lattr,
            start: State::default(),
            now: State::default(),
            utility: Vec::with_capacity(k),
            layout,
            start_dist: Vec::new(),
            start_known: false,
            at_start: true,
        };
        let st = wk.state_after(history, counts);
        wk.start = st.clone();
        wk.now = st;
        wk
    }

    /// The objects of an order (left in `counts` or in `history`), ascending: the walker's
    /// local objects.
    fn order_objects(&self, history: &[usize], counts: &[u32]) -> Vec<usize> {
        let n = self.n;
        let mut present = vec![false; n];
        for (o, &c) in counts.iter().enumerate().take(n) {
            present[o] |= c > 0;
        }
        for &h in history {
            if h != 0 && h - 1 < n {
                present[h - 1] = true;
            }
        }
        (0..n).filter(|&o| present[o]).collect()
    }

    /// The weighted terms that never change along an order, per local object: its rate and its
    /// own attributes.
    fn fixed_terms(&self, global: &[usize], wt: &[f64; D]) -> Vec<f64> {
        let c = self.cache();
        global
            .iter()
            .map(|&g| {
                let mut f = wt[w::RATE] * c.rate[g];
                if let Some(own) = self.own(g) {
                    for (i, v) in own.iter().enumerate() {
                        f += wt[w::A_VOLUME + i] * v;
                    }
                }
                f
            })
            .collect()
    }

    /// The weighted terms of the progress bin, `[bin][o]`: pos and rate_pos.
    fn by_bin(&self, global: &[usize], wt: &[f64; D]) -> Vec<f64> {
        let (k, bins, c) = (global.len(), self.params.bins.max(1), self.cache());
        let mut by_bin = vec![0.0; bins * k];
        for b in 0..bins {
            for o in 0..k {
                let go = global[o];
                by_bin[b * k + o] =
                    wt[w::POS] * c.pos[go * bins + b] + wt[w::RATE_POS] * c.rate_pos[go * bins + b];
            }
        }
        by_bin
    }

    /// The order's `k x k` pair tables: pair log-odds `[a][b]`, rate given another left
    /// `[b][a]` (a's rate while b is left), and the weighted terms a packed object adds to what
    /// is left (`[a][b]`: w.pair_done pair + w.rate_packed rate_packed).
    fn pair_tables(&self, global: &[usize], wt: &[f64; D]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (k, c) = (global.len(), self.cache());
        let mut pair = vec![0.0; k * k];
        let mut rate_left = vec![0.0; k * k];
        let mut per_packed = vec![0.0; k * k];
        for a in 0..k {
            for b in 0..k {
                let (ga, gb) = (global[a], global[b]);
                pair[a * k + b] = c.pair.get(ga, gb);
                rate_left[b * k + a] = c.rate_left.get(ga, gb);
                per_packed[a * k + b] = wt[w::PAIR_DONE] * c.pair.get(ga, gb)
                    + wt[w::RATE_PACKED] * c.rate_packed.get(ga, gb);
            }
        }
        (pair, rate_left, per_packed)
    }
}

impl WithLeft {
    /// `[j][o]`: what o's sums over what is left hold of j, from the pair tables
    /// ([`ChoiceModel::pair_tables`]) and each object's key and attributes.
    fn table(
        wt: &[f64; D],
        pair: &[f64],
        rate_left: &[f64],
        key: &[f64],
        lattr: &[LocalAttr],
    ) -> Vec<WithLeft> {
        let k = key.len();
        let mut with_left = Vec::with_capacity(k * k);
        for j in 0..k {
            for o in 0..k {
                // Attributes::crushes: o's weight over j's load limit (infinite if robust).
                let (x, y) = (&lattr[o], &lattr[j]);
                let crush = (x.has && y.has && x.weight > y.load_limit) as u8 as f64;
                with_left.push(WithLeft {
                    pair: pair[o * k + j],
                    per_left: wt[w::PAIR_MEAN] * pair[o * k + j]
                        + wt[w::RATE_LEFT] * rate_left[o * k + j]
                        + wt[w::A_CRUSHES_LEFT] * crush,
                    ahead: key[j].total_cmp(&key[o]).then(j.cmp(&o)).is_lt() as u32,
                    // j is ahead of o when larger (then by index).
                    ahead_volume: (x.has
                        && y.has
                        && x.volume.total_cmp(&y.volume).then(j.cmp(&o)).is_lt())
                        as u32,
                });
            }
        }
        with_left
    }
}

impl Walker<'_> {
    /// Where an order stands after `history` (model states) with `counts` left: the packed
    /// marked, the sums over what is left summed, the extremes found.
    fn state_after(&self, history: &[usize], counts: &[u32]) -> State {
        let k = self.k;
        let state_local = |s: usize| {
            s.checked_sub(1)
                .and_then(|g| self.global.binary_search(&g).ok())
                .map_or(0, |l| l + 1)
        };
        let left: Vec<u32> = self
            .global
            .iter()
            .map(|&g| counts.get(g).copied().unwrap_or(0))
            .collect();
        let mut st = State {
            last: history.last().map_or(0, |&s| state_local(s)),
            last2: if history.len() >= 2 {
                state_local(history[history.len() - 2])
            } else {
                0
            },
            placed: history.len(),
            alive: (0..k).filter(|&o| left[o] > 0).collect(),
            s: left
                .iter()
                .map(|&left| Slot {
                    left,
                    ..Slot::default()
                })
                .collect(),
            n_packed: 0,
            with_attrs: 0,
            min_packed_limit: f64::INFINITY,
            max_volume: f64::MIN,
            max_robust: f64::NEG_INFINITY,
        };
        for &h in history {
            let l = state_local(h);
            if l > 0 {
                self.pack(&mut st, l - 1);
            }
        }
        self.sum_over_left(&mut st);
        for &o in &st.alive.clone() {
            self.refresh_extremes(&mut st, o);
        }
        (st.max_volume, st.max_robust) = self.attribute_maxes(&st.alive);
        st
    }

    /// Each object's sums over the others left, from nothing.
    fn sum_over_left(&self, st: &mut State) {
        let k = self.k;
        for i in 0..st.alive.len() {
            let o = st.alive[i];
            for &j in &st.alive {
                if j != o {
                    let t = &self.with_left[j * k + o];
                    let s = &mut st.s[o];
                    s.pair_left += t.pair;
                    s.per_left += t.per_left;
                    s.before += t.ahead;
                    s.before_volume += t.ahead_volume;
                }
            }
            st.with_attrs += self.lattr[o].has as usize;
        }
    }
}

impl Walker<'_> {
    /// Makes where the walk stands now its start (what [`Walker::reset`] returns to).
    pub(crate) fn commit(&mut self) {
        self.start.clone_from(&self.now);
        self.start_known = false;
        self.at_start = true;
    }

    /// Back to where the order stood when the walker was built (or last committed).
    pub(crate) fn reset(&mut self) {
        self.now.clone_from(&self.start);
        self.at_start = true;
    }

    /// The minimum pair log-odds and maximum rate over the others left, from o's sorted
    /// lists.
    fn refresh_extremes(&self, st: &mut State, o: usize) {
        self.refresh_low(st, o);
        self.refresh_high(st, o);
    }

    /// o's minimum pair log-odds over the others left (what `pair_min` reads).
    fn refresh_low(&self, st: &mut State, o: usize) {
        let lows = &self.lows[self.lows_at[o]..self.lows_at[o + 1]];
        let (at, j, v) = first_left(lows, st.s[o].low_at as usize, &st.s);
        let s = &mut st.s[o];
        (s.low_at, s.low_j, s.pair_min) = (at, j, v);
    }

    /// o's maximum rate given another object left (what `rate_left_max` reads).
    fn refresh_high(&self, st: &mut State, o: usize) {
        let highs = &self.highs[self.highs_at[o]..self.highs_at[o + 1]];
        let (at, j, v) = first_left(highs, st.s[o].high_at as usize, &st.s);
        let s = &mut st.s[o];
        (s.high_at, s.high_j, s.rate_left_max) = (at, j, v);
    }

    /// The largest volume and robust mass (-infinity if none) of `alive` that have attributes.
    fn attribute_maxes(&self, alive: &[usize]) -> (f64, f64) {
        let (mut max_volume, mut max_robust) = (f64::MIN, f64::NEG_INFINITY);
        for &o in alive {
            let a = &self.lattr[o];
            if a.has {
                max_volume = max_volume.max(a.volume);
                max_robust = max_robust.max(a.robust_mass);
            }
        }
        (max_volume, max_robust)
    }

    /// Marks local object `o` packed (its first copy).
    fn pack(&self, st: &mut State, o: usize) {
        if st.s[o].packed {
            return;
        }
        st.s[o].packed = true;
        st.n_packed += 1;
        // Only what is left reads per_packed again.
        let row = &self.per_packed[o * self.k..][..self.k];
        for &x in &st.alive {
            st.s[x].per_packed += row[x];
        }
        st.min_packed_limit = st.min_packed_limit.min(self.lattr[o].load_limit);
    }

    /// Copies left in the whole rest of the order.
    pub(crate) fn left(&self) -> usize {
        self.now.s.iter().map(|c| c.left as usize).sum()
    }

    /// The distribution over the distinct objects left (model indices, ascending): the same as
    /// [`ChoiceModel::distribution`] at this point of the order.
    pub(crate) fn distribution(&mut self, out: &mut Vec<(usize, f64)>) {
        out.clear();
        if self.at_start && self.start_known {
            out.extend_from_slice(&self.start_dist);
            return;
        }
        if let Some(l) = &mut self.layout {
            l.step(&self.now);
        }
        let st = &self.now;
        let k = self.k;
        let wt = self.weights;
        let kl = st.alive.len();
        if kl == 0 {
            return;
        }
        let km = (kl.max(2) - 1) as f64;
        let np = st.n_packed.max(1) as f64;
        let x = if self.total > 0 {
            st.placed as f64 / self.total as f64
        } else {
            0.0
        };
        let b = bin_of(x, self.bins);
        let h = (x >= 0.5) as usize;
        let (max_volume, mut max_robust) = (st.max_volume, st.max_robust);
        if max_robust == f64::NEG_INFINITY {
            max_robust = f64::INFINITY;
        }
        let last_row = &self.by_last[(h * (k + 1) + st.last) * k..][..k];
        let last2_row = &self.by_last2[st.last2 * k..][..k];
        let bin_row = &self.by_bin[b * k..][..k];
        let inv_km = 1.0 / km;
        let inv_np = 1.0 / np;
        let rank_den = if kl > 1 { (kl - 1) as f64 } else { 1.0 };
        let vol_den = if st.with_attrs > 1 {
            (st.with_attrs - 1) as f64
        } else {
            1.0
        };
        let (w_rank, w_first, w_vrank) = (
            wt[w::RANK] / rank_den,
            wt[w::FIRST],
            wt[w::A_VOLUME_RANK] / vol_den,
        );
        self.utility.clear();
        let wl = &wt[LAYOUT_AT..];
        let mut max = f64::NEG_INFINITY;
        for (i, &o) in st.alive.iter().enumerate() {
            let before = st.s[o].before;
            let mut u = last_row[o]
                + last2_row[o]
                + bin_row[o]
                + wt[w::PAIR_SUM] * st.s[o].pair_left
                + inv_km * st.s[o].per_left
                + inv_np * st.s[o].per_packed
                + self.ln[st.s[o].left as usize]
                + w_rank * before as f64
                + if before == 0 { w_first } else { 0.0 }
                + wt[w::PAIR_MIN] * st.s[o].pair_min
                + wt[w::RATE_LEFT_MAX] * st.s[o].rate_left_max;
            let a = &self.lattr[o];
            if a.has {
                // `w [c]` as `if c { w } else { 0 }`: the same sum (0 and -0 add alike).
                u += when(a.volume >= max_volume, wt[w::A_LARGEST_LEFT])
                    + when(a.robust_mass >= max_robust, wt[w::A_HEAVIEST_ROBUST_LEFT])
                    + w_vrank * st.s[o].before_volume as f64
                    + when(a.weight > st.min_packed_limit, wt[w::A_CRUSHES_PACKED]);
            }
            if let Some(f) = self.layout.as_ref().map(|l| &l.features[i]) {
                u += f.iter().zip(wl).map(|(f, w)| f * w).sum::<f64>();
            }
            max = max.max(u);
            self.utility.push(u);
        }
        let mut z = 0.0;
        for u in &mut self.utility {
            // exp(0) = 1 (the most likely object) without the call.
            let d = *u - max;
            *u = if d == 0.0 { 1.0 } else { d.exp() };
            z += *u;
        }
        out.extend(
            st.alive
                .iter()
                .zip(&self.utility)
                .map(|(&o, &p)| (self.global[o], p / z)),
        );
        if self.at_start {
            self.start_dist.clear();
            self.start_dist.extend_from_slice(out);
            self.start_known = true;
        }
    }

    /// Takes one copy of model object `g` (which must be left).
    pub(crate) fn advance(&mut self, g: usize) {
        let Ok(o) = self.global.binary_search(&g) else {
            return;
        };
        self.at_start = false;
        let mut st = std::mem::take(&mut self.now);
        if st.s[o].left == 0 {
            self.now = st;
            return;
        }
        st.s[o].left -= 1;
        if st.s[o].left == 0 {
            self.remove(&mut st, o);
        }
        self.pack(&mut st, o);
        st.last2 = st.last;
        st.last = o + 1;
        st.placed += 1;
        self.now = st;
    }

    /// Object `j`'s last copy went: it leaves every sum over what is left.
    fn remove(&self, st: &mut State, j: usize) {
        let k = self.k;
        if let Some(i) = st.alive.iter().position(|&a| a == j) {
            st.alive.remove(i);
        }
        st.with_attrs -= self.lattr[j].has as usize;
        let a = &self.lattr[j];
        if a.has && (a.volume == st.max_volume || a.robust_mass == st.max_robust) {
            (st.max_volume, st.max_robust) = self.attribute_maxes(&st.alive);
        }
        let gone = &self.with_left[j * k..][..k];
        for i in 0..st.alive.len() {
            let o = st.alive[i];
            let (t, s) = (&gone[o], &mut st.s[o]);
            s.pair_left -= t.pair;
            s.per_left -= t.per_left;
            s.before -= t.ahead;
            s.before_volume -= t.ahead_volume;
            let (low, high) = (s.low_j == j as u32, s.high_j == j as u32);
            if low {
                self.refresh_low(st, o);
            }
            if high {
                self.refresh_high(st, o);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::beam::Ctx;
    use crate::layout::Layout;
    use crate::Model;

    /// Along real-looking orders (and after a deviation), with and without a layout, the
    /// walker's distribution is the model's, step by step.
    #[test]
    fn the_walker_gives_the_model_distribution_at_every_step() {
        // The built-in model, and the same with a product borrowed from its neighbours.
        let flour = crate::model::tests::catalog_with(
            "{ name: 200 flour bag, size: [0.16, 0.10, 0.24], mass: 2.0, shape: box }",
        );
        for m in [Model::builtin(), Model::builtin().with_catalog(&flour)] {
            check_walker(&m);
        }
    }

    /// Each weight alone (every other 0), with and without a layout: the walker still gives the
    /// model's distribution, so no feature is missing from it or read from the wrong place.
    #[test]
    fn the_walker_reads_every_feature_where_the_model_does() {
        for i in 0..crate::features::D {
            let mut m = Model::builtin();
            let mut alone = [0.0; crate::features::D];
            alone[i] = 1.0;
            m.choice.weights = alone;
            m.choice.layout_weights = Some(alone);
            check_walker(&m);
        }
    }

    fn check_walker(m: &Model) {
        let n = m.catalog.len();
        let orders: Vec<Vec<usize>> = vec![
            (0..n).collect(),
            (0..n).rev().chain([3, 3, 7]).collect(),
            vec![5, 1, 1, 9, 12, 20, 2, 2, 2, 17, n - 1],
        ];
        // Two copies of every object, somewhere on a 0.6 m x 0.4 m table beside the box.
        let spot = |i: usize| {
            [
                0.2 + (i * 37 % 60) as f64 / 100.0,
                (i * 53 % 40) as f64 / 100.0,
            ]
        };
        let table = Layout::new(n, (0..2 * n).map(|i| (i % n, spot(i))));
        for (order, layout) in orders.iter().flat_map(|o| [(o, None), (o, Some(&table))]) {
            for cut in [0, 2] {
                let history: Vec<usize> = order[..cut].iter().map(|&o| o + 1).collect();
                let mut counts = vec![0u32; n];
                for &o in &order[cut..] {
                    counts[o] += 1;
                }
                let mut wk = m.choice.walker(&history, &counts, layout);
                let mut rem = counts.clone();
                let mut packed = vec![0u32; n];
                for &o in &order[..cut] {
                    packed[o] += 1;
                }
                let (mut a, mut b) = (Vec::new(), Vec::new());
                let mut hist = history.clone();
                for &o in &order[cut..] {
                    let ctx = Ctx {
                        last: hist.last().copied().unwrap_or(0),
                        last2: if hist.len() >= 2 {
                            hist[hist.len() - 2]
                        } else {
                            0
                        },
                        placed: hist.len(),
                        total: order.len(),
                        remaining: &rem,
                        start_remaining: &counts,
                        start_packed: &packed,
                    };
                    m.choice.distribution(&ctx, layout, &mut a);
                    wk.distribution(&mut b);
                    assert_eq!(a.len(), b.len());
                    for (x, y) in a.iter().zip(&b) {
                        assert!(x.0 == y.0 && (x.1 - y.1).abs() < 1e-9, "{a:?}\n{b:?}");
                    }
                    wk.advance(o);
                    rem[o] -= 1;
                    hist.push(o + 1);
                }
                assert_eq!(wk.left(), 0);
            }
        }
    }
}
