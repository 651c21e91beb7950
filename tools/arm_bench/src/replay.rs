//! People in our physics: a BoxED scene's own placements replayed in the cell's box, the fair
//! anchor for the packing figures (people got 97.8% of their objects inside the walls in VR).
//!
//! [`replay_scene`] builds the same cell an episode builds (box, shapes, catalog, the scene's
//! table), moves no arm, and in the person's order (`PickPlace_dataset.json`; a re-placement
//! moves that object again) puts each object at its release pose, mapped into the cell's box, as
//! a free body at rest; the world runs [`RUN_AFTER_RELEASE`] before the next release, then settles
//! like an episode ([`EpisodeConfig::final_settle`]). Objects the person never placed stay on
//! the table. The result is an [`EpisodeOutcome`], so it is counted like every other policy: in
//! the box and below the rim by [`mod@cell_world::box_fit`], the peak loads on fragile objects by
//! [`LoadMonitor`], and why an object is not in the box.
//!
//! **The release pose.** The position is `placeTranslation` in BoxED's box frame
//! ([`boxed::dataset::Placement::place_in_box`]: metres from the inner floor's centre along the
//! long side, across, up), the rotation `placeRotation`. Not the trajectory's last sample: the two
//! agree to 2 mm (median) for objects placed once, but in some scenes (p73_s1: 15 cm) the box
//! stood elsewhere than the fitted world box, so only the box-relative position is right there;
//! and a re-placed object has one trajectory for all its placements.
//!
//! **Box frame.** BoxED's `place_in_box` axes are, in REP 103 world axes ([`boxed::frame`]), -x,
//! -y and z (its long side runs along Unity -Z = ROS -x, its across along Unity +X = ROS -y): a
//! turn of pi about z, right-handed. That frame is laid onto the cell's `box` frame as it is:
//! BoxED's long side becomes the cell's x, and the end people start from (normalised -1, where
//! [`placement::PEOPLE_ALONG`] begins) is the arm's end, box -x. Sizes differ by at most 1.4 mm
//! (0.3446 x 0.227 x 0.1646 against 0.346 x 0.228 x 0.165); positions are not scaled.
//!
//! **Object frame.** Our body frame is the centre of the catalog's upright bounding box, axes as
//! the mesh file's (a Y-up file turned z-up, [`cell_world::cell::y_up`]); Unity's object frame is the
//! mesh file's origin, with x mirrored (Unity's OBJ import turns the right-handed file
//! left-handed by negating x). So a Unity rotation `R` is our body rotation
//! `(C R C^T) (C F M^T)` ([`body_axes`]: `C` the Unity-to-ROS axes, `F` the x mirror, `M` the file-to-body
//! axes), and the body centre is the pivot minus that rotation applied to the pivot's place in
//! the body ([`cell_world::cell::mesh_origin_in_body`]). Checked on the data: with this map every mesh
//! object's lowest point on the initial tables is at 0.700-0.707 m (mirroring z instead: 0.50-0.78 m, 5th to 95th percentile),
//! and 94.2% of the 3826 released mesh objects lie within the box walls (1 cm tolerance) at
//! release, against 49.2% when the pivot is taken as the bounding-box centre (the mesh origins lie up
//! to 12 cm off it). With the x mirror on another axis: 64.1% (y), 39.7% (z). The toothbrush and
//! the toothpaste share one Y-up model ([`cell_world::cell::TOOTH_MODEL`]); each one's pivot is that
//! model's origin, placed by the bounding box of its own faces. The egg carton has no model:
//! Y-up as Unity's own models, its pivot fitted on the data ([`EGG_CARTON_PIVOT`]). Without a
//! mesh folder an object's pivot is taken over its body centre, at the height its table pose
//! gives (on the table, top at [`TABLE_TOP`], the body centre is half its height above the top).
//!
//! Every release is checked against the objects and walls with parry3d; the deepest initial
//! penetration is kept per release ([`Release`]), nothing is nudged: about half the releases
//! start 2 mm or more inside something, as often against the others' own release poses, so
//! it is in the data (held objects went through others in VR), and rapier pushes them apart
//! (the README has the figures). Same inputs give bitwise the
//! same poses (one thread, no randomness); bad data gives a [`ReplayError`], never a panic.

