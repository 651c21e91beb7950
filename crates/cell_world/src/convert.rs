//! The one place where geometry types change representation.
//!
//! rapier3d 0.36 / parry3d 0.31 compute in glam (`f32` [`Pose`], [`Vector`], [`Rotation`]); its
//! multibody IK and the URDF loader still speak nalgebra and `f64` arrays. The library's public
//! results use plain `f64` arrays ([`FramePose`]) so callers (the DDS node, tests, the bench) need
//! neither math library. Every conversion lives here, so a change of math backend touches one file.

use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::na;

/// A pose in a parent frame (the world unless said otherwise): position in metres and unit
/// quaternion `[x, y, z, w]`, REP 103 axes (x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FramePose {
    pub position: [f64; 3],
    pub orientation: [f64; 4],
}

impl FramePose {
    pub const IDENTITY: FramePose = FramePose {
        position: [0.0; 3],
        orientation: [0.0, 0.0, 0.0, 1.0],
    };
}

pub fn vector(v: [f64; 3]) -> Vector {
    Vector::new(v[0] as Real, v[1] as Real, v[2] as Real)
}

pub fn array(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

pub fn frame_pose(p: &Pose) -> FramePose {
    let q = p.rotation;
    FramePose {
        position: array(p.translation),
        orientation: [q.x as f64, q.y as f64, q.z as f64, q.w as f64],
    }
}

/// The pose of `p`, its quaternion normalised unless it is a unit one already (so a pose made
/// by [`frame_pose`] comes back bit for bit).
pub fn pose(p: &FramePose) -> Pose {
    let o = p.orientation;
    let q = Rotation::from_xyzw(o[0] as Real, o[1] as Real, o[2] as Real, o[3] as Real);
    let q = if (q.length_squared() - 1.0).abs() > 4.0 * Real::EPSILON {
        q.normalize()
    } else {
        q
    };
    Pose::from_parts(vector(p.position), q)
}

/// URDF `rpy` (fixed-axis roll about x, then pitch about y, then yaw about z) as a rotation.
pub fn rpy(rpy: [f64; 3]) -> Rotation {
    Rotation::from_rotation_z(rpy[2] as Real)
        * Rotation::from_rotation_y(rpy[1] as Real)
        * Rotation::from_rotation_x(rpy[0] as Real)
}

/// A URDF `<origin xyz rpy>` as a pose.
pub fn urdf_pose(p: &rapier3d_urdf::urdf_rs::Pose) -> Pose {
    Pose::from_parts(vector(*p.xyz), rpy(*p.rpy))
}

/// Yaw (rotation about world z) of a rotation, radians.
pub fn yaw(r: Rotation) -> f64 {
    let x = r * Vector::X;
    (x.y as f64).atan2(x.x as f64)
}

/// The 6-vector (linear, angular) nalgebra form rapier's IK uses for a spatial error.
pub fn spatial(linear: Vector, angular: Vector) -> na::SVector<Real, 6> {
    na::SVector::<Real, 6>::from_column_slice(&[
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    ])
}

/// A zeroed nalgebra displacement vector for `n` generalized coordinates.
pub fn dvector_zeros(n: usize) -> na::DVector<Real> {
    na::DVector::zeros(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_pose_round_trips() {
        let p = Pose::from_parts(Vector::new(0.1, -0.2, 0.9), rpy([0.3, -0.2, 1.1]));
        let back = pose(&frame_pose(&p));
        assert!((back.translation - p.translation).length() < 1e-6);
        assert!(back.rotation.angle_between(p.rotation) < 1e-5);
    }

    #[test]
    fn rpy_is_fixed_axis_xyz() {
        let r = rpy([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!(((r * Vector::X) - Vector::Y).length() < 1e-6);
        let r = rpy([-std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        assert!(((r * Vector::Z) - Vector::Y).length() < 1e-6);
        assert!((yaw(rpy([0.0, 0.0, 0.7])) - 0.7).abs() < 1e-6);
    }
}
