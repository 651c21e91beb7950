//! The box as a request describes it, rebuilt in a fresh world: what a real cell gives the
//! placer (perception), never state kept from an earlier call.
//!
//! The contents stand at their poses, settle for [`SETTLE`] s (so they touch and carry loads as
//! a pile does) and are put back at their poses (fruit rolls in a settle: the search must see
//! it where it is); the object to place and those
//! still to come keep their resting poses (the ones a place without a regrasp keeps, and the
//! lookahead's), parked where they touch nothing; the search drops the object itself.

use crate::orient;
use crate::request::{Frame, PlaceRequest, RequestError, MAX_OBJECTS, MAX_OVERLAP, SETTLE};
use catalog::{Catalog, ObjectSpec};
use cell_world::box_fit::over_the_box;
use cell_world::cell::{yaw_and_rest, Cell, CellObject};
use cell_world::convert::{self, FramePose};
use cell_world::touch;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::RigidBodyType;
use rapier3d::prelude::SharedShape;

/// How far (m) a content may reach below the floor: a settled hull sinks into it by a few
/// millimetres.
pub const OUTSIDE_SLACK: f64 = 0.01;

/// What a rebuild needs of the placer: an empty cell of its geometry, its catalog, and each
/// object's shape (a mesh hull, or `None`: the catalog's primitive).
pub trait Shapes {
    fn empty_cell(&self) -> Cell;
    fn catalog(&self) -> &Catalog;
    fn lookup(&self, name: &str) -> Result<&ObjectSpec, RequestError>;
    fn hull(&self, spec: &ObjectSpec) -> Option<SharedShape>;
}

/// The rebuilt cell: the contents first (in packing order), then the object, then what is to come.
pub struct Rebuilt {
    pub cell: Cell,
    /// Cell index of the object to place.
    pub object: usize,
    /// Cell indices of the contents.
    pub placed: Vec<usize>,
    /// World release poses the object fell out of before.
    pub avoid: Vec<Pose>,
}

impl Rebuilt {
    /// Index into the request's `to_come` of cell object `i`.
    pub fn to_come_index(&self, i: usize) -> Option<usize> {
        i.checked_sub(self.object + 1)
    }
}

