//! The fixed part of the cell, read from URDF with rapier3d-urdf: `urdf/cell.urdf` (table, box and
//! arm mount, each link with collision geometry a fixed body) and `urdf/arm.urdf` (the arm, one
//! kinematic multibody whose joints follow the IK exactly, kept out of the stepped world: see
//! [`Arm`]).

use super::groups;
use rapier3d::math::Pose;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use std::path::Path;

use super::CellError;
use catalog::Catalog;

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
    /// The URDF's position limits (rad or m) and speed limit (rad/s or m/s).
    pub lower: f64,
    pub upper: f64,
    pub max_velocity: f64,
}

/// The arm: its kinematic model, a multibody in body and joint sets of its own that the world
/// never steps (rapier would update its mass matrix every step, kinematic or not: 40% of the
/// episode's time), and one kinematic body in the world, the TCP, that follows the model's TCP
/// link and holds objects. The model answers the IK and the links' poses (`/tf`).
#[derive(Debug, Clone)]
pub struct Arm {
    /// URDF link name and multibody link id, for every link.
    pub links: Vec<(String, usize)>,
    /// Movable joints in URDF order (6 arm joints, 2 fingers).
    pub joints: Vec<ArmJoint>,
    pub tcp_link: usize,
    /// The TCP in the world: a position-based kinematic body without colliders, moved to the
    /// model's TCP link (`motion`).
    pub tcp_body: RigidBodyHandle,
    /// Pose of `base_link` in the world.
    pub mount: Pose,
    /// The model's link bodies (their mass properties; never stepped, poses not kept up to date).
    bodies: RigidBodySet,
    multibodies: MultibodyJointSet,
    multibody: MultibodyIndex,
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

    /// The arm's multibody (the model, not in the world).
    pub fn multibody(&self) -> &Multibody {
        self.multibodies
            .get_multibody(self.multibody)
            .expect("the arm's multibody")
    }

    /// The arm's multibody to change, and the model's bodies its kinematics read.
    pub fn multibody_mut(&mut self) -> (&mut Multibody, &RigidBodySet) {
        let mb = self
            .multibodies
            .get_multibody_mut(self.multibody)
            .expect("the arm's multibody");
        (mb, &self.bodies)
    }

    /// World pose of a multibody link, as of the last forward kinematics.
    pub fn link_pose(&self, link: usize) -> Pose {
        self.multibody()
            .link(link)
            .map_or(self.mount, |l| *l.local_to_world())
    }
}

/// Frames of `cell.urdf`, resolved into the world.
pub(super) struct CellFrames {
    pub table: Pose,
    pub box_frame: Pose,
    pub mount: Pose,
}

/// Reads `file` from `dir`, or the built-in copy when there is no folder.
fn read_urdf(
    dir: Option<&Path>,
    file: &str,
    builtin: &str,
    options: UrdfLoaderOptions,
) -> Result<(UrdfRobot, rapier3d_urdf::urdf_rs::Robot, String), CellError> {
    let (loaded, origin) = match dir {
        Some(dir) => {
            let path = dir.join(file);
            let origin = path.display().to_string();
            (UrdfRobot::from_file(&path, options, None), origin)
        }
        None => {
            let origin = format!("the built-in {file}");
            (
                UrdfRobot::from_str(builtin, options, Path::new(".")),
                origin,
            )
        }
    };
    let (robot, urdf) = loaded.map_err(|e| CellError::Urdf {
        path: origin.clone(),
        message: e.to_string(),
    })?;
    Ok((robot, urdf, origin))
}

/// Loads `cell.urdf`: every link with collision geometry becomes a fixed body; returns the frames.
pub(super) fn load_cell_urdf(
    world: &mut PhysicsWorld,
    dir: Option<&Path>,
    catalog: &Catalog,
) -> Result<(CellFrames, Vec<ColliderHandle>), CellError> {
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
    let (robot, urdf, path) = read_urdf(dir, "cell.urdf", super::BUILTIN_CELL_URDF, options)?;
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
    let missing = |what: &str| CellError::Invalid(format!("{path} has no link `{what}`"));
    let frames = CellFrames {
        table: table.ok_or_else(|| missing("table"))?,
        box_frame: box_frame.ok_or_else(|| missing("box"))?,
        mount: mount.ok_or_else(|| missing("arm_mount"))?,
    };
    Ok((frames, box_colliders))
}

