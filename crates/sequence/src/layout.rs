//! Where an order's objects lie on the table, and the choice model's layout features: how near
//! each object left is to the box and to the object taken last, as people reach for what is
//! near the box and near their hand.
//!
//! Positions are horizontal (x, y) in metres in the box's frame (its centre at 0); only
//! distances are used, so the axes' directions do not matter. Copies of an object are taken
//! nearest to the box first: the copies still on the table are the farthest ones, so a step's
//! layout follows from the copies left alone, and a plan needs nothing else to walk it.

use crate::chain::Catalog;

/// The layout features, in weight order (after the attribute features).
pub const LAYOUT_FEATURES: [&str; 2] = ["l_box_ratio", "l_hand_ratio"];
pub const L: usize = LAYOUT_FEATURES.len();

/// An object on the table: its name and horizontal position from the box's centre.
pub type OnTable = (String, [f64; 2]);

/// The positions of each object's copies (by model object index), nearest to the box first,
/// kept in one list with each copy's distance to the box (so that a step reads them).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// Object `o`'s copies are `at[first[o]..first[o + 1]]`.
    first: Vec<usize>,
    at: Vec<[f64; 2]>,
    /// Per copy: its distance to the box's centre plus [`NEAR`].
    to_box: Vec<f64>,
    /// The upper median of `to_box`: the scale of the order's distances, fixed for the
    /// order so that a step computes no statistics (a per-step median ranked equally well,
    /// in `packing eval`, at twice the plan's cost).
    scale: f64,
}

/// Added to every distance, so that touching objects do not dominate the ratios.
const NEAR: f64 = 0.05;

impl Layout {
    /// A layout of `n` objects from (object index, position) pairs; indices >= n are left out.
    pub fn new(n: usize, items: impl IntoIterator<Item = (usize, [f64; 2])>) -> Layout {
        let mut copies = vec![Vec::new(); n];
        for (o, p) in items {
            if o < n && p.iter().all(|v| v.is_finite()) {
                copies[o].push(p);
            }
        }
        for c in &mut copies {
            // Nearest first; ties by x, then y, so the order never depends on the input's.
            c.sort_by(|a, b| {
                let by_xy = a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]));
                norm(a).total_cmp(&norm(b)).then(by_xy)
            });
        }
        Layout::of_copies(&copies)
    }

    /// The layout of each object's copies, nearest to the box first, at the scale of its own
    /// distances.
    fn of_copies(copies: &[Vec<[f64; 2]>]) -> Layout {
        let mut l = Layout::at_scale(copies, 1.0);
        let mut sorted = l.to_box.clone();
        sorted.sort_unstable_by(f64::total_cmp);
        l.scale = sorted.get(sorted.len() / 2).copied().unwrap_or(1.0);
        l
    }

    /// The layout of each object's copies at a given scale.
    fn at_scale(copies: &[Vec<[f64; 2]>], scale: f64) -> Layout {
        let mut first = Vec::with_capacity(copies.len() + 1);
        first.push(0);
        let at: Vec<[f64; 2]> = copies
            .iter()
            .flat_map(|c| {
                first.push(first[first.len() - 1] + c.len());
                c.iter().copied()
            })
            .collect();
        let to_box = at.iter().map(|p| norm(p) + NEAR).collect();
        Layout {
            first,
            at,
            to_box,
            scale,
        }
    }

    /// Object `o`'s copies, nearest to the box first.
    fn copies(&self, o: usize) -> &[[f64; 2]] {
        match (self.first.get(o), self.first.get(o + 1)) {
            (Some(&a), Some(&b)) => &self.at[a..b],
            _ => &[],
        }
    }

    /// Which copy (in `at`) is `o`'s `from_last`-th copy counted from its farthest (0 = the
    /// farthest), if it has that many.
    fn copy(&self, o: usize, from_last: usize) -> Option<usize> {
        let (&a, &b) = (self.first.get(o)?, self.first.get(o + 1)?);
        (from_last < b - a).then(|| b - 1 - from_last)
    }

    /// The layout of a table of (name, position) over the objects of `catalog` (names it does
    /// not have are left out); `None` for an empty table.
    pub fn of_table(catalog: &Catalog, table: &[OnTable]) -> Option<Layout> {
        if table.is_empty() {
            return None;
        }
        let items = table
            .iter()
            .filter_map(|(name, p)| Some((catalog.get(name)?, *p)));
        Some(Layout::new(catalog.len(), items))
    }

    /// The same layout for a subset of objects (`objects[i]` becomes index `i`), at the
    /// same scale.
    pub fn restricted(&self, objects: &[usize]) -> Layout {
        let copies: Vec<Vec<[f64; 2]>> = objects.iter().map(|&o| self.copies(o).to_vec()).collect();
        Layout::at_scale(&copies, self.scale)
    }

    /// Where the next copy of `o` lies when `left` of its copies are left.
    #[cfg(test)]
    fn next_of(&self, o: usize, left: u32) -> Option<[f64; 2]> {
        Some(self.at[self.next_copy(o, left)?])
    }

    /// Which copy (in `at`) is the next of `o` when `left` of its copies are left: the
    /// nearest of those left (the `left - 1`-th from the farthest).
    fn next_copy(&self, o: usize, left: u32) -> Option<usize> {
        self.copy(o, (left as usize).checked_sub(1)?)
    }

    /// Where the hand last was: the copy of the object taken last (state `last`, 0 = none
    /// yet) taken last, when `left_of` that object copies are left (None when not known).
    fn hand(&self, last: usize, left_of: impl Fn(usize) -> u32) -> Option<[f64; 2]> {
        let o = last.checked_sub(1)?;
        Some(self.at[self.copy(o, left_of(o) as usize)?])
    }

    /// The layout features of each alternative (object, copies left), into `out`: how near
    /// it is, to the box and to the hand (where the object taken last, state `last`, lay;
    /// `left_of` an object: its copies left), against the order's scale (the median distance
    /// of its copies to the box): 1 - (d + 5 cm) / scale. Alternatives without a position get
    /// zeros, and so does a step with fewer than two positions to compare.
    pub fn features(
        &self,
        alts: impl IntoIterator<Item = (usize, u32)>,
        last: usize,
        left_of: impl Fn(usize) -> u32,
        out: &mut Vec<[f64; L]>,
    ) {
        out.clear();
        let hand = self.hand(last, left_of);
        let inv = 1.0 / self.scale;
        let mut positioned = 0;
        for (o, l) in alts {
            let mut f = [0.0; L];
            if let Some(c) = self.next_copy(o, l) {
                positioned += 1;
                f[0] = 1.0 - self.to_box[c] * inv;
                if let Some(h) = hand {
                    let p = self.at[c];
                    f[1] = 1.0 - (norm(&[p[0] - h[0], p[1] - h[1]]) + NEAR) * inv;
                }
            }
            out.push(f);
        }
        if positioned < 2 {
            out.fill([0.0; L]);
        }
    }
}

