//! The choice model's features: one name per weight, in weight order, and a constant for each
//! (its index, found from the name at compile time), so the fit ([`crate::choice`]), the walker
//! and the model file all read one table. A new feature is a new name here and its value in the
//! fit and the walker; a test checks the walker against the distribution for each weight alone.

/// Feature names, in weight order (the model file stores weights by these names).
pub const FEATURES: [&str; 33] = [
    "pair_mean",
    "pair_sum",
    "pair_done",
    "next",
    "next2",
    "pos",
    "same",
    "copies",
    "rank",
    "first",
    "rate",
    "rate_pos",
    "rate_packed",
    "rate_left",
    "rate_last",
    "rate_last_pos",
    "pair_min",
    "rate_left_max",
    "a_volume",
    "a_mass",
    "a_height",
    "a_footprint",
    "a_fragile",
    "a_round",
    "a_can",
    "a_largest_left",
    "a_heaviest_robust_left",
    "a_volume_rank",
    "a_crushes_left",
    "a_crushes_packed",
    "a_like_last",
    "l_box_ratio",
    "l_hand_ratio",
];
pub const D: usize = FEATURES.len();
/// Where the attribute features begin ...
pub const ATTRIBUTE_FEATURES: usize = A_VOLUME;
/// ... and the layout features ([`crate::layout::LAYOUT_FEATURES`], the last ones).
pub const LAYOUT_AT: usize = L_BOX_RATIO;
const _: () = assert!(LAYOUT_AT + crate::layout::L == D);
/// The catalog attributes of an object itself ([`crate::attributes::Attributes::own`], in
/// this order) are the features from `a_volume` to `a_can`.
const _: () = assert!(A_CAN + 1 - A_VOLUME == crate::attributes::OWN);

/// The index of feature `name` (a compile error for a name that is not a feature).
const fn index(name: &str) -> usize {
    let mut i = 0;
    while i < D {
        if same(FEATURES[i].as_bytes(), name.as_bytes()) {
            return i;
        }
        i += 1;
    }
    panic!("not a feature name")
}

const fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

pub const PAIR_MEAN: usize = index("pair_mean");
pub const PAIR_SUM: usize = index("pair_sum");
pub const PAIR_DONE: usize = index("pair_done");
pub const NEXT: usize = index("next");
pub const NEXT2: usize = index("next2");
pub const POS: usize = index("pos");
pub const SAME: usize = index("same");
pub const COPIES: usize = index("copies");
pub const RANK: usize = index("rank");
pub const FIRST: usize = index("first");
pub const RATE: usize = index("rate");
pub const RATE_POS: usize = index("rate_pos");
pub const RATE_PACKED: usize = index("rate_packed");
pub const RATE_LEFT: usize = index("rate_left");
pub const RATE_LAST: usize = index("rate_last");
pub const RATE_LAST_POS: usize = index("rate_last_pos");
pub const PAIR_MIN: usize = index("pair_min");
pub const RATE_LEFT_MAX: usize = index("rate_left_max");
pub const A_VOLUME: usize = index("a_volume");
pub const A_MASS: usize = index("a_mass");
pub const A_HEIGHT: usize = index("a_height");
pub const A_FOOTPRINT: usize = index("a_footprint");
pub const A_FRAGILE: usize = index("a_fragile");
pub const A_ROUND: usize = index("a_round");
pub const A_CAN: usize = index("a_can");
pub const A_LARGEST_LEFT: usize = index("a_largest_left");
pub const A_HEAVIEST_ROBUST_LEFT: usize = index("a_heaviest_robust_left");
pub const A_VOLUME_RANK: usize = index("a_volume_rank");
pub const A_CRUSHES_LEFT: usize = index("a_crushes_left");
pub const A_CRUSHES_PACKED: usize = index("a_crushes_packed");
pub const A_LIKE_LAST: usize = index("a_like_last");
pub const L_BOX_RATIO: usize = index("l_box_ratio");
pub const L_HAND_RATIO: usize = index("l_hand_ratio");
