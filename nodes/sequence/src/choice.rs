//! The better model: a conditional-logit choice model of "what next, given what is packed and
//! what is left".
//!
//! At each step the person chooses among the distinct objects still to pack, with probability
//! proportional to `exp(u(o))`:
//!
//! ```text
//! u(o) = pref[o] + prog[o] * P1(x) + prog2[o] * P2(x)          per-object preference and drift
//!      + same * [o == last] + copies * ln(left[o])              copies
//!      + rank * r(o) + first * [r(o) == 0]                      where o stands among what is left
//!      + prev[last][o] + prev2[last2][o]                        previous objects
//!      + sum over other objects j left of before[o][j]          o tends to precede j
//!      + sum over objects j packed of after[j][o]               o tends to follow j
//! ```
//!
//! `x` = objects packed / order size (progress, 0 at the start), P1 and P2 the Legendre
//! polynomials of `2x - 1`; `last` is the previous object
//! (or `start`), `last2` the one before it; `left[o]` the copies of o still to pack; `r(o)` is o's
//! rank among the distinct objects left when sorted by mean position in training, scaled to
//! [0, 1] (0 = the one people usually pack earliest). `prev`/`prev2` carry the chain's information
//! as smooth weights instead of a thresholded probability. Unlike the chain the model never gives
//! zero probability to a possible next object, and it only normalises over what is really left.
//!
//! Fitted by maximum likelihood with an L2 penalty per group (a Gaussian prior) by L-BFGS; the
//! problem is convex, so the fit is unique and deterministic.

use crate::beam::{Ctx, Stepper};
use serde::{Deserialize, Serialize};

/// Regularisation of the choice model (penalty `0.5 * l2 * w^2` per weight, in log-likelihood
/// units summed over training steps).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChoiceParams {
    /// Per-object preference and the shared weights.
    pub l2_pref: f64,
    /// Per-object drift with progress.
    pub l2_progress: f64,
    /// Previous-object term.
    pub l2_previous: f64,
    /// Second-previous-object term.
    pub l2_previous2: f64,
    /// Pairwise precedence terms (`before`, `after`).
    pub l2_before: f64,
    /// L-BFGS iterations; 0 skips fitting (all weights zero: uniform over what is left).
    pub max_iter: usize,
}

impl Default for ChoiceParams {
    fn default() -> Self {
        ChoiceParams {
            l2_pref: 0.1,
            l2_progress: 0.3,
            l2_previous: 2.0,
            l2_previous2: 5.0,
            l2_before: 20.0,
            max_iter: 200,
        }
    }
}

/// Shared weights, in parameter order.
pub const SHARED: [&str; 4] = ["same", "copies", "rank", "first"];

/// Fitted weights over a catalog of `n` objects (object `i` = chain state `i + 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct ChoiceModel {
    pub n: usize,
    pub pref: Vec<f64>,
    pub prog: Vec<f64>,
    pub prog2: Vec<f64>,
    /// `same, copies, rank, first` (see [`SHARED`]).
    pub shared: [f64; 4],
    /// `(n + 1) x n`, row = previous state (0 = start).
    pub prev: Vec<f64>,
    /// `(n + 1) x n`, row = the state before the previous one (0 = none).
    pub prev2: Vec<f64>,
    /// `n x n`: `before[o * n + j]` raises o while j is still to pack.
    pub before: Vec<f64>,
    /// `n x n`: `after[j * n + o]` raises o once j is packed.
    pub after: Vec<f64>,
    /// Mean position of each object in training (fixed, not fitted): orders `r(o)`.
    pub key: Vec<f64>,
}

/// Progress basis: Legendre polynomials P1, P2 of `2x - 1` (orthogonal, well conditioned).
#[inline]
pub fn basis(x: f64) -> (f64, f64) {
    let t = 2.0 * x - 1.0;
    (t, 1.5 * t * t - 0.5)
}

/// One alternative at one step: the parameter-free features.
#[derive(Debug, Clone, Copy)]
struct Alt {
    o: usize,
    ln_left: f64,
    rank: f64,
    first: f64,
}

struct Step {
    packed: std::ops::Range<usize>,
    last: usize,
    last2: usize,
    x: f64,
    chosen: usize,
    alts: std::ops::Range<usize>,
}