/// Rebuilds the cell `request` describes, or says what is wrong with it. A quick request needs
/// no physics (no drop tests, no loads), so its box is not settled.
pub fn rebuild(placer: &impl Shapes, request: &PlaceRequest) -> Result<Rebuilt, RequestError> {
    let n = request.contents.len() + 1 + request.to_come.len();
    if n > MAX_OBJECTS {
        return Err(RequestError::TooMany(n));
    }
    let mut cell = placer.empty_cell();
    let items = request
        .contents
        .iter()
        .chain(std::iter::once(&request.object))
        .chain(&request.to_come);
    let mut poses = Vec::with_capacity(n);
    for item in items {
        let spec = placer.lookup(&item.name)?;
        let i = cell.add_object(placer.catalog(), spec, placer.hull(spec));
        let pose = world_pose(&cell, request.frame, &item.pose)
            .ok_or_else(|| RequestError::BadPose(cell.objects[i].id.clone()))?;
        poses.push(pose);
    }
    let placed: Vec<usize> = (0..request.contents.len()).collect();
    let object = request.contents.len();
    let avoid = request
        .avoid
        .iter()
        .map(|p| {
            world_pose(&cell, request.frame, p)
                .ok_or_else(|| RequestError::BadPose("a place to avoid".into()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    for (i, pose) in poses.iter().enumerate() {
        set_pose(&mut cell, i, pose);
        if i >= object {
            park(&mut cell, i);
        }
    }
    check_contents(&cell, &placed)?;
    // The contacts and the loads they carry come from a short settle; the poses stay the
    // request's, so the search sees the box as the request describes it.
    let steps = if request.quick {
        0
    } else {
        (SETTLE / cell.dt).ceil() as usize
    };
    for _ in 0..steps {
        cell.step();
    }
    // Back where they are, at rest, asleep as a settled pile is: a drop wakes only what it
    // touches.
    for (i, pose) in poses.iter().enumerate().take(object) {
        set_pose(&mut cell, i, pose);
        let body = cell.objects[i].body;
        cell.world.bodies[body].sleep();
    }
    // Dynamic again, touching nothing: the drop tests let it go where they try it.
    let body = cell.objects[object].body;
    cell.world.bodies[body].set_body_type(RigidBodyType::Dynamic, true);
    Ok(Rebuilt {
        cell,
        object,
        placed,
        avoid,
    })
}

/// `pose` (in `frame`) in the world, `None` unless finite with a unit quaternion.
fn world_pose(cell: &Cell, frame: Frame, pose: &FramePose) -> Option<Pose> {
    let finite = pose
        .position
        .iter()
        .chain(&pose.orientation)
        .all(|v| v.is_finite() && v.abs() < 1e3);
    let norm = pose.orientation.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !finite || (norm - 1.0).abs() > 1e-3 {
        return None;
    }
    let p = convert::pose(pose);
    Some(match frame {
        Frame::World => p,
        Frame::Box => cell.box_frame * p,
    })
}

/// World pose `pose` in `frame`.
pub fn to_frame(cell: &Cell, frame: Frame, pose: &Pose) -> FramePose {
    convert::frame_pose(&match frame {
        Frame::World => *pose,
        Frame::Box => cell.box_frame.inv_mul(pose),
    })
}

/// Most tilt (rad) of a body from one of the object's resting poses that still counts as resting
/// in it.
const REST_TILT: f32 = 0.05;

/// The resting pose (one of the object's stable ones, exactly, when the body rests in it within
/// [`REST_TILT`]) and the yaw of a body of object `o` turned by `r`.
fn rest_and_yaw(o: &CellObject, r: Rotation) -> (Rotation, f64) {
    let nearest = orient::rests(o)
        .into_iter()
        .map(|rest| {
            let turn = r * rest.inverse();
            ((turn * Vector::Z).angle_between(Vector::Z), rest, turn)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match nearest {
        Some((tilt, rest, turn)) if tilt < REST_TILT => {
            let x = turn * Vector::X;
            (rest, (x.y as f64).atan2(x.x as f64))
        }
        _ => {
            let (yaw, rest) = yaw_and_rest(r);
            (rest, yaw)
        }
    }
}

/// Puts object `i` at `pose`, at rest, with the resting pose and yaw it has there.
fn set_pose(cell: &mut Cell, i: usize, pose: &Pose) {
    let (rest, yaw) = rest_and_yaw(&cell.objects[i], pose.rotation);
    let o = &mut cell.objects[i];
    o.rest = rest;
    o.table_yaw = yaw;
    let body = &mut cell.world.bodies[o.body];
    body.set_position(*pose, true);
    body.set_linvel(Vector::ZERO, true);
    body.set_angvel(Vector::ZERO, true);
}

/// Object `i` held still where it is, touching nothing, while the box settles.
fn park(cell: &mut Cell, i: usize) {
    touch::set_touches_nothing(cell, i);
    let body = cell.objects[i].body;
    cell.world.bodies[body].set_body_type(RigidBodyType::Fixed, true);
}

/// Each content in or on the box (some of it over the inner floor, none of it below it by more
/// than [`OUTSIDE_SLACK`]) and no two overlapping by more than [`MAX_OVERLAP`].
fn check_contents(cell: &Cell, placed: &[usize]) -> Result<(), RequestError> {
    if let Some(&i) = placed
        .iter()
        .find(|&&i| !over_the_box(cell, i, OUTSIDE_SLACK))
    {
        return Err(RequestError::Outside(cell.objects[i].id.clone()));
    }
    for (k, &a) in placed.iter().enumerate() {
        for &b in &placed[k + 1..] {
            let (oa, ob) = (&cell.objects[a], &cell.objects[b]);
            let contact = parry3d::query::contact(
                &cell.shape_pose(a),
                oa.shape.as_ref(),
                &cell.shape_pose(b),
                ob.shape.as_ref(),
                0.0,
            );
            if let Ok(Some(c)) = contact {
                if (c.dist as f64) < -MAX_OVERLAP {
                    let depth = -c.dist as f64;
                    return Err(RequestError::Overlap {
                        a: oa.id.clone(),
                        b: ob.id.clone(),
                        depth,
                    });
                }
            }
        }
    }
    Ok(())
}