use arm_episode::episode::{
    self, EpisodeConfig, EpisodeOutcome, Failure, ObjectOutcome, OrderOutcome,
};
use arm_motion::motion;
use boxed::dataset::{self, Scene};
use boxed::frame::{self, Matrix, Rigid};
use catalog::Catalog;
use cell_world::box_fit;
use cell_world::cell::{self, Cell};
use cell_world::convert::{self, FramePose};
use cell_world::loads::LoadMonitor;
use rapier3d::math::{Pose, Real, Rotation, Vector};
use std::path::Path;

/// Simulated time (s) the world runs after each release before the next one.
pub const RUN_AFTER_RELEASE: f64 = 1.0;

/// Height (m, world) of BoxED's table top in the data: every object's lowest point at pick-up.
pub const TABLE_TOP: f64 = 0.700;

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{scene}: {name} is not in the catalog")]
    Unknown { scene: String, name: String },
    #[error("{scene}: placement {index} ({id}): no {name} left on the table (it has {have})")]
    NotOnTable {
        scene: String,
        index: usize,
        id: String,
        name: String,
        have: usize,
    },
    #[error("{scene}: placement {index} ({id}): its release pose is not a finite pose")]
    BadPose {
        scene: String,
        index: usize,
        id: String,
    },
    #[error("{scene}: cannot build the cell: {error}")]
    Cell {
        scene: String,
        error: cell::CellError,
    },
}

/// One release: the object, and how deep it started inside another object or a wall.
#[derive(Debug, Clone, PartialEq)]
pub struct Release {
    /// Object id (`<name> #k`).
    pub object: String,
    /// Its body pose at release (world).
    pub pose: FramePose,
    /// Deepest initial penetration (m; 0 when it touches nothing) into the walls or the objects
    /// where our physics has them now, and what with (an object id, or "box").
    pub depth: f64,
    pub with: String,
    /// The same against the walls and the other objects where the person released them (their
    /// latest release, as if nothing had moved since): what the mapping alone gives.
    pub depth_at_release: f64,
}

/// A replayed scene: the figures as for an episode, and every release.
#[derive(Debug, Clone)]
pub struct Replay {
    pub outcome: EpisodeOutcome,
    pub releases: Vec<Release>,
}

/// Replays scene `scene` in a cell built from `config.cell` with `items` (the scene's table
/// objects, as [`cell_world::scene::SceneTable::items`] gives them) on the table. `mesh_dir`: the
/// BoxED meshes, for the pivots (whether or not the cell's shapes are hulls).
pub fn replay_scene(
    config: &EpisodeConfig,
    catalog: &Catalog,
    scene: &Scene,
    items: &[String],
    mesh_dir: Option<&Path>,
) -> Result<Replay, ReplayError> {
    let key = scene.key();
    let mut cell = Cell::new(&config.cell, catalog, items).map_err(|error| ReplayError::Cell {
        scene: key.clone(),
        error,
    })?;
    motion::go_home(&mut cell);
    let targets = release_poses(&cell, catalog, scene, mesh_dir)?;
    let mut run = Replayer {
        monitor: LoadMonitor::new(&cell),
        failure: vec![None; cell.objects.len()],
        placed: Vec::new(),
        releases: Vec::new(),
        released_at: vec![None; cell.objects.len()],
        max_above_rim: config.place.max_above_rim,
        cell,
    };
    for (i, pose) in targets {
        run.release(i, pose);
        run.run_for(RUN_AFTER_RELEASE);
        run.note_leavers(false);
    }
    run.run_for(config.final_settle);
    run.note_leavers(true);
    let releases = std::mem::take(&mut run.releases);
    Ok(Replay {
        outcome: run.finish(&key),
        releases,
    })
}

