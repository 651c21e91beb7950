//! Lookahead: would the objects still on the table fit after a candidate placement?
//!
//! The greedy placement alone takes the best spot for the object in hand even when that is the
//! last spot a later object could use: the large flat fragile things people pack last (bread,
//! a banana, an egg carton) then find every patch of the box covered by something tall. So the
//! best few candidates are compared by a rollout: the candidate's footprint is raised to its top
//! in a copy of the height map, then every remaining object is packed there greedily as a block
//! (its bounding box in each graspable resting pose, turned 0 or 90 degrees), robust ones first
//! and larger first, fragile ones last, each at its deepest bottom-far-left window where it
//! stays under the height limit, within the arm's reach, supported like a real place (at least
//! [`MIN_SUPPORT`] of the window touching, its centre over what it touches) and within the load
//! budget of every fragile object it rests on (its whole weight on each, [`super::SAFETY`] of the
//! limit). The candidate whose rollout leaves the least volume out comes first.
//!
//! The rollout ignores the fingers and the physics, so it is optimistic; it only orders
//! candidates that already passed the real checks. Window heights come from sliding maxima (one
//! pass along y, one along x), so a rollout costs a few passes over the map per block.

use super::MIN_SUPPORT;
use std::collections::VecDeque;

/// A remaining object in one pose: its footprint in cells along x and y, its height, and the
/// first and last map column and row its footprint may cover (the gap it keeps from the walls,
/// the arm's reach in that pose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    pub cx: usize,
    pub cy: usize,
    pub height: f64,
    pub columns: (usize, usize),
    pub rows: (usize, usize),
}

/// An object still to pack: its bounding volume, weight (N), the load (N) it may carry if it is
/// fragile, and its poses.
#[derive(Debug, Clone, PartialEq)]
pub struct Pending {
    pub volume: f64,
    pub weight: f64,
    pub capacity: Option<f64>,
    pub blocks: Vec<Block>,
}

/// The box as the rollout sees it: heights (`nx` x `ny` cells, cell (ix, iy) at `ix * ny + iy`),
/// and for each cell the fragile object whose load budget what rests there draws on (an index
/// into `capacity`, the load in newtons each may still take).
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub nx: usize,
    pub ny: usize,
    pub height: Vec<f64>,
    pub carrier: Vec<Option<usize>>,
    pub capacity: Vec<f64>,
}

impl Scene {
    /// Raises `cells` ((ix, iy) map cells) to `top`; what rests there later loads `carrier`.
    pub fn raise(
        &mut self,
        cells: impl Iterator<Item = (i64, i64)>,
        top: f64,
        carrier: Option<usize>,
    ) {
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        for (ix, iy) in cells {
            if ix >= 0 && iy >= 0 && ix < nx && iy < ny {
                let k = (ix * ny + iy) as usize;
                if top > self.height[k] {
                    self.height[k] = top;
                    self.carrier[k] = carrier;
                }
            }
        }
    }
}

/// Packs `pending` greedily into `scene`, tops at most `limit`; returns the bounding volume of
/// what found no window.
pub fn left_out(mut scene: Scene, limit: f64, pending: &[Pending]) -> f64 {
    let mut order: Vec<&Pending> = pending.iter().collect();
    order.sort_by(|a, b| {
        a.capacity
            .is_some()
            .cmp(&b.capacity.is_some())
            .then(b.volume.total_cmp(&a.volume))
    });
    let mut out = 0.0;
    for p in order {
        let Some(w) = best_window(&scene, limit, p) else {
            out += p.volume;
            continue;
        };
        for &c in &w.carriers {
            scene.capacity[c] -= p.weight;
        }
        let carrier = match p.capacity {
            Some(load) => {
                scene.capacity.push(load);
                Some(scene.capacity.len() - 1)
            }
            None => w.carriers.first().copied(),
        };
        let cells = (w.a..w.a + w.block.cx)
            .flat_map(|ix| (w.b..w.b + w.block.cy).map(move |iy| (ix as i64, iy as i64)));
        scene.raise(cells, w.base + w.block.height, carrier);
    }
    out
}

