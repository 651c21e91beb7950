//! The arm's chain from the URDF: its joints and limits, the TCP's pose, the IK.

use crate::Pose;
use k::nalgebra::{DMatrix, DVector};

/// Why the kinematics could not be built or solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    #[error("cannot read the URDF: {0}")]
    Urdf(String),
    #[error("the URDF has no link `{0}`")]
    NoLink(&'static str),
    #[error("{0} joint values for {1} joints")]
    WrongLength(usize, usize),
    #[error("the IK found no joints for the pose: {0}")]
    NoSolution(String),
}

/// A movable joint of the arm (the fingers are the gripper's), with the URDF's limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    /// Speed limit (rad/s).
    pub max_velocity: f64,
}

/// The arm from its base to the tool-centre point, standing where the cell puts it.
pub struct Kinematics {
    chain: k::SerialChain<f64>,
    joints: Vec<Joint>,
    mount: Pose,
}

/// The cell's own URDF files, built in.
pub const BUILTIN_ARM_URDF: &str = include_str!("../../../urdf/arm.urdf");
pub const BUILTIN_CELL_URDF: &str = include_str!("../../../urdf/cell.urdf");

/// How near (m, rad) the IK must come to its target.
const IK_DISTANCE: f64 = 1e-5;
const IK_ANGLE: f64 = 1e-4;
/// The damping of the IK's least squares.
const IK_DAMPING: f64 = 0.05;
/// Most Jacobian steps of one solve.
const IK_STEPS: usize = 300;

impl Kinematics {
    /// The cell's own arm (`urdf/arm.urdf`, `urdf/cell.urdf`, built in).
    pub fn builtin() -> Result<Kinematics, KinematicsError> {
        Kinematics::from_urdf(BUILTIN_ARM_URDF, BUILTIN_CELL_URDF)
    }

    /// The arm of `arm_urdf`, its `base_link` at the `arm_mount` link of `cell_urdf`.
    pub fn from_urdf(arm_urdf: &str, cell_urdf: &str) -> Result<Kinematics, KinematicsError> {
        let read = |text: &str| {
            urdf_rs::read_from_string(text).map_err(|e| KinematicsError::Urdf(e.to_string()))
        };
        let mount = link_pose(&read(cell_urdf)?, "arm_mount")?;
        let arm: k::Chain<f64> = read(arm_urdf)?.into();
        let tcp = arm.find_link("tcp").ok_or(KinematicsError::NoLink("tcp"))?;
        let chain = k::SerialChain::from_end(tcp);
        chain.set_origin(mount);
        let joints = chain
            .iter_joints()
            .map(|j| {
                let range = j.limits.unwrap_or(k::joint::Range::new(f64::MIN, f64::MAX));
                Joint {
                    name: j.name.clone(),
                    lower: range.min,
                    upper: range.max,
                    max_velocity: f64::INFINITY,
                }
            })
            .collect::<Vec<_>>();
        let joints = with_speed_limits(joints, &read(arm_urdf)?);
        Ok(Kinematics {
            chain,
            joints,
            mount,
        })
    }

    /// Where the arm's `base_link` stands in the world.
    pub fn mount(&self) -> Pose {
        self.mount
    }

    /// The arm's movable joints, base first (as `/joint_states` and the controller name them).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// The TCP's pose in the world with the joints at `q`.
    pub fn tcp(&self, q: &[f64]) -> Result<Pose, KinematicsError> {
        self.set(q)?;
        Ok(self.chain.end_transform())
    }

    /// Joint values that put the TCP at `target`, found from `seed` (where the arm is).
    /// Damped least squares (damping 0.05, as the simulated arm's own IK), so a pose
    /// near a singularity is still reached smoothly.
    pub fn solve(&self, target: &Pose, seed: &[f64]) -> Result<Vec<f64>, KinematicsError> {
        let mut q = seed.to_vec();
        let mut off = (f64::INFINITY, f64::INFINITY);
        for _ in 0..IK_STEPS {
            self.set(&q)?;
            let now = self.chain.end_transform();
            let dp = target.translation.vector - now.translation.vector;
            let dr = (target.rotation * now.rotation.inverse()).scaled_axis();
            off = (dp.norm(), dr.norm());
            if off.0 < IK_DISTANCE && off.1 < IK_ANGLE {
                return Ok(q);
            }
            let j = k::jacobian(&self.chain);
            let error = DVector::from_column_slice(&[dp.x, dp.y, dp.z, dr.x, dr.y, dr.z]);
            let damped = &j * j.transpose() + DMatrix::identity(6, 6) * (IK_DAMPING * IK_DAMPING);
            let Some(inverse) = damped.try_inverse() else {
                break;
            };
            let step = j.transpose() * inverse * error;
            for (qi, d) in q.iter_mut().zip(step.iter()) {
                *qi += d;
            }
        }
        Err(KinematicsError::NoSolution(format!(
            "{:.2} mm and {:.4} rad short of the pose",
            off.0 * 1000.0,
            off.1
        )))
    }

    fn set(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.joints.len() {
            return Err(KinematicsError::WrongLength(q.len(), self.joints.len()));
        }
        self.chain.set_joint_positions_unchecked(q);
        Ok(())
    }
}

/// The speed limit of each of `joints`, from the URDF's `<limit velocity=...>`.
fn with_speed_limits(mut joints: Vec<Joint>, robot: &urdf_rs::Robot) -> Vec<Joint> {
    for j in &mut joints {
        if let Some(u) = robot.joints.iter().find(|u| u.name == j.name) {
            j.max_velocity = u.limit.velocity;
        }
    }
    joints
}

/// The world pose of link `link` of the cell's robot description `cell_urdf` (`box`: the centre
/// of the box's inner floor; `arm_mount`: where the arm stands).
pub fn cell_frame(cell_urdf: &str, link: &'static str) -> Result<Pose, KinematicsError> {
    let robot =
        urdf_rs::read_from_string(cell_urdf).map_err(|e| KinematicsError::Urdf(e.to_string()))?;
    link_pose(&robot, link)
}

/// The world pose of `link` in `robot` (its root at the world origin).
fn link_pose(robot: &urdf_rs::Robot, link: &'static str) -> Result<Pose, KinematicsError> {
    let chain: k::Chain<f64> = robot.into();
    chain.update_transforms();
    let node = chain.find_link(link).ok_or(KinematicsError::NoLink(link))?;
    node.world_transform().ok_or(KinematicsError::NoLink(link))
}
