//! Planning with a trained [`Model`]: the rest of an order ([`Model::plan`]) and the
//! distribution over the next object ([`Model::next`]), by [`Method`].
//!
//! Names go in and out; inside, objects are catalog indices, states are `index + 1` (`0` =
//! `start`) and what is left is a count per object. The chain methods and `choice` run the beam
//! search of [`crate::beam`] over a step model (the chain's first transition level, or the
//! choice model's distribution); `frequency` is the same search over the fallback order; the
//! other `choice_*` plans are drawn from the choice model (the private module `choice_plans`).
//! Every plan is deterministic. Names the model never saw are appended last, in the order given,
//! with score 0; a placed name it never saw counts as `start`.

use crate::beam::{self, Ctx, Search, Stepper};
use crate::chain::{Chain, LevelScratch, START};
use crate::choice::LaidOut;
use crate::choice_plans::seeded;
use crate::layout::{Layout, OnTable};
use crate::method::{Method, UnknownMethod};
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// A planned rest of an order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub objects: Vec<String>,
    /// The model's probability of each step (0 for objects appended by the fallback).
    pub scores: Vec<f64>,
}

/// The chain as a step model.
struct ChainStepper<'a> {
    chain: &'a Chain,
    max_levels: usize,
    scratch: LevelScratch,
}

impl Stepper for ChainStepper<'_> {
    fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        self.chain.first_level(
            ctx.last,
            ctx.remaining,
            self.max_levels,
            &mut self.scratch,
            out,
        );
    }
}

/// Fallback-order stepper: the `frequency` baseline as a degenerate search.
struct OrderStepper<'a>(&'a [usize]);

impl Stepper for OrderStepper<'_> {
    fn step(&mut self, ctx: &Ctx, out: &mut Vec<(usize, f64)>) {
        out.clear();
        if let Some(&o) = self.0.iter().find(|&&o| ctx.remaining[o] > 0) {
            out.push((o, 1.0));
        }
    }
}

