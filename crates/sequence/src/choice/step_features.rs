//! The features of one step: each alternative's row of [`crate::features::FEATURES`], read
//! from the log tables, the step's ranks, and what the attribute features compare with.

use super::counts::{bin_of, half};
use super::ChoiceModel;
use crate::attributes::{distance2, Attributes, OWN};
use crate::features as fx;
use crate::features::{D, LAYOUT_AT};

/// The state of a step, as the features see it.
pub(super) struct StepView<'a> {
    pub(super) last: usize,
    pub(super) last2: usize,
    pub(super) x: f64,
    /// Distinct objects left (sorted by index) and their copies left.
    pub(super) alts: &'a [(usize, u32)],
    /// Rank in [0, 1] of each alternative (same order as `alts`).
    pub(super) ranks: &'a [f64],
    /// Distinct objects packed.
    pub(super) packed: &'a [usize],
    /// The layout features of each alternative, when the order's layout is known.
    pub(super) layout: Option<&'a [[f64; crate::layout::L]]>,
}

/// The feature rows of training steps, and where each step's rows start with the offset of
/// the object chosen.
#[derive(Default)]
pub(super) struct Rows {
    pub(super) feats: Vec<[f64; D]>,
    pub(super) steps: Vec<(usize, usize)>,
}

/// What the attribute features of one step compare with ([`ChoiceModel::step_attributes`]).
struct StepAttributes {
    max_volume: f64,
    max_robust_mass: f64,
    volume_rank: Vec<f64>,
    min_packed_limit: f64,
}

/// Ranks of `alts` by `key`, then index, scaled to [0, 1].
pub(super) fn ranks(alts: &[(usize, u32)], key: &[f64], out: &mut Vec<f64>) {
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

impl ChoiceModel {
    /// Features of every alternative (into `out`), from the cached log tables.
    pub(super) fn features(&self, v: &StepView, out: &mut Vec<[f64; D]>) {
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
}
