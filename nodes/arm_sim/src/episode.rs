//! Executing one order: ask what comes next, pick it, carry it, place it, let it settle, repeat.
//!
//! [`run_order`] builds a fresh [`Cell`] with the order's objects on the table and loops: it calls
//! `next_object(placed so far)` (catalog names, in packing order); `Ok(None)` ends the order. Each
//! object is grasped from the top ([`crate::grasp`]), lifted above everything, carried on an arc around
//! the base to above its place ([`crate::placement`]), lowered, released and left to settle while the
//! arm fetches the next one. A robust box or tall can with no room left as it lies is put back,
//! turned onto another face where it fits (a regrasp, modelled: see `Run::turn_over`) and picked
//! again. At the end the arm goes home and the box settles for
//! [`EpisodeConfig::final_settle`] seconds; then every object's final pose, whether it is in the
//! box, and the peak load measured on each fragile object below it ([`crate::loads`]) are reported.
//!
//! The order fails (with the reason) when an item is unknown or not on the table, when the planner
//! callback fails, when nothing fits any more (box full), or when the arm cannot follow a path
//! (unreachable). A failed order never panics; the caller can go on with the next one.
//! Same config, items and callback answers give bitwise-identical results.

use crate::cell::{self, Cell, CellConfig, CellError};
use crate::convert::{self, FramePose};
use crate::loads::{self, FragileLoad, LoadMonitor};
use crate::motion::{self, Move, PathKind, Speeds};
use crate::{grasp, placement};
use catalog::Catalog;
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::ColliderHandle;

/// What shapes an episode.
#[derive(Debug, Clone)]
pub struct EpisodeConfig {
    pub cell: CellConfig,
    pub speeds: Speeds,
    /// Observer rate (Hz of simulated time) for joint states and frames.
    pub observe_hz: f64,
    /// Settling time (s) after the last object, before poses are read.
    pub final_settle: f64,
    /// Largest IK tracking error (m) tolerated before a target counts as unreachable.
    pub max_tracking_error: f64,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        EpisodeConfig {
            cell: CellConfig::default(),
            speeds: Speeds::default(),
            observe_hz: 50.0,
            final_settle: 1.0,
            max_tracking_error: 0.005,
        }
    }
}

/// How an order ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum OrderOutcome {
    Done,
    Failed(String),
}

/// Where one object ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ObjectOutcome {
    /// Frame id: `<catalog name> #k`.
    pub object: String,
    /// Catalog name.
    pub name: String,
    /// Final body pose in the world frame (z up).
    pub pose: FramePose,
    /// True if it was placed and its bounding box ended inside the box.
    pub in_box: bool,
    /// True if the arm placed it (false: still on the table, the order failed before).
    pub placed: bool,
    /// Fragile objects below it (transitively) with their peak load over the episode and limit.
    pub fragile_below: Vec<FragileLoad>,
}

/// The result of an order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EpisodeOutcome {
    pub order_id: String,
    pub outcome: OrderOutcome,
    /// Placed objects in packing order, then the ones left on the table.
    pub objects: Vec<ObjectOutcome>,
    /// Peak loads of all fragile objects of the order.
    pub fragile: Vec<FragileLoad>,
    /// Simulated time (s) and physics steps.
    pub sim_time: f64,
    pub steps: u64,
}

impl EpisodeOutcome {
    /// Ids of the objects that did not end in the box.
    pub fn outside_box(&self) -> Vec<&str> {
        self.objects
            .iter()
            .filter(|o| !o.in_box)
            .map(|o| o.object.as_str())
            .collect()
    }

    /// Fragile objects whose peak load exceeded their limit.
    pub fn violations(&self) -> Vec<&FragileLoad> {
        self.fragile
            .iter()
            .filter(|f| f.peak_load > f.limit)
            .collect()
    }
}

/// What an observer sees, at `observe_hz` of simulated time.
#[derive(Debug, Clone)]
pub struct Snapshot<'a> {
    /// Simulated time (s) since the order started.
    pub time: f64,
    /// Movable joints (`/joint_states` names, URDF order) and their values (rad or m).
    pub joint_names: &'a [String],
    pub joint_positions: &'a [f64],
    /// Every frame's pose in `world`: `table`, `box`, the arm's links (URDF names), the objects.
    pub frames: &'a [(String, FramePose)],
}

