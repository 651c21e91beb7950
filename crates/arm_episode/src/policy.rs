//! Packing-order policies for tests and the bench, and the planner stand-in that plays an order
//! back ([`scripted`]).
//!
//! `random` shuffles the items with a seed; `heuristic` is a stand-in for a learnt sequence: large
//! and heavy things first, fragile things last (lightest fragile last of all).

use crate::next_object::{NextAnswer, NextObject};
use catalog::Catalog;
use rand::{seq::SliceRandom, SeedableRng};

/// Items in a seeded random order.
pub fn random(items: &[String], seed: u64) -> Vec<String> {
    let mut out = items.to_vec();
    out.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed));
    out
}

/// Robust before fragile; among each, larger first, then heavier.
pub fn heuristic(catalog: &Catalog, items: &[String]) -> Vec<String> {
    let mut out = items.to_vec();
    let key = |name: &String| {
        catalog
            .lookup(name)
            .map_or((true, 0.0, 0.0), |s| (s.is_fragile(), -s.volume(), -s.mass))
    };
    out.sort_by(|a, b| {
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    out
}

/// A planner that answers `sequence` in order, skipping what is already placed (counting copies),
/// with the rest of the sequence as its remaining order, and done at the end.
pub fn scripted(sequence: Vec<String>) -> Scripted {
    Scripted { sequence }
}

/// See [`scripted`].
#[derive(Debug, Clone)]
pub struct Scripted {
    pub sequence: Vec<String>,
}

impl NextObject for Scripted {
    fn next_object(
        &mut self,
        placed: &[String],
        _: &[[f64; 2]],
    ) -> Result<NextAnswer, crate::outcome::OrderFailure> {
        let mut left = self.sequence.clone();
        for p in placed {
            if let Some(k) = left.iter().position(|s| s == p) {
                left.remove(k);
            }
        }
        let mut left = left.into_iter();
        Ok(NextAnswer {
            object: left.next(),
            remaining: left.collect(),
        })
    }
}

/// 20 small and medium objects that fit the box together (about 60% of its volume): the bench's
/// and the hull test's episode.
pub fn twenty_small_items() -> Vec<String> {
    [
        "005 tomato soup can",
        "002 masterchef can",
        "010 potted meat can",
        "008 pudding box",
        "007 tuna fish can",
        "007 tuna fish can",
        "103 toothpaste",
        "102 toothbrush",
        "014 lemon",
        "014 lemon",
        "017 orange",
        "013 apple",
        "015 peach",
        "057 racquetball",
        "058 golf ball",
        "058 golf ball",
        "018 plum",
        "018 plum",
        "012 strawberry",
        "012 strawberry",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}
