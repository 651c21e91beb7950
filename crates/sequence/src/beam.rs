//! Modified beam search over any next-step model: greedy (width 1), Beam-N (no length limit)
//! and Beam-3 (chunks of at most 3 objects, each chunk restarting from `start`).
//!
//! At each step every beam is extended by each object still to pack that its step model offers
//! (for the chain: the lowest transition level that offers any, see [`crate::chain`]). Beams that
//! can still grow are preferred over beams that cannot; among them the `width` most likely are
//! kept. Ties are broken by the object sequence (lower catalog indices first, i.e. alphabetical
//! names), so the search is deterministic. The most likely complete beam wins.
//!
//! **Fallback.** A beam that cannot grow (no level reaches any object left) keeps its objects.
//! For Beam-3 the next chunk then restarts from `start`; otherwise, and when even `start` reaches
//! nothing left, the remaining objects are appended in the fallback order (the model's mean
//! position in training, then name) with score 0.

use crate::chain::START;
use std::cmp::Ordering;

/// What a step model sees: where the beam is and what is left.
#[derive(Debug, Clone, Copy)]
pub struct Ctx<'a> {
    /// The last packed state (`START` at the beginning or after a Beam-3 restart).
    pub last: usize,
    /// The state before that (`START` if none).
    pub last2: usize,
    /// Objects packed so far in the whole order.
    pub placed: usize,
    /// Size of the whole order (placed + remaining, copies counted).
    pub total: usize,
    /// Copies left per object index.
    pub remaining: &'a [u32],
    /// Copies left per object index when this search began ...
    pub start_remaining: &'a [u32],
    /// ... and copies packed then: see [`Ctx::packed`].
    pub start_packed: &'a [u32],
}

impl Ctx<'_> {
    /// Copies of object `j` packed so far in the whole order.
    #[inline]
    pub fn packed(&self, j: usize) -> u32 {
        let base = self.start_packed.get(j).copied().unwrap_or(0);
        let before = self.start_remaining.get(j).copied().unwrap_or(0);
        base + before.saturating_sub(self.remaining.get(j).copied().unwrap_or(0))
    }
}

/// A next-step model: fills `out` with (object index, probability > 0) over objects with
/// `remaining > 0`, in any deterministic order; empty when it offers nothing.
pub trait Stepper {
    fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>);
}

/// Search settings.
#[derive(Debug, Clone, Copy)]
pub struct Search {
    pub width: usize,
    /// `Some(3)` for Beam-3: chunks of at most this many objects, each from `start`.
    pub chunk: Option<usize>,
}

#[derive(Clone, Default)]
struct Beam {
    seq: Vec<usize>,
    probs: Vec<f64>,
    logp: f64,
    counts: Vec<u32>,
    last: usize,
    last2: usize,
    frozen: bool,
}

fn cmp_beams(a: &Beam, b: &Beam) -> Ordering {
    a.frozen
        .cmp(&b.frozen)
        .then(b.logp.partial_cmp(&a.logp).unwrap_or(Ordering::Equal))
        .then_with(|| a.seq.cmp(&b.seq))
}