/// Gets snapshots while an episode runs (the DDS node publishes them; it may also sleep here to
/// pace the simulation to real time).
pub trait Observer {
    fn observe(&mut self, snapshot: &Snapshot);
}

impl<F: FnMut(&Snapshot)> Observer for F {
    fn observe(&mut self, snapshot: &Snapshot) {
        self(snapshot)
    }
}

/// An observer that ignores everything.
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _: &Snapshot) {}
}

/// Runs one order. `items` are the order's objects (catalog names, or what people type; repeat for
/// copies); they are laid out on the table. `next_object` gets the names placed so far and answers
/// the next name, `None` when done, or an error.
pub fn run_order(
    config: &EpisodeConfig,
    catalog: &Catalog,
    order_id: &str,
    items: &[String],
    mut next_object: impl FnMut(&[String]) -> Result<Option<String>, String>,
    observer: &mut dyn Observer,
) -> EpisodeOutcome {
    let cell = match Cell::new(&config.cell, catalog, items) {
        Ok(c) => c,
        Err(e) => {
            let reason = match &e {
                CellError::UnknownObject(_) | CellError::TableFull(_) => e.to_string(),
                _ => format!("cannot build the cell: {e}"),
            };
            return EpisodeOutcome {
                order_id: order_id.to_string(),
                outcome: OrderOutcome::Failed(reason),
                objects: Vec::new(),
                fragile: Vec::new(),
                sim_time: 0.0,
                steps: 0,
            };
        }
    };
    let mut run = Run::new(config, cell, observer);
    let outcome = match run.pack(catalog, &mut next_object) {
        Ok(()) => OrderOutcome::Done,
        Err(reason) => OrderOutcome::Failed(reason),
    };
    run.finish(order_id, outcome)
}

/// Simulated time (s) charged for turning an object onto another face (see `Run::turn_over`).
pub const REGRASP_TIME: f64 = 5.0;

/// An episode in progress.
struct Run<'a> {
    config: &'a EpisodeConfig,
    cell: Cell,
    monitor: LoadMonitor,
    observer: &'a mut dyn Observer,
    next_observe: f64,
    joint_names: Vec<String>,
    /// Objects placed, in order (cell indices).
    placed: Vec<usize>,
    book: placement::LoadBook,
    finger: f64,
    /// The object held and its pose in the TCP frame.
    held: Option<(usize, Pose)>,
    /// Objects already turned onto another face (at most once each).
    turned: Vec<usize>,
}

