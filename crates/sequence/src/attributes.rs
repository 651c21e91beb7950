//! What an object *is*, from its catalog entry, as the choice model sees it: size, mass, shape
//! class, fragility; the choice model's attribute features ([`crate::choice`]) and the
//! similarity that lets an object no demonstration has shown borrow the count-table behaviour of
//! the known objects it resembles ([`Attributes::neighbours`]).
//!
//! Every attribute is a number from the catalog entry alone (`size`, `mass`, `shape`,
//! `load_limit`), so an operator who adds a product to the catalog gives the model all it needs.
//! For similarity, each object becomes a point ([`Attributes::point`]): the logs of volume,
//! mass, height, footprint and aspect (height over the footprint's side), standardised over the
//! objects the model was trained on, plus fragility and the shape class (box, can, round) as
//! 0/1 coordinates. An unseen object's neighbours are the [`NEIGHBOURS`] nearest known objects,
//! weighted by a Gaussian kernel whose width is the distance of the farthest of them.

use catalog::{ObjectSpec, Shape};

/// Known objects an unseen object borrows its behaviour from.
pub const NEIGHBOURS: usize = 4;
/// Standard gravity (N per kg), to compare masses with load limits: the cell's
/// `cell_world::cell::GRAVITY`, repeated here because this light crate does not depend on the
/// physics (keep the two equal).
const G: f64 = 9.81;

/// Shape class: what matters for packing (stacks, rolls), coarser than the collision shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShapeClass {
    /// Boxes and other flat-sided items.
    Box,
    /// Cans, bottles, mugs.
    Cylinder,
    /// Spheres and capsules: fruit, balls.
    Round,
}

/// One object's attributes, from its catalog entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attributes {
    /// Bounding-box volume (m^3).
    pub volume: f64,
    /// kg.
    pub mass: f64,
    /// Upright height (m).
    pub height: f64,
    /// Upright base area (m^2).
    pub footprint: f64,
    /// Most weight (N) that may rest on it; `None` = robust.
    pub load_limit: Option<f64>,
    pub shape: ShapeClass,
}

/// Features of [`Attributes::own`].
pub const OWN: usize = 7;

/// Coordinates of [`Attributes::point`].
pub const POINT: usize = 9;

impl Attributes {
    /// The attributes of each name's catalog entry (`None` for a name it does not list).
    pub fn of_names(names: &[String], products: &catalog::Catalog) -> Vec<Option<Attributes>> {
        names
            .iter()
            .map(|nm| products.lookup(nm).map(Attributes::from_spec))
            .collect()
    }

    pub fn from_spec(spec: &ObjectSpec) -> Attributes {
        Attributes {
            volume: spec.volume(),
            mass: spec.mass,
            height: spec.height(),
            footprint: spec.footprint(),
            load_limit: spec.load_limit,
            shape: match spec.shape {
                Shape::Box => ShapeClass::Box,
                Shape::Cylinder => ShapeClass::Cylinder,
                Shape::Sphere | Shape::Capsule => ShapeClass::Round,
            },
        }
    }

    pub fn fragile(&self) -> bool {
        self.load_limit.is_some()
    }

    /// Weight (N).
    pub fn weight(&self) -> f64 {
        self.mass * G
    }

    /// The features of what it is on its own (`a_volume` to `a_can` of
    /// [`crate::features::FEATURES`]): the logs of its volume, mass, height and footprint,
    /// fragile, round, can.
    pub fn own(&self) -> [f64; OWN] {
        [
            self.volume.ln(),
            self.mass.ln(),
            self.height.ln(),
            self.footprint.ln(),
            self.fragile() as u8 as f64,
            (self.shape == ShapeClass::Round) as u8 as f64,
            (self.shape == ShapeClass::Cylinder) as u8 as f64,
        ]
    }

    /// Would its weight exceed what `other` may carry?
    pub fn crushes(&self, other: &Attributes) -> bool {
        other.load_limit.is_some_and(|l| self.weight() > l)
    }

    /// The raw continuous coordinates (logs), before standardising.
    fn raw(&self) -> [f64; 5] {
        let tiny = 1e-9;
        [
            self.volume.max(tiny).ln(),
            self.mass.max(tiny).ln(),
            self.height.max(tiny).ln(),
            self.footprint.max(tiny).ln(),
            (self.height / self.footprint.max(tiny).sqrt())
                .max(tiny)
                .ln(),
        ]
    }

