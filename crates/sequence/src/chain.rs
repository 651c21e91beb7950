//! The paper's Markov chain over packing steps, and its transition levels.
//!
//! States are `start` plus one per object. For each ordered pair of consecutive objects
//! (`start -> first` included) we count the sequences that contain it at least once; pairs whose
//! support (count / number of sequences) reaches the threshold are kept, and each state's kept
//! outgoing weights are normalised to 1. Self-loops are kept like any pair: they are how copies
//! of one object follow each other.
//!
//! **Transition levels.** Level k of state s holds the states reached from s in exactly k steps,
//! with the k-step probability. The paper precomputes every level of every state, which costs
//! O(levels x states^2) memory. Here levels are computed on demand for the question the beam
//! search actually asks: "from s, which objects still to pack come first, and how likely?". Mass
//! flows from s along kept transitions; it stops at objects still to pack (they are *offered* at
//! that level) and flows on through every other state (objects not in the order, or already
//! packed), so the probability of an offered object is the sum over paths through objects that
//! are not left to pack. A self-loop only carries mass while another copy remains. The first
//! level that offers anything is returned; the search stops early once a level reaches no state
//! it has not reached before (then no later level can offer anything either). The cost is the
//! number of transitions touched, typically a handful; memory is O(kept pairs) for the chain
//! plus O(states) of scratch.

use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// The `start` state's index.
pub const START: usize = 0;

/// Objects by name, sorted; object `i` is chain state `i + 1`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Catalog {
    pub names: Vec<String>,
    index: HashMap<String, usize>,
}

impl Catalog {
    pub fn new(mut names: Vec<String>) -> Catalog {
        names.sort();
        names.dedup();
        let index = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        Catalog { names, index }
    }
    /// Names in the order given (not sorted): trained objects, then ones added later
    /// ([`crate::Model::with_catalog`]). Repeats keep their first index.
    pub fn appended(names: Vec<String>) -> Catalog {
        let mut index = HashMap::new();
        for (i, n) in names.iter().enumerate() {
            index.entry(n.clone()).or_insert(i);
        }
        Catalog { names, index }
    }
    pub fn get(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }
    pub fn len(&self) -> usize {
        self.names.len()
    }
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}

/// A kept pair as stored in the model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    /// `start` or an object name.
    pub from: String,
    pub to: String,
    /// Sequences that contain the pair at least once.
    pub count: u32,
    /// count / number of sequences.
    pub support: f64,
    /// Normalised transition probability.
    pub probability: f64,
}

/// The chain in compressed sparse rows: state `s`'s transitions are
/// `to[row[s]..row[s + 1]]` with probabilities `p[..]`, sorted by target.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chain {
    /// Number of states (objects + 1).
    pub n_states: usize,
    pub row: Vec<usize>,
    pub to: Vec<u32>,
    pub p: Vec<f64>,
}

/// Counts pairs in `sequences` (object indices) and keeps those with support >= `threshold`.
/// Returns the kept pairs as (from state, to state, count), sorted.
pub fn count_pairs(
    sequences: &[Vec<usize>],
    n_objects: usize,
    threshold: f64,
) -> Vec<(usize, usize, u32)> {
    let n_states = n_objects + 1;
    let mut counts: HashMap<u64, u32> = HashMap::new();
    let mut seen: Vec<u64> = Vec::new();
    for seq in sequences {
        seen.clear();
        let mut prev = START;
        for &o in seq {
            let s = o + 1;
            seen.push((prev * n_states + s) as u64);
            prev = s;
        }
        seen.sort_unstable();
        seen.dedup();
        for &k in &seen {
            *counts.entry(k).or_insert(0) += 1;
        }
    }
    let n = sequences.len().max(1) as f64;
    let mut kept: Vec<(usize, usize, u32)> = counts
        .into_iter()
        .filter(|&(_, c)| c as f64 / n >= threshold - 1e-12)
        .map(|(k, c)| ((k as usize) / n_states, (k as usize) % n_states, c))
        .collect();
    kept.sort_unstable();
    kept
}