/// Plans the rest of an order.
///
/// `history` = states already packed (object index + 1), `remaining` = copies left per object,
/// `fallback` = object indices in fallback order (every object index at least once).
/// Returns (object indices, step probabilities); objects appended by the fallback score 0.
pub fn plan(
    stepper: &mut dyn Stepper,
    search: Search,
    history: &[usize],
    remaining: &[u32],
    fallback: &[usize],
) -> (Vec<usize>, Vec<f64>) {
    let total_left: usize = remaining.iter().map(|&c| c as usize).sum();
    let total = history.len() + total_left;
    let mut counts = remaining.to_vec();
    let mut packed = vec![0u32; remaining.len()];
    for &h in history {
        if h != START && h - 1 < packed.len() {
            packed[h - 1] += 1;
        }
    }
    let mut seq = Vec::with_capacity(total_left);
    let mut probs = Vec::with_capacity(total_left);
    let mut last = history.last().copied().unwrap_or(START);
    let mut last2 = if history.len() >= 2 {
        history[history.len() - 2]
    } else {
        START
    };
    let width = search.width.max(1);
    let mut left = total_left;
    let mut pool = Pool::default();
    while left > 0 {
        let placed = history.len() + seq.len();
        let steps = match search.chunk {
            Some(c) => {
                let c = c.max(1);
                if placed.is_multiple_of(c) {
                    last2 = START;
                    last = START;
                }
                (c - placed % c).min(left)
            }
            None => left,
        };
        let (s, p, grew) = search_chunk(
            &mut pool, stepper, width, steps, last, last2, placed, total, &counts, &packed,
        );
        for &o in &s {
            counts[o] -= 1;
            packed[o] += 1;
        }
        left -= s.len();
        if let Some(&o) = s.last() {
            last2 = if s.len() >= 2 {
                s[s.len() - 2] + 1
            } else {
                last
            };
            last = o + 1;
        }
        let restarted_from_start = last == START;
        seq.extend(s);
        probs.extend(p);
        if !grew {
            // Stuck. Beam-3 restarts from start once; from start, or without chunks, fall back.
            let chunked_retry = search.chunk.is_some() && !restarted_from_start && left > 0;
            if chunked_retry {
                let (s2, p2, _) = search_chunk(
                    &mut pool,
                    stepper,
                    width,
                    search.chunk.unwrap_or(1).min(left),
                    START,
                    START,
                    history.len() + seq.len(),
                    total,
                    &counts,
                    &packed,
                );
                if !s2.is_empty() {
                    for &o in &s2 {
                        counts[o] -= 1;
                        packed[o] += 1;
                    }
                    left -= s2.len();
                    last2 = if s2.len() >= 2 {
                        s2[s2.len() - 2] + 1
                    } else {
                        START
                    };
                    last = s2[s2.len() - 1] + 1;
                    seq.extend(s2);
                    probs.extend(p2);
                    continue;
                }
            }
            for &o in fallback {
                while counts.get(o).is_some_and(|&c| c > 0) {
                    counts[o] -= 1;
                    seq.push(o);
                    probs.push(0.0);
                }
            }
            break;
        }
    }
    (seq, probs)
}

/// One beam search of up to `steps` objects. Returns the best beam's objects and step
/// probabilities, and whether it made all `steps` steps. Beams are recycled between steps, so a
/// search allocates only at its first steps.
#[allow(clippy::too_many_arguments)]
fn search_chunk(
    pool: &mut Pool,
    stepper: &mut dyn Stepper,
    width: usize,
    steps: usize,
    last: usize,
    last2: usize,
    placed: usize,
    total: usize,
    counts: &[u32],
    packed: &[u32],
) -> (Vec<usize>, Vec<f64>, bool) {
    let Pool {
        beams,
        next,
        spare,
        dist,
        children,
        frozen,
    } = pool;
    spare.append(beams);
    spare.append(next);
    let mut first = spare.pop().unwrap_or_default();
    first.seq.clear();
    first.probs.clear();
    first.counts.clear();
    first.counts.extend_from_slice(counts);
    first.logp = 0.0;
    first.last = last;
    first.last2 = last2;
    first.frozen = false;
    beams.push(first);
    for _ in 0..steps {
        children.clear();
        frozen.clear();
        for (bi, b) in beams.iter_mut().enumerate() {
            if b.frozen {
                frozen.push(bi);
                continue;
            }
            let ctx = Ctx {
                last: b.last,
                last2: b.last2,
                placed: placed + b.seq.len(),
                total,
                remaining: &b.counts,
                start_remaining: counts,
                start_packed: packed,
            };
            stepper.step(&ctx, dist);
            dist.retain(|&(o, p)| p > 0.0 && b.counts[o] > 0);
            if dist.is_empty() {
                b.frozen = true;
                frozen.push(bi);
            }
            for &(o, p) in dist.iter() {
                children.push((bi, o, p, b.logp + p.ln()));
            }
        }
        if children.is_empty() {
            break;
        }
        let by_rank = |a: &(usize, usize, f64, f64), b: &(usize, usize, f64, f64)| {
            b.3.partial_cmp(&a.3)
                .unwrap_or(Ordering::Equal)
                .then_with(|| beams[a.0].seq.cmp(&beams[b.0].seq))
                .then(a.1.cmp(&b.1))
        };
        if children.len() > width {
            children.select_nth_unstable_by(width - 1, by_rank);
            children.truncate(width);
        }
        children.sort_unstable_by(by_rank);
        next.clear();
        for &(bi, o, p, lp) in children.iter() {
            let parent = &beams[bi];
            let mut b = spare.pop().unwrap_or_default();
            b.seq.clone_from(&parent.seq);
            b.probs.clone_from(&parent.probs);
            b.counts.clone_from(&parent.counts);
            b.logp = lp;
            b.last = o + 1;
            b.last2 = parent.last;
            b.frozen = false;
            b.seq.push(o);
            b.probs.push(p);
            b.counts[o] -= 1;
            next.push(b);
        }
        // Beams that cannot grow only fill places the growing ones leave.
        frozen.sort_by(|&a, &b| cmp_beams(&beams[a], &beams[b]));
        for &bi in frozen.iter() {
            if next.len() >= width {
                break;
            }
            next.push(std::mem::take(&mut beams[bi]));
        }
        std::mem::swap(beams, next);
        spare.append(next);
    }
    beams.sort_by(cmp_beams);
    let best = &beams[0];
    let grew = best.seq.len() == steps;
    (best.seq.clone(), best.probs.clone(), grew)
}

