//! BoxED loader: reads the human packing demonstrations collected in VR.
//!
//! A dataset folder holds one `p<P>_s<S>/` folder per scene (participant P, scene S) with
//! `PickPlace_dataset.json` (the placements in the order they happened), `initial_objects.json`
//! (the table at the start) and, on request, `<id>_trajectory.json` (each object's pose from
//! pick-up to release at 20 Hz) and `main_camera_trajectory.json` (the headset, some participants
//! only). Poses are kept exactly as stored: Unity world frame, left-handed, Y up, rotations as
//! row-major 3x3 matrices, translations in metres. Converting them is the caller's business (the
//! VR simulator reuses this loader for that).
//!
//! The packing order counts each physical object (instance id) at its first placement: a person
//! who picks an object up again and re-places it does not pack it twice. Copies of one object are
//! separate items. [`Scene::order`] gives that order; [`Scene::demonstration`] turns a scene into
//! the training input of the learners (`sequence::train`).
//!
//! Every failure is a [`DatasetError`] that names the file and what is wrong; nothing panics on
//! bad input.

/// Where the BoxED dataset is when nobody says: `$BOXED_DATASET`, else `shared/boxed/Dataset`
/// beside the current folder or any folder above it (a checkout's `../shared`), so an installed
/// binary looks where it runs, not where it was built.
pub fn default_dir() -> Option<std::path::PathBuf> {
    find_shared("BOXED_DATASET", "shared/boxed/Dataset")
}

/// The BoxED object meshes, found like [`default_dir`]: `$BOXED_MESHES`, else
/// `shared/boxed/meshes` beside the current folder or above it.
pub fn default_meshes_dir() -> Option<std::path::PathBuf> {
    find_shared("BOXED_MESHES", "shared/boxed/meshes")
}

/// The mesh of an object in a BoxED mesh folder: the OBJ file whose name starts with the object's
/// number (`005 Tomato Coup Can.obj` for `005 tomato soup can`; the first such file in name
/// order). Toothbrush, toothpaste (one combined model) and the egg carton (no model) have none.
pub fn mesh_file(dir: &Path, object: &str) -> Option<PathBuf> {
    let number = object.split(' ').next()?;
    let prefix = format!("{number} ");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj"))
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(&prefix))
        })
        .collect();
    files.sort();
    files.into_iter().next()
}

/// `$variable`, else the first `folder` found in the current folder or the ones above it.
fn find_shared(variable: &str, folder: &str) -> Option<std::path::PathBuf> {
    if let Some(d) = std::env::var_os(variable) {
        return Some(d.into());
    }
    let here = std::env::current_dir().ok()?;
    here.ancestors()
        .map(|dir| dir.join(folder))
        .find(|candidate| candidate.is_dir())
}

/// For tests and benches on the shared scenes: the default folder, or None after saying plainly
/// that it is absent. With `PACKING_REQUIRE_DATASET=1` (as CI runs) an absent dataset fails the
/// test instead of skipping it.
pub fn shared_for_tests() -> Option<std::path::PathBuf> {
    let found = default_dir().filter(|d| d.is_dir());
    if found.is_none() {
        let missing = "no BoxED dataset (set BOXED_DATASET, or put it at ../shared/boxed/Dataset)";
        if std::env::var_os("PACKING_REQUIRE_DATASET").is_some_and(|v| v == "1") {
            panic!("{missing}, and PACKING_REQUIRE_DATASET=1 requires it");
        }
        eprintln!("skipped: {missing}");
    }
    found
}

use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// What went wrong while reading a dataset, always with the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{path}: cannot read: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: malformed JSON: {error}")]
    Json {
        path: PathBuf,
        error: serde_json::Error,
    },
    #[error("{path}: {what}")]
    Invalid { path: PathBuf, what: String },
}

/// A rigid pose exactly as BoxED stores it ([`crate::frame::UnityPose`]).
pub use crate::frame::UnityPose as Pose;

/// One placement: an object picked up and released in the box.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The raw id, e.g. `004 sugar box(Clone)-8620`.
    pub id: String,
    /// Canonical object name, e.g. `004 sugar box`.
    pub name: String,
    /// Instance number that tells copies apart within a scene (`8620`).
    pub instance: u64,
    /// The grasp in the object's frame.
    pub pick: Pose,
    /// As stored: the world rotation at release, and the position **in the box, normalised by
    /// its inner half-extents** (x, z in [-1, 1] along the long side and across, y in [0, 1]
    /// from floor to rim), not a world position. [`Placement::place_world`] gives the world
    /// pose; the box's own frame is [`BOX_INNER`].
    pub place: Pose,
}