impl<'a> Run<'a> {
    fn new(config: &'a EpisodeConfig, mut cell: Cell, observer: &'a mut dyn Observer) -> Run<'a> {
        motion::go_home(&mut cell);
        let monitor = LoadMonitor::new(&cell);
        let joint_names = cell.arm.joints.iter().map(|j| j.name.clone()).collect();
        let mut run = Run {
            config,
            cell,
            monitor,
            observer,
            next_observe: 0.0,
            joint_names,
            placed: Vec::new(),
            book: placement::LoadBook::default(),
            finger: 0.04,
            held: None,
            turned: Vec::new(),
        };
        run.observe();
        run
    }

    fn observe(&mut self) {
        let q = motion::joint_positions(&self.cell);
        let mut frames =
            Vec::with_capacity(4 + self.cell.arm.links.len() + self.cell.objects.len());
        frames.push(("table".to_string(), convert::frame_pose(&self.cell.table)));
        frames.push(("box".to_string(), convert::frame_pose(&self.cell.box_frame)));
        for (name, h) in &self.cell.arm.links {
            frames.push((name.clone(), convert::frame_pose(&self.cell.body_pose(*h))));
        }
        for (i, o) in self.cell.objects.iter().enumerate() {
            frames.push((o.id.clone(), convert::frame_pose(&self.cell.object_pose(i))));
        }
        self.observer.observe(&Snapshot {
            time: self.cell.time,
            joint_names: &self.joint_names,
            joint_positions: &q,
            frames: &frames,
        });
        self.next_observe += 1.0 / self.config.observe_hz;
    }

    /// One physics step with the arm tracking `target`.
    fn step_to(&mut self, target: &Pose) -> f64 {
        let err = motion::track(&mut self.cell, target, self.finger);
        self.cell.step();
        self.monitor.update(&self.cell);
        if self.cell.time + 1e-9 >= self.next_observe {
            self.observe();
        }
        err
    }

    /// Follows a move to its end; `Err` when the IK cannot keep the TCP on it.
    fn follow(&mut self, mv: &Move, what: &str) -> Result<(), String> {
        self.follow_until(mv, what, None)
    }

    /// Follows a move, stopping early (after a short brake) once collider `touch` touches anything.
    fn follow_until(
        &mut self,
        mv: &Move,
        what: &str,
        touch: Option<ColliderHandle>,
    ) -> Result<(), String> {
        let n = (mv.duration / self.cell.dt).ceil() as usize;
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            if let Some(c) = touch {
                if grasp::rests_on_something(&self.cell, c) {
                    break;
                }
            }
            let target = mv.at(k as f64 * self.cell.dt);
            self.step_to(&target);
            if let (Some((o, rel)), true) = (self.held, std::env::var_os("ARM_SIM_DEBUG").is_some())
            {
                let want = motion::tcp_pose(&self.cell) * rel;
                let have = self.cell.object_pose(o);
                let a = want.rotation.angle_between(have.rotation);
                if a > 0.02 {
                    let contacts: Vec<String> = self
                        .cell
                        .world
                        .narrow_phase
                        .contact_pairs_with(self.cell.objects[o].collider)
                        .filter(|p| p.has_any_active_contact())
                        .map(|p| format!("{:?}-{:?}", p.collider1, p.collider2))
                        .collect();
                    eprintln!(
                        "  {what} step {k}/{n}: held off by {a:.3} rad, contacts {contacts:?}"
                    );
                }
            }
            let actual =
                (motion::tcp_pose(&self.cell).translation - target.translation).length() as f64;
            worst = worst.max(actual);
            if actual > self.config.max_tracking_error {
                let p = mv.to.translation;
                return Err(format!(
                    "cannot reach {what}: the arm cannot follow the path to ({:.3}, {:.3}, {:.3}) m (tracking error {:.1} mm)",
                    p.x,
                    p.y,
                    p.z,
                    actual * 1000.0
                ));
            }
        }
        Ok(())
    }

    /// Holds the arm still for `secs`, moving only the fingers to `finger`.
    fn wait(&mut self, secs: f64) {
        let here = motion::tcp_pose(&self.cell);
        let n = (secs / self.cell.dt).ceil() as usize;
        for _ in 0..n {
            self.step_to(&here);
        }
    }

    fn move_to(&mut self, to: Pose, kind: PathKind, what: &str) -> Result<(), String> {
        let from = motion::tcp_pose(&self.cell);
        let mv = Move::new(from, to, kind, self.config.speeds);
        self.follow(&mv, what)
    }

    /// Height (world z) above which the held object's bottom clears the box rim and the table's objects.
    fn clear_height(&self) -> f64 {
        let rim = self.cell.box_frame.translation.z as f64 + self.cell.box_inner().2;
        let tallest = (0..self.cell.objects.len())
            .map(|i| {
                self.cell.objects[i]
                    .shape
                    .compute_aabb(&self.cell.shape_pose(i))
                    .maxs
                    .z as f64
            })
            .fold(rim, f64::max);
        tallest + 0.04
    }

    fn pack(
        &mut self,
        catalog: &Catalog,
        next_object: &mut dyn FnMut(&[String]) -> Result<Option<String>, String>,
    ) -> Result<(), String> {
        let axis = self.cell.arm.mount.translation;
        loop {
            let names: Vec<String> = self
                .placed
                .iter()
                .map(|&i| self.cell.objects[i].spec.name.clone())
                .collect();
            let Some(typed) =
                next_object(&names).map_err(|e| format!("next_object failed: {e}"))?
            else {
                let left: Vec<&str> = (0..self.cell.objects.len())
                    .filter(|i| !self.placed.contains(i))
                    .map(|i| self.cell.objects[i].id.as_str())
                    .collect();
                if left.is_empty() {
                    return Ok(());
                }
                return Err(format!(
                    "the planner ended the order with {} object(s) still on the table: {}",
                    left.len(),
                    left.join(", ")
                ));
            };
            let spec = catalog.lookup(&typed).ok_or_else(|| {
                format!("the planner asked for `{typed}`, which is not in the catalog")
            })?;
            let i = (0..self.cell.objects.len())
                .find(|i| !self.placed.contains(i) && self.cell.objects[*i].spec.name == spec.name)
                .ok_or_else(|| {
                    format!(
                        "the planner asked for {}, but none is left on the table",
                        spec.name
                    )
                })?;
            self.pick_and_place(i, axis)?;
        }
    }

    fn pick_and_place(&mut self, i: usize, axis: Vector) -> Result<(), String> {
        let id = self.cell.objects[i].id.clone();
        if std::env::var_os("ARM_SIM_DEBUG").is_some() {
            for &k in &self.placed {
                let lo = self.cell.objects[k]
                    .shape
                    .compute_aabb(&self.cell.shape_pose(k))
                    .mins
                    .z
                    - self.cell.box_frame.translation.z;
                if lo < -0.003 {
                    eprintln!(
                        "  below the floor: {} lowest point {lo:.4}",
                        self.cell.objects[k].id
                    );
                }
            }
            for k in 0..self.cell.objects.len() {
                if !self.placed.contains(&k) {
                    eprintln!(
                        "  on table {} {:?} {:?}",
                        self.cell.objects[k].id,
                        self.cell.object_pose(k).translation,
                        self.cell.object_pose(k).rotation
                    );
                }
            }
        }
        // Approach from above and grasp.
        let tcp_now = motion::tcp_pose(&self.cell);
        let plan = grasp::plan(&self.cell, i, grasp::tool_yaw(&tcp_now));
        let hang = plan.tcp.translation.z as f64
            - self.cell.objects[i]
                .shape
                .compute_aabb(&self.cell.shape_pose(i))
                .mins
                .z as f64;
        let carry_z = (self.clear_height() + hang) as Real;
        let above_pick = Pose::from_parts(
            Vector::new(plan.tcp.translation.x, plan.tcp.translation.y, carry_z),
            plan.tcp.rotation,
        );
        self.finger = plan.open;
        self.move_to(above_pick, PathKind::Arc { axis }, &id)?;
        self.move_to(plan.tcp, PathKind::Line, &id)?;
        self.finger = plan.closed;
        self.wait(0.1);
        let (joint, obj_in_tcp) = grasp::attach(&mut self.cell, i);
        self.held = Some((i, obj_in_tcp));
        self.move_to(above_pick, PathKind::Line, &id)?;

        // Where to? The box has settled while the arm was away.
        let place = match placement::choose(&self.cell, i, &self.placed, &self.book) {
            Ok(p) => p,
            Err(reason) => {
                // Put it back where it was, then report.
                let _ = self.move_to(plan.tcp, PathKind::Line, &id);
                grasp::release(&mut self.cell, i, joint);
                self.held = None;
                self.finger = plan.open;
                let _ = self.move_to(above_pick, PathKind::Line, &id);
                // No room as it lies: if it fits on another face, turn it over and go again.
                if !self.turned.contains(&i) {
                    if let Some(rest) = self.other_face(i) {
                        self.turned.push(i);
                        self.turn_over(i, rest);
                        return self.pick_and_place(i, axis);
                    }
                }
                return Err(reason);
            }
        };
        let tcp_place = place.pose * obj_in_tcp.inverse();
        let above_place = Pose::from_parts(
            Vector::new(tcp_place.translation.x, tcp_place.translation.y, carry_z),
            tcp_place.rotation,
        );
        self.move_to(
            above_place,
            PathKind::Arc { axis },
            &format!("the box with {id}"),
        )?;
        // Lower it; if it touches something on the way (a neighbour moved since the plan), let go there.
        let from = motion::tcp_pose(&self.cell);
        let descend = Move::new(from, tcp_place, PathKind::Line, self.config.speeds);
        self.follow_until(
            &descend,
            &format!("the place of {id}"),
            Some(self.cell.objects[i].collider),
        )?;
        let held = self.cell.object_pose(i);
        if std::env::var_os("ARM_SIM_DEBUG").is_some() {
            let b = &self.cell.world.bodies[self.cell.objects[i].body];
            eprintln!(
                "release {id}: linvel {:?} angvel {:?} tcp err {:?}",
                b.linvel(),
                b.angvel(),
                (motion::tcp_pose(&self.cell).translation - tcp_place.translation)
            );
        }
        grasp::release(&mut self.cell, i, joint);
        self.held = None;
        self.finger = plan.open;
        self.wait(0.05);
        if std::env::var_os("ARM_SIM_DEBUG").is_some() {
            let now = self.cell.object_pose(i);
            eprintln!(
                "{id}: target {:?} held {:?} (err {:.4} m {:.3} rad) after release {:?} {:.3} rad",
                place.pose.translation,
                held.translation,
                (held.translation - place.pose.translation).length(),
                held.rotation.angle_between(place.pose.rotation),
                now.translation,
                now.rotation.angle_between(place.pose.rotation)
            );
        }
        placement::commit(&mut self.book, &self.cell, i, &place);
        self.placed.push(i);
        let up = Pose::from_parts(
            tcp_place.translation + Vector::new(0.0, 0.0, 0.08),
            tcp_place.rotation,
        );
        self.move_to(up, PathKind::Line, "above the box")?;
        Ok(())
    }

    /// Another face object `i` could lie on and still be grasped, with room for it in the box.
    fn other_face(&mut self, i: usize) -> Option<Rotation> {
        let table_rest = self.cell.objects[i].rest;
        let found = cell::other_rests(&self.cell.objects[i])
            .into_iter()
            .find(|&rest| {
                self.cell.objects[i].rest = rest;
                let (mins, maxs) = self.cell.objects[i].aabb_at(0.0);
                let narrow = (maxs.x - mins.x).min(maxs.y - mins.y) as f64;
                narrow <= grasp::MAX_WIDTH
                    && placement::choose(&self.cell, i, &self.placed, &self.book).is_ok()
            });
        self.cell.objects[i].rest = table_rest;
        found
    }

    /// Turns object `i` onto the face `rest` where it lies, its new footprint inside the old one
    /// when it can be (a box; a lying can's sticks out by less than the table layout's clearance).
    /// The regrasp that would do it (tip it with a tilted tool, set it down, pick it again) is not
    /// simulated: the object is turned in place while the arm waits [`REGRASP_TIME`].
    fn turn_over(&mut self, i: usize, rest: Rotation) {
        let o = &self.cell.objects[i];
        let (lo, hi) = o.aabb_at(0.0);
        let mut turned = o.clone();
        turned.rest = rest;
        let nests = |yaw: f64| {
            let (l, h) = turned.aabb_at(yaw);
            h.x - l.x <= hi.x - lo.x + 1e-4 && h.y - l.y <= hi.y - lo.y + 1e-4
        };
        let quarter = if nests(0.0) {
            0.0
        } else {
            std::f64::consts::FRAC_PI_2
        };
        let yaw = o.table_yaw + quarter;
        let (mins, _) = turned.aabb_at(yaw);
        let at = self.cell.object_pose(i).translation;
        let top = self.cell.table_top() as Real;
        let pose = Pose::from_parts(
            Vector::new(at.x, at.y, top - mins.z + 0.0005),
            Rotation::from_rotation_z(yaw as Real) * rest,
        );
        self.cell.objects[i].rest = rest;
        self.cell.objects[i].table_yaw = yaw;
        let body = &mut self.cell.world.bodies[self.cell.objects[i].body];
        body.set_position(pose, true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(Vector::ZERO, true);
        self.wait(REGRASP_TIME);
        // Held still that long, the arm falls asleep and would ignore its joint velocities.
        for (_, h) in &self.cell.arm.links {
            self.cell.world.bodies[*h].wake_up(true);
        }
    }

    fn finish(mut self, order_id: &str, outcome: OrderOutcome) -> EpisodeOutcome {
        // Home (best effort) and let everything settle.
        let home = motion::home_pose(&self.cell);
        let _ = self.move_to(
            home,
            PathKind::Arc {
                axis: self.cell.arm.mount.translation,
            },
            "home",
        );
        self.wait(self.config.final_settle);
        let cell = &self.cell;
        let mut order: Vec<usize> = self.placed.clone();
        order.extend((0..cell.objects.len()).filter(|i| !self.placed.contains(i)));
        let objects = order
            .iter()
            .map(|&i| {
                let placed = self.placed.contains(&i);
                ObjectOutcome {
                    object: cell.objects[i].id.clone(),
                    name: cell.objects[i].spec.name.clone(),
                    pose: convert::frame_pose(&cell.object_pose(i)),
                    in_box: placed && placement::in_box(cell, i),
                    placed,
                    fragile_below: loads::below(cell, i)
                        .into_iter()
                        .filter_map(|f| self.monitor.peak(cell, f))
                        .collect(),
                }
            })
            .collect();
        EpisodeOutcome {
            order_id: order_id.to_string(),
            outcome,
            objects,
            fragile: self.monitor.peaks(cell),
            sim_time: cell.time,
            steps: cell.steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    pub(crate) fn ten_items() -> Vec<String> {
        names(&[
            "003 cracker box",
            "004 sugar box",
            "005 tomato soup can",
            "007 tuna fish can",
            "008 pudding box",
            "010 potted meat can",
            "014 lemon",
            "012 strawberry",
            "018 plum",
            "058 golf ball",
        ])
    }

    fn run(items: &[String], seed: u64) -> EpisodeOutcome {
        let catalog = Catalog::builtin();
        let mut config = EpisodeConfig::default();
        config.cell.seed = seed;
        let order = policy::heuristic(&catalog, items);
        run_order(
            &config,
            &catalog,
            "test",
            items,
            policy::scripted(order),
            &mut NoObserver,
        )
    }

    #[test]
    fn ten_objects_end_in_the_box_without_overload() {
        let out = run(&ten_items(), 7);
        for o in &out.objects {
            eprintln!(
                "{} in_box {} {:?} below {:?}",
                o.object, o.in_box, o.pose.position, o.fragile_below
            );
        }
        eprintln!("fragile {:?} sim {:.1}s", out.fragile, out.sim_time);
        assert_eq!(out.outcome, OrderOutcome::Done);
        assert_eq!(out.objects.len(), 10);
        assert!(out.objects.iter().all(|o| o.in_box), "not all in the box");
        assert!(
            out.violations().is_empty(),
            "overloaded: {:?}",
            out.violations()
        );
    }

    #[test]
    fn same_order_and_seed_give_identical_poses() {
        let a = run(&ten_items(), 3);
        let b = run(&ten_items(), 3);
        assert_eq!(a.outcome, b.outcome);
        let bits = |o: &EpisodeOutcome| -> Vec<u64> {
            o.objects
                .iter()
                .flat_map(|x| {
                    x.pose
                        .position
                        .iter()
                        .chain(x.pose.orientation.iter())
                        .map(|v| v.to_bits())
                })
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a.steps, b.steps);
    }

    #[test]
    fn a_box_that_is_full_fails_the_order_with_a_reason() {
        let items = names(&[
            "021 bleach cleanser",
            "021 bleach cleanser",
            "021 bleach cleanser",
            "003 cracker box",
            "003 cracker box",
            "003 cracker box",
            "006 mustard bottle",
            "006 mustard bottle",
        ]);
        let out = run(&items, 1);
        match &out.outcome {
            OrderOutcome::Failed(reason) => assert!(reason.contains("box full"), "{reason}"),
            OrderOutcome::Done => panic!("eight big items cannot all fit"),
        }
        assert!(
            out.objects.iter().any(|o| o.placed),
            "the first items are placed"
        );
    }

    #[test]
    fn an_item_with_no_room_lying_flat_is_turned_onto_its_edge() {
        // Lying flat, the pudding box (13.8 x 12.9 cm) finds no strip wide enough beside the
        // cracker box, the bleach bottle and the mugs (seed 6); on its edge it does.
        let items = names(&[
            "003 cracker box",
            "021 bleach cleanser",
            "025 mug",
            "025 mug",
            "008 pudding box",
        ]);
        let out = run(&items, 6);
        assert_eq!(out.outcome, OrderOutcome::Done);
        assert!(
            out.objects.iter().all(|o| o.in_box),
            "{:?}",
            out.outside_box()
        );
        let pudding = out.objects.iter().find(|o| o.name == "008 pudding box");
        // The box floor is at z = 0.865 (urdf/cell.urdf); lying flat its centre would be 2 cm up.
        let up = pudding.map_or(0.0, |o| o.pose.position[2] - 0.865);
        assert!(
            up > 0.05,
            "centre {up:.3} m above the floor: not on its edge"
        );
    }

    #[test]
    fn unknown_and_unavailable_items_fail_without_panicking() {
        let catalog = Catalog::builtin();
        let config = EpisodeConfig::default();
        let out = run_order(
            &config,
            &catalog,
            "x",
            &names(&["004 sugar box", "999 anvil"]),
            policy::scripted(vec![]),
            &mut NoObserver,
        );
        assert!(
            matches!(&out.outcome, OrderOutcome::Failed(r) if r.contains("999 anvil")),
            "{:?}",
            out.outcome
        );
        let items = names(&["004 sugar box"]);
        let ask = |_: &[String]| Ok(Some("013 apple".to_string()));
        let out = run_order(&config, &catalog, "y", &items, ask, &mut NoObserver);
        assert!(
            matches!(&out.outcome, OrderOutcome::Failed(r) if r.contains("none is left")),
            "{:?}",
            out.outcome
        );
        let fail = |_: &[String]| Err("planner down".to_string());
        let out = run_order(&config, &catalog, "z", &items, fail, &mut NoObserver);
        assert!(
            matches!(&out.outcome, OrderOutcome::Failed(r) if r.contains("planner down")),
            "{:?}",
            out.outcome
        );
    }

    #[test]
    fn an_unreachable_place_fails_with_a_reason() {
        // Put the only object far out of reach on the table.
        let catalog = Catalog::builtin();
        let mut config = EpisodeConfig::default();
        config.cell.layout = crate::cell::Layout::Given(vec![([0.85, 0.45], 0.0)]);
        let items = names(&["007 tuna fish can"]);
        let out = run_order(
            &config,
            &catalog,
            "far",
            &items,
            policy::scripted(items.clone()),
            &mut NoObserver,
        );
        assert!(
            matches!(&out.outcome, OrderOutcome::Failed(r) if r.contains("cannot reach")),
            "{:?}",
            out.outcome
        );
    }

    #[test]
    fn the_observer_sees_joint_states_and_frames_at_50_hz() {
        let catalog = Catalog::builtin();
        let items = names(&["007 tuna fish can"]);
        let mut times = Vec::new();
        let mut frames = 0;
        let mut obs = |s: &Snapshot| {
            times.push(s.time);
            frames = s.frames.len();
            assert_eq!(s.joint_names.len(), s.joint_positions.len());
        };
        let out = run_order(
            &EpisodeConfig::default(),
            &catalog,
            "o",
            &items,
            policy::scripted(items.clone()),
            &mut obs,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let rate = (times.len() - 1) as f64 / (times.last().unwrap() - times[0]);
        assert!((rate - 50.0).abs() < 1.0, "rate {rate}");
        assert!(frames >= 2 + 12 + 1, "frames {frames}");
    }
}

#[cfg(test)]
mod hull_tests {
    use super::*;

    /// 20 objects as convex hulls of the BoxED meshes (skipped when the meshes are absent): all end
    /// in the box. Guards against hulls sinking into the floor (rapier's contact recycling).
    #[test]
    fn twenty_hull_objects_end_in_the_box() {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/boxed/meshes");
        if !dir.is_dir() {
            eprintln!("skipped: no BoxED meshes at {}", dir.display());
            return;
        }
        let catalog = Catalog::builtin();
        let mut config = EpisodeConfig::default();
        config.cell.seed = 1;
        config.cell.mesh_dir = Some(dir);
        let items = crate::policy::twenty_small_items();
        let order = crate::policy::heuristic(&catalog, &items);
        let out = run_order(
            &config,
            &catalog,
            "hulls",
            &items,
            crate::policy::scripted(order),
            &mut NoObserver,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let outside = out.outside_box();
        assert!(outside.is_empty(), "outside the box: {outside:?}");
    }
}