/// The cell object and its world body pose for every placement, in the person's order.
fn release_poses(
    cell: &Cell,
    catalog: &Catalog,
    scene: &Scene,
    mesh_dir: Option<&Path>,
) -> Result<Vec<(usize, Pose)>, ReplayError> {
    let key = scene.key();
    let mut assigned: Vec<(&str, usize)> = Vec::new();
    let mut out = Vec::with_capacity(scene.placements.len());
    for (index, p) in scene.placements.iter().enumerate() {
        let spec = catalog
            .lookup(&p.name)
            .ok_or_else(|| ReplayError::Unknown {
                scene: key.clone(),
                name: p.name.clone(),
            })?;
        let i = match assigned.iter().find(|(id, _)| *id == p.id) {
            Some(&(_, i)) => i,
            None => {
                let same = |j: &usize| cell.objects[*j].spec.name == spec.name;
                let free = (0..cell.objects.len())
                    .filter(same)
                    .find(|j| assigned.iter().all(|(_, k)| k != j));
                let i = free.ok_or_else(|| ReplayError::NotOnTable {
                    scene: key.clone(),
                    index,
                    id: p.id.clone(),
                    name: spec.name.clone(),
                    have: (0..cell.objects.len()).filter(same).count(),
                })?;
                assigned.push((&p.id, i));
                i
            }
        };
        let pivot = pivot_in_body(cell, i, scene, mesh_dir);
        let rotation = frame::mul(
            &frame::mul(
                &transpose_of_box_turn(),
                &Rigid::from_unity(&p.place).rotation,
            ),
            &body_axes(&spec.name),
        );
        let turned = frame::apply(&rotation, pivot);
        let at = p.place_in_box();
        let local = FramePose {
            position: [0, 1, 2].map(|k| at[k] - turned[k]),
            orientation: frame::quaternion(&rotation),
        };
        // The loader checked the numbers are finite; a matrix far from a rotation is refused.
        let proper = (frame::det(&rotation) - 1.0).abs() < 0.1;
        if !proper || !local.position.iter().all(|v| v.is_finite()) {
            return Err(ReplayError::BadPose {
                scene: key.clone(),
                index,
                id: p.id.clone(),
            });
        }
        out.push((i, cell.box_frame * convert::pose(&local)));
    }
    Ok(out)
}

