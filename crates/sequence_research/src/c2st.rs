//! The classifier two-sample test of human-likeness: a logistic regression on pairwise
//! who-comes-first features (for each pair of objects +1, -1, or 0 when not both present) is
//! trained to tell the human orders from a method's orders of the same scenes, cross-validated
//! by participant; its held-out accuracy is the figure (0.5 = indistinguishable from people).

use std::collections::{BTreeSet, HashMap};

fn pair_features(order: &[String], index: &HashMap<&str, usize>, n: usize) -> Vec<f64> {
    let mut first = vec![usize::MAX; n];
    for (t, o) in order.iter().enumerate() {
        if let Some(&i) = index.get(o.as_str()) {
            if first[i] == usize::MAX {
                first[i] = t;
            }
        }
    }
    let mut f = Vec::with_capacity(n * (n - 1) / 2 + 1);
    f.push(1.0);
    for i in 0..n {
        for j in i + 1..n {
            f.push(if first[i] == usize::MAX || first[j] == usize::MAX {
                0.0
            } else if first[i] < first[j] {
                1.0
            } else {
                -1.0
            });
        }
    }
    f
}

/// L2-regularised logistic regression (the intercept is not penalised). Returns weights.
pub fn logistic_regression(x: &[Vec<f64>], y: &[f64], l2: f64) -> Vec<f64> {
    let d = x.first().map_or(0, Vec::len);
    crate::optim::lbfgs(
        |w, g| {
            g.iter_mut().for_each(|v| *v = 0.0);
            let mut loss = 0.0;
            for (xi, &yi) in x.iter().zip(y) {
                let z: f64 = xi.iter().zip(w).map(|(a, b)| a * b).sum();
                // log(1 + exp(-s z)) with s = +-1
                let s = if yi > 0.5 { 1.0 } else { -1.0 };
                let m = -s * z;
                loss += if m > 0.0 {
                    m + (-m).exp().ln_1p()
                } else {
                    m.exp().ln_1p()
                };
                let sig = 1.0 / (1.0 + (-m).exp());
                for (gj, xj) in g.iter_mut().zip(xi) {
                    *gj += -s * sig * xj;
                }
            }
            for j in 1..d {
                loss += 0.5 * l2 * w[j] * w[j];
                g[j] += l2 * w[j];
            }
            loss
        },
        vec![0.0; d],
        200,
        1e-8,
    )
}

/// Held-out accuracy per fold of telling `real[i]` from `fake[i]` (same scenes, fold `fold[i]`).
pub fn c2st(
    real: &[Vec<String>],
    fake: &[Vec<String>],
    fold: &[usize],
    k: usize,
    l2: f64,
) -> Vec<f64> {
    let names: BTreeSet<&str> = real.iter().flatten().map(String::as_str).collect();
    let index: HashMap<&str, usize> = names.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let n = index.len();
    let fr: Vec<Vec<f64>> = real.iter().map(|o| pair_features(o, &index, n)).collect();
    let ff: Vec<Vec<f64>> = fake.iter().map(|o| pair_features(o, &index, n)).collect();
    let mut acc = Vec::new();
    for f in 0..k {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for i in 0..real.len() {
            if fold[i] != f {
                x.push(fr[i].clone());
                y.push(1.0);
                x.push(ff[i].clone());
                y.push(0.0);
            }
        }
        if x.is_empty() {
            continue;
        }
        let w = logistic_regression(&x, &y, l2);
        // Counted in halves: a tie (z == 0, e.g. identical orders) is half right.
        let (mut halves, mut total) = (0usize, 0usize);
        for i in (0..real.len()).filter(|&i| fold[i] == f) {
            for (feat, label) in [(&fr[i], true), (&ff[i], false)] {
                let z: f64 = feat.iter().zip(&w).map(|(a, b)| a * b).sum();
                halves += if z == 0.0 {
                    1
                } else {
                    2 * ((z > 0.0) == label) as usize
                };
                total += 1;
            }
        }
        if total > 0 {
            acc.push(halves as f64 / (2 * total) as f64);
        }
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::mean_sd;
    use crate::eval::tests::s;

    #[test]
    fn c2st_tells_reversed_orders_apart_but_not_copies() {
        let real: Vec<Vec<String>> = (0..40)
            .map(|i| {
                if i % 2 == 0 {
                    s(&["a", "b", "c", "d"])
                } else {
                    s(&["b", "a", "c", "d"])
                }
            })
            .collect();
        let fold: Vec<usize> = (0..40).map(|i| i % 4).collect();
        let rev: Vec<Vec<String>> = real
            .iter()
            .map(|o| o.iter().rev().cloned().collect())
            .collect();
        let acc = c2st(&real, &rev, &fold, 4, 1.0);
        assert!(mean_sd(&acc)[0] > 0.95, "{acc:?}");
        let acc = c2st(&real, &real, &fold, 4, 1.0);
        assert!((mean_sd(&acc)[0] - 0.5).abs() < 1e-9, "{acc:?}");
    }
}