/// Loads `arm.urdf` as a kinematic multibody at `mount`, in sets of its own, and puts its TCP
/// into the world as a kinematic body. Joint limits are cleared (an all-kinematic multibody with
/// limits panics in rapier 0.36); the motion module enforces the finger range.
pub(super) fn load_arm(
    world: &mut PhysicsWorld,
    dir: Option<&Path>,
    mount: Pose,
) -> Result<Arm, CellError> {
    // The links' colliders would touch nothing: the model has none.
    let options = UrdfLoaderOptions {
        create_colliders_from_collision_shapes: false,
        create_colliders_from_visual_shapes: false,
        make_roots_fixed: true,
        shift: mount,
        ..Default::default()
    };
    let (mut robot, urdf, _) = read_urdf(dir, "arm.urdf", super::BUILTIN_ARM_URDF, options)?;
    for j in &mut robot.joints {
        j.joint.limit_axes = JointAxesMask::empty();
    }
    let link_names: Vec<String> = robot
        .links
        .iter()
        .map(|l| urdf.links[l.urdf_link_index].name.clone())
        .collect();
    let joint_names: Vec<(String, bool, rapier3d_urdf::urdf_rs::JointLimit)> = robot
        .joints
        .iter()
        .map(|j| {
            let uj = &urdf.joints[j.urdf_joint_index];
            (
                uj.name.clone(),
                !matches!(uj.joint_type, rapier3d_urdf::urdf_rs::JointType::Fixed),
                uj.limit.clone(),
            )
        })
        .collect();
    let mut bodies = RigidBodySet::new();
    let mut multibodies = MultibodyJointSet::new();
    let handles = robot.insert_using_multibody_joints(
        &mut bodies,
        &mut ColliderSet::new(),
        &mut multibodies,
        UrdfMultibodyOptions::JOINTS_ARE_KINEMATIC | UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );
    let link_of = |body: RigidBodyHandle, multibodies: &MultibodyJointSet| {
        multibodies.rigid_body_link(body).copied()
    };
    let tcp = link_names
        .iter()
        .position(|n| n == "tcp")
        .ok_or_else(|| CellError::Invalid("arm.urdf has no link `tcp`".into()))?;
    let tcp = link_of(handles.links[tcp].body, &multibodies)
        .ok_or_else(|| CellError::Invalid("`tcp` is not part of the arm's multibody".into()))?;
    let mut links = Vec::new();
    for (name, l) in link_names.iter().zip(&handles.links) {
        let link = link_of(l.body, &multibodies)
            .filter(|l| l.multibody == tcp.multibody)
            .ok_or_else(|| CellError::Invalid(format!("arm.urdf link {name} is not in the arm")))?;
        links.push((name.clone(), link.id));
    }
    // The first forward kinematics turns the fixed root's free joint into a fixed one, which
    // renumbers the generalized coordinates: do it before reading them.
    let no_multibody = || CellError::Invalid("the arm's multibody is missing".into());
    multibodies
        .get_multibody_mut(tcp.multibody)
        .ok_or_else(no_multibody)?
        .forward_kinematics(&bodies, true);
    let mb = multibodies
        .get_multibody(tcp.multibody)
        .ok_or_else(no_multibody)?;
    let mut joints = Vec::new();
    for (jh, (name, movable, limit)) in handles.joints.iter().zip(joint_names) {
        if !movable {
            continue;
        }
        let bad = |what: &str| CellError::Invalid(format!("arm.urdf joint {name}: {what}"));
        let link_id = link_of(jh.link2, &multibodies)
            .ok_or_else(|| bad("its link is not in the multibody"))?
            .id;
        let link = mb.link(link_id).ok_or_else(|| bad("no such link"))?;
        let locked = link.joint.data.locked_axes.bits();
        let coord = (0..6)
            .find(|i| locked & (1 << i) == 0)
            .ok_or_else(|| bad("a movable joint with no free axis"))? as usize;
        joints.push(ArmJoint {
            is_finger: name.contains("finger"),
            name,
            link_id,
            dof: link.assembly_id(),
            coord,
            lower: limit.lower,
            upper: limit.upper,
            max_velocity: limit.velocity,
        });
    }
    let tcp_pose = *mb.link(tcp.id).ok_or_else(no_multibody)?.local_to_world();
    let tcp_body = world
        .bodies
        .insert(RigidBodyBuilder::kinematic_position_based().pose(tcp_pose));
    Ok(Arm {
        links,
        joints,
        tcp_link: tcp.id,
        tcp_body,
        mount,
        bodies,
        multibodies,
        multibody: tcp.multibody,
    })
}
