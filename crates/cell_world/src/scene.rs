//! BoxED scenes as tables: what lay on a scene's table and where (`initial_objects.json`), read
//! with the `boxed` crate's loader and turned into REP 103 by its Unity conversion (`boxed::frame`). The
//! scene's objects are an order ([`SceneTable::items`]); their arrangement, mapped into the arm's
//! reach ([`crate::layout::from_scene`]), is its table layout ([`SceneTable::layout_for`]).

use crate::cell::Layout;
use boxed::dataset::{self, DatasetError, LoadOptions};
use boxed::frame::Rigid;
use catalog::Catalog;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    #[error("{path}: object {name:?} is not in the catalog")]
    Unknown { path: String, name: String },
    #[error("{item} is not on the table of scene {scene} (the order has more than its {have})")]
    NotOnTable {
        scene: String,
        item: String,
        have: usize,
    },
}

/// A scene's table: catalog names and world (x, y) positions (REP 103, the scene's own frame).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneTable {
    /// `p10_s1`.
    pub key: String,
    pub objects: Vec<(String, [f64; 2])>,
}

impl SceneTable {
    /// Reads a scene folder (`.../Dataset/p10_s1`).
    pub fn load(dir: &Path, catalog: &Catalog) -> Result<SceneTable, SceneError> {
        let scene = dataset::load_scene(dir, LoadOptions::default())?;
        Self::from_scene(&scene, catalog)
    }

    pub fn from_scene(scene: &dataset::Scene, catalog: &Catalog) -> Result<SceneTable, SceneError> {
        let objects = scene
            .initial_objects
            .iter()
            .map(|o| {
                let spec = catalog.lookup(&o.name).ok_or_else(|| SceneError::Unknown {
                    path: scene.dir.join("initial_objects.json").display().to_string(),
                    name: o.name.clone(),
                })?;
                let t = Rigid::from_unity(&o.pose).translation;
                Ok((spec.name.clone(), [t[0], t[1]]))
            })
            .collect::<Result<_, SceneError>>()?;
        Ok(SceneTable {
            key: scene.key(),
            objects,
        })
    }

    /// The scene's objects as an order's items (copies repeated), in the file's order.
    pub fn items(&self) -> Vec<String> {
        self.objects.iter().map(|(n, _)| n.clone()).collect()
    }

    /// The scene's arrangement for an order's items: the k-th copy of an item stands where the
    /// scene's k-th object of that name stood. Scene objects the order lacks are left out.
    pub fn layout_for(&self, items: &[String], catalog: &Catalog) -> Result<Layout, SceneError> {
        let mut used = vec![false; self.objects.len()];
        let mut xy = Vec::with_capacity(items.len());
        for item in items {
            let name = catalog
                .lookup(item)
                .map_or(item.as_str(), |s| s.name.as_str());
            let same = |(n, _): &(String, [f64; 2])| n == name;
            let free = (0..self.objects.len()).find(|&j| !used[j] && same(&self.objects[j]));
            let j = free.ok_or_else(|| SceneError::NotOnTable {
                scene: self.key.clone(),
                item: item.clone(),
                have: self.objects.iter().filter(|o| same(o)).count(),
            })?;
            used[j] = true;
            xy.push(self.objects[j].1);
        }
        Ok(Layout::Scene(xy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> SceneTable {
        let obj = |n: &str, x: f64, y: f64| (n.to_string(), [x, y]);
        SceneTable {
            key: "p1_s1".into(),
            objects: vec![
                obj("018 plum", 0.0, 1.0),
                obj("004 sugar box", 0.1, 2.0),
                obj("018 plum", 0.2, 3.0),
            ],
        }
    }

    #[test]
    fn copies_take_the_scene_objects_in_turn() {
        let c = Catalog::builtin();
        let items: Vec<String> = ["plum", "018 plum", "004 sugar box"]
            .map(String::from)
            .to_vec();
        let Layout::Scene(xy) = table().layout_for(&items, &c).unwrap() else {
            panic!("a scene layout")
        };
        assert_eq!(xy, vec![[0.0, 1.0], [0.2, 3.0], [0.1, 2.0]]);
        let err = table()
            .layout_for(&vec!["018 plum".to_string(); 3], &c)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("not on the table of scene p1_s1 (the order has more than its 2)"),
            "{err}"
        );
    }

    #[test]
    fn reads_initial_objects_in_ros_axes() {
        let unity = |x: f64, z: f64| dataset::InitialObject {
            raw_name: String::new(),
            name: "018 plum".into(),
            instance: 1,
            pose: dataset::Pose {
                rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                translation: [x, 0.7, z],
            },
        };
        let scene = dataset::Scene {
            participant: 3,
            scene: 2,
            dir: "p3_s2".into(),
            placements: Vec::new(),
            initial_objects: vec![unity(1.5, -0.7)],
            trajectories: Vec::new(),
            camera: None,
        };
        let t = SceneTable::from_scene(&scene, &Catalog::builtin()).unwrap();
        // Unity forward (+z) is ROS +x, Unity right (+x) is ROS -y.
        assert_eq!(t.objects, vec![("018 plum".to_string(), [-0.7, -1.5])]);
        assert_eq!(t.key, "p3_s2");
    }
}