/// A window found for a block: its first cell (a, b), resting height, and the fragile objects
/// it loads.
struct Window {
    block: Block,
    a: usize,
    b: usize,
    base: f64,
    carriers: Vec<usize>,
}

/// The deepest window for any of `p`'s blocks (then the farthest, then the leftmost), supported,
/// within the load budgets of what it rests on, and under `limit`.
fn best_window(scene: &Scene, limit: f64, p: &Pending) -> Option<Window> {
    let (nx, ny) = (scene.nx, scene.ny);
    let mut best: Option<Window> = None;
    for &block in &p.blocks {
        let (x0, x1) = (block.columns.0, block.columns.1.min(nx - 1));
        let (y0, y1) = (block.rows.0, block.rows.1.min(ny - 1));
        if block.cx == 0 || block.cy == 0 || x1 + 1 < x0 + block.cx || y1 + 1 < y0 + block.cy {
            continue;
        }
        let window = window_max(&scene.height, nx, ny, block.cx, block.cy);
        let wy = ny - block.cy + 1;
        for a in (x0..=x1 + 1 - block.cx).rev() {
            for b in (y0..=y1 + 1 - block.cy).rev() {
                let base = window[a * wy + b];
                if base + block.height > limit {
                    continue;
                }
                // Deeper wins; at equal depth the first found (farthest, then leftmost) stays.
                if best.as_ref().is_some_and(|w| base >= w.base - 1e-9) {
                    continue;
                }
                if let Some(carriers) = support(scene, block, a, b, base, p.weight) {
                    best = Some(Window {
                        block,
                        a,
                        b,
                        base,
                        carriers,
                    });
                }
            }
        }
    }
    best
}

/// The fragile objects a window loads, if it is supported: at least [`MIN_SUPPORT`] of it
/// touches (within 4 mm of its resting height), its centre is over what touches, and each
/// fragile object under it can take `weight` more; anything on the floor is supported.
fn support(
    scene: &Scene,
    block: Block,
    a: usize,
    b: usize,
    base: f64,
    weight: f64,
) -> Option<Vec<usize>> {
    if base < 0.003 {
        return Some(Vec::new());
    }
    let ny = scene.ny;
    let (mut n, mut lo, mut hi) = (0usize, [usize::MAX; 2], [0usize; 2]);
    let mut carriers: Vec<usize> = Vec::new();
    for ix in a..a + block.cx {
        for iy in b..b + block.cy {
            let k = ix * ny + iy;
            if scene.height[k] >= base - 0.004 {
                n += 1;
                lo = [lo[0].min(ix), lo[1].min(iy)];
                hi = [hi[0].max(ix), hi[1].max(iy)];
                if let Some(c) = scene.carrier[k] {
                    if !carriers.contains(&c) {
                        carriers.push(c);
                    }
                }
            }
        }
    }
    let (mx, my) = (2 * a + block.cx - 1, 2 * b + block.cy - 1);
    let stable = n as f64 >= MIN_SUPPORT * (block.cx * block.cy) as f64
        && 2 * lo[0] <= mx
        && mx <= 2 * hi[0]
        && 2 * lo[1] <= my
        && my <= 2 * hi[1];
    (stable && carriers.iter().all(|&c| scene.capacity[c] >= weight)).then_some(carriers)
}

/// Highest cell of every `cx` x `cy` window: entry `a * (ny - cy + 1) + b` covers cells
/// a..a + cx by b..b + cy.
fn window_max(height: &[f64], nx: usize, ny: usize, cx: usize, cy: usize) -> Vec<f64> {
    let wy = ny - cy + 1;
    let mut along_y = Vec::with_capacity(nx * wy);
    for ix in 0..nx {
        along_y.extend(sliding_max(&height[ix * ny..(ix + 1) * ny], cy));
    }
    let wx = nx - cx + 1;
    let mut out = vec![0.0; wx * wy];
    let mut column = vec![0.0; nx];
    for b in 0..wy {
        for (ix, c) in column.iter_mut().enumerate() {
            *c = along_y[ix * wy + b];
        }
        for (a, m) in sliding_max(&column, cx).into_iter().enumerate() {
            out[a * wy + b] = m;
        }
    }
    out
}