/// Buffers reused by every search step and chunk of one plan.
#[derive(Default)]
struct Pool {
    beams: Vec<Beam>,
    next: Vec<Beam>,
    spare: Vec<Beam>,
    dist: Vec<(usize, f64)>,
    /// (parent, object, probability, new log-probability)
    children: Vec<(usize, usize, f64, f64)>,
    frozen: Vec<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed table of next-step probabilities by last state, ignoring everything else.
    struct Table(Vec<Vec<(usize, f64)>>);
    impl Stepper for Table {
        fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
            out.clear();
            for &(o, p) in &self.0[ctx.last] {
                if ctx.remaining[o] > 0 {
                    out.push((o, p));
                }
            }
        }
    }

    #[test]
    fn beam_finds_a_better_sequence_than_greedy() {
        // Objects 0,1,2. start -> 0 (0.6) | 1 (0.4); 0 -> 2 (0.5) 1 (0.5); 1 -> 0 (1.0);
        // 2 -> 1 (0.1)
        let t = vec![
            vec![(0, 0.6), (1, 0.4)],
            vec![(1, 0.5), (2, 0.5)],
            vec![(0, 1.0), (2, 0.2)],
            vec![(1, 0.1)],
        ];
        let fb = [0, 1, 2];
        let rem = [1, 1, 1];
        let w1 = Search {
            width: 1,
            chunk: None,
        };
        let w5 = Search {
            width: 5,
            chunk: None,
        };
        let (g, _) = plan(&mut Table(t.clone()), w1, &[], &rem, &fb);
        // Greedy: 0 (0.6), then 1 (tie 0.5 broken by index), then 1 -> 2 (0.2): 0.06.
        assert_eq!(g, vec![0, 1, 2]);
        let (b, p) = plan(&mut Table(t.clone()), w5, &[], &rem, &fb);
        // Beam: 1 (0.4) -> 0 (1.0) -> 2 (0.5) = 0.2 beats 0,1,2 = 0.06 and 0,2,1 = 0.03.
        assert_eq!(b, vec![1, 0, 2]);
        assert!((p.iter().product::<f64>() - 0.2).abs() < 1e-12);
        // Beam-3 with history: one object already placed, chunk continues.
        let (c, _) = plan(
            &mut Table(t),
            Search {
                width: 5,
                chunk: Some(3),
            },
            &[1],
            &[0, 1, 1],
            &fb,
        );
        assert_eq!(c, vec![1, 2]); // 0.5 * 0.2 beats 0.5 * 0.1
    }

    #[test]
    fn stuck_beams_fall_back_and_unknown_copies_are_appended() {
        // start -> 0 only; nothing from 0.
        let t = vec![vec![(0, 1.0)], vec![], vec![], vec![]];
        let fb = [2, 1, 0];
        let (s, p) = plan(
            &mut Table(t.clone()),
            Search {
                width: 5,
                chunk: None,
            },
            &[],
            &[1, 2, 1],
            &fb,
        );
        assert_eq!(s, vec![0, 2, 1, 1]);
        assert_eq!(p, vec![1.0, 0.0, 0.0, 0.0]);
        let (s3, _) = plan(
            &mut Table(t),
            Search {
                width: 5,
                chunk: Some(3),
            },
            &[],
            &[2, 1, 0],
            &fb,
        );
        // 0, stuck, restart from start: 0 again, stuck from start... then fallback.
        assert_eq!(s3, vec![0, 0, 1]);
    }
}
