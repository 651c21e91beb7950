//! Objects by what they are: each object's catalog attributes, their scale and similarity
//! points, and the model extended to objects no training order contains, whose count
//! features are borrowed from the known objects they resemble.

use super::counts::Cache;
use super::ChoiceModel;
use crate::attributes::{Attributes, Scale, OWN, POINT};
use crate::table::Table;

impl ChoiceModel {
    /// Object `o`'s similarity point, if it has attributes.
    pub(crate) fn point(&self, o: usize) -> Option<[f64; POINT]> {
        self.points.get(o).copied().flatten()
    }

    /// Sets each object's attributes (`None` where the catalog has no entry) and the scale
    /// of the similarity points, over the objects that have attributes.
    pub fn set_attributes(&mut self, attrs: Vec<Option<Attributes>>) {
        self.attrs = attrs;
        self.attrs.resize(self.n, None);
        // Over the trained objects (those with items), so that adding unseen ones later
        // ([`ChoiceModel::extended`]) moves no point.
        let trained = || {
            self.attrs
                .iter()
                .zip(&self.items)
                .filter(|e| *e.1 > 0)
                .filter_map(|e| e.0.as_ref())
        };
        self.scale = if trained().next().is_some() {
            Scale::of(trained())
        } else {
            Scale::of(self.attrs.iter().flatten())
        };
        self.derive_points();
    }

    /// Each object's similarity point and own attribute features, from its attributes.
    fn derive_points(&mut self) {
        let scale = self.scale;
        self.points = self
            .attrs
            .iter()
            .map(|a| a.map(|a| a.point(&scale)))
            .collect();
        self.own = self.attrs.iter().map(|a| a.map(|a| a.own())).collect();
    }

    /// Object `o`'s own attribute features ([`Attributes::own`]), if it has attributes.
    pub(crate) fn own(&self, o: usize) -> Option<[f64; OWN]> {
        let attrs = || self.attrs.get(o).copied().flatten();
        self.own
            .get(o)
            .copied()
            .flatten()
            .or_else(|| attrs().map(|a| a.own()))
    }

    /// The same model over `n + unseen.len()` objects: object `n + u` is `unseen[u]`, an object
    /// no training order contains, with those attributes. Its count features are borrowed from
    /// the known objects it resembles ([`Attributes::neighbours`]): every log table's row and
    /// column of it is the neighbours' rows and columns, averaged with their weights (its mean
    /// position likewise). The count tables get zero rows for it, so the result plans but is
    /// not for counting more orders into (or saving: the borrowed tables are not in the file).
    /// An unseen object with no neighbour (no known object has attributes) gets neutral tables.
    pub fn extended(&self, unseen: &[Attributes]) -> ChoiceModel {
        let n = self.n;
        let m = n + unseen.len();
        let bins = self.params.bins.max(1);
        // Neighbours among the trained objects only.
        let known: Vec<Option<[f64; POINT]>> = self
            .points
            .iter()
            .zip(&self.items)
            .map(|(p, &c)| p.filter(|_| c > 0))
            .collect();
        // Each object of the extended model as a mixture of known objects.
        let mix: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|o| vec![(o, 1.0)])
            .chain(unseen.iter().map(|a| a.neighbours(&known, &self.scale)))
            .collect();
        let smix = |s: usize| -> Vec<(usize, f64)> {
            if s == 0 {
                vec![(0, 1.0)]
            } else {
                mix[s - 1].iter().map(|&(o, w)| (o + 1, w)).collect()
            }
        };
        // t: old table of `blocks` blocks of rows (objects, or states when `states`).
        let ext = |t: &Table<f64>, blocks: usize, states: bool| -> Table<f64> {
            let (rows_old, rows_new) = if states { (n + 1, m + 1) } else { (n, m) };
            let mut out = Table::new(blocks * rows_new, m, 0.0);
            for b in 0..blocks {
                for r in 0..rows_new {
                    let rm = if states { smix(r) } else { mix[r].clone() };
                    for (c, cm) in mix.iter().enumerate() {
                        let mut v = 0.0;
                        for &(ro, wr) in &rm {
                            for &(co, wc) in cm {
                                v += wr * wc * t.get(b * rows_old + ro, co);
                            }
                        }
                        out.set(b * rows_new + r, c, v);
                    }
                }
            }
            out
        };
        let per_object = |t: &[f64], width: usize| -> Vec<f64> {
            let mut out = vec![0.0; m * width];
            for (o, mx) in mix.iter().enumerate() {
                for &(k, w) in mx {
                    for b in 0..width {
                        out[o * width + b] += w * t[k * width + b];
                    }
                }
            }
            out
        };
        let c = &self.cache;
        let mut e = ChoiceModel::zeros(m, &self.params);
        e.weights = self.weights;
        e.layout_weights = self.layout_weights;
        e.key = per_object(&self.key, 1);
        let mut attrs = self.attrs.clone();
        attrs.extend(unseen.iter().map(|&a| Some(a)));
        e.attrs = attrs;
        e.scale = self.scale;
        e.derive_points();
        // Copy the known counts (restrided) so that the known part of the file stays the same.
        for o in 0..n {
            e.items[o] = self.items[o];
            e.pos[o * bins..(o + 1) * bins].copy_from_slice(&self.pos[o * bins..(o + 1) * bins]);
            e.rate_pos[o * bins..(o + 1) * bins]
                .copy_from_slice(&self.rate_pos[o * bins..(o + 1) * bins]);
        }
        for (o, j, c) in self.prec.cells() {
            e.prec.set(o, j, c);
        }
        for (t, out) in [
            (&self.rate_packed, &mut e.rate_packed),
            (&self.rate_left, &mut e.rate_left),
            (&self.rate_last, &mut e.rate_last),
        ] {
            for (r, o, c) in t.cells() {
                out.set(r, o, c);
            }
        }
        for (t, out) in [(&self.next, &mut e.next), (&self.next2, &mut e.next2)] {
            for (s, o, c) in t.cells() {
                out.set(s, o, c);
            }
        }
        for (r, o, c) in self.rate_last_pos.cells() {
            let (h, s) = (r / (n + 1), r % (n + 1));
            e.rate_last_pos.set(h * (m + 1) + s, o, c);
        }
        e.cache = Cache {
            pair: ext(&c.pair, 1, false),
            next: ext(&c.next, 1, true),
            next2: ext(&c.next2, 1, true),
            pos: per_object(&c.pos, bins),
            q: per_object(&c.q, 1),
            rate: per_object(&c.rate, 1),
            rate_pos: per_object(&c.rate_pos, bins),
            rate_packed: ext(&c.rate_packed, 1, false),
            rate_left: ext(&c.rate_left, 1, false),
            rate_last: ext(&c.rate_last, 1, true),
            rate_last_pos: ext(&c.rate_last_pos, 2, true),
        };
        // An object's pair log-odds with itself is 0, also for a borrowed one.
        for o in n..m {
            e.cache.pair.set(o, o, 0.0);
        }
        e
    }
}
