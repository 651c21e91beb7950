//! Builds the simulated cell: the rapier world, the arm from `urdf/arm.urdf`, the table and box from
//! `urdf/cell.urdf`, and the order's objects from the catalog, laid out on the table.
//!
//! The arm is one kinematic multibody (its joints follow the IK exactly, forces do not move it),
//! kept apart from the stepped world: there it is one kinematic body without colliders, the TCP,
//! which follows the multibody's TCP link (see [`Arm`]). Objects are held to it by a fixed joint
//! (see `arm_motion::grasp`), so the arm cannot knock over what stands on the table. A held object
//! touches other objects but not the box or the table. Objects collide with
//! each other, the table and the box. Objects are primitives from the catalog, or convex hulls of the
//! BoxED meshes (<= 64 points, scaled to the catalog size) when a mesh folder is given.
//!
//! Frames: `world` (floor under the arm base, REP 103), `table`, `box` (centre of the inner floor
//! surface), robot links by their URDF names, objects as `<catalog name> #<k>` (k = 1, 2, ... among
//! copies of the same object in the order, in order of appearance).
//!
//! Parts: `urdf` (the fixed cell and the arm), `object` (the order's objects as bodies),
//! `mesh` (BoxED meshes as hulls); this module puts them together and lays the objects out.

mod mesh;
mod object;
mod urdf;

pub use mesh::{
    hull_from_mesh, mesh_file, mesh_origin_in_body, shape_set, tooth_origin_in_body, y_up,
    TOOTH_MODEL, TOOTH_MODEL_SCALE,
};
pub use object::{yaw_and_rest, CellObject};
pub use urdf::{Arm, ArmJoint};

use crate::layout;
use catalog::Catalog;
use object::make_object;
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::*;
use std::path::PathBuf;
use urdf::{load_arm, load_cell_urdf};

/// Collision groups.
pub mod groups {
    use rapier3d::prelude::Group;
    pub const STATIC: Group = Group::GROUP_1;
    pub const OBJECT: Group = Group::GROUP_2;
}

/// The physics rate (Hz) of the standard cell: [`CellConfig::default`] steps `1.0 / RATE_HZ` s.
pub const RATE_HZ: f64 = 240.0;

/// Gravity (m/s^2) of the cell's world, pulling along -z; the weight (N) of a mass (kg) is
/// `mass * GRAVITY`.
pub const GRAVITY: f64 = 9.81;

/// Relative motion (m) after which rapier recomputes a pair's contacts instead of reusing them.
pub const CONTACT_RECYCLE_DISTANCE: Real = 0.005;

/// Angular damping of objects (1/s), and of round ones (spheres, capsules), standing in for the
/// rolling resistance rapier does not model.
pub const ANGULAR_DAMPING: Real = 0.5;
pub const ROUND_ANGULAR_DAMPING: Real = 5.0;

/// The cell's URDF files as built into the binary, so an installed `arm_sim` runs anywhere.
pub const BUILTIN_ARM_URDF: &str = include_str!("../../../../urdf/arm.urdf");
pub const BUILTIN_CELL_URDF: &str = include_str!("../../../../urdf/cell.urdf");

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

/// Everything that shapes a cell; `Default` is the standard cell ([`RATE_HZ`], primitives).
#[derive(Debug, Clone)]
pub struct CellConfig {
    /// Physics step (s); `1.0 / RATE_HZ` by default.
    pub dt: f64,
    /// Folder with the BoxED OBJ meshes: objects become convex hulls. `None`: primitives.
    pub mesh_dir: Option<PathBuf>,
    /// Folder with `arm.urdf` and `cell.urdf`; `None`: the ones built in.
    pub urdf_dir: Option<PathBuf>,
    /// Seed of the table layout.
    pub seed: u64,
    pub layout: Layout,
}

