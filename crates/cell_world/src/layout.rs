//! Table layouts: where an order's objects stand before the arm starts. Every object gets a slot
//! the arm reaches without sweeping over its base or the box: rings 0.36-0.685 m around the base,
//! bearings 0.5-2.4 rad to either side of the box (which is straight ahead). Footprints, grown by
//! 2.5 cm, must not overlap each other or the box (grown by 4 cm): parry3d checks them. An object
//! faces the arm (yaw = its bearing).
//!
//! [`auto`] fills the rings nearest the arm first, in seed-shuffled order; [`from_scene`] keeps the
//! arrangement of a BoxED table (whose objects lie beyond this arm) by mapping it into the same
//! rings. Both are pure: the cell turns their poses into bodies ([`crate::cell::Layout`]).

use rand::{seq::SliceRandom, SeedableRng};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::SharedShape;
use std::f64::consts::PI;

/// Innermost ring, ring spacing, number of rings, spacing of slots along a ring (m).
const RING_MIN: f64 = 0.36;
const RING_STEP: f64 = 0.025;
const RINGS: usize = 14;
const SLOT_STEP: f64 = 0.02;
/// Bearings (rad, from straight ahead) left free: the box in front, the base's back behind.
const BEARING_MIN: f64 = 0.5;
const BEARING_MAX: f64 = 2.4;
/// Clearance around every object and around the box.
const GAP: Real = 0.025;
const BOX_MARGIN: Real = 0.04;

/// An object's footprint on the table at yaw 0: half extents and where its centre is relative to
/// the body origin (x, y; m), and the farthest ring (m from the base) the arm can still pick it
/// from (a tall object must stand nearer the base: the arm reaches less high farther out).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    pub half: [f64; 2],
    pub centre: [f64; 2],
    pub max_radius: f64,
}

/// The table around the arm: its base and the box's footprint (world x, y).
#[derive(Debug, Clone)]
pub struct TableArea {
    pub base: [f64; 2],
    pub box_centre: [f64; 2],
    pub box_yaw: f64,
    /// Outer half size of the box.
    pub box_half: [f64; 2],
}

/// A pose on the table: world (x, y) and yaw, as [`crate::cell::Layout::Given`] takes them.
pub type TablePose = ([f64; 2], f64);

/// A slot: ring radius and bearing around the base.
type Slot = (f64, f64);

impl TableArea {
    /// Every slot, ring by ring.
    fn slots(&self) -> Vec<Slot> {
        let mut slots = Vec::new();
        for ring in 0..RINGS {
            let r = RING_MIN + RING_STEP * ring as f64;
            let steps = (2.0 * PI * r / SLOT_STEP) as usize;
            for s in 0..steps {
                let a = -PI + 2.0 * PI * s as f64 / steps as f64;
                if a.abs() > BEARING_MAX || a.abs() < BEARING_MIN {
                    continue;
                }
                slots.push((r, a));
            }
        }
        slots
    }

    fn pose_at(&self, (r, a): Slot) -> TablePose {
        ([self.base[0] + r * a.cos(), self.base[1] + r * a.sin()], a)
    }

    /// The object's grown footprint at `pose`, unless it touches the box or one already `taken`.
    fn fits(
        &self,
        fp: &Footprint,
        (xy, yaw): TablePose,
        taken: &[(Pose, SharedShape)],
    ) -> Option<(Pose, SharedShape)> {
        let rot = Rotation::from_rotation_z(yaw as Real);
        let c = rot * Vector::new(fp.centre[0] as Real, fp.centre[1] as Real, 0.0);
        let centre = Vector::new(xy[0] as Real + c.x, xy[1] as Real + c.y, 0.0);
        let shape = SharedShape::cuboid(fp.half[0] as Real + GAP, fp.half[1] as Real + GAP, 0.05);
        let pose = Pose::from_parts(centre, rot);
        let box_pose = Pose::from_parts(
            Vector::new(self.box_centre[0] as Real, self.box_centre[1] as Real, 0.0),
            Rotation::from_rotation_z(self.box_yaw as Real),
        );
        let box_shape = SharedShape::cuboid(
            self.box_half[0] as Real + BOX_MARGIN,
            self.box_half[1] as Real + BOX_MARGIN,
            0.05,
        );
        let hits = |p: &Pose, s: &SharedShape| {
            parry3d::query::intersection_test(&pose, shape.as_ref(), p, s.as_ref())
                .map(|r| r.intersecting)
                .unwrap_or(true)
        };
        if hits(&box_pose, &box_shape) || taken.iter().any(|(p, s)| hits(p, s)) {
            return None;
        }
        Some((pose, shape))
    }

