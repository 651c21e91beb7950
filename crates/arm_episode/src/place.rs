//! Asking the placer where and how to put an object: the [`PlaceObject`] trait the episode calls
//! before each pick, with a request built from what the cell sees ([`request`]). The placer
//! library answers it in-process ([`placement::service::Placer`]); the node can send the same
//! request over DDS as `/place_object`. Both give the same answer, bit for bit: the answer
//! depends on the request alone.

use cell_world::box_fit::{over_the_box, WALL_SLACK};
use cell_world::cell::Cell;
use cell_world::convert;
use placement::service::{Frame, Item, PlaceAnswer, PlaceRequest, Placer};
use rapier3d::math::{Pose, Real, Rotation};

/// What the episode asks before each pick.
pub trait PlaceObject {
    /// The placer's answer, or why there is none (a refused request, no placer answering).
    fn place_object(&mut self, request: &PlaceRequest) -> Result<PlaceAnswer, String>;
}

impl PlaceObject for Placer {
    fn place_object(&mut self, request: &PlaceRequest) -> Result<PlaceAnswer, String> {
        self.answer(request).map_err(|e| e.to_string())
    }
}

/// The request for object `obj` of `cell`: what of `placed` lies in or on the box as it lies now
/// (an object knocked onto the table is not in the box), in packing order; `obj` and every other object still to come in their resting poses on
/// the table; `avoid` the world release poses it fell out from. Returns the request and the cell
/// index of each object to come.
pub fn request(
    cell: &Cell,
    obj: usize,
    placed: &[usize],
    avoid: &[Pose],
    max_above_rim: f64,
    quick: bool,
) -> (PlaceRequest, Vec<usize>) {
    let item = |i: usize, pose: Pose| Item {
        name: cell.objects[i].spec.name.clone(),
        pose: convert::frame_pose(&pose),
    };
    // As it stands on the table, however the gripper holds it now.
    let on_table = |i: usize| {
        let o = &cell.objects[i];
        let at = cell.object_pose(i).translation;
        item(
            i,
            Pose::from_parts(at, Rotation::from_rotation_z(o.table_yaw as Real) * o.rest),
        )
    };
    let to_come: Vec<usize> = (0..cell.objects.len())
        .filter(|&i| i != obj && !placed.contains(&i))
        .collect();
    let request = PlaceRequest {
        object: on_table(obj),
        frame: Frame::World,
        contents: placed
            .iter()
            .filter(|&&i| over_the_box(cell, i, WALL_SLACK))
            .map(|&i| item(i, cell.object_pose(i)))
            .collect(),
        to_come: to_come.iter().map(|&i| on_table(i)).collect(),
        avoid: avoid.iter().map(convert::frame_pose).collect(),
        max_above_rim: Some(max_above_rim),
        drop_tests: None,
        quick,
    };
    (request, to_come)
}