impl Default for CellConfig {
    fn default() -> Self {
        CellConfig {
            dt: 1.0 / RATE_HZ,
            mesh_dir: None,
            urdf_dir: None,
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
    /// How the shapes were made, for reports ("primitives" or "hulls from `<dir>` (...)").
    pub shapes_note: String,
    /// What it packs as shapes, for nodes to check they agree ([`shape_set`]).
    pub shapes: String,
}

impl crate::reach::Mount for Cell {
    fn mount(&self) -> Pose {
        self.arm.mount
    }
}

impl Cell {
    /// Builds the cell for an order's items (catalog names, repeated for copies).
    pub fn new(
        config: &CellConfig,
        catalog: &Catalog,
        items: &[String],
    ) -> Result<Cell, CellError> {
        let mut cell = Cell::empty(config, catalog)?;
        let mut meshes_used = 0;
        for item in items {
            let spec = catalog
                .lookup(item)
                .ok_or_else(|| CellError::UnknownObject(item.clone()))?;
            let hull = config
                .mesh_dir
                .as_deref()
                .and_then(|dir| hull_from_mesh(dir, spec));
            meshes_used += hull.is_some() as usize;
            cell.add_object(catalog, spec, hull);
        }
        if let Some(dir) = &config.mesh_dir {
            cell.shapes_note = format!(
                "convex hulls (<= 64 points) from {} for {meshes_used} of {} objects, primitives for the rest",
                dir.display(),
                cell.objects.len()
            );
        }
        cell.lay_out(&config.layout, config.seed)?;
        Ok(cell)
    }

    /// The cell without objects: the arm, the table and the box.
    pub fn empty(config: &CellConfig, catalog: &Catalog) -> Result<Cell, CellError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -GRAVITY as Real);
        world.integration_parameters.dt = config.dt as Real;
        // Contact recycling reuses a pair's contacts until the pair has moved 5 cm (default): a
        // tuna-can hull landing on one edge kept its stale contacts while it tipped flat and sank
        // 1.5 cm into the box floor. 5 mm keeps most of the speed-up without that.
        world
            .integration_parameters
            .normalized_contact_recycle_distance = CONTACT_RECYCLE_DISTANCE;
        let urdf_dir = config.urdf_dir.as_deref();
        let (frames, box_colliders) = load_cell_urdf(&mut world, urdf_dir, catalog)?;
        let arm = load_arm(&mut world, urdf_dir, frames.mount)?;
        Ok(Cell {
            world,
            arm,
            objects: Vec::new(),
            table: frames.table,
            box_frame: frames.box_frame,
            box_spec: catalog.box_spec.clone(),
            box_colliders,
            dt: config.dt,
            time: 0.0,
            steps: 0,
            shapes_note: "primitives".to_string(),
            shapes: shape_set(config.mesh_dir.as_deref(), catalog),
        })
    }

