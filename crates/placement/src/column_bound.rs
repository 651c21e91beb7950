//! A looser and cheaper bound of a position's cost than [`crate::spot::cost_bound`]'s: read from
//! tables of the height map's columns (prefix sums and range maxima along y) once per run of
//! the footprint along y, not once per sample. [`crate::candidates::best_safe`] takes it for
//! every position and makes the pass over the samples only where it cannot rule one out.

use crate::height_map::{HeightMap, Profile};
use crate::spot::{least_cost, ObjectSearch, PoseTerms, Spot};

/// How far (m) the mean gap read from prefix sums may round above the measured one.
const SUM_ROUNDING: f64 = 1e-9;

/// Per column of the map: prefix sums of height along y, and the highest height over every
/// run of 2^j cells (`max[j]`).
pub(crate) struct ColumnTables {
    ny: usize,
    prefix: Vec<f64>,
    max: Vec<Vec<f64>>,
}

impl ColumnTables {
    pub(crate) fn of(map: &HeightMap) -> ColumnTables {
        let (nx, ny) = (map.nx, map.ny);
        let mut prefix = vec![0.0; nx * (ny + 1)];
        for ix in 0..nx {
            for iy in 0..ny {
                prefix[ix * (ny + 1) + iy + 1] =
                    prefix[ix * (ny + 1) + iy] + map.height[ix * ny + iy];
            }
        }
        let mut max = vec![map.height.clone()];
        let mut width = 1;
        while 2 * width <= ny {
            let last = &max[max.len() - 1];
            let next: Vec<f64> = (0..nx * ny)
                .map(|k| match k % ny + width < ny {
                    true => last[k].max(last[k + width]),
                    false => last[k],
                })
                .collect();
            max.push(next);
            width *= 2;
        }
        ColumnTables { ny, prefix, max }
    }

    /// Sum of heights in column `ix`, rows `y0..=y1`.
    fn sum(&self, ix: usize, y0: usize, y1: usize) -> f64 {
        let row = ix * (self.ny + 1);
        self.prefix[row + y1 + 1] - self.prefix[row + y0]
    }

    /// Highest height in column `ix`, rows `y0..=y1`.
    fn max(&self, ix: usize, y0: usize, y1: usize) -> f64 {
        let level = (usize::BITS - 1 - (y1 - y0 + 1).leading_zeros()) as usize;
        let table = &self.max[level.min(self.max.len() - 1)];
        let (a, b) = (ix * self.ny + y0, ix * self.ny + y1 + 1 - (1 << level));
        table[a].max(table[b])
    }
}

/// A profile's samples as runs along y: column offset, first and last row offset, and the
/// highest underside in the run; and the sum of every sample's underside height.
pub(crate) struct Runs {
    runs: Vec<(i64, i64, i64, f64)>,
    sum_b: f64,
}

impl Runs {
    pub(crate) fn of(p: &Profile) -> Runs {
        let mut runs: Vec<(i64, i64, i64, f64)> = Vec::new();
        for s in &p.samples {
            let (mx, my) = (s.mx as i64, s.my as i64);
            match runs.last_mut() {
                Some(r) if r.0 == mx && r.2 + 1 == my => {
                    r.2 = my;
                    r.3 = r.3.max(s.b);
                }
                _ => runs.push((mx, my, my, s.b)),
            }
        }
        let sum_b = p.samples.iter().map(|s| s.b).sum();
        Runs { runs, sum_b }
    }
}

/// At most the cost at `at` (within the search's bound slack), when the weights of gap,
/// support and bump and those that grow with the resting height (base, top, above, roll) are
/// at least 0: the resting height is at least each run's highest map cell less its highest
/// underside, and the mean gap at least that height plus the mean underside less the mean map
/// height. `None` where the footprint leaves the map or the top passes the limit even so.
pub(crate) fn column_bound(
    s: &ObjectSearch,
    pose: &PoseTerms,
    at: Spot,
    (tables, runs): (&ColumnTables, &Runs),
) -> Option<f64> {
    let (nx, ny) = (s.map.nx as i64, s.map.ny as i64);
    let (mut base, mut sum_h): (f64, f64) = (0.0, 0.0);
    for &(mx, my0, my1, b) in &runs.runs {
        let (ix, y0, y1) = (at.kx + mx, at.ky + my0, at.ky + my1);
        if ix < 0 || ix >= nx || y0 < 0 || y1 >= ny {
            return None;
        }
        let (ix, y0, y1) = (ix as usize, y0 as usize, y1 as usize);
        base = base.max(tables.max(ix, y0, y1) - b);
        sum_h += tables.sum(ix, y0, y1);
    }
    if base + at.p.height > s.height_limit() {
        return None;
    }
    let n = at.p.samples.len() as f64;
    let gap = base + (runs.sum_b - sum_h) / n - SUM_ROUNDING;
    Some(least_cost(s, pose, at, base, gap))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_tables_give_the_sums_and_maxima_of_every_run() {
        let (nx, ny) = (3, 11);
        let height: Vec<f64> = (0..nx * ny)
            .map(|k| ((k * 7919) % 13) as f64 * 0.01)
            .collect();
        let map = HeightMap {
            nx,
            ny,
            origin: [0.0; 2],
            height: height.clone(),
            owner: vec![None; nx * ny],
        };
        let t = ColumnTables::of(&map);
        for ix in 0..nx {
            for y0 in 0..ny {
                for y1 in y0..ny {
                    let cells = &height[ix * ny + y0..=ix * ny + y1];
                    let max = cells.iter().fold(0.0, |m: f64, &h| m.max(h));
                    let sum: f64 = cells.iter().sum();
                    assert_eq!(t.max(ix, y0, y1), max);
                    assert!((t.sum(ix, y0, y1) - sum).abs() < 1e-12);
                }
            }
        }
    }
}