/// The BoxED rig's box, from the dataset's README: inner half-extents along the long side
/// (Unity -Z), the height (floor to rim, Unity +Y) and across (Unity +X), and the world position
/// of the floor's centre, fitted on 4008 placements (median error 2 mm).
pub struct BoxFrame {
    pub half_long: f64,
    pub height: f64,
    pub half_across: f64,
    /// Unity world position of the inner floor's centre.
    pub floor_centre: [f64; 3],
}

pub const BOX_INNER: BoxFrame = BoxFrame {
    half_long: 0.1723,
    height: 0.1646,
    half_across: 0.1135,
    floor_centre: [2.1819, 0.7241, -0.6689],
};

impl Placement {
    /// The release pose in Unity world coordinates: the stored rotation, and the box-normalised
    /// position mapped to `(2.1819 + 0.1135 z, 0.7241 + 0.1646 y, -0.6689 - 0.1723 x)`.
    pub fn place_world(&self) -> Pose {
        let [x, y, z] = self.place.translation;
        let b = &BOX_INNER;
        Pose {
            rotation: self.place.rotation,
            translation: [
                b.floor_centre[0] + b.half_across * z,
                b.floor_centre[1] + b.height * y,
                b.floor_centre[2] - b.half_long * x,
            ],
        }
    }

    /// The release position in the box's own frame (metres from the inner floor's centre: along
    /// the long side, across, up), as a box-centred cell would use it.
    pub fn place_in_box(&self) -> [f64; 3] {
        let [x, y, z] = self.place.translation;
        let b = &BOX_INNER;
        [b.half_long * x, b.half_across * z, b.height * y]
    }
}

/// An object on the table when the scene started.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialObject {
    pub raw_name: String,
    pub name: String,
    pub instance: u64,
    pub pose: Pose,
}

/// One trajectory sample (20 Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Milliseconds since the scene started.
    pub time_ms: f64,
    pub pose: Pose,
}

/// An object's trajectory, from pick-up to release.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The placement id it belongs to.
    pub id: String,
    pub samples: Vec<Sample>,
}

/// One scene: a participant packing one random set of objects.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub participant: u32,
    pub scene: u32,
    /// The scene folder.
    pub dir: PathBuf,
    /// Every placement in the order it happened, re-placements included.
    pub placements: Vec<Placement>,
    pub initial_objects: Vec<InitialObject>,
    /// One per distinct placed instance, in packing order; empty unless requested.
    pub trajectories: Vec<Trajectory>,
    /// The headset, when recorded and requested.
    pub camera: Option<Vec<Sample>>,
}

/// A packing order used for training and evaluation: built from a BoxED scene or (later) a bag.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Demonstration {
    /// Who packed (for grouping folds): `p10` for BoxED.
    pub participant: String,
    /// Which scene or recording: `p10_s1` for BoxED.
    pub scene: String,
    /// Canonical object names in packing order, copies repeated.
    pub objects: Vec<String>,
    /// Where each object lay on the table before packing began: canonical name and horizontal
    /// (x, y) position in metres from the box's centre (REP 103 axes); empty when not known.
    #[serde(default)]
    pub table: Vec<(String, [f64; 2])>,
}

/// What to read besides the placements and the initial objects.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadOptions {
    /// Also read every object trajectory and the headset trajectory.
    pub trajectories: bool,
}

impl Scene {
    /// Indices into `placements` of the first placement of each instance: the packing order.
    pub fn order_indices(&self) -> Vec<usize> {
        let mut seen = HashSet::new();
        (0..self.placements.len())
            .filter(|&i| seen.insert(self.placements[i].id.as_str()))
            .collect()
    }

    /// Canonical object names in packing order (re-placements dropped, copies repeated).
    pub fn order(&self) -> Vec<String> {
        self.order_indices()
            .into_iter()
            .map(|i| self.placements[i].name.clone())
            .collect()
    }

    /// `p10_s1`.
    pub fn key(&self) -> String {
        format!("p{}_s{}", self.participant, self.scene)
    }

    pub fn demonstration(&self) -> Demonstration {
        Demonstration {
            participant: format!("p{}", self.participant),
            scene: self.key(),
            objects: self.order(),
            table: self.table(),
        }
    }

