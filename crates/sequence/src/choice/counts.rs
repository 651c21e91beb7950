//! The count tables: one order counted in or out, and the smoothed log tables ([`Cache`])
//! derived from the counts, for the whole catalog or for a part of it (one order's objects).

use super::ChoiceModel;
use crate::table::Table;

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
    pub(super) fn empty() -> Cache {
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

/// Which half of the order progress `x` is in (0 or 1).
#[inline]
pub(super) fn half(x: f64) -> usize {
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
    /// Adds (`sign` = 1) or takes out (-1) one order's counts. The choice rates given another
    /// object packed or left are counted from first and last positions, O(objects^2) per order
    /// instead of O(steps x objects^2); the order's objects are indexed locally, so an order
    /// costs nothing per object of the catalog.
    pub(super) fn count(&mut self, seq: &[usize], sign: i32) {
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
    pub(super) fn shares(&self) -> (Vec<f64>, Vec<f64>) {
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
    pub(super) fn part(&self, objects: &[usize], q: &[f64], rate: &[f64]) -> ChoiceModel {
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

    /// The log tables the features read.
    pub(crate) fn cache(&self) -> &Cache {
        &self.cache
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::choice::ChoiceParams;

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
}
