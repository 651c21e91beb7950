//! Loads on fragile objects, from the contact forces the solver applied.
//!
//! Each step, for every fragile object f, the vertical (downward) part of the contact forces that
//! other objects exert on f is summed: `sum(impulse) / dt`, with the sign that pushes f down (the
//! box, the table and the arm do not count; the arm touches nothing). A moving average over
//! [`WINDOW`] seconds takes out the single-step spikes of impacts, and the peak of that average over
//! the episode is the object's peak load, compared with its `load_limit`.

use crate::cell::Cell;
use std::collections::VecDeque;

/// Averaging window (s) of the load.
pub const WINDOW: f64 = 0.1;

/// Peak load on one fragile object.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FragileLoad {
    /// Object id (`<name> #k`).
    pub object: String,
    /// Peak of the averaged downward contact force from objects above (N).
    pub peak_load: f64,
    /// The catalog's load limit (N).
    pub limit: f64,
}

struct Tracked {
    obj: usize,
    limit: f64,
    window: VecDeque<f64>,
    sum: f64,
    peak: f64,
}

/// Follows the load on every fragile object of a cell.
pub struct LoadMonitor {
    tracked: Vec<Tracked>,
    window_len: usize,
}

/// Downward force (N) that object `other` exerts on object `f` now (0 if none or upward).
pub fn downward_force(cell: &Cell, f: usize, other: usize) -> f64 {
    let cf = cell.objects[f].collider;
    let co = cell.objects[other].collider;
    let Some(pair) = cell.world.narrow_phase.contact_pair(cf, co) else {
        return 0.0;
    };
    if !pair.has_any_active_contact() {
        return 0.0;
    }
    // total_impulse() pushes collider2 along the normal out of collider1.
    let on_2 = pair.total_impulse();
    let on_f = if pair.collider2 == cf { on_2 } else { -on_2 };
    (-(on_f.z as f64) / cell.dt).max(0.0)
}

/// Total downward force (N) of the objects touching f from above.
pub fn load_on(cell: &Cell, f: usize) -> f64 {
    let cf = cell.objects[f].collider;
    let mut total = 0.0;
    for pair in cell.world.narrow_phase.contact_pairs_with(cf) {
        if !pair.has_any_active_contact() {
            continue;
        }
        let other = if pair.collider1 == cf {
            pair.collider2
        } else {
            pair.collider1
        };
        if cell.object_of(other).is_none() {
            continue;
        }
        let on_2 = pair.total_impulse();
        let on_f = if pair.collider2 == cf { on_2 } else { -on_2 };
        total += -(on_f.z as f64);
    }
    (total / cell.dt).max(0.0)
}

impl LoadMonitor {
    pub fn new(cell: &Cell) -> LoadMonitor {
        let tracked = cell
            .objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                o.spec.load_limit.map(|limit| Tracked {
                    obj: i,
                    limit,
                    window: VecDeque::new(),
                    sum: 0.0,
                    peak: 0.0,
                })
            })
            .collect();
        LoadMonitor {
            tracked,
            window_len: ((WINDOW / cell.dt).round() as usize).max(1),
        }
    }

    /// Reads the contact forces of the step just taken.
    pub fn update(&mut self, cell: &Cell) {
        for t in &mut self.tracked {
            let load = load_on(cell, t.obj);
            t.window.push_back(load);
            t.sum += load;
            if t.window.len() > self.window_len {
                t.sum -= t.window.pop_front().unwrap_or(0.0);
            }
            if t.window.len() == self.window_len {
                let avg = t.sum / self.window_len as f64;
                if avg > t.peak && avg > t.limit && log::log_enabled!(log::Level::Debug) {
                    let by: Vec<(&str, f64)> = (0..cell.objects.len())
                        .filter(|&o| o != t.obj)
                        .map(|o| (cell.objects[o].id.as_str(), downward_force(cell, t.obj, o)))
                        .filter(|(_, f)| *f > 0.0)
                        .collect();
                    log::debug!(
                        "t {:.3} load on {} {avg:.2} N now {load:.2}: {by:?}",
                        cell.time,
                        cell.objects[t.obj].id
                    );
                }
                t.peak = t.peak.max(avg);
            }
        }
    }

    /// Peak load of object `i` if it is fragile.
    pub fn peak(&self, cell: &Cell, i: usize) -> Option<FragileLoad> {
        self.tracked
            .iter()
            .find(|t| t.obj == i)
            .map(|t| FragileLoad {
                object: cell.objects[i].id.clone(),
                peak_load: t.peak,
                limit: t.limit,
            })
    }

    /// Peak loads of all fragile objects.
    pub fn peaks(&self, cell: &Cell) -> Vec<FragileLoad> {
        self.tracked
            .iter()
            .filter_map(|t| self.peak(cell, t.obj))
            .collect()
    }
}

/// Objects resting on object `f` (pushing it down with more than 0.01 N) now.
pub fn resting_on(cell: &Cell, f: usize) -> Vec<usize> {
    (0..cell.objects.len())
        .filter(|&o| o != f && downward_force(cell, f, o) > 0.01)
        .collect()
}

/// Objects below object `o` in the support graph (transitively), nearest first.
pub fn below(cell: &Cell, o: usize) -> Vec<usize> {
    let n = cell.objects.len();
    let mut seen = vec![false; n];
    let mut out = Vec::new();
    let mut frontier = vec![o];
    seen[o] = true;
    while let Some(x) = frontier.pop() {
        for (f, seen) in seen.iter_mut().enumerate() {
            if !*seen && downward_force(cell, f, x) > 0.01 {
                *seen = true;
                out.push(f);
                frontier.insert(0, f);
            }
        }
    }
    out
}
