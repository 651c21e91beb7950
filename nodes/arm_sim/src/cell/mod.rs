//! Builds the simulated cell: the rapier world, the arm from `urdf/arm.urdf`, the table and box from
//! `urdf/cell.urdf`, and the order's objects from the catalog, laid out on the table.
//!
//! The arm is one kinematic multibody (its joints follow the IK exactly, forces do not move it).
//! Its colliders are members of [`groups::ARM`] and touch nothing: objects are held by a fixed joint
//! (see [`crate::grasp`]), so the arm cannot knock over what stands on the table. A held object
//! touches other objects but not the box or the table. Objects collide with
//! each other, the table and the box. Objects are primitives from the catalog, or convex hulls of the
//! BoxED meshes (<= 64 points, scaled to the catalog size) when a mesh folder is given.
//!
//! Frames: `world` (floor under the arm base, REP 103), `table`, `box` (centre of the inner floor
//! surface), robot links by their URDF names, objects as `<catalog name> #<k>` (k = 1, 2, ... among
//! copies of the same object in the order, in order of appearance).

use crate::{convert, layout};
use catalog::{Catalog, ObjectSpec, Shape};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use std::path::{Path, PathBuf};

/// Collision groups.
pub mod groups {
    use rapier3d::prelude::Group;
    pub const STATIC: Group = Group::GROUP_1;
    pub const OBJECT: Group = Group::GROUP_2;
    pub const ARM: Group = Group::GROUP_3;
}

/// The `/tf` frame of an object id: `004 sugar box #2` -> `004_sugar_box_2` (tf2 frame ids should
/// not contain spaces or `#`).
pub fn tf_frame_id(id: &str) -> String {
    let mut out = String::with_capacity(id.len());
    for c in id.chars() {
        match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '_' => out.push(c),
            '#' => {}
            _ => {
                if !out.ends_with('_') {
                    out.push('_');
                }
            }
        }
    }
    out.trim_matches('_').to_string()
}

/// Relative motion (m) after which rapier recomputes a pair's contacts instead of reusing them.
pub const CONTACT_RECYCLE_DISTANCE: Real = 0.005;

/// Angular damping of objects (1/s), and of round ones (spheres, capsules), standing in for the
/// rolling resistance rapier does not model.
pub const ANGULAR_DAMPING: Real = 0.5;
pub const ROUND_ANGULAR_DAMPING: Real = 5.0;

/// Where the URDF files live in this workspace (resolved at compile time, no machine paths).
pub fn default_urdf_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf")
}

/// How the objects are placed on the table before an order starts.
#[derive(Debug, Clone, Default)]
pub enum Layout {
    /// A reachable, non-overlapping layout around the arm, shuffled by the seed.
    #[default]
    Auto,
    /// Given positions (world frame, on the table; z is ignored, objects are set down on the top)
    /// and yaws, one per item in the order's item order.
    Given(Vec<([f64; 2], f64)>),
    /// Another table's arrangement (world x, y per item, any offset and scale), mapped into the
    /// arm's reach by [`layout::from_scene`]: a BoxED scene's table ([`crate::scene`]).
    Scene(Vec<[f64; 2]>),
}

/// Everything that shapes a cell; `Default` is the cell of the issue (240 Hz, primitives).
#[derive(Debug, Clone)]
pub struct CellConfig {
    /// Physics step (s); 1/240 by default.
    pub dt: f64,
    /// Folder with the BoxED OBJ meshes: objects become convex hulls. `None`: primitives.
    pub mesh_dir: Option<PathBuf>,
    /// Folder with `arm.urdf` and `cell.urdf`.
    pub urdf_dir: PathBuf,
    /// Seed of the table layout.
    pub seed: u64,
    pub layout: Layout,
}

