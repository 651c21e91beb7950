//! Which way up people packed each product: for each catalog name, the share of its BoxED
//! releases that had each of its body axes pointing up (+x, -x, +y, -y, +z, -z of our body
//! frame, the catalog's upright bounding box). People stood the bleach and the mustard upright
//! (95-97%), the cracker box mostly, the pudding box on its edge; a placement that packs an
//! object the way people did costs less ([`crate::params::Weights::pose`]).
//!
//! Derived from the dataset's release rotations mapped into our body frame
//! (`arm_bench`'s `replay::body_rotation`) by the `people_faces` binary, kept in
//! `config/people_faces.json` and built in. A product people never packed has no shares: no
//! preference.

use rapier3d::math::{Rotation, Vector};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The axes, in the order of the shares.
const AXES: [Vector; 6] = [
    Vector::X,
    Vector::NEG_X,
    Vector::Y,
    Vector::NEG_Y,
    Vector::Z,
    Vector::NEG_Z,
];

/// Shares of releases by the body axis pointing up, per product.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PeopleFaces {
    /// How many releases the shares come from, per product.
    pub releases: BTreeMap<String, usize>,
    /// Per product: shares of +x, -x, +y, -y, +z, -z up (they sum to 1).
    pub shares: BTreeMap<String, [f64; 6]>,
}

impl PeopleFaces {
    /// The table derived from the shared BoxED scenes (`config/people_faces.json`).
    pub fn builtin() -> PeopleFaces {
        serde_json::from_str(include_str!("../../../config/people_faces.json")).unwrap_or_default()
    }

    /// Counts releases: (catalog name, body rotation at release in a z-up frame).
    pub fn count(releases: impl IntoIterator<Item = (String, Rotation)>) -> PeopleFaces {
        let mut counts: BTreeMap<String, [usize; 6]> = BTreeMap::new();
        for (name, rotation) in releases {
            counts.entry(name).or_default()[up_axis(rotation)] += 1;
        }
        let mut faces = PeopleFaces::default();
        for (name, c) in counts {
            let n: usize = c.iter().sum();
            faces.releases.insert(name.clone(), n);
            faces
                .shares
                .insert(name, c.map(|k| k as f64 / n.max(1) as f64));
        }
        faces
    }

    /// Share of people's releases of `name` with the same body axis up as resting pose `rest`
    /// (a body rotation before yaw); `None` for a product people never packed.
    pub fn share(&self, name: &str, rest: Rotation) -> Option<f64> {
        self.shares.get(name).map(|s| s[up_axis(rest)])
    }
}

/// Index into [`AXES`] of the body axis nearest to pointing up under `rotation`.
fn up_axis(rotation: Rotation) -> usize {
    let up = rotation.inverse() * Vector::Z;
    (0..AXES.len())
        .max_by(|&a, &b| up.dot(AXES[a]).total_cmp(&up.dot(AXES[b])))
        .unwrap_or(4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn shares_count_which_body_axis_pointed_up() {
        let upright = Rotation::from_rotation_z(0.7);
        let on_side = Rotation::from_rotation_z(-1.2) * Rotation::from_rotation_x(FRAC_PI_2);
        let releases =
            [upright, upright, upright, on_side].map(|r| ("021 bleach cleanser".to_string(), r));
        let faces = PeopleFaces::count(releases);
        assert_eq!(faces.releases["021 bleach cleanser"], 4);
        assert_eq!(
            faces.share("021 bleach cleanser", Rotation::IDENTITY),
            Some(0.75)
        );
        // Rx(pi/2) turns body -y up.
        let side = Rotation::from_rotation_x(FRAC_PI_2);
        assert_eq!(faces.share("021 bleach cleanser", side), Some(0.25));
        assert_eq!(faces.share("013 apple", Rotation::IDENTITY), None);
    }

    #[test]
    fn the_built_in_table_has_people_standing_the_bleach_upright() {
        let faces = PeopleFaces::builtin();
        let upright = faces
            .share("021 bleach cleanser", Rotation::IDENTITY)
            .unwrap();
        let down = Rotation::from_rotation_x(std::f32::consts::PI);
        let either = upright + faces.share("021 bleach cleanser", down).unwrap();
        assert!(either > 0.9, "{faces:?}");
    }
}