    /// Places the objects in `order`, each in the first free slot of `slots_for(object)`.
    /// Err(index) names the first object that found none.
    fn place(
        &self,
        footprints: &[Footprint],
        order: &[usize],
        slots_for: impl Fn(usize) -> Vec<Slot>,
    ) -> Result<Vec<TablePose>, usize> {
        let mut taken = Vec::new();
        let mut out = vec![([0.0; 2], 0.0); footprints.len()];
        for &i in order {
            let found = slots_for(i).into_iter().find_map(|slot| {
                if slot.0 > footprints[i].max_radius {
                    return None;
                }
                let pose = self.pose_at(slot);
                self.fits(&footprints[i], pose, &taken).map(|t| (pose, t))
            });
            let (pose, t) = found.ok_or(i)?;
            taken.push(t);
            out[i] = pose;
        }
        Ok(out)
    }
}

/// Indices of the objects that must stand nearest the base first (tall ones: the arm reaches
/// less high farther out), then largest footprint first (so big things find room); `order`
/// decides among equal ones.
fn largest_first(footprints: &[Footprint], mut order: Vec<usize>) -> Vec<usize> {
    let area = |i: usize| {
        let [hx, hy] = footprints[i].half.map(|v| v as Real);
        (2.0 * hx) * (2.0 * hy)
    };
    let reach = |i: usize| (footprints[i].max_radius * 100.0).round() as i64;
    order.sort_by(|&a, &b| reach(a).cmp(&reach(b)).then(area(b).total_cmp(&area(a))));
    order
}

/// Greedy layout: objects (seed-shuffled, then largest first) each take the free slot nearest the
/// arm, then nearest straight ahead. Err(index) names an object that found no slot.
pub fn auto(
    area: &TableArea,
    footprints: &[Footprint],
    seed: u64,
) -> Result<Vec<TablePose>, usize> {
    let mut order: Vec<usize> = (0..footprints.len()).collect();
    order.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed));
    let order = largest_first(footprints, order);
    let mut slots = area.slots();
    slots.sort_by(|p, q| (p.0 + 0.05 * p.1.abs()).total_cmp(&(q.0 + 0.05 * q.1.abs())));
    area.place(footprints, &order, |_| slots.clone())
}

