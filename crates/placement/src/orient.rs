//! Orientations an object may be packed in: its stable resting poses times yaws, kept only where a
//! top-down parallel-jaw grasp can hold it.
//!
//! Resting poses are rotations from the catalog's upright (the pose objects stand in on the table):
//! - a robust box: each of its faces down (three distinct ones for a primitive cuboid, six for a
//!   mesh hull, whose opposite faces differ);
//! - a can or bottle (cylinder): upright, upside down (hulls only: a mug on its rim), and on its
//!   side when it is longer than wide (a tuna can or a mug on its side would stand on an edge);
//! - a fragile box (bread): as on the table or on a side, never on end;
//! - fruit, balls, other fragile things and what the catalog marks `upright_only` (eggs, a
//!   banana): as on the table only (a hull settles the way it lies).
//!
//! Yaws: 8 (every 45 degrees), fewer where the shape repeats itself: a primitive cuboid or lying
//! cylinder looks the same after half a turn (4 yaws), an upright cylinder or a ball after any (1),
//! a fruit's hull nearly so (2).
//!
//! Graspable: the jaws close across the narrower horizontal side of the pose (as
//! `arm_motion::grasp::plan` does), which must be at most [`MAX_JAW`]. A pose other than the table's
//! needs a regrasp (see `episode`).

use catalog::Shape;
use cell_world::cell::CellObject;
use cell_world::reach::FINGER_MAX;
use rapier3d::math::{Pose, Real, Rotation};
use std::f32::consts::{FRAC_PI_2, PI};

/// Widest side (m) the jaws can close across: the full opening less 5 mm each side.
pub const MAX_JAW: f64 = 2.0 * FINGER_MAX - 0.01;

/// One way to pack an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orientation {
    /// Resting pose (rotation from the catalog's upright, before yaw).
    pub rest: Rotation,
    /// Yaw (rad) about the box's vertical axis.
    pub yaw: f64,
    /// True when `rest` differs from the pose the object has on the table: it needs a regrasp.
    pub turned: bool,
}

/// The stable resting poses of an object, the table's first.
pub fn rests(o: &CellObject) -> Vec<Rotation> {
    let size = o.spec.size;
    let mut out = vec![Rotation::IDENTITY];
    if o.spec.upright_only {
        return out;
    }
    let fragile = o.spec.is_fragile();
    match o.spec.shape {
        // A fragile box (bread) may lie on its side, never stand on end on its smallest face.
        Shape::Box if fragile => {
            let longest = size[0].max(size[1]).max(size[2]);
            if size[0] < longest {
                out.push(Rotation::from_rotation_y(FRAC_PI_2));
                if o.from_mesh {
                    out.push(Rotation::from_rotation_y(-FRAC_PI_2));
                }
            }
            if size[1] < longest {
                out.push(Rotation::from_rotation_x(FRAC_PI_2));
                if o.from_mesh {
                    out.push(Rotation::from_rotation_x(-FRAC_PI_2));
                }
            }
        }
        _ if fragile => {}
        Shape::Box => {
            out.push(Rotation::from_rotation_y(FRAC_PI_2));
            out.push(Rotation::from_rotation_x(FRAC_PI_2));
            if o.from_mesh {
                out.push(Rotation::from_rotation_x(PI));
                out.push(Rotation::from_rotation_y(-FRAC_PI_2));
                out.push(Rotation::from_rotation_x(-FRAC_PI_2));
            }
        }
        Shape::Cylinder => {
            if o.from_mesh {
                out.push(Rotation::from_rotation_x(PI));
            }
            if size[2] > size[0].max(size[1]) {
                out.push(Rotation::from_rotation_x(FRAC_PI_2));
            }
        }
        Shape::Sphere | Shape::Capsule => {}
    }
    out
}

/// Yaws (rad) worth trying for an object in resting pose `rest`.
pub fn yaws(o: &CellObject, rest: Rotation) -> Vec<f64> {
    let eighth = std::f64::consts::FRAC_PI_4;
    let upright = (rest * rapier3d::math::Vector::Z).z.abs() > 0.99;
    let n = match (o.from_mesh, o.spec.shape) {
        // A fruit's hull is nearly round: a few yaws find where it nests.
        (true, Shape::Sphere) => 2,
        (true, _) => 8,
        (false, Shape::Sphere) => 1,
        (false, Shape::Cylinder) if upright => 1,
        (false, _) => 4,
    };
    (0..n).map(|k| k as f64 * eighth).collect()
}

