//! The `/place_object` request built from what the cell shows.

use arm_kinematics::Pose;
use packing_msgs::geometry_msgs;
use packing_msgs::srv::PlaceObjectRequest;

/// An object by catalog name, where it is seen.
#[derive(Debug, Clone)]
pub struct Item {
    pub name: String,
    pub pose: Pose,
}

/// Where `object` goes, with `contents` in the box as they lie now (in packing order) and
/// `to_come` still on the table (in planned order), in the world frame; `max_above_rim`
/// negative: the placer's.
pub fn place_request(
    object: &Item,
    contents: &[Item],
    to_come: &[Item],
    max_above_rim: f64,
) -> PlaceObjectRequest {
    let names = |items: &[Item]| items.iter().map(|i| i.name.clone()).collect();
    let poses = |items: &[Item]| items.iter().map(|i| pose_msg(&i.pose)).collect();
    PlaceObjectRequest {
        object: object.name.clone(),
        pose: pose_msg(&object.pose),
        frame: "world".into(),
        contents: names(contents),
        content_poses: poses(contents),
        to_come: names(to_come),
        to_come_poses: poses(to_come),
        avoid: Vec::new(),
        max_above_rim,
        drop_tests: -1,
        quick: false,
        deadline: 0.0,
        shapes: String::new(),
    }
}

/// A pose as a message.
pub fn pose_msg(p: &Pose) -> geometry_msgs::Pose {
    let (t, q) = (p.translation, p.rotation);
    geometry_msgs::Pose {
        position: geometry_msgs::Point {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        orientation: geometry_msgs::Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}