    /// Adds an object of `spec` (a mesh hull, or `None`: the catalog primitive) at the world
    /// origin, upright, and returns its index; its id is `<name> #k`, k counting the copies.
    pub fn add_object(
        &mut self,
        catalog: &Catalog,
        spec: &catalog::ObjectSpec,
        hull: Option<SharedShape>,
    ) -> usize {
        let k = self
            .objects
            .iter()
            .filter(|o| o.spec.name == spec.name)
            .count()
            + 1;
        let id = spec.object_id(k);
        let object = make_object(&mut self.world, catalog, spec, id, hull);
        self.objects.push(object);
        self.objects.len() - 1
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

    /// Every frame's pose in `world`, as `/tf` gives them: `table`, `box`, the arm's links (URDF
    /// names), the objects (their ids).
    pub fn frames(&self) -> Vec<(String, crate::convert::FramePose)> {
        use crate::convert::frame_pose;
        let mut frames = Vec::with_capacity(2 + self.arm.links.len() + self.objects.len());
        frames.push(("table".to_string(), frame_pose(&self.table)));
        frames.push(("box".to_string(), frame_pose(&self.box_frame)));
        for (name, link) in &self.arm.links {
            frames.push((name.clone(), frame_pose(&self.arm.link_pose(*link))));
        }
        for (i, o) in self.objects.iter().enumerate() {
            frames.push((o.id.clone(), frame_pose(&self.object_pose(i))));
        }
        frames
    }

    /// A copy of the cell with its own physics world (same bodies, contacts and sleep states) and
    /// arm, for trying a placement without touching the episode: stepping the copy never changes
    /// this cell.
    pub fn fork(&self) -> Cell {
        let w = &self.world;
        let mut world = PhysicsWorld::new();
        world.gravity = w.gravity;
        world.integration_parameters = w.integration_parameters;
        world.islands = w.islands.clone();
        world.broad_phase = w.broad_phase.clone();
        world.narrow_phase = w.narrow_phase.clone();
        world.bodies = w.bodies.clone();
        world.colliders = w.colliders.clone();
        world.impulse_joints = w.impulse_joints.clone();
        world.multibody_joints = w.multibody_joints.clone();
        world.soft_bodies = w.soft_bodies.clone();
        Cell {
            world,
            arm: self.arm.clone(),
            objects: self.objects.clone(),
            table: self.table,
            box_frame: self.box_frame,
            box_spec: self.box_spec.clone(),
            box_colliders: self.box_colliders.clone(),
            dt: self.dt,
            time: self.time,
            steps: self.steps,
            shapes_note: self.shapes_note.clone(),
            shapes: self.shapes.clone(),
        }
    }

    /// Box height (world z) of the rim.
    pub fn rim_z(&self) -> f64 {
        self.box_frame.translation.z as f64 + self.box_inner().2
    }

    /// Advances the physics by one step.
    pub fn step(&mut self) {
        self.world.step();
        self.steps += 1;
        self.time = self.steps as f64 * self.dt;
    }

    fn lay_out(&mut self, layout: &Layout, seed: u64) -> Result<(), CellError> {
        let top = self.table_top() as Real;
        let footprints: Vec<layout::Footprint> =
            self.objects.iter().map(|o| footprint(self, o)).collect();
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
        let area = self.table_area();
        let lay = |footprints: &[layout::Footprint]| match layout {
            Layout::Given(p) => Ok(p.clone()),
            Layout::Scene(p) => layout::from_scene(&area, p, footprints),
            Layout::Auto => layout::auto(&area, footprints, seed),
        };
        // A crowded table may have no room for every tall object near enough to be carried high:
        // then they stand where they fit (the arm carries them as high as it reaches).
        let poses: Vec<layout::TablePose> = match lay(&footprints) {
            Ok(p) => p,
            Err(_) => {
                let anywhere: Vec<layout::Footprint> = footprints
                    .iter()
                    .map(|f| layout::Footprint {
                        max_radius: 1.0,
                        ..*f
                    })
                    .collect();
                lay(&anywhere).map_err(no_room)?
            }
        };
        for (i, (xy, yaw)) in poses.into_iter().enumerate() {
            let (mins, _) = self.objects[i].aabb_at(yaw);
            let rot = Rotation::from_rotation_z(yaw as Real) * self.objects[i].rest;
            let pose = Pose::from_parts(
                Vector::new(xy[0] as Real, xy[1] as Real, top - mins.z + 0.0005),
                rot,
            );
            self.objects[i].table_yaw = yaw;
            self.objects[i].table_xy = xy;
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

/// Step (m) of the search for the farthest ring an object is picked from ([`footprint`]): a
/// resolution of the layout, not a reach margin (that is [`crate::reach::REACH_MARGIN`]).
const RADIUS_STEP: f64 = 0.005;

/// Footprint at yaw 0 of an object in its rest orientation, and the farthest ring the arm picks
/// it from: its grasp (the TCP [`crate::reach::GRASP_DEPTH`] below its top) lifted 6 cm, and
/// lifted until its bottom clears the box rim by 3 cm, must be within reach
/// ([`crate::reach::max_tool_down_z`]): tall objects stand nearer the base.
fn footprint(cell: &Cell, o: &CellObject) -> layout::Footprint {
    let (mins, maxs) = o.aabb_at(0.0);
    let (half, centre) = ((maxs - mins) * 0.5, (maxs + mins) * 0.5);
    let height = (maxs.z - mins.z) as f64;
    let hang = height - crate::reach::GRASP_DEPTH.min(height / 2.0);
    let need = (cell.table_top() + hang + 0.06).max(cell.rim_z() + 0.03 + hang);
    let mut max_radius = 0.3;
    while max_radius < 1.0
        && crate::reach::max_tool_down_z(cell, max_radius + RADIUS_STEP).is_some_and(|z| z >= need)
    {
        max_radius += RADIUS_STEP;
    }
    layout::Footprint {
        half: [half.x as f64, half.y as f64],
        centre: [centre.x as f64, centre.y as f64],
        max_radius,
    }
}