    /// A point for similarity: the 5 log coordinates standardised by `scale` (mean, sd per
    /// coordinate, from [`Scale::of`]), then fragile, box, can, round as 0/1.
    pub fn point(&self, scale: &Scale) -> [f64; POINT] {
        let r = self.raw();
        let mut p = [0.0; POINT];
        for i in 0..5 {
            p[i] = (r[i] - scale.mean[i]) / scale.sd[i];
        }
        p[5] = self.fragile() as u8 as f64;
        p[6] = (self.shape == ShapeClass::Box) as u8 as f64;
        p[7] = (self.shape == ShapeClass::Cylinder) as u8 as f64;
        p[8] = (self.shape == ShapeClass::Round) as u8 as f64;
        p
    }

    /// The known objects this one resembles: up to [`NEIGHBOURS`] (index into `known`, weight),
    /// weights summing to 1, nearest first; ties by index. Empty when nothing is known.
    pub fn neighbours(&self, known: &[Option<[f64; POINT]>], scale: &Scale) -> Vec<(usize, f64)> {
        let me = self.point(scale);
        let mut d: Vec<(f64, usize)> = known
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.map(|p| (distance2(&me, &p).sqrt(), i)))
            .collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        d.truncate(NEIGHBOURS);
        let h = d.last().map_or(1.0, |e| e.0).max(1e-6);
        let w: Vec<f64> = d.iter().map(|e| (-(e.0 / h).powi(2)).exp()).collect();
        let z: f64 = w.iter().sum();
        d.iter().zip(&w).map(|(e, &w)| (e.1, w / z)).collect()
    }
}

/// Squared Euclidean distance.
pub fn distance2(a: &[f64; POINT], b: &[f64; POINT]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

/// Mean and standard deviation of each log coordinate over a set of objects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    pub mean: [f64; 5],
    pub sd: [f64; 5],
}

impl Default for Scale {
    fn default() -> Self {
        Scale {
            mean: [0.0; 5],
            sd: [1.0; 5],
        }
    }
}

impl Scale {
    /// Over the given objects (the model's known ones); sd at least 0.05 (so a coordinate all
    /// objects share does not blow up).
    pub fn of<'a>(objects: impl Iterator<Item = &'a Attributes>) -> Scale {
        let raws: Vec<[f64; 5]> = objects.map(Attributes::raw).collect();
        if raws.is_empty() {
            return Scale::default();
        }
        let n = raws.len() as f64;
        let mut s = Scale::default();
        for i in 0..5 {
            let m = raws.iter().map(|r| r[i]).sum::<f64>() / n;
            let v = raws.iter().map(|r| (r[i] - m).powi(2)).sum::<f64>() / n;
            s.mean[i] = m;
            s.sd[i] = v.sqrt().max(0.05);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(name: &str) -> Attributes {
        let c = catalog::Catalog::builtin();
        Attributes::from_spec(c.get(name).unwrap())
    }

    #[test]
    fn a_peach_resembles_other_fruit_and_a_cereal_box_other_boxes() {
        let c = catalog::Catalog::builtin();
        let all: Vec<Attributes> = c.objects.iter().map(Attributes::from_spec).collect();
        let scale = Scale::of(all.iter());
        let known_except = |skip: &str| -> Vec<Option<[f64; POINT]>> {
            c.objects
                .iter()
                .zip(&all)
                .map(|(o, a)| (o.name != skip).then(|| a.point(&scale)))
                .collect()
        };
        let nb = of("015 peach").neighbours(&known_except("015 peach"), &scale);
        assert_eq!(nb.len(), NEIGHBOURS);
        assert!((nb.iter().map(|e| e.1).sum::<f64>() - 1.0).abs() < 1e-12);
        for (i, _) in &nb {
            assert_eq!(all[*i].shape, ShapeClass::Round, "{}", c.objects[*i].name);
        }
        let nb = of("003 cracker box").neighbours(&known_except("003 cracker box"), &scale);
        assert_eq!(all[nb[0].0].shape, ShapeClass::Box);
        assert!(nb.windows(2).all(|w| w[0].1 >= w[1].1));
    }

    #[test]
    fn heavy_items_crush_fragile_ones() {
        assert!(of("006 mustard bottle").crushes(&of("101 bread")));
        assert!(!of("012 strawberry").crushes(&of("013 apple")));
        assert!(!of("006 mustard bottle").crushes(&of("003 cracker box")));
    }
}