    /// The initial objects' horizontal positions from the box's centre ([`Demonstration::table`]).
    pub fn table(&self) -> Vec<(String, [f64; 2])> {
        self.initial_objects
            .iter()
            .map(|o| {
                let world = crate::frame::apply(&crate::frame::C, o.pose.translation);
                (o.name.clone(), from_box_centre(world))
            })
            .collect()
    }
}

/// A world position (REP 103, the rig's world as `frame::Rigid::from_unity` gives it) as the
/// horizontal offset from the box's centre, as [`Demonstration::table`] has it.
pub fn from_box_centre(world: [f64; 3]) -> [f64; 2] {
    let centre = crate::frame::apply(&crate::frame::C, BOX_INNER.floor_centre);
    [world[0] - centre[0], world[1] - centre[1]]
}

/// Splits a BoxED id (`004 sugar box(Clone)-8620`, `058 golf ball-23680`) into the canonical name
/// (text before the first `(` or `-`, trimmed) and the trailing instance number.
pub fn parse_id(id: &str) -> Option<(String, u64)> {
    let end = id.find(['(', '-']).unwrap_or(id.len());
    let name = id[..end].trim();
    let instance = id.rsplit('-').next()?.trim().parse().ok()?;
    if name.is_empty() || !id.contains('-') {
        return None;
    }
    Some((name.to_string(), instance))
}