impl Model {
    /// Every planning method ([`Method::ALL`]); each model plans with all of them.
    pub fn methods(&self) -> &'static [Method] {
        &Method::ALL
    }

    /// Plans the rest of an order. `placed` = what is already in the box, in order (may be
    /// empty); `remaining` = items still to pack (canonical names, repeats = copies).
    /// Deterministic; `plan(m, &[], items)` is the full plan; for `beam3` the chunk position
    /// continues from `placed.len()`. Objects the model never saw are appended last, in the
    /// order given, with score 0. `method` is a name of [`Method`]; any other is an error.
    pub fn plan(
        &self,
        method: &str,
        placed: &[String],
        remaining: &[String],
    ) -> Result<Plan, UnknownMethod> {
        Ok(self.plan_with(method.parse()?, placed, remaining))
    }

    /// [`Model::plan`] with a parsed method.
    pub fn plan_with(&self, method: Method, placed: &[String], remaining: &[String]) -> Plan {
        self.plan_on(method, placed, remaining, &[])
    }

    /// [`Model::plan_with`] on a known table: where the order's objects lie, as (name,
    /// horizontal position from the box's centre), one per copy, placed or not
    /// ([`crate::layout`]). An empty table plans as [`Model::plan_with`] does, bit for bit.
    pub fn plan_on(
        &self,
        method: Method,
        placed: &[String],
        remaining: &[String],
        table: &[OnTable],
    ) -> Plan {
        let (history, counts, unknown) = self.encode(placed, remaining);
        let layout = Layout::of_table(&self.catalog, table);
        let (idx, mut scores) = self.plan_indices(method, &history, &counts, layout.as_ref());
        let mut objects: Vec<String> = idx.iter().map(|&i| self.catalog.names[i].clone()).collect();
        for u in unknown {
            objects.push(u);
            scores.push(0.0);
        }
        Plan { objects, scores }
    }

    /// [`Model::plan`] on catalog indices: `history` in states (`0` = `start`), `counts` per
    /// object. Returns the objects and the probability of each step.
    pub fn plan_indices(
        &self,
        method: Method,
        history: &[usize],
        counts: &[u32],
        layout: Option<&Layout>,
    ) -> (Vec<usize>, Vec<f64>) {
        let w = self.params.beam_width;
        let (search, mut stepper): (Search, Box<dyn Stepper + '_>) = match method {
            Method::ChoiceSample => {
                return self.sample_order(
                    history,
                    counts,
                    layout,
                    &mut seeded(history, counts, self.trained(), self.salt(0)),
                )
            }
            Method::ChoiceMean => {
                return self.mode_then(history, counts, layout, Model::mean_order)
            }
            Method::ChoiceMedoid => {
                return self.mode_then(history, counts, layout, Model::medoid_order)
            }
            Method::ChoiceConsensus => {
                return self.mode_then(history, counts, layout, Model::consensus_order)
            }
            Method::Greedy | Method::BeamN | Method::Beam3 => (
                Search {
                    width: if method == Method::Greedy { 1 } else { w },
                    chunk: (method == Method::Beam3).then_some(self.params.chunk),
                },
                Box::new(ChainStepper {
                    chain: &self.chain,
                    max_levels: self.params.max_levels,
                    scratch: LevelScratch::default(),
                }),
            ),
            Method::Choice => (
                Search {
                    width: w,
                    chunk: None,
                },
                Box::new(LaidOut {
                    model: &self.choice,
                    layout,
                }),
            ),
            Method::Frequency => (
                Search {
                    width: 1,
                    chunk: None,
                },
                Box::new(OrderStepper(&self.fallback)),
            ),
        };
        beam::plan(stepper.as_mut(), search, history, counts, &self.fallback)
    }

    /// The method's probabilities for the next object (distinct objects left, best first, ties
    /// by name), or `None` for a method without probabilities (`frequency`). For the chain
    /// methods these are the first level's probabilities renormalised over what is left (empty
    /// when no level reaches anything left); Beam-3 starts from `start` at a chunk boundary.
    /// Every `choice_*` method answers with the choice model's distribution.
    pub fn next(
        &self,
        method: &str,
        placed: &[String],
        remaining: &[String],
    ) -> Result<Option<Vec<(String, f64)>>, UnknownMethod> {
        Ok(self.next_with(method.parse()?, placed, remaining))
    }

    /// [`Model::next`] with a parsed method.
    pub fn next_with(
        &self,
        method: Method,
        placed: &[String],
        remaining: &[String],
    ) -> Option<Vec<(String, f64)>> {
        self.next_on(method, placed, remaining, &[])
    }

    /// [`Model::next_with`] on a known table (as [`Model::plan_on`]).
    pub fn next_on(
        &self,
        method: Method,
        placed: &[String],
        remaining: &[String],
        table: &[OnTable],
    ) -> Option<Vec<(String, f64)>> {
        let (history, counts, _) = self.encode(placed, remaining);
        let layout = Layout::of_table(&self.catalog, table);
        self.next_indices(method, &history, &counts, layout.as_ref())
            .map(|d| {
                d.into_iter()
                    .map(|(o, p)| (self.catalog.names[o].clone(), p))
                    .collect()
            })
    }

    /// [`Model::next`] on catalog indices.
    pub fn next_indices(
        &self,
        method: Method,
        history: &[usize],
        counts: &[u32],
        layout: Option<&Layout>,
    ) -> Option<Vec<(usize, f64)>> {
        let total = history.len() + counts.iter().map(|&c| c as usize).sum::<usize>();
        let mut last = history.last().copied().unwrap_or(START);
        let last2 = if history.len() >= 2 {
            history[history.len() - 2]
        } else {
            START
        };
        if method == Method::Beam3 && history.len().is_multiple_of(self.params.chunk.max(1)) {
            last = START;
        }
        let mut packed = vec![0u32; counts.len()];
        for &h in history {
            if h != START && h - 1 < packed.len() {
                packed[h - 1] += 1;
            }
        }
        let ctx = Ctx {
            last,
            last2,
            placed: history.len(),
            total,
            remaining: counts,
            start_remaining: counts,
            start_packed: &packed,
        };
        let mut out = Vec::new();
        if method.uses_chain() {
            self.chain.first_level(
                last,
                counts,
                self.params.max_levels,
                &mut LevelScratch::default(),
                &mut out,
            );
            let z: f64 = out.iter().map(|e| e.1).sum();
            out.iter_mut().for_each(|e| e.1 /= z);
        } else if method.uses_choice() {
            self.choice.distribution(&ctx, layout, &mut out);
        } else {
            return None;
        }
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        Some(out)
    }

    /// (history states, remaining counts, unknown remaining names in input order).
    fn encode(
        &self,
        placed: &[String],
        remaining: &[String],
    ) -> (Vec<usize>, Vec<u32>, Vec<String>) {
        let history = placed
            .iter()
            .map(|p| self.catalog.get(p).map_or(START, |i| i + 1))
            .collect();
        let mut counts = vec![0u32; self.catalog.len()];
        let mut unknown = Vec::new();
        for r in remaining {
            match self.catalog.get(r) {
                Some(i) => counts[i] += 1,
                None => unknown.push(r.clone()),
            }
        }
        (history, counts, unknown)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::tests::{strings, toy};

    #[test]
    fn every_method_plans_each_item_once_and_appends_unknown_names() {
        let m = toy();
        for &method in m.methods() {
            let p = m.plan_with(
                method,
                &[],
                &strings(&["plum", "can", "box", "can", "mystery"]),
            );
            assert_eq!(p.objects.len(), 5, "{method}");
            assert_eq!(p.objects[4], "mystery");
            let mut sorted = p.objects.clone();
            sorted.sort();
            assert_eq!(sorted, strings(&["box", "can", "can", "mystery", "plum"]));
            assert_eq!(p.scores.len(), 5);
            assert_eq!(p.scores[4], 0.0);
            assert_eq!(
                m.plan(method.name(), &[], &strings(&["plum", "can", "box"])),
                Ok(m.plan_with(method, &[], &strings(&["plum", "can", "box"])))
            );
        }
    }

    #[test]
    fn beam_n_finds_the_likelier_order_and_beam3_continues_a_chunk() {
        let m = toy();
        let p = m
            .plan("beamN", &[], &strings(&["plum", "can", "box"]))
            .unwrap();
        // box (0.75), plum (0.5), can (1.0) beats box, can (0.5), plum (0.5).
        assert_eq!(p.objects, strings(&["box", "plum", "can"]));
        let rest = m
            .plan("beam3", &strings(&["box"]), &strings(&["plum", "can"]))
            .unwrap();
        assert_eq!(rest.objects, strings(&["plum", "can"]));
    }

    #[test]
    fn an_unknown_method_is_an_error_not_another_plan() {
        let m = toy();
        let e = m.plan("nope", &[], &strings(&["box"])).unwrap_err();
        assert_eq!(e.name, "nope");
        assert!(e.to_string().contains(&Method::names()), "{e}");
        assert!(m.next("Beam3", &[], &strings(&["box"])).is_err());
    }

    #[test]
    fn next_step_distributions_sum_to_one_except_for_frequency() {
        let m = toy();
        let next = m
            .next("greedy", &strings(&["box"]), &strings(&["plum", "can"]))
            .unwrap()
            .unwrap();
        assert!((next.iter().map(|e| e.1).sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(m
            .next("frequency", &[], &strings(&["can"]))
            .unwrap()
            .is_none());
    }
}
