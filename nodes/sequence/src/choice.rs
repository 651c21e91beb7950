//! The better model: a conditional-logit choice model of "what next, given what is packed and
//! what is left".
//!
//! At each step the person chooses among the distinct objects still to pack, with probability
//! proportional to `exp(u(o))`:
//!
//! ```text
//! u(o) = pref[o] + prog[o] * x + prog2[o] * x^2 + same * [o == last] + prev[last][o]
//! ```
//!
//! where `x` = objects packed / order size (progress through the order, 0 at the start), `last`
//! is the previous object (or `start`). `pref` is the object's own preference, `prog`/`prog2` let
//! it drift earlier or later through the order, `same` is a shared bonus for packing copies one
//! after another, and `prev` is the previous-object term (the chain's information, but as a
//! smooth weight instead of a thresholded probability). Unlike the chain it never gives zero
//! probability to a possible next object, and it only ever normalises over what is really left.
//!
//! Fitted by maximum likelihood with an L2 penalty per group (a Gaussian prior), with L-BFGS;
//! the problem is convex, so the fit is unique and deterministic.

use crate::beam::{Ctx, Stepper};
use serde::{Deserialize, Serialize};

/// Regularisation of the choice model (penalty `0.5 * l2 * w^2` per weight, in log-likelihood
/// units summed over training steps).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChoiceParams {
    pub l2_pref: f64,
    pub l2_progress: f64,
    pub l2_previous: f64,
    pub max_iter: usize,
}

impl Default for ChoiceParams {
    fn default() -> Self {
        ChoiceParams {
            l2_pref: 0.1,
            l2_progress: 0.3,
            l2_previous: 2.0,
            max_iter: 300,
        }
    }
}

/// Fitted weights over a catalog of `n` objects (object `i` = chain state `i + 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct ChoiceModel {
    pub n: usize,
    pub pref: Vec<f64>,
    pub prog: Vec<f64>,
    pub prog2: Vec<f64>,
    pub same: f64,
    /// `(n + 1) x n`, row = previous state (0 = start).
    pub prev: Vec<f64>,
}

struct Step {
    last: usize,
    x: f64,
    chosen: usize,
    alts: std::ops::Range<usize>,
}

impl ChoiceModel {
    pub fn zeros(n: usize) -> ChoiceModel {
        ChoiceModel {
            n,
            pref: vec![0.0; n],
            prog: vec![0.0; n],
            prog2: vec![0.0; n],
            same: 0.0,
            prev: vec![0.0; (n + 1) * n],
        }
    }

    fn n_params(n: usize) -> usize {
        3 * n + 1 + (n + 1) * n
    }

    fn from_vec(n: usize, v: &[f64]) -> ChoiceModel {
        ChoiceModel {
            n,
            pref: v[0..n].to_vec(),
            prog: v[n..2 * n].to_vec(),
            prog2: v[2 * n..3 * n].to_vec(),
            same: v[3 * n],
            prev: v[3 * n + 1..].to_vec(),
        }
    }

    /// Utility of object `o` after state `last` at progress `x`.
    #[inline]
    pub fn utility(&self, last: usize, x: f64, o: usize) -> f64 {
        let same = if o + 1 == last { self.same } else { 0.0 };
        self.pref[o] + (self.prog[o] + self.prog2[o] * x) * x + same + self.prev[last * self.n + o]
    }

    /// The next-object distribution over distinct objects with `remaining > 0`, sorted by index.
    pub fn distribution(&self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let x = if ctx.total > 0 {
            ctx.placed as f64 / ctx.total as f64
        } else {
            0.0
        };
        let mut max = f64::NEG_INFINITY;
        for (o, &c) in ctx.remaining.iter().enumerate().take(self.n) {
            if c > 0 {
                let u = self.utility(ctx.last, x, o);
                max = max.max(u);
                out.push((o, u));
            }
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

    /// Fits the model to sequences of object indices (< n).
    /// `max_iter == 0` skips fitting (all weights zero: uniform over what is left).
    pub fn fit(sequences: &[Vec<usize>], n: usize, params: &ChoiceParams) -> ChoiceModel {
        if params.max_iter == 0 {
            return Self::zeros(n);
        }
        let mut steps = Vec::new();
        let mut alts: Vec<u32> = Vec::new();
        let mut counts = vec![0u32; n];
        for seq in sequences {
            counts.iter_mut().for_each(|c| *c = 0);
            for &o in seq {
                counts[o] += 1;
            }
            let mut last = 0;
            for (t, &o) in seq.iter().enumerate() {
                let start = alts.len();
                alts.extend((0..n).filter(|&j| counts[j] > 0).map(|j| j as u32));
                if alts.len() - start >= 2 {
                    steps.push(Step {
                        last,
                        x: t as f64 / seq.len() as f64,
                        chosen: o,
                        alts: start..alts.len(),
                    });
                } else {
                    alts.truncate(start);
                }
                counts[o] -= 1;
                last = o + 1;
            }
        }
        let np = Self::n_params(n);
        let mut probs = Vec::new();
        let objective = |v: &[f64], g: &mut [f64]| -> f64 {
            let m = Self::from_vec(n, v);
            g.iter_mut().for_each(|x| *x = 0.0);
            let mut nll = 0.0;
            for s in &steps {
                probs.clear();
                let mut max = f64::NEG_INFINITY;
                for &o in &alts[s.alts.clone()] {
                    let u = m.utility(s.last, s.x, o as usize);
                    max = max.max(u);
                    probs.push(u);
                }
                let mut z = 0.0;
                for p in probs.iter_mut() {
                    *p = (*p - max).exp();
                    z += *p;
                }
                let mut u_chosen = 0.0;
                for (k, &o) in alts[s.alts.clone()].iter().enumerate() {
                    let o = o as usize;
                    let p = probs[k] / z;
                    let mut d = p;
                    if o == s.chosen {
                        d -= 1.0;
                        u_chosen = probs[k];
                    }
                    g[o] += d;
                    g[n + o] += d * s.x;
                    g[2 * n + o] += d * s.x * s.x;
                    if o + 1 == s.last {
                        g[3 * n] += d;
                    }
                    g[3 * n + 1 + s.last * n + o] += d;
                }
                nll -= (u_chosen / z).ln();
            }
            let groups = [
                (0..n, params.l2_pref),
                (n..3 * n, params.l2_progress),
                (3 * n..3 * n + 1, params.l2_pref),
                (3 * n + 1..np, params.l2_previous),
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
        Self::from_vec(n, &v)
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
        let m = ChoiceModel::fit(&seqs, 3, &ChoiceParams::default());
        let mut out = Vec::new();
        let rem = [2, 1, 1];
        let ctx = Ctx {
            last: 0,
            last2: 0,
            placed: 0,
            total: 4,
            remaining: &rem,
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
        };
        m.distribution(&ctx, &mut out);
        assert!(out[0].1 > 0.8, "{out:?}");
    }
}