impl Default for CellConfig {
    fn default() -> Self {
        CellConfig {
            dt: 1.0 / 240.0,
            mesh_dir: None,
            urdf_dir: default_urdf_dir(),
            seed: 0,
            layout: Layout::Auto,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CellError {
    #[error("cannot load {path}: {message}")]
    Urdf { path: String, message: String },
    #[error("{0} is not in the catalog")]
    UnknownObject(String),
    #[error("no free, reachable spot on the table for {0}")]
    TableFull(String),
    #[error("cell description: {0}")]
    Invalid(String),
}

/// A movable arm joint, as in `/joint_states`.
#[derive(Debug, Clone)]
pub struct ArmJoint {
    pub name: String,
    /// Multibody link the joint moves.
    pub link_id: usize,
    /// Index of the joint's single degree of freedom in the multibody's generalized coordinates.
    pub dof: usize,
    /// Index into `MultibodyJoint::coords()` holding the joint value.
    pub coord: usize,
    pub is_finger: bool,
}

/// The arm as it sits in the world.
#[derive(Debug, Clone)]
pub struct Arm {
    /// URDF link name and rigid body, for every link.
    pub links: Vec<(String, RigidBodyHandle)>,
    /// Movable joints in URDF order (6 arm joints, 2 fingers).
    pub joints: Vec<ArmJoint>,
    pub multibody: MultibodyIndex,
    pub tcp_link: usize,
    pub tcp_body: RigidBodyHandle,
    /// Pose of `base_link` in the world.
    pub mount: Pose,
}

impl Arm {
    /// Multibody link ids of the finger joints (kept out of the arm's IK).
    pub fn finger_links(&self) -> Vec<usize> {
        self.joints
            .iter()
            .filter(|j| j.is_finger)
            .map(|j| j.link_id)
            .collect()
    }
}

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
    /// Orientation on the table and in the box (before yaw), relative to the catalog's upright:
    /// boxes lie on their largest face (see [`box_rest`]), everything else stands as in the catalog.
    pub rest: Rotation,
    /// True when the shape is a hull from a mesh.
    pub from_mesh: bool,
    /// Yaw (rad) it was set down with on the table; the body's rotation is `Rz(table_yaw) * rest`.
    pub table_yaw: f64,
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

/// The simulated cell.
pub struct Cell {
    pub world: PhysicsWorld,
    pub arm: Arm,
    pub objects: Vec<CellObject>,
    pub table: Pose,
    pub box_frame: Pose,
    pub box_spec: catalog::BoxSpec,
    /// Colliders of the box (floor and walls).
    pub box_colliders: Vec<ColliderHandle>,
    pub dt: f64,
    pub time: f64,
    pub steps: u64,
    /// How the shapes were made, for reports ("primitives" or "hulls from <dir> (...)").
    pub shapes_note: String,
}

/// Frames of `cell.urdf`, resolved into the world.
struct CellFrames {
    table: Pose,
    box_frame: Pose,
    mount: Pose,
}

impl Cell {
    /// Builds the cell for an order's items (catalog names, repeated for copies).
    pub fn new(
        config: &CellConfig,
        catalog: &Catalog,
        items: &[String],
    ) -> Result<Cell, CellError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = config.dt as Real;
        // Contact recycling reuses a pair's contacts until the pair has moved 5 cm (default): a
        // tuna-can hull landing on one edge kept its stale contacts while it tipped flat and sank
        // 1.5 cm into the box floor. 5 mm keeps most of the speed-up without that.
        world
            .integration_parameters
            .normalized_contact_recycle_distance = CONTACT_RECYCLE_DISTANCE;

        let (frames, box_colliders) = load_cell_urdf(&mut world, &config.urdf_dir, catalog)?;
        let arm = load_arm(&mut world, &config.urdf_dir, frames.mount)?;

        let mut objects = Vec::new();
        let mut meshes_used = 0;
        for (i, item) in items.iter().enumerate() {
            let spec = catalog
                .lookup(item)
                .ok_or_else(|| CellError::UnknownObject(item.clone()))?;
            let k = items[..i]
                .iter()
                .filter(|o| catalog.lookup(o).map(|s| &s.name) == Some(&spec.name))
                .count()
                + 1;
            let id = format!("{} #{}", spec.name, k);
            let hull = config
                .mesh_dir
                .as_deref()
                .and_then(|dir| crate::cell::hull_from_mesh(dir, spec));
            meshes_used += hull.is_some() as usize;
            objects.push(make_object(&mut world, catalog, spec, id, hull));
        }
        let shapes_note = match &config.mesh_dir {
            None => "primitives".to_string(),
            Some(dir) => format!(
                "convex hulls (<= 64 points) from {} for {meshes_used} of {} objects, primitives for the rest",
                dir.display(),
                objects.len()
            ),
        };
        let mut cell = Cell {
            world,
            arm,
            objects,
            table: frames.table,
            box_frame: frames.box_frame,
            box_spec: catalog.box_spec.clone(),
            box_colliders,
            dt: config.dt,
            time: 0.0,
            steps: 0,
            shapes_note,
        };
        cell.lay_out(&config.layout, config.seed)?;
        Ok(cell)
    }

    /// Table top height in the world.
    pub fn table_top(&self) -> f64 {
        self.table.translation.z as f64
    }

    pub fn object_pose(&self, i: usize) -> Pose {
        *self.world.bodies[self.objects[i].body].position()
    }

    /// World pose of an object's collider shape.
    pub fn shape_pose(&self, i: usize) -> Pose {
        self.object_pose(i) * self.objects[i].shape_local
    }

    /// Index of the object owning a collider.
    pub fn object_of(&self, c: ColliderHandle) -> Option<usize> {
        self.objects.iter().position(|o| o.collider == c)
    }

    /// Inner half size of the box (x, y) and its depth.
    pub fn box_inner(&self) -> (f64, f64, f64) {
        let b = &self.box_spec;
        (b.inner[0] / 2.0, b.inner[1] / 2.0, b.inner[2])
    }

    /// Pose of a body in the world.
    pub fn body_pose(&self, h: RigidBodyHandle) -> Pose {
        *self.world.bodies[h].position()
    }

    /// Advances the physics by one step.
    pub fn step(&mut self) {
        self.world.step();
        self.steps += 1;
        self.time = self.steps as f64 * self.dt;
    }

    fn lay_out(&mut self, layout: &Layout, seed: u64) -> Result<(), CellError> {
        let top = self.table_top() as Real;
        let footprints: Vec<layout::Footprint> = self.objects.iter().map(footprint).collect();
        let no_room = |i: usize| CellError::TableFull(self.objects[i].id.clone());
        let given = match layout {
            Layout::Given(p) => Some(p.len()),
            Layout::Scene(p) => Some(p.len()),
            Layout::Auto => None,
        };
        if let Some(n) = given.filter(|&n| n != self.objects.len()) {
            return Err(CellError::Invalid(format!(
                "the layout gives {n} positions for {} objects",
                self.objects.len()
            )));
        }
        let poses: Vec<layout::TablePose> = match layout {
            Layout::Given(p) => p.clone(),
            Layout::Scene(p) => {
                layout::from_scene(&self.table_area(), p, &footprints).map_err(no_room)?
            }
            Layout::Auto => layout::auto(&self.table_area(), &footprints, seed).map_err(no_room)?,
        };
        for (i, (xy, yaw)) in poses.into_iter().enumerate() {
            let (mins, _) = self.objects[i].aabb_at(yaw);
            let rot = Rotation::from_rotation_z(yaw as Real) * self.objects[i].rest;
            let pose = Pose::from_parts(
                Vector::new(xy[0] as Real, xy[1] as Real, top - mins.z + 0.0005),
                rot,
            );
            self.objects[i].table_yaw = yaw;
            let body = &mut self.world.bodies[self.objects[i].body];
            body.set_position(pose, true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
        }
        Ok(())
    }

    /// The table around the arm, for [`layout`].
    fn table_area(&self) -> layout::TableArea {
        let b = &self.box_spec;
        let c = self.box_frame.translation;
        let ahead = self.box_frame.rotation * Vector::X;
        let base = self.arm.mount.translation;
        layout::TableArea {
            base: [base.x as f64, base.y as f64],
            box_centre: [c.x as f64, c.y as f64],
            box_yaw: (ahead.y as f64).atan2(ahead.x as f64),
            box_half: [b.inner[0] / 2.0 + b.wall, b.inner[1] / 2.0 + b.wall],
        }
    }
}

/// Footprint at yaw 0 of an object in its rest orientation.
fn footprint(o: &CellObject) -> layout::Footprint {
    let (mins, maxs) = o.aabb_at(0.0);
    let (half, centre) = ((maxs - mins) * 0.5, (maxs + mins) * 0.5);
    layout::Footprint {
        half: [half.x as f64, half.y as f64],
        centre: [centre.x as f64, centre.y as f64],
    }
}

/// Loads `cell.urdf`: every link with collision geometry becomes a fixed body; returns the frames.
fn load_cell_urdf(
    world: &mut PhysicsWorld,
    dir: &Path,
    catalog: &Catalog,
) -> Result<(CellFrames, Vec<ColliderHandle>), CellError> {
    let path = dir.join("cell.urdf");
    let blueprint = ColliderBuilder::default()
        .density(0.0)
        .friction(catalog.material.friction as Real)
        .restitution(catalog.material.restitution as Real)
        .collision_groups(InteractionGroups::new(
            groups::STATIC,
            groups::OBJECT,
            InteractionTestMode::And,
        ));
    let options = UrdfLoaderOptions {
        collider_blueprint: blueprint,
        squeeze_empty_fixed_links: false,
        apply_imported_mass_props: false,
        ..Default::default()
    };
    let (robot, urdf) =
        UrdfRobot::from_file(&path, options, None).map_err(|e| CellError::Urdf {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    let mut table = None;
    let mut box_frame = None;
    let mut mount = None;
    let mut box_colliders = Vec::new();
    for link in robot.links {
        let name = urdf.links[link.urdf_link_index].name.as_str();
        let pose = *link.body.position();
        match name {
            "table" => table = Some(pose),
            "box" => box_frame = Some(pose),
            "arm_mount" => mount = Some(pose),
            _ => {}
        }
        if link.colliders.is_empty() {
            continue;
        }
        let body = world.bodies.insert(RigidBodyBuilder::fixed().pose(pose));
        for c in link.colliders {
            let h = world
                .colliders
                .insert_with_parent(c.collider, body, &mut world.bodies);
            if name == "box" {
                box_colliders.push(h);
            }
        }
    }
    let missing =
        |what: &str| CellError::Invalid(format!("{} has no link `{what}`", path.display()));
    let frames = CellFrames {
        table: table.ok_or_else(|| missing("table"))?,
        box_frame: box_frame.ok_or_else(|| missing("box"))?,
        mount: mount.ok_or_else(|| missing("arm_mount"))?,
    };
    Ok((frames, box_colliders))
}

/// Loads `arm.urdf` as a kinematic multibody at `mount`. Joint limits are cleared (an all-kinematic
/// multibody with limits panics in rapier 0.36); the motion module enforces the finger range.
fn load_arm(world: &mut PhysicsWorld, dir: &Path, mount: Pose) -> Result<Arm, CellError> {
    let path = dir.join("arm.urdf");
    let blueprint =
        ColliderBuilder::default()
            .density(0.0)
            .collision_groups(InteractionGroups::new(
                groups::ARM,
                Group::NONE,
                InteractionTestMode::And,
            ));
    let options = UrdfLoaderOptions {
        collider_blueprint: blueprint,
        make_roots_fixed: true,
        shift: mount,
        ..Default::default()
    };
    let (mut robot, urdf) =
        UrdfRobot::from_file(&path, options, None).map_err(|e| CellError::Urdf {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    for j in &mut robot.joints {
        j.joint.limit_axes = JointAxesMask::empty();
    }
    let link_names: Vec<String> = robot
        .links
        .iter()
        .map(|l| urdf.links[l.urdf_link_index].name.clone())
        .collect();
    let joint_names: Vec<(String, bool)> = robot
        .joints
        .iter()
        .map(|j| {
            let uj = &urdf.joints[j.urdf_joint_index];
            (
                uj.name.clone(),
                !matches!(uj.joint_type, rapier3d_urdf::urdf_rs::JointType::Fixed),
            )
        })
        .collect();
    let handles = robot.insert_using_multibody_joints(
        &mut world.bodies,
        &mut world.colliders,
        &mut world.multibody_joints,
        UrdfMultibodyOptions::JOINTS_ARE_KINEMATIC | UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );
    let links: Vec<(String, RigidBodyHandle)> = link_names
        .iter()
        .cloned()
        .zip(handles.links.iter().map(|l| l.body))
        .collect();
    let body_of = |name: &str| links.iter().find(|(n, _)| n == name).map(|(_, h)| *h);
    let tcp_body =
        body_of("tcp").ok_or_else(|| CellError::Invalid("arm.urdf has no link `tcp`".into()))?;
    let tcp = *world
        .multibody_joints
        .rigid_body_link(tcp_body)
        .ok_or_else(|| CellError::Invalid("`tcp` is not part of the arm's multibody".into()))?;
    // The first forward kinematics turns the fixed root's free joint into a fixed one, which
    // renumbers the generalized coordinates: do it before reading them.
    let mb = world
        .multibody_joints
        .get_multibody_mut(tcp.multibody)
        .expect("multibody exists");
    mb.forward_kinematics(&world.bodies, true);
    mb.update_rigid_bodies(&mut world.bodies, true);
    let mb = world
        .multibody_joints
        .get_multibody(tcp.multibody)
        .expect("multibody exists");
    let mut joints = Vec::new();
    for (jh, (name, movable)) in handles.joints.iter().zip(joint_names) {
        if !movable {
            continue;
        }
        let link_id = world
            .multibody_joints
            .rigid_body_link(jh.link2)
            .expect("joint link")
            .id;
        let link = mb.link(link_id).expect("link");
        let locked = link.joint.data.locked_axes.bits();
        let coord = (0..6)
            .find(|i| locked & (1 << i) == 0)
            .expect("a movable joint has a free axis") as usize;
        joints.push(ArmJoint {
            is_finger: name.contains("finger"),
            name,
            link_id,
            dof: link.assembly_id(),
            coord,
        });
    }
    Ok(Arm {
        links,
        joints,
        multibody: tcp.multibody,
        tcp_link: tcp.id,
        tcp_body,
        mount,
    })
}

/// Collider for an object: a hull when given, else the catalog primitive (axes as in the catalog:
/// cylinders along z, capsules along the longest side).
fn make_object(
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
                dims.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                let r = dims[1].0 / 2.0;
                let half = (dims[2].0 / 2.0 - r).max(0.001);
                (
                    SharedShape::capsule(-dims[2].1 * half, dims[2].1 * half, r),
                    Pose::IDENTITY,
                )
            }
        },
    };
    let rest = match spec.shape {
        Shape::Box => box_rest(sx, sy, sz),
        _ => Rotation::IDENTITY,
    };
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
    }
}

/// Rest orientation of a box-shaped object: lying on its largest face (smallest side vertical).
/// Standing robust boxes on their long edge "like books" was tried: it filled the box less
/// (heuristic order, 10 BoxED-like orders: 49% of the box volume against 54% lying flat).
fn box_rest(sx: Real, sy: Real, sz: Real) -> Rotation {
    if sz <= sx && sz <= sy {
        Rotation::IDENTITY
    } else if sx <= sy {
        Rotation::from_rotation_y(std::f32::consts::FRAC_PI_2)
    } else {
        Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2)
    }
}

/// The other faces an object could lie on after a regrasp, lowest first. A robust box: on its long
/// edge (middle side up), then on end. A can taller than wide: on its side (its footprint grows
/// by less than the table layout's clearance). Fragile objects, fruit, a tuna can (it would stand
/// on its rim) and a mug (on its handle): none.
pub fn other_rests(o: &CellObject) -> Vec<Rotation> {
    let size = o.spec.size;
    let up = |axis: usize| match axis {
        0 => Rotation::from_rotation_y(std::f32::consts::FRAC_PI_2),
        1 => Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2),
        _ => Rotation::IDENTITY,
    };
    match o.spec.shape {
        _ if o.spec.is_fragile() => Vec::new(),
        Shape::Box => {
            let mut axes = [0, 1, 2];
            axes.sort_by(|&a, &b| size[a].total_cmp(&size[b]));
            axes.into_iter()
                .map(up)
                .filter(|r| r.angle_between(o.rest) > 1e-3)
                .collect()
        }
        Shape::Cylinder if size[2] > size[0].max(size[1]) => vec![up(1)],
        _ => Vec::new(),
    }
}

/// Mesh file of a catalog object in a BoxED mesh folder: the file whose name starts with the
/// object's number (`005 Tomato Coup Can.obj` for `005 tomato soup can`). Toothbrush, toothpaste
/// (one combined model) and the egg carton (no model) have none.
pub fn mesh_file(dir: &Path, spec: &ObjectSpec) -> Option<PathBuf> {
    let number = spec.name.split(' ').next()?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj"))
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(&format!("{number} ")))
        })
        .collect();
    files.sort();
    files.into_iter().next()
}

