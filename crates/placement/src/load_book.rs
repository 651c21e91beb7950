//! Estimated static loads on the objects in the box, kept across the placements of an episode: a
//! new object's weight is shared among what it rests on and passed down the support graph.

use cell_world::cell::{Cell, GRAVITY};
use cell_world::loads;

/// Object `obj`'s weight (N).
pub(crate) fn weight_of(cell: &Cell, obj: usize) -> f64 {
    cell.objects[obj].spec.mass * GRAVITY
}

/// Estimated static loads, kept across placements of an episode.
#[derive(Debug, Clone, Default)]
pub struct LoadBook {
    /// For each placed object (cell index), the objects it rests on and the share of its load each
    /// carries.
    supports: Vec<(usize, Vec<(usize, f64)>)>,
    /// Estimated weight (N) resting on each object.
    load: Vec<(usize, f64)>,
}

impl LoadBook {
    /// The loads as the pile carries them now, from the contact forces of the cell's last step:
    /// each placed object rests on those it pushes down, each carrying the share of the force
    /// it passes on, and the weight on each is what presses on it from above.
    pub fn from_contacts(cell: &Cell, placed: &[usize]) -> LoadBook {
        let mut book = LoadBook::default();
        for &j in placed {
            let pushes: Vec<(usize, f64)> = placed
                .iter()
                .filter(|&&i| i != j)
                .map(|&i| (i, loads::downward_force(cell, i, j)))
                .filter(|&(_, f)| f > 0.01)
                .collect();
            let load = loads::load_on(cell, j);
            let through = cell.objects[j].spec.mass * GRAVITY + load;
            let supports = pushes
                .into_iter()
                .map(|(i, f)| (i, (f / through.max(1e-9)).min(1.0)))
                .collect();
            book.supports.push((j, supports));
            if load > 0.0 {
                book.load.push((j, load));
            }
        }
        book
    }

    fn supports_of(&self, i: usize) -> &[(usize, f64)] {
        self.supports
            .iter()
            .find(|(o, _)| *o == i)
            .map_or(&[], |(_, s)| s.as_slice())
    }

    /// Estimated weight (N) on object i.
    pub fn load(&self, i: usize) -> f64 {
        self.load
            .iter()
            .find(|(o, _)| *o == i)
            .map_or(0.0, |(_, l)| *l)
    }

    /// Adds `w` newtons onto object `i` and everything under it; returns the per-object additions.
    pub(crate) fn spread(
        &self,
        supports: &[(usize, f64)],
        w: f64,
        out: &mut Vec<(usize, f64)>,
        depth: usize,
    ) {
        if depth > 32 {
            return;
        }
        for &(o, share) in supports {
            let add = w * share;
            match out.iter_mut().find(|(x, _)| *x == o) {
                Some(e) => e.1 += add,
                None => out.push((o, add)),
            }
            self.spread(self.supports_of(o), add, out, depth + 1);
        }
    }

    pub(crate) fn commit(&mut self, obj: usize, supports: Vec<(usize, f64)>, w: f64) {
        let mut adds = Vec::new();
        self.spread(&supports, w, &mut adds, 0);
        for (o, a) in adds {
            match self.load.iter_mut().find(|(x, _)| *x == o) {
                Some(e) => e.1 += a,
                None => self.load.push((o, a)),
            }
        }
        self.supports.push((obj, supports));
    }

    /// Takes back [`LoadBook::commit`] of `obj` (weight `w`): it has left the box.
    pub(crate) fn remove(&mut self, obj: usize, w: f64) {
        let Some(k) = self.supports.iter().position(|(o, _)| *o == obj) else {
            return;
        };
        let (_, supports) = self.supports.remove(k);
        let mut adds = Vec::new();
        self.spread(&supports, w, &mut adds, 0);
        for (o, a) in adds {
            if let Some(e) = self.load.iter_mut().find(|(x, _)| *x == o) {
                e.1 = (e.1 - a).max(0.0);
            }
        }
    }
}