/// `p10_s1` -> (10, 1).
fn parse_scene_dir(name: &str) -> Option<(u32, u32)> {
    let rest = name.strip_prefix('p')?;
    let (p, s) = rest.split_once("_s")?;
    Some((p.parse().ok()?, s.parse().ok()?))
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawPlacement {
    id: String,
    pick_rotation: [[f64; 3]; 3],
    pick_translation: [f64; 3],
    place_rotation: [[f64; 3]; 3],
    place_translation: [f64; 3],
}

#[derive(Deserialize)]
struct RawInitial {
    name: String,
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawSample {
    time_stamp: f64,
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, DatasetError> {
    let bytes = std::fs::read(path).map_err(|error| DatasetError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    serde_json::from_slice(&bytes).map_err(|error| DatasetError::Json {
        path: path.to_path_buf(),
        error,
    })
}

fn invalid(path: &Path, what: impl Into<String>) -> DatasetError {
    DatasetError::Invalid {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

fn check_pose(path: &Path, what: &str, pose: &Pose) -> Result<(), DatasetError> {
    let finite = pose.rotation.iter().flatten().all(|v| v.is_finite())
        && pose.translation.iter().all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err(invalid(
            path,
            format!("{what}: pose has a non-finite number"),
        ))
    }
}

fn read_trajectory(path: &Path) -> Result<Vec<Sample>, DatasetError> {
    let raw: Vec<RawSample> = read_json(path)?;
    raw.into_iter()
        .enumerate()
        .map(|(i, s)| {
            let pose = Pose {
                rotation: s.rotation,
                translation: s.translation,
            };
            check_pose(path, &format!("sample {i}"), &pose)?;
            Ok(Sample {
                time_ms: s.time_stamp,
                pose,
            })
        })
        .collect()
}

/// Reads one scene folder (`.../p10_s1`).
pub fn load_scene(dir: &Path, options: LoadOptions) -> Result<Scene, DatasetError> {
    let folder = dir.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let (participant, scene) = parse_scene_dir(folder)
        .ok_or_else(|| invalid(dir, "scene folder name is not p<participant>_s<scene>"))?;

    let pp = dir.join("PickPlace_dataset.json");
    let raw: Vec<RawPlacement> = read_json(&pp)?;
    if raw.is_empty() {
        return Err(invalid(&pp, "no placements"));
    }
    let mut placements = Vec::with_capacity(raw.len());
    for (i, r) in raw.into_iter().enumerate() {
        let (name, instance) = parse_id(&r.id).ok_or_else(|| {
            invalid(
                &pp,
                format!(
                    "placement {i}: id {:?} is not `<name>(Clone)-<number>`",
                    r.id
                ),
            )
        })?;
        let p = Placement {
            id: r.id,
            name,
            instance,
            pick: Pose {
                rotation: r.pick_rotation,
                translation: r.pick_translation,
            },
            place: Pose {
                rotation: r.place_rotation,
                translation: r.place_translation,
            },
        };
        check_pose(&pp, &format!("placement {i} pick"), &p.pick)?;
        check_pose(&pp, &format!("placement {i} place"), &p.place)?;
        placements.push(p);
    }

    let ip = dir.join("initial_objects.json");
    let raw: Vec<RawInitial> = read_json(&ip)?;
    let mut initial_objects = Vec::with_capacity(raw.len());
    for (i, r) in raw.into_iter().enumerate() {
        let (name, instance) = parse_id(&r.name).ok_or_else(|| {
            invalid(
                &ip,
                format!("object {i}: name {:?} is not `<name>-<number>`", r.name),
            )
        })?;
        let pose = Pose {
            rotation: r.rotation,
            translation: r.translation,
        };
        check_pose(&ip, &format!("object {i}"), &pose)?;
        initial_objects.push(InitialObject {
            raw_name: r.name,
            name,
            instance,
            pose,
        });
    }

    let mut s = Scene {
        participant,
        scene,
        dir: dir.to_path_buf(),
        placements,
        initial_objects,
        trajectories: Vec::new(),
        camera: None,
    };
    if options.trajectories {
        for i in s.order_indices() {
            let id = &s.placements[i].id;
            let path = dir.join(format!("{id}_trajectory.json"));
            let samples = read_trajectory(&path)?;
            s.trajectories.push(Trajectory {
                id: id.clone(),
                samples,
            });
        }
        let cam = dir.join("main_camera_trajectory.json");
        if cam.exists() {
            s.camera = Some(read_trajectory(&cam)?);
        }
    }
    Ok(s)
}

/// Reads every `p<P>_s<S>` folder of a dataset, sorted by participant then scene. Other entries
/// are ignored. Scenes are read on two threads.
pub fn load_dataset(dir: &Path, options: LoadOptions) -> Result<Vec<Scene>, DatasetError> {
    let entries = std::fs::read_dir(dir).map_err(|error| DatasetError::Io {
        path: dir.to_path_buf(),
        error,
    })?;
    let mut dirs = Vec::new();
    for e in entries {
        let e = e.map_err(|error| DatasetError::Io {
            path: dir.to_path_buf(),
            error,
        })?;
        let name = e.file_name();
        if let Some(key) = name.to_str().and_then(parse_scene_dir) {
            if e.path().is_dir() {
                dirs.push((key, e.path()));
            }
        }
    }
    if dirs.is_empty() {
        return Err(invalid(
            dir,
            "no scene folders (p<participant>_s<scene>) here",
        ));
    }
    dirs.sort();
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, 4);
    let chunk = dirs.len().div_ceil(threads);
    let results: Vec<Result<Vec<Scene>, DatasetError>> = std::thread::scope(|sc| {
        let handles: Vec<_> = dirs
            .chunks(chunk)
            .map(|part| {
                sc.spawn(move || {
                    part.iter()
                        .map(|(_, d)| load_scene(d, options))
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(invalid(dir, "a loader thread panicked (this is a bug)"))
                })
            })
            .collect()
    });
    let mut scenes = Vec::with_capacity(dirs.len());
    for r in results {
        scenes.extend(r?);
    }
    Ok(scenes)
}

/// The demonstrations (packing orders) of a dataset folder.
pub fn load_demonstrations(dir: &Path) -> Result<Vec<Demonstration>, DatasetError> {
    Ok(load_dataset(dir, LoadOptions::default())?
        .iter()
        .map(Scene::demonstration)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn place_positions_are_box_normalised_and_map_to_the_release_pose() {
        let Some(dir) = shared_for_tests() else {
            return;
        };
        let options = LoadOptions { trajectories: true };
        let mut errors = Vec::new();
        for name in ["p10_s1", "p11_s1"] {
            let scene = load_scene(&dir.join(name), options).unwrap();
            for (trajectory, i) in scene.trajectories.iter().zip(scene.order_indices()) {
                let p = &scene.placements[i];
                let [x, y, z] = p.place.translation;
                assert!(
                    x.abs() <= 1.5 && z.abs() <= 1.5 && (-0.5..=2.5).contains(&y),
                    "{x} {y} {z}"
                );
                let Some(last) = trajectory.samples.last() else {
                    continue;
                };
                let world = p.place_world().translation;
                let d: f64 = (0..3)
                    .map(|k| (world[k] - last.pose.translation[k]).powi(2))
                    .sum();
                errors.push(d.sqrt());
            }
        }
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        assert!(median < 0.01, "median release error {median} m");
    }

    #[test]
    fn parses_ids() {
        assert_eq!(
            parse_id("004 sugar box(Clone)-8620"),
            Some(("004 sugar box".into(), 8620))
        );
        assert_eq!(
            parse_id("058 golf ball-23680"),
            Some(("058 golf ball".into(), 23680))
        );
        assert_eq!(parse_id("no number"), None);
        assert_eq!(parse_id("(Clone)-12"), None);
        assert_eq!(parse_scene_dir("p10_s3"), Some((10, 3)));
        assert_eq!(parse_scene_dir("meshes"), None);
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("seq_ds_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const POSE: &str = r#""Rotation": [[1,0,0],[0,1,0],[0,0,1]], "Translation": [0.1,0.2,0.3]"#;

    fn placement(id: &str) -> String {
        let p = POSE.replace("\"R", "\"pickR").replace("\"T", "\"pickT");
        let q = POSE.replace("\"R", "\"placeR").replace("\"T", "\"placeT");
        format!(r#"{{"id": "{id}", {p}, {q}}}"#)
    }

    #[test]
    fn loads_a_small_scene_and_counts_first_placements() {
        let root = tmp("ok");
        let s = root.join("p3_s2");
        std::fs::create_dir_all(&s).unwrap();
        let ids = [
            "004 sugar box(Clone)-1",
            "018 plum(Clone)-2",
            "004 sugar box(Clone)-1",
            "018 plum(Clone)-3",
        ];
        let body: Vec<String> = ids.iter().map(|i| placement(i)).collect();
        std::fs::write(
            s.join("PickPlace_dataset.json"),
            format!("[{}]", body.join(",")),
        )
        .unwrap();
        std::fs::write(
            s.join("initial_objects.json"),
            r#"[{"name": "018 plum-7", "rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [1,2,3]}]"#,
        )
        .unwrap();
        let traj = r#"[{"timeStamp": 0, "rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [1,2,3]},
                       {"timeStamp": 50, "rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [1,2,4]}]"#;
        for id in &ids[..2] {
            std::fs::write(s.join(format!("{id}_trajectory.json")), traj).unwrap();
        }
        let scenes = load_dataset(&root, LoadOptions::default()).unwrap();
        assert_eq!(scenes.len(), 1);
        let d = scenes[0].demonstration();
        assert_eq!(d.participant, "p3");
        assert_eq!(d.scene, "p3_s2");
        assert_eq!(d.objects, vec!["004 sugar box", "018 plum", "018 plum"]);
        assert_eq!(scenes[0].initial_objects[0].name, "018 plum");
        // The third instance has no trajectory file: asking for trajectories names it.
        let err = load_dataset(&root, LoadOptions { trajectories: true }).unwrap_err();
        assert!(
            err.to_string()
                .contains("018 plum(Clone)-3_trajectory.json"),
            "{err}"
        );
        std::fs::write(s.join("018 plum(Clone)-3_trajectory.json"), traj).unwrap();
        let scenes = load_dataset(&root, LoadOptions { trajectories: true }).unwrap();
        assert_eq!(scenes[0].trajectories.len(), 3);
        assert_eq!(scenes[0].trajectories[0].samples[1].time_ms, 50.0);
        assert_eq!(
            scenes[0].trajectories[0].samples[1].pose.translation[2],
            4.0
        );
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn errors_name_the_file() {
        let root = tmp("bad");
        let s = root.join("p1_s1");
        std::fs::create_dir_all(&s).unwrap();
        let err = load_dataset(&root, LoadOptions::default()).unwrap_err();
        assert!(err.to_string().contains("PickPlace_dataset.json"), "{err}");
        std::fs::write(s.join("PickPlace_dataset.json"), "[{\"id\": 3}]").unwrap();
        let err = load_dataset(&root, LoadOptions::default()).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("PickPlace_dataset.json") && msg.contains("malformed JSON"),
            "{msg}"
        );
        std::fs::write(
            s.join("PickPlace_dataset.json"),
            format!("[{}]", placement("nonsense")),
        )
        .unwrap();
        let err = load_dataset(&root, LoadOptions::default()).unwrap_err();
        assert!(err.to_string().contains("placement 0"), "{err}");
        let err = load_dataset(&root.join("nope"), LoadOptions::default()).unwrap_err();
        assert!(err.to_string().contains("cannot read"), "{err}");
        let _ = std::fs::remove_dir_all(&root);
    }
}
