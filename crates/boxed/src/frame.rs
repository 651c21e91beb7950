//! The one place where BoxED's Unity frame becomes the ROS frame.
//!
//! Unity is left-handed with Y up; ROS (REP 103) is right-handed with X forward, Y left, Z up.
//! The axis map is `x_ros = z_unity, y_ros = -x_unity, z_ros = y_unity`, i.e. `p_ros = C p_unity`
//! with `C = [[0,0,1],[-1,0,0],[0,1,0]]` (det -1: it flips handedness). A rotation (or a whole
//! rigid transform, absolute or relative) converts by conjugation, `R_ros = C R_unity C^T`,
//! which keeps det +1, so composing poses before or after conversion gives the same result.
//! No offset is added: the table top, about 0.70 m up Unity's Y in the data, is 0.70 m up Z.

use packing_msgs::geometry_msgs::{Point, Pose, Quaternion};

/// A rigid pose exactly as BoxED stores it (Unity world frame, left-handed, Y up).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct UnityPose {
    /// Row-major 3x3 rotation matrix.
    pub rotation: [[f64; 3]; 3],
    /// Metres.
    pub translation: [f64; 3],
}

pub type Matrix = [[f64; 3]; 3];

/// The Unity -> ROS axis map.
pub const C: Matrix = [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

pub fn mul(a: &Matrix, b: &Matrix) -> Matrix {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

pub fn transpose(a: &Matrix) -> Matrix {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = a[j][i];
        }
    }
    m
}

pub fn apply(a: &Matrix, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

pub fn det(a: &Matrix) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// A rigid transform (rotation, then translation) in the ROS frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    pub rotation: Matrix,
    pub translation: [f64; 3],
}

impl Rigid {
    /// A BoxED pose (Unity frame) in the ROS frame.
    pub fn from_unity(pose: &UnityPose) -> Rigid {
        Rigid {
            rotation: mul(&mul(&C, &pose.rotation), &transpose(&C)),
            translation: apply(&C, pose.translation),
        }
    }

    /// `self * other`: `other` expressed in `self`'s frame, taken to `self`'s parent.
    pub fn compose(&self, other: &Rigid) -> Rigid {
        let t = apply(&self.rotation, other.translation);
        Rigid {
            rotation: mul(&self.rotation, &other.rotation),
            translation: [0, 1, 2].map(|i| t[i] + self.translation[i]),
        }
    }

    pub fn inverse(&self) -> Rigid {
        let r = transpose(&self.rotation);
        let t = apply(&r, self.translation);
        Rigid {
            rotation: r,
            translation: t.map(|v| -v),
        }
    }

    pub fn to_pose(&self) -> Pose {
        let [x, y, z, w] = quaternion(&self.rotation);
        Pose {
            position: Point {
                x: self.translation[0],
                y: self.translation[1],
                z: self.translation[2],
            },
            orientation: Quaternion { x, y, z, w },
        }
    }
}

