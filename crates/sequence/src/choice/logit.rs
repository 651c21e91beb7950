//! The conditional logit: the softmax over a step's alternatives, the penalised likelihood
//! with its gradient and Hessian, and Newton's method that fits the weights (convex, so
//! deterministic).

use crate::features::D;

/// Turns utilities into probabilities in place (shifted by the largest, so none overflows).
pub(super) fn softmax(u: &mut [f64]) {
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
pub(super) fn newton(
    feats: &[[f64; D]],
    steps: &[(usize, usize)],
    l2: f64,
    max_iter: usize,
) -> [f64; D] {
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