/// Fills `alts` with the alternatives for `remaining` (ranks by `key`, then index).
fn alternatives(remaining: &[u32], key: &[f64], n: usize, alts: &mut Vec<Alt>) {
    let start = alts.len();
    for (o, &c) in remaining.iter().enumerate().take(n) {
        if c > 0 {
            alts.push(Alt {
                o,
                ln_left: (c as f64).ln(),
                rank: 0.0,
                first: 0.0,
            });
        }
    }
    let block = &mut alts[start..];
    let k = block.len();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| {
        key[block[a].o]
            .total_cmp(&key[block[b].o])
            .then(block[a].o.cmp(&block[b].o))
    });
    for (r, &i) in order.iter().enumerate() {
        block[i].rank = if k > 1 {
            r as f64 / (k - 1) as f64
        } else {
            0.0
        };
        block[i].first = (r == 0) as u8 as f64;
    }
}

impl ChoiceModel {
    pub fn zeros(n: usize) -> ChoiceModel {
        ChoiceModel {
            n,
            pref: vec![0.0; n],
            prog: vec![0.0; n],
            prog2: vec![0.0; n],
            shared: [0.0; 4],
            prev: vec![0.0; (n + 1) * n],
            prev2: vec![0.0; (n + 1) * n],
            before: vec![0.0; n * n],
            after: vec![0.0; n * n],
            key: vec![0.5; n],
        }
    }

    // Parameter vector layout: pref | prog | prog2 | shared | prev | prev2 | before | after.
    fn offsets(n: usize) -> [usize; 9] {
        let m = (n + 1) * n;
        let b = 3 * n + 4 + 2 * m;
        [
            0,
            n,
            2 * n,
            3 * n,
            3 * n + 4,
            3 * n + 4 + m,
            b,
            b + n * n,
            b + 2 * n * n,
        ]
    }

    fn from_vec(n: usize, v: &[f64], key: &[f64]) -> ChoiceModel {
        let o = Self::offsets(n);
        ChoiceModel {
            n,
            pref: v[o[0]..o[1]].to_vec(),
            prog: v[o[1]..o[2]].to_vec(),
            prog2: v[o[2]..o[3]].to_vec(),
            shared: [v[o[3]], v[o[3] + 1], v[o[3] + 2], v[o[3] + 3]],
            prev: v[o[4]..o[5]].to_vec(),
            prev2: v[o[5]..o[6]].to_vec(),
            before: v[o[6]..o[7]].to_vec(),
            after: v[o[7]..o[8]].to_vec(),
            key: key.to_vec(),
        }
    }

    /// Utility of each alternative (into `u`).
    fn utilities(
        &self,
        last: usize,
        last2: usize,
        x: f64,
        alts: &[Alt],
        packed: &[usize],
        u: &mut Vec<f64>,
    ) {
        u.clear();
        let n = self.n;
        for a in alts {
            let row = &self.before[a.o * n..(a.o + 1) * n];
            let before: f64 = alts.iter().filter(|b| b.o != a.o).map(|b| row[b.o]).sum();
            let after: f64 = packed.iter().map(|&j| self.after[j * n + a.o]).sum();
            u.push(self.utility(last, last2, x, a) + before + after);
        }
    }

    #[inline]
    fn utility(&self, last: usize, last2: usize, x: f64, a: &Alt) -> f64 {
        let o = a.o;
        let same = if o + 1 == last { self.shared[0] } else { 0.0 };
        self.pref[o]
            + self.prog[o] * basis(x).0
            + self.prog2[o] * basis(x).1
            + same
            + self.shared[1] * a.ln_left
            + self.shared[2] * a.rank
            + self.shared[3] * a.first
            + self.prev[last * self.n + o]
            + self.prev2[last2 * self.n + o]
    }

    /// The next-object distribution over distinct objects with `remaining > 0`, sorted by index.
    pub fn distribution(&self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let x = if ctx.total > 0 {
            ctx.placed as f64 / ctx.total as f64
        } else {
            0.0
        };
        let mut alts = Vec::with_capacity(ctx.remaining.len().min(64));
        alternatives(ctx.remaining, &self.key, self.n, &mut alts);
        let packed: Vec<usize> = (0..self.n).filter(|&j| ctx.packed(j) > 0).collect();
        let mut us = Vec::with_capacity(alts.len());
        self.utilities(ctx.last, ctx.last2, x, &alts, &packed, &mut us);
        let mut max = f64::NEG_INFINITY;
        for (a, &u) in alts.iter().zip(&us) {
            max = max.max(u);
            out.push((a.o, u));
        }
        let mut z = 0.0;
        for e in out.iter_mut() {
            e.1 = (e.1 - max).exp();
            z += e.1;
        }
        for e in out.iter_mut() {
            e.1 /= z;
        }
    }

