//! The plans drawn from the choice model ([`crate::choice`]): `choice_sample` (one order drawn),
//! `choice_mean` (the rest sorted by mean position over [`crate::Sampling::draws`] drawn orders),
//! `choice_medoid` (the drawn order that agrees most with the others on who comes first) and
//! `choice_consensus` (the Kemeny order of the smoothed pair counts). All but `choice_sample`
//! start with the choice model's most likely next object.
//!
//! Draws come from a generator seeded by the planning input ([`seeded`]), so the same
//! `placed` and `remaining` always give the same plan. Every plan carries the choice model's
//! probability of each of its steps, also when it was made by sorting.

use crate::layout::Layout;
use crate::model::Model;
use crate::walker::Walker;
use std::collections::BTreeMap;

/// A generator seeded by the planning input, so that plans stay deterministic. `trained` =
/// objects the model was trained on: objects added after them ([`Model::with_catalog`]) enter
/// the seed only when the order has them, so adding products to the catalog leaves the plans
/// of orders without them unchanged.
pub(crate) fn seeded(
    history: &[usize],
    counts: &[u32],
    trained: usize,
    salt: u64,
) -> rand::rngs::StdRng {
    use rand::SeedableRng;
    let mut h: u64 = 0xcbf29ce484222325 ^ salt.wrapping_mul(0x9e3779b97f4a7c15);
    let mut mix = |x: u64| h = (h ^ x).wrapping_mul(0x100000001b3);
    for &x in history.iter().chain(&[usize::MAX]) {
        mix(x as u64);
    }
    let trained = trained.min(counts.len());
    for &c in &counts[..trained] {
        mix(c as u64);
    }
    for (i, &c) in counts.iter().enumerate().skip(trained) {
        if c > 0 {
            mix(i as u64);
            mix(c as u64);
        }
    }
    rand::rngs::StdRng::seed_from_u64(h)
}

/// `dist` at temperature `t`: p^(1/t), renormalised, into `out`.
fn temper<'a>(dist: &[(usize, f64)], t: f64, out: &'a mut Vec<(usize, f64)>) -> &'a [(usize, f64)] {
    out.clear();
    let e = 1.0 / t.max(1e-3);
    out.extend(dist.iter().map(|&(o, p)| (o, p.powf(e))));
    let z: f64 = out.iter().map(|e| e.1).sum();
    out.iter_mut().for_each(|x| x.1 /= z);
    out
}

/// Index drawn from a distribution (probabilities in order) with one uniform number.
fn draw(dist: &[(usize, f64)], rng: &mut rand::rngs::StdRng) -> usize {
    use rand::Rng;
    let mut r = rng.random::<f64>();
    let mut k = 0;
    while k + 1 < dist.len() && r >= dist[k].1 {
        r -= dist[k].1;
        k += 1;
    }
    k
}

/// Walks `wk` to the end of the order: at each step `pick` chooses an index into the
/// distribution over what is left (None stops). Returns the objects and their probabilities.
fn walk(
    wk: &mut Walker<'_>,
    mut pick: impl FnMut(&[(usize, f64)]) -> Option<usize>,
) -> (Vec<usize>, Vec<f64>) {
    let left = wk.left();
    let (mut seq, mut probs) = (Vec::with_capacity(left), Vec::with_capacity(left));
    let mut dist = Vec::new();
    for _ in 0..left {
        wk.distribution(&mut dist);
        let Some(k) = (if dist.is_empty() { None } else { pick(&dist) }) else {
            break;
        };
        let (o, p) = dist[k];
        seq.push(o);
        probs.push(p);
        wk.advance(o);
    }
    (seq, probs)
}