/// Maximum of every run of `w` consecutive values (a monotone queue: linear time).
fn sliding_max(values: &[f64], w: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(values.len() + 1 - w);
    let mut queue: VecDeque<usize> = VecDeque::new();
    for (i, &v) in values.iter().enumerate() {
        while queue.back().is_some_and(|&j| values[j] <= v) {
            queue.pop_back();
        }
        queue.push_back(i);
        if queue.front().is_some_and(|&j| j + w <= i) {
            queue.pop_front();
        }
        if i + 1 >= w {
            if let Some(&j) = queue.front() {
                out.push(values[j]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_maxima_cover_every_window() {
        let v = [1.0, 3.0, 2.0, 0.0, 5.0, 4.0];
        assert_eq!(sliding_max(&v, 1), v.to_vec());
        assert_eq!(sliding_max(&v, 2), vec![3.0, 3.0, 2.0, 5.0, 5.0]);
        assert_eq!(sliding_max(&v, 3), vec![3.0, 3.0, 5.0, 5.0]);
        assert_eq!(sliding_max(&v, 6), vec![5.0]);
    }

    fn block(cx: usize, cy: usize, height: f64) -> Block {
        Block {
            cx,
            cy,
            height,
            columns: (0, usize::MAX / 2),
            rows: (0, usize::MAX / 2),
        }
    }

    fn empty(nx: usize, ny: usize) -> Scene {
        Scene {
            nx,
            ny,
            height: vec![0.0; nx * ny],
            carrier: vec![None; nx * ny],
            capacity: Vec::new(),
        }
    }

    fn flat(capacity: Option<f64>) -> Pending {
        Pending {
            volume: 1.0,
            weight: 1.0,
            capacity,
            blocks: vec![block(4, 4, 0.2)],
        }
    }

    #[test]
    fn a_tall_block_in_the_middle_leaves_no_window_for_a_wide_flat_one() {
        // A 10 x 6 box; a flat fragile 4 x 6 object packed last, under a limit of 1.0.
        let (nx, ny) = (10, 6);
        let bread = Pending {
            volume: 1.0,
            weight: 1.0,
            capacity: Some(0.0),
            blocks: vec![block(4, 6, 0.3)],
        };
        let tall = |column: i64| {
            let mut s = empty(nx, ny);
            s.raise((0..ny as i64).map(|iy| (column, iy)), 0.9, None);
            s
        };
        // Standing at one end, it leaves the rest free; in the middle, no 4-wide window is left.
        assert_eq!(left_out(tall(0), 1.0, std::slice::from_ref(&bread)), 0.0);
        assert_eq!(left_out(tall(4), 1.0, std::slice::from_ref(&bread)), 1.0);
    }

    #[test]
    fn what_a_fragile_object_carries_stays_within_its_budget() {
        // Room for two side by side; a third goes on top only where the one below can take it.
        let three = |capacity| {
            vec![
                flat(Some(capacity)),
                flat(Some(capacity)),
                flat(Some(capacity)),
            ]
        };
        assert_eq!(left_out(empty(8, 4), 1.0, &three(0.5)), 1.0);
        assert_eq!(left_out(empty(8, 4), 1.0, &three(1.5)), 0.0);
        // A robust object under them carries anything.
        assert_eq!(
            left_out(empty(4, 4), 1.0, &[flat(None), flat(Some(0.0))]),
            0.0
        );
    }

    #[test]
    fn a_block_beyond_its_reach_is_left_out() {
        let mut p = flat(None);
        p.blocks[0].columns.1 = 2;
        assert_eq!(left_out(empty(8, 4), 1.0, &[p]), 1.0);
    }
}