/// Horizontal extents (x, y) of the object in pose `rest` at yaw 0.
pub fn extents(o: &CellObject, rest: Rotation) -> (f64, f64) {
    let aabb = o
        .shape
        .compute_aabb(&(Pose::from_rotation(rest) * o.shape_local));
    let e = aabb.maxs - aabb.mins;
    (e.x as f64, e.y as f64)
}

/// True when a top-down grasp can hold the object in pose `rest`.
pub fn graspable(o: &CellObject, rest: Rotation) -> bool {
    let (ex, ey) = extents(o, rest);
    ex.min(ey) <= MAX_JAW
}

/// Every orientation to try for object `o` now: graspable resting poses times yaws. `table_rest`
/// is the pose it has now (no regrasp needed for that one).
pub fn orientations(o: &CellObject, table_rest: Rotation) -> Vec<Orientation> {
    let mut out = Vec::new();
    for rest in rests(o) {
        if !graspable(o, rest) {
            continue;
        }
        let turned = rest.angle_between(table_rest) > 1e-3;
        for yaw in yaws(o, rest) {
            out.push(Orientation { rest, yaw, turned });
        }
    }
    out
}

/// Rotation of a body in pose `rest` at `yaw`.
pub fn rotation(rest: Rotation, yaw: f64) -> Rotation {
    Rotation::from_rotation_z(yaw as Real) * rest
}

#[cfg(test)]
mod tests {
    use super::*;
    use catalog::Catalog;
    use cell_world::cell::{Cell, CellConfig};

    fn cell(items: &[&str]) -> Cell {
        let items: Vec<String> = items.iter().map(|s| s.to_string()).collect();
        Cell::new(&CellConfig::default(), &Catalog::builtin(), &items).expect("cell")
    }

    fn heights(o: &CellObject) -> Vec<i64> {
        orientations(o, Rotation::IDENTITY)
            .iter()
            .filter(|p| p.yaw == 0.0)
            .map(|p| {
                let aabb = o
                    .shape
                    .compute_aabb(&(Pose::from_rotation(p.rest) * o.shape_local));
                ((aabb.maxs.z - aabb.mins.z) * 1000.0).round() as i64
            })
            .collect()
    }

    #[test]
    fn a_cracker_box_stands_upright_on_its_long_side_or_end_but_is_never_held_flat() {
        let c = cell(&["003 cracker box", "021 bleach cleanser"]);
        // Upright 21.3 cm; on its long side 16.4 cm (jaws across 7.2 cm); lying flat it is
        // 16.4 x 21.3 cm across, wider than the jaws open, so that pose is left out.
        assert_eq!(heights(&c.objects[0]), vec![213, 164]);
        let all = orientations(&c.objects[0], Rotation::IDENTITY);
        assert_eq!(all.len(), 8);
        assert!(all[..4].iter().all(|p| !p.turned) && all[4..].iter().all(|p| p.turned));
        assert_eq!(yaws(&c.objects[0], Rotation::IDENTITY).len(), 4);
        // The bleach bottle: upright, on its narrow side, on its broad side.
        assert_eq!(heights(&c.objects[1]), vec![251, 102, 68]);
    }

    #[test]
    fn cans_lie_on_their_side_only_when_longer_than_wide_and_fruit_and_upright_only_stay_as_they_are(
    ) {
        let c = cell(&[
            "005 tomato soup can",
            "007 tuna fish can",
            "025 mug",
            "018 plum",
            "011 banana",
            "100 half egg carton",
        ]);
        assert_eq!(heights(&c.objects[0]), vec![102, 68]);
        assert_eq!(orientations(&c.objects[0], Rotation::IDENTITY).len(), 1 + 4);
        assert_eq!(heights(&c.objects[1]), vec![34]);
        assert_eq!(heights(&c.objects[2]), vec![81]);
        assert_eq!(orientations(&c.objects[3], Rotation::IDENTITY).len(), 1);
        assert_eq!(rests(&c.objects[4]).len(), 1, "upright only");
        assert_eq!(rests(&c.objects[5]).len(), 1, "upright only");
    }

    #[test]
    fn bread_lies_flat_or_on_its_side_but_never_stands_on_end() {
        let c = cell(&["101 bread"]);
        // 8.8 x 18.6 x 6.6 cm: flat 6.6 cm high, on its side 8.8 cm; on end (18.6) left out.
        assert_eq!(heights(&c.objects[0]), vec![66, 88]);
    }
}