fn norm(p: &[f64; 2]) -> f64 {
    (p[0] * p[0] + p[1] * p[1]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copies_are_taken_nearest_to_the_box_first() {
        let table = [
            (0, [0.9, 0.0]),
            (0, [0.3, 0.0]),
            (1, [0.0, 0.5]),
            (2, [0.0, 0.6]),
        ];
        let l = Layout::new(3, table.into_iter().chain([(5, [0.0, 0.0])]));
        assert_eq!(l.next_of(0, 2), Some([0.3, 0.0]));
        assert_eq!(l.next_of(0, 1), Some([0.9, 0.0]));
        assert_eq!(l.hand(1, |_| 1), Some([0.3, 0.0]));
        assert_eq!(l.hand(1, |_| 2), None, "no copy of it taken yet");
        assert_eq!(l.hand(0, |_| 0), None, "nothing taken yet");
        assert_eq!(l.next_of(1, 2), None, "more copies left than it knows");
        let mut f = Vec::new();
        // Object 2 (at 0, 0.6) was taken last.
        l.features([(0, 2), (1, 1)], 3, |_| 0, &mut f);
        // Distances to the box (+ 5 cm) 0.35, 0.95, 0.55, 0.65: the scale is 0.65 (the upper
        // median). Nearer the box: object 0's copy at 0.3; nearer the hand: object 1.
        let hand0 = 0.45f64.sqrt() + 0.05;
        let want = [
            [1.0 - 0.35 / 0.65, 1.0 - hand0 / 0.65],
            [1.0 - 0.55 / 0.65, 1.0 - 0.15 / 0.65],
        ];
        for (got, want) in f.iter().zip(&want) {
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-12, "{f:?}");
            }
        }
        l.features([(0, 2)], 0, |_| 0, &mut f);
        assert_eq!(f, vec![[0.0; L]], "one alternative: nothing to compare");
    }
}