/// What follows the mode in [`Model::mode_then`]: a plan (objects, step probabilities) of the
/// rest after `history`.
/// It walks `wk`, a walker standing at `history` (its start).
type RestPlan = fn(&Model, &mut Walker<'_>, &[usize], &[u32]) -> (Vec<usize>, Vec<f64>);

impl Model {
    /// Objects the model was trained on (they come first; [`Model::with_catalog`] appends
    /// the others, with no items).
    pub(crate) fn trained(&self) -> usize {
        self.choice
            .items
            .iter()
            .rposition(|&c| c > 0)
            .map_or(0, |i| i + 1)
    }

    /// The salt of draw `i`: `i` mixed with [`Sampling::seed`] (seed 0: `i` itself).
    pub(crate) fn salt(&self, i: u64) -> u64 {
        i ^ self.sampling.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
    }

    /// One order drawn from the choice model (the rest after `history`).
    pub(crate) fn sample_order(
        &self,
        history: &[usize],
        counts: &[u32],
        layout: Option<&Layout>,
        rng: &mut rand::rngs::StdRng,
    ) -> (Vec<usize>, Vec<f64>) {
        let t = self.sampling.temperature;
        let mut tempered = Vec::new();
        let mut wk = self.choice.walker(history, counts, layout);
        walk(&mut wk, |dist| {
            Some(if t == 1.0 {
                draw(dist, rng)
            } else {
                draw(temper(dist, t, &mut tempered), rng)
            })
        })
    }

    /// The choice model's probability of each step of `seq` (the rest from where `wk`
    /// starts), so that plans made by sorting samples still carry the model's probabilities.
    fn choice_scores(wk: &mut Walker<'_>, seq: &[usize]) -> Vec<f64> {
        wk.reset();
        let mut next = seq.iter();
        let (_, mut probs) = walk(wk, |dist| {
            let o = *next.next()?;
            dist.iter().position(|&(d, _)| d == o)
        });
        probs.resize(seq.len(), 0.0);
        probs
    }

    /// [`crate::Sampling::draws`] orders drawn from the choice model, with their step probabilities.
    fn samples(
        &self,
        wk: &mut Walker<'_>,
        history: &[usize],
        counts: &[u32],
    ) -> Vec<(Vec<usize>, Vec<f64>)> {
        let t = self.sampling.temperature;
        let mut tempered = Vec::new();
        (0..self.sampling.draws.max(1) as u64)
            .map(|i| {
                wk.reset();
                let mut rng = seeded(history, counts, self.trained(), self.salt(i));
                walk(wk, |dist| {
                    Some(if t == 1.0 {
                        draw(dist, &mut rng)
                    } else {
                        draw(temper(dist, t, &mut tempered), &mut rng)
                    })
                })
            })
            .collect()
    }

    /// Items sorted by their mean position over samples (k-th copy to k-th copy).
    pub(crate) fn mean_order(
        &self,
        wk: &mut Walker<'_>,
        history: &[usize],
        counts: &[u32],
    ) -> (Vec<usize>, Vec<f64>) {
        let samples: Vec<Vec<usize>> = self
            .samples(wk, history, counts)
            .into_iter()
            .map(|s| s.0)
            .collect();
        let mut sum: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for s in &samples {
            let mut seen = vec![0usize; counts.len()];
            for (t, &o) in s.iter().enumerate() {
                *sum.entry((o, seen[o])).or_insert(0.0) += t as f64;
                seen[o] += 1;
            }
        }
        let mut items: Vec<((usize, usize), f64)> = sum.into_iter().collect();
        items.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let seq: Vec<usize> = items.iter().map(|e| e.0 .0).collect();
        let probs = Model::choice_scores(wk, &seq);
        (seq, probs)
    }

    /// The most likely next object, then `rest` after it (so the plan starts where the choice
    /// model is most sure).
    pub(crate) fn mode_then(
        &self,
        history: &[usize],
        counts: &[u32],
        layout: Option<&Layout>,
        rest: RestPlan,
    ) -> (Vec<usize>, Vec<f64>) {
        let mut wk = self.choice.walker(history, counts, layout);
        if counts.iter().filter(|&&c| c > 0).count() >= 2 {
            let mut d = Vec::new();
            wk.distribution(&mut d);
            // The most likely; ties to the lower index (as `next` sorts).
            if let Some(&(o, p)) = d
                .iter()
                .reduce(|best, e| if e.1 > best.1 { e } else { best })
            {
                wk.advance(o);
                wk.commit();
                let mut h = history.to_vec();
                h.push(o + 1);
                let mut c = counts.to_vec();
                c[o] -= 1;
                let (mut seq, mut probs) = rest(self, &mut wk, &h, &c);
                seq.insert(0, o);
                probs.insert(0, p);
                return (seq, probs);
            }
        }
        rest(self, &mut wk, history, counts)
    }

    /// The order that agrees with the most training orders on who comes first (a Kemeny order,
    /// found by moving one object at a time from the frequency order while that gains
    /// agreement), copies kept together. Best for Kendall tau; easy to tell from people, who
    /// disagree with each other on many pairs.
    pub(crate) fn consensus_order(
        &self,
        wk: &mut Walker<'_>,
        _history: &[usize],
        counts: &[u32],
    ) -> (Vec<usize>, Vec<f64>) {
        let mut objs: Vec<usize> = self
            .fallback
            .iter()
            .copied()
            .filter(|&o| counts.get(o).is_some_and(|&k| k > 0))
            .collect();
        loop {
            let mut best = (1e-12, 0, 0);
            for from in 0..objs.len() {
                let x = objs[from];
                let mut gain = 0.0;
                for (to, &y) in objs[..from].iter().enumerate().rev() {
                    gain += self.choice.lead(x, y);
                    if gain > best.0 {
                        best = (gain, from, to);
                    }
                }
                gain = 0.0;
                for (to, &y) in objs.iter().enumerate().skip(from + 1) {
                    gain += self.choice.lead(y, x);
                    if gain > best.0 {
                        best = (gain, from, to);
                    }
                }
            }
            if best.0 <= 1e-12 {
                break;
            }
            let x = objs.remove(best.1);
            objs.insert(best.2, x);
        }
        let seq: Vec<usize> = objs
            .iter()
            .flat_map(|&o| std::iter::repeat_n(o, counts[o] as usize))
            .collect();
        let probs = Model::choice_scores(wk, &seq);
        (seq, probs)
    }

    /// The drawn order (of the [`crate::Sampling::draws`]) that agrees most with the others on who comes first:
    /// a real-looking order near the centre of the distribution.
    pub(crate) fn medoid_order(
        &self,
        wk: &mut Walker<'_>,
        history: &[usize],
        counts: &[u32],
    ) -> (Vec<usize>, Vec<f64>) {
        let samples = self.samples(wk, history, counts);
        let n = counts.len();
        let objs: Vec<usize> = (0..n).filter(|&o| counts[o] > 0).collect();
        let k = objs.len();
        let mut local = vec![usize::MAX; n];
        for (l, &o) in objs.iter().enumerate() {
            local[o] = l;
        }
        // Each sample's objects (local indices) by first appearance, those it lacks after
        // them: `a` precedes `b` in a sample when `a` comes first in this list and appears.
        let mut firsts: Vec<(Vec<usize>, usize)> = Vec::with_capacity(samples.len());
        for (s, _) in &samples {
            let mut seen = vec![false; k];
            let mut list = Vec::with_capacity(k);
            for &o in s {
                let l = local[o];
                if l < k && !seen[l] {
                    seen[l] = true;
                    list.push(l);
                }
            }
            let appeared = list.len();
            list.extend((0..k).filter(|&l| !seen[l]));
            firsts.push((list, appeared));
        }
        // m[i][j] = samples in which i comes before j (each pair of a sample once: the first
        // `appeared` of its list, each before all that follow it).
        let mut m = vec![0u32; k * k];
        for (list, appeared) in &firsts {
            for (x, &a) in list[..*appeared].iter().enumerate() {
                let row = &mut m[a * k..(a + 1) * k];
                for &b in &list[x + 1..] {
                    row[b] += 1;
                }
            }
        }
        // A sample's score sums m over its pairs.
        let mut best = (0u64, usize::MAX);
        for (s, (list, appeared)) in firsts.iter().enumerate() {
            let mut score = 0u64;
            for (x, &a) in list[..*appeared].iter().enumerate() {
                let row = &m[a * k..(a + 1) * k];
                score += list[x + 1..].iter().map(|&b| row[b] as u64).sum::<u64>();
            }
            if best.1 == usize::MAX || score > best.0 {
                best = (score, s);
            }
        }
        samples.into_iter().nth(best.1).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use crate::method::Method;
    use crate::model::tests::{strings, toy};
    use crate::Model;

    #[test]
    fn choice_plans_carry_the_model_probability_of_every_step() {
        let m = Model::builtin();
        let items = strings(&[
            "003 cracker box",
            "004 sugar box",
            "013 apple",
            "013 apple",
            "101 bread",
        ]);
        for method in Method::ALL.into_iter().filter(|m| m.uses_choice()) {
            let plan = m.plan_with(method, &[], &items);
            assert_eq!(plan.scores.len(), items.len(), "{method}");
            assert!(
                plan.scores.iter().all(|p| *p > 0.0 && *p <= 1.0),
                "{method}: {:?}",
                plan.scores
            );
        }
    }

    #[test]
    fn consensus_follows_the_majority_of_pairs_with_copies_together() {
        let m = toy();
        let items = strings(&["plum", "can", "box", "can"]);
        let plan = m.plan_with(Method::ChoiceConsensus, &[], &items);
        assert_eq!(plan.objects, strings(&["box", "can", "can", "plum"]));
        // After a deviation, the consensus of what is left.
        let rest = m.plan_with(
            Method::ChoiceConsensus,
            &strings(&["plum"]),
            &strings(&["can", "box"]),
        );
        assert_eq!(rest.objects, strings(&["box", "can"]));
    }

    #[test]
    fn sampled_plans_depend_only_on_the_input() {
        let m = Model::builtin();
        let items = strings(&["003 cracker box", "013 apple", "101 bread", "004 sugar box"]);
        for method in [
            Method::ChoiceSample,
            Method::ChoiceMean,
            Method::ChoiceMedoid,
        ] {
            assert_eq!(
                m.plan_with(method, &[], &items),
                m.clone().plan_with(method, &[], &items),
                "{method}"
            );
        }
    }
}