/// The unit quaternion `[x, y, z, w]` (w >= 0) of a rotation matrix (Shepperd's method; the
/// data's slightly non-orthogonal matrices give the nearest unit quaternion).
pub fn quaternion(m: &Matrix) -> [f64; 4] {
    let trace = m[0][0] + m[1][1] + m[2][2];
    let q = if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        [
            (m[2][1] - m[1][2]) / s,
            (m[0][2] - m[2][0]) / s,
            (m[1][0] - m[0][1]) / s,
            0.25 * s,
        ]
    } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
        let s = (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt() * 2.0;
        [
            0.25 * s,
            (m[0][1] + m[1][0]) / s,
            (m[0][2] + m[2][0]) / s,
            (m[2][1] - m[1][2]) / s,
        ]
    } else if m[1][1] > m[2][2] {
        let s = (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt() * 2.0;
        [
            (m[0][1] + m[1][0]) / s,
            0.25 * s,
            (m[1][2] + m[2][1]) / s,
            (m[0][2] - m[2][0]) / s,
        ]
    } else {
        let s = (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt() * 2.0;
        [
            (m[0][2] + m[2][0]) / s,
            (m[1][2] + m[2][1]) / s,
            0.25 * s,
            (m[1][0] - m[0][1]) / s,
        ]
    };
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
    if n > 0.0 && n.is_finite() {
        q.map(|v| sign * v / n)
    } else {
        [0.0, 0.0, 0.0, 1.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unity(rotation: Matrix, translation: [f64; 3]) -> UnityPose {
        UnityPose {
            rotation,
            translation,
        }
    }

    #[test]
    fn axes_map_as_rep_103_says() {
        // Unity up (+Y) is ROS up (+Z); Unity forward (+Z) is ROS forward (+X); Unity right (+X)
        // is ROS right (-Y).
        let up = Rigid::from_unity(&unity(IDENTITY, [0.0, 0.7, 0.0]));
        assert_eq!(up.translation, [0.0, 0.0, 0.7]);
        assert_eq!(
            Rigid::from_unity(&unity(IDENTITY, [0.0, 0.0, 2.0])).translation,
            [2.0, 0.0, 0.0]
        );
        assert_eq!(
            Rigid::from_unity(&unity(IDENTITY, [3.0, 0.0, 0.0])).translation,
            [0.0, -3.0, 0.0]
        );
        assert!(
            (det(&C) + 1.0).abs() < 1e-12,
            "C is improper: it flips handedness"
        );
    }

    const IDENTITY: Matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn a_turn_about_unity_up_is_a_turn_about_ros_up() {
        // Unity's left-handed +90 deg about +Y takes +Z (forward) to +X (right) ...
        let yaw: Matrix = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
        assert_eq!(apply(&yaw, [0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]);
        let r = Rigid::from_unity(&unity(yaw, [0.0; 3]));
        // ... which in ROS takes forward (+X) to right (-Y): -90 deg about +Z.
        let v = apply(&r.rotation, [1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-12 && (v[1] + 1.0).abs() < 1e-12 && v[2].abs() < 1e-12);
        assert!((det(&r.rotation) - 1.0).abs() < 1e-12);
        let [x, y, z, w] = quaternion(&r.rotation);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            x.abs() < 1e-12 && y.abs() < 1e-12 && (z + h).abs() < 1e-12 && (w - h).abs() < 1e-12
        );
    }

    #[test]
    fn conversion_commutes_with_composition_and_inverse() {
        let a = unity(
            [[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]],
            [0.1, 0.7, -0.4],
        );
        let b = unity(
            [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            [0.02, 0.0, 0.17],
        );
        // Compose in Unity, then convert ...
        let unity_ab = unity(
            mul(&a.rotation, &b.rotation),
            [0, 1, 2].map(|i| apply(&a.rotation, b.translation)[i] + a.translation[i]),
        );
        let left = Rigid::from_unity(&unity_ab);
        // ... or convert, then compose.
        let right = Rigid::from_unity(&a).compose(&Rigid::from_unity(&b));
        for i in 0..3 {
            assert!((left.translation[i] - right.translation[i]).abs() < 1e-12);
            for j in 0..3 {
                assert!((left.rotation[i][j] - right.rotation[i][j]).abs() < 1e-12);
            }
        }
        let id = right.compose(&right.inverse());
        assert!(id.translation.iter().all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn shared_scenes_give_proper_rotations_and_the_table_is_up_z() {
        let Some(dir) = crate::dataset::shared_for_tests() else {
            return;
        };
        let options = crate::dataset::LoadOptions::default();
        let scenes = crate::dataset::load_dataset(&dir, options).unwrap();
        let mut heights = Vec::new();
        for s in &scenes {
            for o in &s.initial_objects {
                let r = Rigid::from_unity(&o.pose);
                assert!(
                    (det(&r.rotation) - 1.0).abs() < 1e-3,
                    "{} {}",
                    s.key(),
                    o.raw_name
                );
                heights.push(r.translation[2]);
            }
            for p in &s.placements {
                for pose in [&p.pick, &p.place] {
                    let d = det(&Rigid::from_unity(pose).rotation);
                    assert!((d - 1.0).abs() < 1e-3, "{} {}: det {d}", s.key(), p.id);
                }
            }
        }
        heights.sort_by(f64::total_cmp);
        let median = heights[heights.len() / 2];
        // Objects rest on the table: about 0.70 m up in this data (not the 0.85 m of the
        // Unity scene's table model), and up is +Z.
        assert!(
            (0.65..0.75).contains(&median),
            "median object height {median}"
        );
    }
}