/// BoxED's box frame (`place_in_box` axes) in REP 103 world axes is a turn of pi about z; its
/// transpose takes a world rotation into that frame.
fn transpose_of_box_turn() -> Matrix {
    [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
}

/// `C F M^T`: our body axes in Unity's object axes, converted to ROS, so that a BoxED rotation
/// `R` becomes our body rotation `from_unity(R) * body_axes` (see the module doc). `F` mirrors
/// x (Unity's OBJ import); `M` turns a Y-up file z-up (`(x, y, z)` to `(x, -z, y)`), for the
/// bread and the objects without a mesh of their own (Unity's native Y-up).
pub fn body_axes(name: &str) -> Matrix {
    let mirror_x: Matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let y_up_file = cell::y_up(name) || NO_MESH.iter().any(|n| name.starts_with(n));
    // M^T: body (x, y, z) back to the file's (x, z, -y).
    let file_of_body: Matrix = if y_up_file {
        [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
    } else {
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    };
    frame::mul(&frame::mul(&frame::C, &mirror_x), &file_of_body)
}

/// Objects with no BoxED mesh of their own (the toothbrush and toothpaste share one model).
const NO_MESH: [&str; 3] = ["100 ", "102 ", "103 "];

/// Where the Unity pivot of object `i` lies in its body frame: from its mesh (the toothbrush and
/// toothpaste: from their shared model) when the mesh folder has it, [`EGG_CARTON_PIVOT`] for
/// the egg carton, else over the body centre at the height its table pose gives.
fn pivot_in_body(cell: &Cell, i: usize, scene: &Scene, mesh_dir: Option<&Path>) -> [f64; 3] {
    let o = &cell.objects[i];
    let name = o.spec.name.as_str();
    if name.starts_with("100 ") {
        return EGG_CARTON_PIVOT;
    }
    let from_mesh = mesh_dir.and_then(|d| {
        cell::tooth_origin_in_body(d, name).or_else(|| {
            (!NO_MESH.iter().any(|n| name.starts_with(n)))
                .then(|| cell::mesh_origin_in_body(d, &o.spec))
                .flatten()
        })
    });
    if let Some(v) = from_mesh {
        return convert::array(v);
    }
    match scene.initial_objects.iter().find(|t| t.name == name) {
        Some(on_table) => pivot_from_table(o, &on_table.pose),
        None => [0.0; 3],
    }
}

/// The egg carton's pivot in its body frame (m). It has no model; fitted on its 187 releases
/// in the 228 scenes (5 mm grid, least squares of how far its catalog box sticks out of the
/// walls or the floor at release): 7 cm towards one end. Releases more than 1 cm outside: 31
/// of 187, against 143 with the pivot over the body centre. The same fit for the toothbrush and
/// the toothpaste lands within 5 mm of their model's origin, which checks the method.
pub const EGG_CARTON_PIVOT: [f64; 3] = [-0.070, -0.005, -0.005];

/// The pivot in the body frame of object `o` standing on the table with Unity pose `pose`:
/// centred over the body, its height over the body centre as the table top gives it.
fn pivot_from_table(o: &cell::CellObject, pose: &dataset::Pose) -> [f64; 3] {
    let world = Rigid::from_unity(pose);
    let rotation = frame::mul(&world.rotation, &body_axes(&o.spec.name));
    let r = convert::pose(&FramePose {
        position: [0.0; 3],
        orientation: frame::quaternion(&rotation),
    });
    let aabb = o.shape.compute_aabb(&(r * o.shape_local));
    let centre_z = TABLE_TOP + (aabb.maxs.z - aabb.mins.z) as f64 / 2.0;
    let offset = [0.0, 0.0, world.translation[2] - centre_z];
    frame::apply(&frame::transpose(&rotation), offset)
}

/// A replay in progress.
struct Replayer {
    cell: Cell,
    monitor: LoadMonitor,
    /// Why each object is not in the box, once known.
    failure: Vec<Option<Failure>>,
    /// Objects released, in the order of their first release.
    placed: Vec<usize>,
    releases: Vec<Release>,
    /// Each object's latest release pose.
    released_at: Vec<Option<Pose>>,
    max_above_rim: f64,
}

impl Replayer {
    /// Puts object `i` at `pose`, at rest, and notes how deep it starts in something.
    fn release(&mut self, i: usize, pose: Pose) {
        let body = &mut self.cell.world.bodies[self.cell.objects[i].body];
        body.set_position(pose, true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(Vector::ZERO, true);
        if !self.placed.contains(&i) {
            self.placed.push(i);
        }
        // Released again: its earlier exit no longer says why it ends outside.
        self.failure[i] = None;
        self.released_at[i] = Some(pose);
        let now = |j: usize| Some(self.cell.object_pose(j));
        let (depth, with) = self.deepest_penetration(i, now);
        let (depth_at_release, _) = self.deepest_penetration(i, |j| self.released_at[j]);
        self.releases.push(Release {
            object: self.cell.objects[i].id.clone(),
            pose: convert::frame_pose(&pose),
            depth,
            with,
            depth_at_release,
        });
    }

    /// Deepest penetration (m) of object `i` into the box or another object at body pose
    /// `body(j)` (`None`: not there), and what.
    fn deepest_penetration(&self, i: usize, body: impl Fn(usize) -> Option<Pose>) -> (f64, String) {
        let cell = &self.cell;
        let o = &cell.objects[i];
        let at = cell.shape_pose(i);
        let depth =
            |p2: &Pose, s2: &dyn rapier3d::parry::shape::Shape| match parry3d::query::contact(
                &at,
                o.shape.as_ref(),
                p2,
                s2,
                0.0,
            ) {
                Ok(Some(c)) => (-c.dist as f64).max(0.0),
                _ => 0.0,
            };
        let objects = (0..cell.objects.len()).filter(|&j| j != i).filter_map(|j| {
            let shape_pose = body(j)? * cell.objects[j].shape_local;
            Some((
                depth(&shape_pose, cell.objects[j].shape.as_ref()),
                cell.objects[j].id.clone(),
            ))
        });
        let walls = cell.box_colliders.iter().map(|&c| {
            let col = &cell.world.colliders[c];
            (depth(col.position(), col.shape()), "box".to_string())
        });
        objects
            .chain(walls)
            .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
    }

    fn run_for(&mut self, secs: f64) {
        let n = (secs / self.cell.dt).ceil() as usize;
        for _ in 0..n {
            self.cell.step();
            self.monitor.update(&self.cell);
        }
    }

    /// Notes the released objects that have left the box since the last look, and why.
    fn note_leavers(&mut self, final_settle: bool) {
        let cell = &self.cell;
        episode::note_leavers(cell, &self.placed, &mut self.failure, final_settle, |j| {
            !box_fit::box_fit(cell, j).inside()
        });
    }

    fn finish(self, key: &str) -> EpisodeOutcome {
        let cell = &self.cell;
        let mut order = self.placed.clone();
        order.extend((0..cell.objects.len()).filter(|i| !self.placed.contains(i)));
        let max = self.max_above_rim;
        let objects: Vec<ObjectOutcome> = order
            .iter()
            .map(|&i| {
                let placed = self.placed.contains(&i);
                episode::object_outcome(cell, &self.monitor, i, placed, max, |fit| {
                    if !placed {
                        Some(Failure::NeverPlaced)
                    } else if fit.inside() {
                        Some(Failure::TopOverLimit)
                    } else {
                        self.failure[i].clone()
                    }
                })
            })
            .collect();
        // Done by the episode's own rule: every object in the box.
        let outcome = episode::honest(OrderOutcome::Done, &objects);
        EpisodeOutcome {
            order_id: key.to_string(),
            outcome,
            objects,
            fragile: self.monitor.peaks(cell),
            sim_time: cell.time,
            steps: cell.steps,
        }
    }
}

/// Rotation of a Unity pose as a rapier rotation of our body (for tests and checks).
pub fn body_rotation(name: &str, unity: &dataset::Pose) -> Rotation {
    let m = frame::mul(&Rigid::from_unity(unity).rotation, &body_axes(name));
    let [x, y, z, w] = frame::quaternion(&m);
    Rotation::from_xyzw(x as Real, y as Real, z as Real, w as Real).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use boxed::dataset::{InitialObject, Placement, Pose as UnityPose};
    use cell_world::scene::SceneTable;

    const IDENTITY: Matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    /// The sugar box's rotation on BoxED's tables (upright).
    const SUGAR_UPRIGHT: Matrix = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]];

    fn on_table(name: &str, x: f64, rotation: Matrix) -> InitialObject {
        InitialObject {
            raw_name: format!("{name}-1"),
            name: name.to_string(),
            instance: 1,
            // The pivot at the bottom: on the table top.
            pose: UnityPose {
                rotation,
                translation: [x, TABLE_TOP, -0.5],
            },
        }
    }

    /// A release at box-normalised `(along, up, across)`, the rotation it had on the table.
    fn placement(id: &str, at: [f64; 3], rotation: Matrix) -> Placement {
        let (name, instance) = dataset::parse_id(id).expect("a BoxED id");
        let pose = UnityPose {
            rotation,
            translation: at,
        };
        Placement {
            id: id.to_string(),
            name,
            instance,
            pick: pose,
            place: pose,
        }
    }

    /// A sugar box placed at the arm's end, then moved to the far end; a tuna can never placed.
    fn scene() -> Scene {
        Scene {
            participant: 1,
            scene: 1,
            dir: "p1_s1".into(),
            placements: vec![
                placement("004 sugar box(Clone)-7", [-0.5, 0.01, 0.0], SUGAR_UPRIGHT),
                placement("004 sugar box(Clone)-7", [0.5, 0.01, 0.5], SUGAR_UPRIGHT),
            ],
            initial_objects: vec![
                on_table("004 sugar box", 1.5, SUGAR_UPRIGHT),
                on_table("007 tuna fish can", 1.6, IDENTITY),
            ],
            trajectories: Vec::new(),
            camera: None,
        }
    }

    fn replay(scene: &Scene) -> Result<Replay, ReplayError> {
        let catalog = Catalog::builtin();
        let table = SceneTable::from_scene(scene, &catalog).expect("its table");
        let items = table.items();
        let mut config = EpisodeConfig::default();
        config.cell.layout = table.layout_for(&items, &catalog).expect("its layout");
        replay_scene(&config, &catalog, scene, &items, None)
    }

    #[test]
    fn a_replayed_object_ends_where_its_last_release_put_it_and_the_unplaced_stay_out() {
        let r = replay(&scene()).expect("a valid scene");
        let out = &r.outcome;
        assert_eq!(r.releases.len(), 2);
        assert!(
            r.releases.iter().all(|s| s.depth < 0.002),
            "{:?}",
            r.releases
        );
        let sugar = &out.objects[0];
        assert_eq!(sugar.object, "004 sugar box #1");
        assert!(sugar.placed && sugar.in_box, "{sugar:?}");
        // Along +0.5 of the half length is the cell's +x (away from the arm), across +0.5 its
        // +y; upright, its centre half its height over the floor.
        let b = Cell::new(&Default::default(), &Catalog::builtin(), &[])
            .expect("an empty cell")
            .box_frame;
        let local = b.inv_mul(&convert::pose(&sugar.pose));
        let (x, y, z) = (
            local.translation.x,
            local.translation.y,
            local.translation.z,
        );
        assert!(
            (x - 0.086).abs() < 0.005 && (y - 0.057).abs() < 0.005,
            "{local:?}"
        );
        assert!((z - 0.088).abs() < 0.005, "{local:?}");
        assert!((local.rotation * Vector::Z).z > 0.99, "upright: {local:?}");
        let tuna = &out.objects[1];
        assert!(!tuna.placed && !tuna.in_box);
        assert_eq!(tuna.failure, Some(Failure::NeverPlaced));
        assert!(matches!(out.outcome, OrderOutcome::Failed(_)));
    }

    #[test]
    fn the_same_scene_twice_gives_bitwise_the_same_poses() {
        let bits = |r: &Replay| -> Vec<u64> {
            r.outcome
                .objects
                .iter()
                .flat_map(|o| o.pose.position.iter().chain(&o.pose.orientation))
                .map(|v| v.to_bits())
                .collect()
        };
        let (a, b) = (replay(&scene()).unwrap(), replay(&scene()).unwrap());
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a.outcome.steps, b.outcome.steps);
    }

    #[test]
    fn bad_scenes_are_refused_with_the_reason() {
        let catalog = Catalog::builtin();
        let config = EpisodeConfig::default();
        let items = vec!["004 sugar box".to_string(), "007 tuna fish can".to_string()];
        let mut s = scene();
        s.placements.push(placement(
            "004 sugar box(Clone)-8",
            [0.0, 0.1, 0.0],
            SUGAR_UPRIGHT,
        ));
        let err = replay_scene(&config, &catalog, &s, &items, None).unwrap_err();
        assert!(
            err.to_string()
                .contains("placement 2 (004 sugar box(Clone)-8): no 004 sugar box left on the table (it has 1)"),
            "{err}"
        );
        let mut s = scene();
        s.placements
            .push(placement("999 anvil(Clone)-9", [0.0, 0.1, 0.0], IDENTITY));
        let err = replay_scene(&config, &catalog, &s, &items, None).unwrap_err();
        assert!(
            err.to_string().contains("999 anvil is not in the catalog"),
            "{err}"
        );
        let mut s = scene();
        s.placements[1].place.rotation = [[0.0; 3]; 3];
        let err = replay_scene(&config, &catalog, &s, &items, None).unwrap_err();
        assert!(err.to_string().contains("not a finite pose"), "{err}");
    }

    #[test]
    fn objects_stand_upright_in_our_axes_with_their_boxed_table_rotations() {
        // Rotations as BoxED's tables hold them (one per object, all copies alike).
        let tables: [(&str, Matrix); 5] = [
            (
                "002 masterchef can",
                [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
            ),
            ("004 sugar box", SUGAR_UPRIGHT),
            ("101 bread", IDENTITY),
            ("102 toothbrush", IDENTITY),
            (
                "100 half egg carton",
                [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
            ),
        ];
        for (name, rotation) in tables {
            assert!((frame::det(&body_axes(name)) - 1.0).abs() < 1e-12, "{name}");
            let pose = UnityPose {
                rotation,
                translation: [0.0; 3],
            };
            let up = body_rotation(name, &pose) * Vector::Z;
            assert!(up.z > 0.99, "{name}: body z points {up:?}");
        }
    }

    /// BoxED's box axes in ROS world axes are a turn of pi about z: the box-frame position
    /// turned and moved to the box's floor centre is the world release position.
    #[test]
    fn place_in_box_is_the_world_release_in_a_box_frame_turned_by_pi() {
        let Some(dir) = dataset::shared_for_tests() else {
            return;
        };
        let s = dataset::load_scene(&dir.join("p10_s1"), Default::default()).unwrap();
        let floor = frame::apply(&frame::C, dataset::BOX_INNER.floor_centre);
        let turn = frame::transpose(&transpose_of_box_turn());
        for p in &s.placements {
            let world = Rigid::from_unity(&p.place_world()).translation;
            let local = frame::apply(&turn, p.place_in_box());
            for k in 0..3 {
                assert!((world[k] - floor[k] - local[k]).abs() < 1e-9, "{}", p.id);
            }
        }
    }

    /// Shared scenes (skipped without the dataset): releases with hulls start inside the box
    /// and end there, and the egg carton's pivot keeps most of its releases inside the walls.
    #[test]
    fn shared_scenes_replay_into_the_box_and_the_egg_carton_pivot_fits_them() {
        let (Some(dir), Some(meshes)) = (
            dataset::shared_for_tests(),
            dataset::default_meshes_dir().filter(|d| d.is_dir()),
        ) else {
            return;
        };
        let catalog = Catalog::builtin();
        let scene = dataset::load_scene(&dir.join("p10_s1"), Default::default()).unwrap();
        let table = SceneTable::from_scene(&scene, &catalog).unwrap();
        let items = table.items();
        let mut config = EpisodeConfig::default();
        config.cell.layout = table.layout_for(&items, &catalog).unwrap();
        config.cell.mesh_dir = Some(meshes.clone());
        let r = replay_scene(&config, &catalog, &scene, &items, Some(&meshes)).unwrap();
        let (in_box, _) = r.outcome.in_box_count();
        assert!(
            in_box * 10 >= items.len() * 9,
            "{in_box} of {}",
            items.len()
        );
        // Every release starts with its centre inside the walls, over the floor.
        let b = Cell::new(&Default::default(), &catalog, &[]).unwrap();
        let (hx, hy, depth) = b.box_inner();
        for s in &r.releases {
            let p = b.box_frame.inv_mul(&convert::pose(&s.pose)).translation;
            let inside = (p.x as f64).abs() < hx && (p.y as f64).abs() < hy;
            assert!(inside && p.z > 0.0 && (p.z as f64) < depth + 0.1, "{s:?}");
        }

        // The egg carton's catalog box at release against BoxED's walls and floor.
        let spec = catalog.get("100 half egg carton").unwrap();
        let half = [0.1723, 0.1135];
        let (mut n, mut out) = (0, 0);
        for s in dataset::load_dataset(&dir, Default::default()).unwrap() {
            for p in s.placements.iter().filter(|p| p.name == spec.name) {
                let r = frame::mul(
                    &frame::mul(
                        &transpose_of_box_turn(),
                        &Rigid::from_unity(&p.place).rotation,
                    ),
                    &body_axes(&spec.name),
                );
                let at = p.place_in_box();
                let mut excess: f64 = 0.0;
                for corner in 0..8 {
                    let c = [0, 1, 2].map(|k| {
                        let sign = if corner >> k & 1 == 1 { 1.0 } else { -1.0 };
                        sign * spec.size[k] / 2.0 - EGG_CARTON_PIVOT[k]
                    });
                    let w = frame::apply(&r, c);
                    let w = [0, 1, 2].map(|k| w[k] + at[k]);
                    excess = excess
                        .max(w[0].abs() - half[0])
                        .max(w[1].abs() - half[1])
                        .max(-w[2]);
                }
                n += 1;
                out += (excess > 0.01) as usize;
            }
        }
        assert!(
            n > 100 && out * 5 <= n,
            "{out} of {n} egg cartons 1 cm outside"
        );
    }
}