/// Convex hull of an object's mesh, in the catalog's upright frame: Y-up meshes (`101 Bread`) are
/// turned z-up, the points are centred on their bounding box and scaled per axis to the catalog
/// size, and the hull is simplified to at most 64 points (farthest-point sampling, deterministic).
pub fn hull_from_mesh(dir: &Path, spec: &ObjectSpec) -> Option<SharedShape> {
    let path = mesh_file(dir, spec)?;
    let text = std::fs::read_to_string(&path).ok()?;
    let y_up = spec.name.starts_with("101 ");
    let mut points: Vec<Vector> = text
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .filter_map(|l| {
            let v: Vec<Real> = l
                .split_whitespace()
                .take(3)
                .filter_map(|t| t.parse().ok())
                .collect();
            (v.len() == 3).then(|| {
                if y_up {
                    Vector::new(v[0], -v[2], v[1])
                } else {
                    Vector::new(v[0], v[1], v[2])
                }
            })
        })
        .collect();
    if points.len() < 4 {
        return None;
    }
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in &points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let ext = hi - lo;
    if ext.min_element() <= 0.0 {
        return None;
    }
    let target = convert::vector(spec.size);
    let centre = (hi + lo) * 0.5;
    for p in &mut points {
        *p = (*p - centre) / ext * target;
    }
    let (hull_points, _) = parry3d::transformation::convex_hull(&points);
    let simplified = farthest_points(&hull_points, 64);
    SharedShape::convex_hull(&simplified)
}

