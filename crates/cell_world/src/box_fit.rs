//! "In the box", as people and the literature count it: within the inner walls, resting on the
//! box or on what is in it, its top at most `max_above_rim` over the rim.

use crate::cell::Cell;

/// How far (m) an object's top may stand above the rim and still count as below it.
pub const RIM_TOLERANCE: f64 = 0.01;
/// Slack (m) of the inner walls for "in the box".
pub const WALL_SLACK: f64 = 0.005;

/// Where an object ended relative to the box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxFit {
    /// Its bounding box inside the inner walls ([`WALL_SLACK`]) and not below the floor.
    pub within_walls: bool,
    /// It rests on the box floor or touches an object that is within the walls (so it is not
    /// lying on a wall top or on the table).
    pub supported: bool,
    /// How far (m) its top stands above the rim (negative: below).
    pub above_rim: f64,
}

impl BoxFit {
    /// In the box, as people and the literature count it: within the walls, resting on the box
    /// or on what is in it, the top at most `max_above_rim` over the rim.
    pub fn in_box(&self, max_above_rim: f64) -> bool {
        self.inside() && self.above_rim <= max_above_rim + 1e-6
    }

    /// Within the walls and resting on the box or on what is in it, however high its top.
    pub fn inside(&self) -> bool {
        self.within_walls && self.supported
    }

    /// In the box with its top at most [`RIM_TOLERANCE`] over the rim.
    pub fn below_rim(&self, max_above_rim: f64) -> bool {
        self.in_box(max_above_rim) && self.above_rim <= RIM_TOLERANCE
    }
}

/// Where object `i` is now relative to the box.
pub fn box_fit(cell: &Cell, i: usize) -> BoxFit {
    let (hx, hy, depth) = cell.box_inner();
    let walls = |j: usize| {
        let local = cell.box_frame.inv_mul(&cell.shape_pose(j));
        let aabb = cell.objects[j].shape.compute_aabb(&local);
        let (lo, hi) = (aabb.mins.as_dvec3(), aabb.maxs.as_dvec3());
        let s = WALL_SLACK;
        let within =
            lo.x >= -hx - s && hi.x <= hx + s && lo.y >= -hy - s && hi.y <= hy + s && lo.z >= -s;
        (within, lo.z, hi.z)
    };
    let (within_walls, bottom, top) = walls(i);
    let collider = cell.objects[i].collider;
    let supported = bottom < 0.003
        || cell
            .world
            .narrow_phase
            .contact_pairs_with(collider)
            .filter(|pair| pair.has_any_active_contact())
            .any(|pair| {
                let other = if pair.collider1 == collider {
                    pair.collider2
                } else {
                    pair.collider1
                };
                cell.box_colliders.contains(&other)
                    || cell.object_of(other).is_some_and(|j| j != i && walls(j).0)
            });
    BoxFit {
        within_walls,
        supported,
        above_rim: top - depth,
    }
}

/// True when object `i` lies in or on the box: some of it over the inner floor, none of it more
/// than `below` (m) under it (an object leaning over a wall counts; one on the table does not).
pub fn over_the_box(cell: &Cell, i: usize, below: f64) -> bool {
    let (hx, hy, _) = cell.box_inner();
    let local = cell.box_frame.inv_mul(&cell.shape_pose(i));
    let aabb = cell.objects[i].shape.compute_aabb(&local);
    let (lo, hi) = (aabb.mins.as_dvec3(), aabb.maxs.as_dvec3());
    lo.x < hx && hi.x > -hx && lo.y < hy && hi.y > -hy && lo.z >= -below
}

/// True when object `i` is in the box (see [`BoxFit::in_box`]).
pub fn in_box(cell: &Cell, i: usize, max_above_rim: f64) -> bool {
    box_fit(cell, i).in_box(max_above_rim)
}