impl Chain {
    /// Builds the chain from kept pairs (from, to, weight); each state's weights are normalised.
    pub fn from_weights(n_states: usize, pairs: &[(usize, usize, f64)]) -> Chain {
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n_states];
        for &(f, t, w) in pairs {
            if f < n_states && t < n_states && t != START && w > 0.0 {
                rows[f].push((t as u32, w));
            }
        }
        let mut chain = Chain {
            n_states,
            row: vec![0],
            to: Vec::new(),
            p: Vec::new(),
        };
        for r in &mut rows {
            r.sort_by_key(|e| e.0);
            let total: f64 = r.iter().map(|e| e.1).sum();
            for &(t, w) in r.iter() {
                chain.to.push(t);
                chain.p.push(w / total);
            }
            chain.row.push(chain.to.len());
        }
        chain
    }

    /// Transitions out of `s`: (target state, probability).
    pub fn out(&self, s: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.row[s]..self.row[s + 1];
        self.to[r.clone()]
            .iter()
            .zip(&self.p[r])
            .map(|(&t, &p)| (t as usize, p))
    }

    /// Probability of the direct transition `from -> to` (0 if not kept).
    pub fn prob(&self, from: usize, to: usize) -> f64 {
        let r = self.row[from]..self.row[from + 1];
        match self.to[r.clone()].binary_search(&(to as u32)) {
            Ok(i) => self.p[r.start + i],
            Err(_) => 0.0,
        }
    }

    pub fn n_pairs(&self) -> usize {
        self.to.len()
    }

    /// The first transition level from state `from` that offers any object still to pack
    /// (`remaining[o] > 0` for object o, i.e. state o + 1). Fills `out` with (object, k-step
    /// probability) in a deterministic order (not sorted) and returns the level (1-based), or 0
    /// if no level up to `max_levels` offers anything. See the module doc for how mass flows.
    pub fn first_level(
        &self,
        from: usize,
        remaining: &[u32],
        max_levels: usize,
        scratch: &mut LevelScratch,
        out: &mut Vec<(usize, f64)>,
    ) -> usize {
        out.clear();
        scratch.ensure(self.n_states);
        let remains = |s: usize| s != START && remaining.get(s - 1).is_some_and(|&c| c > 0);
        let LevelScratch {
            cur,
            next,
            cur_list,
            next_list,
            offered,
            offered_list,
            seen,
            seen_list,
        } = scratch;
        cur_list.clear();
        cur_list.push(from);
        cur[from] = 1.0;
        seen[from] = true;
        seen_list.push(from);
        let mut level = 0;
        let mut found = 0;
        while !cur_list.is_empty() && level < max_levels {
            level += 1;
            let seen_before = seen_list.len();
            for &u in cur_list.iter() {
                let m = cur[u];
                cur[u] = 0.0;
                for (t, p) in self.out(u) {
                    if t == u && !remains(u) {
                        continue; // a self-loop needs another copy
                    }
                    if remains(t) {
                        if offered[t] == 0.0 {
                            offered_list.push(t);
                        }
                        offered[t] += m * p;
                    } else {
                        if next[t] == 0.0 {
                            next_list.push(t);
                            if !seen[t] {
                                seen[t] = true;
                                seen_list.push(t);
                            }
                        }
                        next[t] += m * p;
                    }
                }
            }
            cur_list.clear();
            std::mem::swap(cur, next);
            std::mem::swap(cur_list, next_list);
            if !offered_list.is_empty() {
                found = level;
                break;
            }
            if seen_list.len() == seen_before {
                // No new state: later levels only revisit these, so nothing left is reachable.
                break;
            }
        }
        for &u in seen_list.iter() {
            seen[u] = false;
        }
        seen_list.clear();
        for &u in cur_list.iter() {
            cur[u] = 0.0;
        }
        cur_list.clear();
        for &t in offered_list.iter() {
            out.push((t - 1, offered[t]));
            offered[t] = 0.0;
        }
        offered_list.clear();
        found
    }

    /// The paper's dense precomputation: level k (1..=levels) of every state as a dense
    /// states x states matrix, unrestricted (plain k-step probabilities). O(levels x states^2)
    /// memory; kept for tests and for comparison in the benchmark.
    pub fn dense_levels(&self, levels: usize) -> Vec<Vec<f64>> {
        let n = self.n_states;
        let mut p1 = vec![0.0; n * n];
        for s in 0..n {
            for (t, p) in self.out(s) {
                p1[s * n + t] = p;
            }
        }
        let mut out = vec![p1];
        for level in 1..levels {
            let prev = &out[level - 1];
            let mut m = vec![0.0; n * n];
            for s in 0..n {
                for k in 0..n {
                    let a = prev[s * n + k];
                    if a != 0.0 {
                        for (t, p) in self.out(k) {
                            m[s * n + t] += a * p;
                        }
                    }
                }
            }
            out.push(m);
        }
        out
    }
}