/// Maps a table arrangement (one world (x, y) per object, REP 103, any offset and scale: a BoxED
/// scene's table) into the arm's rings, keeping its order: left to right (+y to -y) becomes
/// bearing from +2.4 rad (left, beside the base) over the front to -2.4 rad (right), skipping
/// the box; near to far (+x, away from where the person stood) becomes the inner to the outer
/// ring. Each object (largest first) then takes the free slot nearest its mapped point. Err(index)
/// names an object that found no slot.
pub fn from_scene(
    area: &TableArea,
    scene: &[[f64; 2]],
    footprints: &[Footprint],
) -> Result<Vec<TablePose>, usize> {
    assert_eq!(
        scene.len(),
        footprints.len(),
        "one scene position per footprint"
    );
    let unit = |k: usize| {
        let lo = scene.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let hi = scene.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
        move |v: f64| {
            if hi - lo > 1e-6 {
                (v - lo) / (hi - lo)
            } else {
                0.5
            }
        }
    };
    let (near_far, right_left) = (unit(0), unit(1));
    let side = BEARING_MAX - BEARING_MIN;
    let targets: Vec<Slot> = scene
        .iter()
        .map(|p| {
            let s = (1.0 - right_left(p[1])) * 2.0 * side;
            let a = if s <= side {
                BEARING_MAX - s
            } else {
                -BEARING_MIN - (s - side)
            };
            let r = RING_MIN + near_far(p[0]) * RING_STEP * (RINGS - 1) as f64;
            (r, a)
        })
        .collect();
    let slots = area.slots();
    let order = largest_first(footprints, (0..scene.len()).collect());
    area.place(footprints, &order, |i| {
        let (target, _) = area.pose_at(targets[i]);
        let distance = |s: &Slot| {
            let (q, _) = area.pose_at(*s);
            (q[0] - target[0]).powi(2) + (q[1] - target[1]).powi(2)
        };
        let mut nearest = slots.clone();
        nearest.sort_by(|p, q| distance(p).total_cmp(&distance(q)));
        nearest
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box's centre (x, y) in the world frame of `urdf/cell.urdf`, 0.48 m ahead of the base.
    const BOX_CENTRE: [f64; 2] = [0.48, 0.0];

    #[test]
    fn the_box_centre_is_the_box_origin_in_the_cell_urdf() {
        let cell =
            rapier3d_urdf::urdf_rs::read_from_string(crate::cell::BUILTIN_CELL_URDF).unwrap();
        let joint = cell
            .joints
            .iter()
            .find(|j| j.name == "world_to_box")
            .unwrap();
        assert_eq!(joint.origin.xyz[..2], BOX_CENTRE);
    }

    /// The cell's table: base at the origin, the box at [`BOX_CENTRE`] (outer 0.378 x 0.26 m).
    fn area() -> TableArea {
        TableArea {
            base: [0.0, 0.0],
            box_centre: BOX_CENTRE,
            box_yaw: 0.0,
            box_half: [0.189, 0.13],
        }
    }

    fn fp(hx: f64, hy: f64) -> Footprint {
        Footprint {
            half: [hx, hy],
            centre: [0.0, 0.0],
            max_radius: 1.0,
        }
    }

    /// A BoxED-like table, 2 rows of 4 at 15 cm, 1.6 m away and in another frame's offset: a
    /// cracker box and a bleach bottle among cans and fruit.
    fn scene() -> (Vec<[f64; 2]>, Vec<Footprint>) {
        let mut xy = Vec::new();
        for row in 0..2 {
            for col in 0..4 {
                xy.push([-0.75 + 0.13 * row as f64, -1.15 - 0.15 * col as f64]);
            }
        }
        let fps = vec![
            fp(0.107, 0.082),
            fp(0.034, 0.034),
            fp(0.126, 0.051),
            fp(0.028, 0.028),
            fp(0.043, 0.043),
            fp(0.069, 0.065),
            fp(0.034, 0.034),
            fp(0.03, 0.03),
        ];
        (xy, fps)
    }

    fn bearing(p: &TablePose) -> f64 {
        p.0[1].atan2(p.0[0])
    }

    #[test]
    fn scene_layout_is_reachable_and_free() {
        let (xy, fps) = scene();
        let a = area();
        let out = from_scene(&a, &xy, &fps).unwrap();
        let mut taken = Vec::new();
        for (p, f) in out.iter().zip(&fps) {
            let r = p.0[0].hypot(p.0[1]);
            let b = bearing(p).abs();
            assert!((RING_MIN - 1e-9..=0.686).contains(&r), "radius {r}");
            assert!(
                (BEARING_MIN - 1e-9..=BEARING_MAX + 1e-9).contains(&b),
                "bearing {b}"
            );
            taken.push(a.fits(f, *p, &taken).expect("no overlap"));
        }
        assert_eq!(out, from_scene(&a, &xy, &fps).unwrap(), "deterministic");
    }

    #[test]
    fn scene_layout_keeps_left_right_and_near_far() {
        let (xy, fps) = scene();
        let out = from_scene(&area(), &xy, &fps).unwrap();
        // In each row, left (+y) to right: bearing falls, and the left half lands on the left.
        for row in 0..2 {
            let b: Vec<f64> = (0..4).map(|c| bearing(&out[4 * row + c])).collect();
            assert!(b.windows(2).all(|w| w[0] > w[1]), "row {row}: {b:?}");
            assert!(out[4 * row].0[1] > 0.0 && out[4 * row + 3].0[1] < 0.0);
        }
        // The near row (smaller x) stays nearer the arm.
        let r = |i: usize| out[i].0[0].hypot(out[i].0[1]);
        assert!((0..4).map(r).sum::<f64>() < (4..8).map(r).sum::<f64>());
    }

    #[test]
    fn a_crowded_table_reports_who_found_no_room() {
        let xy: Vec<[f64; 2]> = (0..40).map(|i| [0.0, i as f64]).collect();
        let fps = vec![fp(0.1, 0.1); 40];
        assert!(from_scene(&area(), &xy, &fps).is_err());
    }
}