    /// Fits the model to sequences of object indices (< n); `key` = mean position per object.
    pub fn fit(
        sequences: &[Vec<usize>],
        n: usize,
        key: &[f64],
        params: &ChoiceParams,
    ) -> ChoiceModel {
        if params.max_iter == 0 {
            return ChoiceModel {
                key: key.to_vec(),
                ..Self::zeros(n)
            };
        }
        let mut steps = Vec::new();
        let mut alts: Vec<Alt> = Vec::new();
        let mut packed_at: Vec<usize> = Vec::new();
        let mut counts = vec![0u32; n];
        for seq in sequences {
            counts.iter_mut().for_each(|c| *c = 0);
            for &o in seq {
                counts[o] += 1;
            }
            let (mut last, mut last2) = (0, 0);
            for (t, &o) in seq.iter().enumerate() {
                let start = alts.len();
                alternatives(&counts, key, n, &mut alts);
                if alts.len() - start >= 2 {
                    let p0 = packed_at.len();
                    let mut ps: Vec<usize> = seq[..t].to_vec();
                    ps.sort_unstable();
                    ps.dedup();
                    packed_at.extend(ps);
                    steps.push(Step {
                        packed: p0..packed_at.len(),
                        last,
                        last2,
                        x: t as f64 / seq.len() as f64,
                        chosen: o,
                        alts: start..alts.len(),
                    });
                } else {
                    alts.truncate(start);
                }
                counts[o] -= 1;
                last2 = last;
                last = o + 1;
            }
        }
        let off = Self::offsets(n);
        let np = off[8];
        let mut probs = Vec::new();
        let objective = |v: &[f64], g: &mut [f64]| -> f64 {
            let m = Self::from_vec(n, v, key);
            g.iter_mut().for_each(|x| *x = 0.0);
            let mut nll = 0.0;
            for s in &steps {
                let block = &alts[s.alts.clone()];
                let pk = &packed_at[s.packed.clone()];
                m.utilities(s.last, s.last2, s.x, block, pk, &mut probs);
                let max = probs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let mut z = 0.0;
                for p in probs.iter_mut() {
                    *p = (*p - max).exp();
                    z += *p;
                }
                for (k, a) in block.iter().enumerate() {
                    let o = a.o;
                    let p = probs[k] / z;
                    let mut d = p;
                    if o == s.chosen {
                        d -= 1.0;
                        nll -= p.ln();
                    }
                    g[off[0] + o] += d;
                    let (b1, b2) = basis(s.x);
                    g[off[1] + o] += d * b1;
                    g[off[2] + o] += d * b2;
                    if o + 1 == s.last {
                        g[off[3]] += d;
                    }
                    g[off[3] + 1] += d * a.ln_left;
                    g[off[3] + 2] += d * a.rank;
                    g[off[3] + 3] += d * a.first;
                    g[off[4] + s.last * n + o] += d;
                    g[off[5] + s.last2 * n + o] += d;
                    for b in block {
                        if b.o != o {
                            g[off[6] + o * n + b.o] += d;
                        }
                    }
                    for &j in pk {
                        g[off[7] + j * n + o] += d;
                    }
                }
            }
            let groups = [
                (off[0]..off[1], params.l2_pref),
                (off[1]..off[3], params.l2_progress),
                (off[3]..off[4], params.l2_pref),
                (off[4]..off[5], params.l2_previous),
                (off[5]..off[6], params.l2_previous2),
                (off[6]..off[8], params.l2_before),
            ];
            for (r, l) in groups {
                for i in r {
                    nll += 0.5 * l * v[i] * v[i];
                    g[i] += l * v[i];
                }
            }
            nll
        };
        let v = crate::optim::lbfgs(objective, vec![0.0; np], params.max_iter, 1e-7);
        Self::from_vec(n, &v, key)
    }
}

impl Stepper for &ChoiceModel {
    fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        self.distribution(ctx, out);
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
        let m = ChoiceModel::fit(&seqs, 3, &[0.5, 1.0, 0.0], &ChoiceParams::default());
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
        m.distribution(&ctx, &mut out);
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
        m.distribution(&ctx, &mut out);
        assert!(out[0].1 > 0.8, "{out:?}");
    }
}