/// Up to `n` points spread over the set: start at the first extreme point, then repeatedly take
/// the point farthest from those already taken.
fn farthest_points(points: &[Vector], n: usize) -> Vec<Vector> {
    if points.len() <= n {
        return points.to_vec();
    }
    let first = (0..points.len())
        .max_by(|&a, &b| points[a].x.partial_cmp(&points[b].x).unwrap())
        .unwrap();
    let mut taken = vec![points[first]];
    let mut dist: Vec<Real> = points
        .iter()
        .map(|p| (*p - points[first]).length_squared())
        .collect();
    while taken.len() < n {
        let (far, _) = dist
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.partial_cmp(b.1).unwrap())
            .unwrap();
        let p = points[far];
        taken.push(p);
        for (d, q) in dist.iter_mut().zip(points) {
            *d = d.min((*q - p).length_squared());
        }
    }
    taken
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robust_boxes_turn_onto_an_edge_then_an_end_and_tall_cans_onto_their_side() {
        let items: Vec<String> = [
            "003 cracker box",
            "011 banana",
            "018 plum",
            "005 tomato soup can",
            "007 tuna fish can",
            "025 mug",
        ]
        .map(String::from)
        .to_vec();
        let mut cell = Cell::new(&CellConfig::default(), &Catalog::builtin(), &items).unwrap();
        let rests = other_rests(&cell.objects[0]);
        assert_eq!(rests.len(), 2);
        // Up: 7.2 cm lying flat, 16.4 cm on its edge, 21.3 cm on end.
        let mut heights = Vec::new();
        for rest in rests {
            cell.objects[0].rest = rest;
            let (lo, hi) = cell.objects[0].aabb_at(0.0);
            heights.push(((hi.z - lo.z) * 1000.0).round());
        }
        assert_eq!(heights, vec![164.0, 213.0]);
        assert!(other_rests(&cell.objects[1]).is_empty(), "fragile");
        assert!(other_rests(&cell.objects[2]).is_empty(), "round");
        // The soup can lies on its side: 6.8 cm up instead of 10.2 cm.
        let rests = other_rests(&cell.objects[3]);
        assert_eq!(rests.len(), 1);
        cell.objects[3].rest = rests[0];
        let (lo, hi) = cell.objects[3].aabb_at(0.0);
        assert!(((hi.z - lo.z) - 0.068).abs() < 1e-3, "{}", hi.z - lo.z);
        assert!(other_rests(&cell.objects[4]).is_empty(), "on its rim");
        assert!(other_rests(&cell.objects[5]).is_empty(), "on its handle");
    }
}
