//! Which objects an object's collider touches: the box and the table or not (held, released),
//! or nothing (turned in the gripper).

use crate::cell::{groups, Cell};
use rapier3d::prelude::*;

/// While held, an object touches other objects but not the box or the table: lowered 3 mm from a
/// wall, its bottom edge would catch the wall's top edge (speculative contacts) and twist it out of
/// the gripper's hold. The placement is planned inside the walls, and the descent is vertical.
pub fn set_touches_static(cell: &mut Cell, i: usize, touches: bool) {
    let c = &mut cell.world.colliders[cell.objects[i].collider];
    c.set_collision_groups(groups_of(touches));
}

fn groups_of(touches_static: bool) -> InteractionGroups {
    let filter = if touches_static {
        groups::OBJECT | groups::STATIC
    } else {
        groups::OBJECT
    };
    InteractionGroups::new(groups::OBJECT, filter, InteractionTestMode::And)
}

/// While an object is turned in the gripper (a modelled regrasp) it touches nothing.
pub fn set_touches_nothing(cell: &mut Cell, i: usize) {
    let c = &mut cell.world.colliders[cell.objects[i].collider];
    c.set_collision_groups(InteractionGroups::new(
        groups::OBJECT,
        Group::NONE,
        InteractionTestMode::And,
    ));
}
