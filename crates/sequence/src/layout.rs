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

/// The positions of each object's copies (by model object index), nearest to the box first.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    copies: Vec<Vec<[f64; 2]>>,
}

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
        Layout { copies }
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

    /// The same layout for a subset of objects (`objects[i]` becomes index `i`).
    pub fn restricted(&self, objects: &[usize]) -> Layout {
        let copies = objects
            .iter()
            .map(|&o| self.copies.get(o).cloned().unwrap_or_default())
            .collect();
        Layout { copies }
    }

    /// Where the next copy of `o` lies when `left` of its copies are left.
    pub fn next_of(&self, o: usize, left: u32) -> Option<[f64; 2]> {
        let c = self.copies.get(o)?;
        c.get(c.len().checked_sub(left as usize)?).copied()
    }

    /// Where the hand last was: the copy of the object taken last (state `last`, 0 = none
    /// yet) taken last, when `left_of` that object copies are left (None when not known).
    fn hand(&self, last: usize, left_of: impl Fn(usize) -> u32) -> Option<[f64; 2]> {
        let o = last.checked_sub(1)?;
        let c = self.copies.get(o)?;
        c.get(c.len().checked_sub(left_of(o) as usize + 1)?)
            .copied()
    }

    /// The layout features of each alternative (object, copies left), into `out`: how much
    /// nearer it is than the alternatives' median, to the box and to the hand (where the
    /// object taken last, state `last`, lay; `left_of` an object: its copies left): 1 - (d +
    /// 5 cm) / median(d + 5 cm), the 5 cm so that touching objects do not dominate, the median
    /// the upper one of an even count. Alternatives without a position get zeros, and so does
    /// a step with fewer than two positions to compare. `scratch` is reused from step to step.
    pub fn features(
        &self,
        alts: &[(usize, u32)],
        last: usize,
        left_of: impl Fn(usize) -> u32,
        out: &mut Vec<[f64; L]>,
        scratch: &mut Scratch,
    ) {
        out.clear();
        out.resize(alts.len(), [0.0; L]);
        scratch.at.clear();
        scratch.at.extend(
            alts.iter()
                .enumerate()
                .filter_map(|(i, &(o, l))| Some((i, self.next_of(o, l)?))),
        );
        if scratch.at.len() < 2 {
            return;
        }
        nearer(scratch, norm, out, 0);
        if let Some(h) = self.hand(last, left_of) {
            nearer(scratch, |p| norm(&[p[0] - h[0], p[1] - h[1]]), out, 1);
        }
    }
}

/// What [`Layout::features`] works in: the alternatives' positions and their distances.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    at: Vec<(usize, [f64; 2])>,
    distances: Vec<f64>,
    sorted: Vec<f64>,
}

/// Writes into `out[i][col]` 1 - (d + 5 cm) / the median of d + 5 cm, over the positions
/// `scratch.at` (at least two).
fn nearer(
    scratch: &mut Scratch,
    distance: impl Fn(&[f64; 2]) -> f64,
    out: &mut [[f64; L]],
    col: usize,
) {
    scratch.distances.clear();
    scratch
        .distances
        .extend(scratch.at.iter().map(|(_, p)| distance(p) + 0.05));
    scratch.sorted.clone_from(&scratch.distances);
    let half = scratch.sorted.len() / 2;
    let (_, &mut median, _) = scratch.sorted.select_nth_unstable_by(half, f64::total_cmp);
    for (&(i, _), d) in scratch.at.iter().zip(&scratch.distances) {
        out[i][col] = 1.0 - d / median;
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
        let mut scratch = Scratch::default();
        // Object 2 (at 0, 0.6) was taken last.
        l.features(&[(0, 2), (1, 1)], 3, |_| 0, &mut f, &mut scratch);
        // Nearer the box: object 0's copy at 0.3 (object 1 at 0.5); nearer the hand: object 1.
        let hand0 = 0.45f64.sqrt() + 0.05;
        let want = [[1.0 - 0.35 / 0.55, 0.0], [0.0, 1.0 - 0.15 / hand0]];
        for (got, want) in f.iter().zip(&want) {
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-12, "{f:?}");
            }
        }
        l.features(&[(0, 2)], 0, |_| 0, &mut f, &mut scratch);
        assert_eq!(f, vec![[0.0; L]], "one alternative: nothing to compare");
    }
}
