//! The order's objects as rapier bodies: a catalog primitive or a mesh hull per object, its mass,
//! friction and damping, and the orientation it stands in on the table.

use super::{groups, ANGULAR_DAMPING, ROUND_ANGULAR_DAMPING};
use catalog::{Catalog, ObjectSpec, Shape};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::*;

/// One object of the order.
#[derive(Debug, Clone)]
pub struct CellObject {
    /// Stable frame id: `<name> #<k>`.
    pub id: String,
    pub spec: ObjectSpec,
    pub body: RigidBodyHandle,
    pub collider: ColliderHandle,
    /// Collider shape and its pose in the body frame.
    pub shape: SharedShape,
    pub shape_local: Pose,
    /// Orientation (before yaw) relative to the catalog's upright: on the table the catalog's
    /// upright, as objects stood on BoxED's tables; in the box the resting pose the placement chose
    /// (see `placement::orient`).
    pub rest: Rotation,
    /// True when the shape is a hull from a mesh.
    pub from_mesh: bool,
    /// Yaw (rad) it was set down with on the table; the body's rotation is `Rz(table_yaw) * rest`.
    pub table_yaw: f64,
    /// Where it was set down on the table (world x, y), before packing began.
    pub table_xy: [f64; 2],
}

impl CellObject {
    /// Bounding box (min, max) of the shape when the body has rotation `rest` and yaw `yaw`, in a
    /// frame at the body origin.
    pub fn aabb_at(&self, yaw: f64) -> (Vector, Vector) {
        let rot = Rotation::from_rotation_z(yaw as Real) * self.rest;
        let aabb = self
            .shape
            .compute_aabb(&(Pose::from_rotation(rot) * self.shape_local));
        (aabb.mins, aabb.maxs)
    }
}

/// The yaw and the resting pose (before yaw) of a body with rotation `r`: the yaw of its most
/// nearly horizontal axis, and `Rz(-yaw) * r`.
pub fn yaw_and_rest(r: Rotation) -> (f64, Rotation) {
    let axis = [Vector::X, Vector::Y, Vector::Z]
        .into_iter()
        .map(|a| r * a)
        .max_by(|a, b| a.z.abs().total_cmp(&b.z.abs()).reverse())
        .unwrap_or(Vector::X);
    let yaw = (axis.y as f64).atan2(axis.x as f64);
    (yaw, Rotation::from_rotation_z(-yaw as Real) * r)
}

/// Collider for an object: a hull when given, else the catalog primitive (axes as in the catalog:
/// cylinders along z, capsules along the longest side).
pub(super) fn make_object(
    world: &mut PhysicsWorld,
    catalog: &Catalog,
    spec: &ObjectSpec,
    id: String,
    hull: Option<SharedShape>,
) -> CellObject {
    let [sx, sy, sz] = spec.size.map(|v| v as Real);
    let from_mesh = hull.is_some();
    let (shape, shape_local) = match hull {
        Some(h) => (h, Pose::IDENTITY),
        None => match spec.shape {
            Shape::Box => (
                SharedShape::cuboid(sx / 2.0, sy / 2.0, sz / 2.0),
                Pose::IDENTITY,
            ),
            Shape::Cylinder => (
                SharedShape::cylinder(sz / 2.0, sx.max(sy) / 2.0),
                Pose::from_rotation(Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2)),
            ),
            Shape::Sphere => (SharedShape::ball(sx.max(sy).max(sz) / 2.0), Pose::IDENTITY),
            Shape::Capsule => {
                let mut dims = [(sx, Vector::X), (sy, Vector::Y), (sz, Vector::Z)];
                dims.sort_by(|a, b| a.0.total_cmp(&b.0));
                let r = dims[1].0 / 2.0;
                let half = (dims[2].0 / 2.0 - r).max(0.001);
                (
                    SharedShape::capsule(-dims[2].1 * half, dims[2].1 * half, r),
                    Pose::IDENTITY,
                )
            }
        },
    };
    let rest = Rotation::IDENTITY;
    // rapier has no rolling resistance: without angular damping a plum rolls across the box for
    // seconds. Real fruit is neither round nor rigid; damping stands in for that.
    let angular_damping = match spec.shape {
        Shape::Sphere | Shape::Capsule => ROUND_ANGULAR_DAMPING,
        _ => ANGULAR_DAMPING,
    };
    let body = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_translation(Vector::new(0.0, 0.0, -5.0)))
            .angular_damping(angular_damping),
    );
    let collider = ColliderBuilder::new(shape.clone())
        .position(shape_local)
        .mass(spec.mass as Real)
        .friction(catalog.material.friction as Real)
        .restitution(catalog.material.restitution as Real)
        .collision_groups(InteractionGroups::new(
            groups::OBJECT,
            groups::OBJECT | groups::STATIC,
            InteractionTestMode::And,
        ));
    let collider = world
        .colliders
        .insert_with_parent(collider, body, &mut world.bodies);
    CellObject {
        id,
        spec: spec.clone(),
        body,
        collider,
        shape,
        shape_local,
        rest,
        from_mesh,
        table_yaw: 0.0,
        table_xy: [0.0; 2],
    }
}