/// Reusable buffers for [`Chain::first_level`] (all zero between calls).
#[derive(Debug, Default, Clone)]
pub struct LevelScratch {
    cur: Vec<f64>,
    next: Vec<f64>,
    cur_list: Vec<usize>,
    next_list: Vec<usize>,
    offered: Vec<f64>,
    offered_list: Vec<usize>,
    seen: Vec<bool>,
    seen_list: Vec<usize>,
}

impl LevelScratch {
    fn ensure(&mut self, n: usize) {
        if self.cur.len() < n {
            self.cur.resize(n, 0.0);
            self.next.resize(n, 0.0);
            self.offered.resize(n, 0.0);
            self.seen.resize(n, false);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_each_pair_once_per_sequence_and_normalises() {
        // objects 0,1,2
        let seqs = vec![vec![0, 1, 0, 1], vec![0, 2], vec![1, 1]];
        let kept = count_pairs(&seqs, 3, 0.5);
        // start->1 (obj 0) in 2/3, 1->2 (0->1) 1/3, ...
        assert_eq!(kept, vec![(0, 1, 2)]);
        let all = count_pairs(&seqs, 3, 0.0);
        assert!(all.contains(&(1, 2, 1))); // counted once although it occurs twice
        assert!(all.contains(&(2, 2, 1))); // self-loop
        let chain = Chain::from_weights(
            4,
            &all.iter()
                .map(|&(f, t, c)| (f, t, c as f64))
                .collect::<Vec<_>>(),
        );
        for s in 0..4 {
            let tot: f64 = chain.out(s).map(|e| e.1).sum();
            assert!(tot == 0.0 || (tot - 1.0).abs() < 1e-12);
        }
        assert!((chain.prob(0, 1) - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn levels_flow_through_objects_not_left_to_pack() {
        // start -> a (0.5), start -> b (0.5); a -> c; b -> c (0.5), b -> d (0.5); c -> c
        let (a, b, c, d) = (1, 2, 3, 4);
        let chain = Chain::from_weights(
            5,
            &[
                (START, a, 1.0),
                (START, b, 1.0),
                (a, c, 1.0),
                (b, c, 1.0),
                (b, d, 1.0),
                (c, c, 1.0),
            ],
        );
        let mut sc = LevelScratch::default();
        let mut out = Vec::new();
        // Only c and d left: level 2 from start, c = 0.5 + 0.25, d = 0.25.
        let rem = [0, 0, 1, 1];
        assert_eq!(chain.first_level(START, &rem, 10, &mut sc, &mut out), 2);
        out.sort_by_key(|e| e.0);
        assert_eq!(out, vec![(2, 0.75), (3, 0.25)]);
        // Matches the dense 2-step probabilities where no path passes a remaining object.
        let dense = chain.dense_levels(2);
        assert!((dense[1][c] - 0.75).abs() < 1e-12);
        // From c with one copy of c left: self-loop offered at level 1.
        assert_eq!(
            chain.first_level(c, &[0, 0, 1, 0], 10, &mut sc, &mut out),
            1
        );
        assert_eq!(out, vec![(2, 1.0)]);
        // From c with no copy left: nothing is reachable (the self-loop does not carry mass).
        assert_eq!(
            chain.first_level(c, &[1, 0, 0, 1], 10, &mut sc, &mut out),
            0
        );
        assert!(out.is_empty());
        // Scratch is clean afterwards.
        assert_eq!(
            chain.first_level(START, &[1, 1, 0, 0], 10, &mut sc, &mut out),
            1
        );
        assert_eq!(out, vec![(0, 0.5), (1, 0.5)]);
    }
}
