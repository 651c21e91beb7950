//! Executing one order: ask what comes next, pick it, carry it, place it, let it settle, repeat.
//!
//! [`run_order`] builds a fresh [`Cell`] with the order's objects on the table and hands it to the
//! order loop ([`crate::sequencing`]), which asks the planner ([`NextObject`]) what comes next and,
//! when that fits nowhere now, takes the next of its remaining order. Packing one object
//! (`Run::pick_and_place`): is there room at all (a quick search, before the arm moves); grasp it from
//! the top ([`arm_motion::grasp`]), lift it above everything, choose the place ([`placement`]:
//! the box has settled while the arm was away), turn it into the chosen resting pose if that
//! differs from the table's (a modelled regrasp, [`REGRASP_TIME`]), carry it on an arc around the
//! base to above the place, lower, release, and leave it to settle while the arm fetches the next.
//! No place after all: it is put back where it was. A packed object that a later placement
//! knocked out onto the table, where the arm reaches it, is picked again (at most [`REPICKS`]
//! times; not at a place it fell from) as the order loop asks for it; one left sticking out of
//! the box (over a wall, or its top over the limit, with nothing on it) is taken out and packed
//! again at once, the same way (`Run::put_in_again`). When the last object is in, the arm goes
//! home and waits (up to [`EpisodeConfig::final_settle`] seconds) until the pile is at rest, and
//! what that left sticking out or on the table is packed again as above: the pile's last
//! movements (an object leaning on a wall tipped over it as the arm went home) happen before the
//! order ends, not after. Then the box settles for [`EpisodeConfig::final_settle`] seconds; then
//! every object's final pose, whether it is in the box and below the rim
//! ([`cell_world::box_fit::BoxFit`]), and the peak load measured on each fragile object below it
//! ([`cell_world::loads`]) are reported.
//!
//! The order fails (with the reason) when an item is unknown or not on the table, when the planner
//! fails, when what is left fits nowhere (box full), or when the arm cannot follow a path
//! (unreachable). A failed order never panics; the caller can go on with the next one.
//! Same config, items and planner answers give bitwise-identical results (the placement's physics
//! checks run in copies of the world, on this thread).

mod moves;
mod pick_place;
mod repack;

pub use crate::outcome::{
    honest, note_leavers, object_outcome, BoxFull, EpisodeOutcome, Failure, ObjectOutcome,
    OrderFailure, OrderOutcome,
};

use crate::next_object::NextObject;
use crate::place::{self, PlaceObject};
use crate::sequencing::{self, Attempt, Packer};
use arm_motion::grasp;
use arm_motion::motion::{self, Move, PathKind, Speeds};
use catalog::Catalog;
use cell_world::box_fit;
use cell_world::cell::{Cell, CellConfig, CellError};
use cell_world::convert::{self, FramePose};
use cell_world::loads::{self, LoadMonitor};
use cell_world::touch;
use placement::service::{resting_rotation, NoPlace, Place, Placer};
use placement::{self, orient, PlaceParams};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::{ColliderHandle, ImpulseJointHandle, RigidBodyType};

pub use cell_world::reach::TURN_RADIUS;

/// An object just picked up: its grasp, the TCP above where it lay, the height (m) its bottom
/// cleared there, its joint to the gripper and its pose in the TCP frame.
struct PickedUp {
    plan: grasp::GraspPlan,
    above_pick: Pose,
    lift: f64,
    joint: ImpulseJointHandle,
    obj_in_tcp: Pose,
}

/// Most force (N) beyond its own weight a held object may press on what is below it before the
/// descent stops and lets it go there: a force-limited descent, as a real arm's wrist sensor
/// gives it (a toothpaste blocked by an apple was pushed on into it with 700 N).
pub const PRESS_LIMIT: f64 = 1.0;

/// How far (m) above its place a held object that lands is let go: higher up, what it touches
/// is a neighbour brushed on the way down or a pile that moved since the plan.
pub const BLOCKED_HIGH: f64 = 0.04;
/// How many times at most the arm picks one packed object again (knocked out onto the table,
/// or left sticking out): an orange that rolls off the top of the pile again is tried once
/// more, elsewhere, but no object is tried for ever.
pub const REPICKS: usize = 2;
/// How long (s) the arm waits between looks at a pile that is still moving.
const SETTLE_STEP: f64 = 0.1;
/// Most time (s) the arm waits for a sticking-out object a placement set moving.
const STRAIGHTEN_WAIT: f64 = 1.0;

/// The observer's default rate (Hz of simulated time): [`EpisodeConfig::observe_hz`], and
/// `arm_sim`'s `joint_state_hz` (`/joint_states`, `/tf`, `/clock`).
pub const OBSERVE_HZ: f64 = 50.0;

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
    /// The placement search (`max_above_rim`, weights, physics checks).
    pub place: PlaceParams,
    /// Pick again ([`REPICKS`] times at most each) packed objects knocked out of the box onto
    /// the table or left sticking out of it.
    pub repick_fallen: bool,
    /// Tell the planner where the objects were set down on the table
    /// ([`crate::sequencing::Packer::table`]).
    pub send_layout: bool,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        EpisodeConfig {
            cell: CellConfig::default(),
            speeds: Speeds::default(),
            observe_hz: OBSERVE_HZ,
            final_settle: 1.0,
            max_tracking_error: 0.005,
            place: PlaceParams::default(),
            repick_fallen: true,
            send_layout: false,
        }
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
    /// A placed object has settled (the arm has picked the next one, or the order ended): how it
    /// lies now, `index` its place in the packing order. An object placed again after it fell
    /// out is told again, at its new index.
    fn settled(&mut self, _index: usize, _object: &ObjectOutcome) {}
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
/// the next name (and its remaining plan), `None` when done, or an error. The placer library
/// answers in-process where each object goes ([`run_order_placing`] takes another placer).
pub fn run_order(
    config: &EpisodeConfig,
    catalog: &Catalog,
    order_id: &str,
    items: &[String],
    next_object: &mut dyn NextObject,
    observer: &mut dyn Observer,
) -> EpisodeOutcome {
    match Placer::new(catalog.clone(), config.cell.clone(), config.place.clone()) {
        Ok(mut placer) => run_order_placing(
            config,
            catalog,
            order_id,
            items,
            next_object,
            &mut placer,
            observer,
        ),
        Err(e) => failed(
            order_id,
            OrderFailure::Setup(format!("cannot build the placer: {e}")),
        ),
    }
}

/// [`run_order`] with `placer` answering where each object goes.
pub fn run_order_placing(
    config: &EpisodeConfig,
    catalog: &Catalog,
    order_id: &str,
    items: &[String],
    next_object: &mut dyn NextObject,
    placer: &mut dyn PlaceObject,
    observer: &mut dyn Observer,
) -> EpisodeOutcome {
    let cell = match Cell::new(&config.cell, catalog, items) {
        Ok(c) => c,
        Err(e) => {
            let reason = match &e {
                CellError::UnknownObject(_) | CellError::TableFull(_) => {
                    OrderFailure::InvalidOrder(e.to_string())
                }
                _ => OrderFailure::Setup(format!("cannot build the cell: {e}")),
            };
            return failed(order_id, reason);
        }
    };
    let mut run = Run::new(config, cell, placer, observer);
    let mut placed = Vec::new();
    let outcome = match sequencing::pack(&mut run, next_object, catalog, &mut placed) {
        Ok(()) => OrderOutcome::Done,
        Err(reason) => OrderOutcome::Failed(reason),
    };
    run.finish(order_id, outcome)
}

/// An order that failed before anything moved.
fn failed(order_id: &str, reason: OrderFailure) -> EpisodeOutcome {
    EpisodeOutcome {
        order_id: order_id.to_string(),
        outcome: OrderOutcome::Failed(reason),
        objects: Vec::new(),
        fragile: Vec::new(),
        sim_time: 0.0,
        steps: 0,
    }
}

/// What the episode takes from the placer's answer (world frame).
#[derive(Debug, Clone)]
struct Chosen {
    /// Body pose at release.
    pose: Pose,
    /// Resting pose before the yaw, and the yaw in the box frame.
    rest: Rotation,
    yaw: f64,
    turned: bool,
    carry_bottom: f64,
    top_above_rim: f64,
    /// Cell indices of the objects whose last place it takes (see [`Place::displaces`]).
    displaces: Vec<usize>,
    drop: Option<placement::service::DropSeen>,
}

impl Chosen {
    /// `place` of a request made in the world frame whose objects to come are `to_come`.
    fn of(place: &Place, to_come: &[usize]) -> Chosen {
        Chosen {
            pose: convert::pose(&place.release),
            rest: resting_rotation(place),
            yaw: place.yaw,
            turned: place.regrasp,
            carry_bottom: place.carry_bottom,
            top_above_rim: place.top_above_rim,
            displaces: place
                .displaces
                .iter()
                .filter_map(|&k| to_come.get(k).copied())
                .collect(),
            drop: place.drop,
        }
    }
}

/// Simulated time (s) charged for a regrasp: turning an object into another resting pose. The
/// regrasp is modelled, not simulated: the object turns under the gripper, touching nothing,
/// while the arm holds still (see `Run::regrasp`).
pub const REGRASP_TIME: f64 = 5.0;

/// What [`Run::take_out`] changed of a placed object, for [`Run::put_back`].
struct TakenOut {
    /// The object, and its index in `placed`.
    j: usize,
    k: usize,
    released_at: Pose,
    failure: Option<Failure>,
    turned: bool,
    /// Its table yaw and resting pose before it was reseated as it lies.
    table_pose: (f64, Rotation),
}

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
    finger: f64,
    /// The object held and its pose in the TCP frame.
    held: Option<(usize, Pose)>,
    /// Objects packed in another resting pose than on the table.
    turned: Vec<usize>,
    placer: &'a mut dyn PlaceObject,
    /// Release poses (world) each object fell out of the box from.
    fell_from: Vec<(usize, Pose)>,
    /// Why each object is not in the box, once known (see [`ObjectOutcome::failure`]).
    failure: Vec<Option<Failure>>,
    /// Objects packed again (knocked onto the table, or left sticking out of the box), once
    /// per time (at most [`REPICKS`] times each).
    repicked: Vec<usize>,
    /// Each placed object's pose at release.
    placed_pose: Vec<Pose>,
    /// Debugging: placed objects seen tipped over.
    tipped: Vec<usize>,
    /// How many of `placed` the observer has been told have settled.
    settled: usize,
}

impl<'a> Run<'a> {
    fn new(
        config: &'a EpisodeConfig,
        mut cell: Cell,
        placer: &'a mut dyn PlaceObject,
        observer: &'a mut dyn Observer,
    ) -> Run<'a> {
        motion::go_home(&mut cell);
        let n = cell.objects.len();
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
            finger: 0.04,
            held: None,
            turned: Vec::new(),
            placer,
            fell_from: Vec::new(),
            failure: vec![None; n],
            repicked: Vec::new(),
            placed_pose: Vec::new(),
            tipped: Vec::new(),
            settled: 0,
        };
        run.observe();
        run
    }

    fn observe(&mut self) {
        let q = motion::joint_positions(&self.cell);
        let frames = self.cell.frames();
        self.observer.observe(&Snapshot {
            time: self.cell.time,
            joint_names: &self.joint_names,
            joint_positions: &q,
            frames: &frames,
        });
        self.next_observe += 1.0 / self.config.observe_hz;
    }

    fn finish(mut self, order_id: &str, outcome: OrderOutcome) -> EpisodeOutcome {
        // Home (best effort) and let everything settle.
        self.go_home();
        self.note_leavers(false);
        self.wait(self.config.final_settle);
        self.note_leavers(true);
        let cell = &self.cell;
        let mut order: Vec<usize> = self.placed.clone();
        order.extend((0..cell.objects.len()).filter(|i| !self.placed.contains(i)));
        let max = self.config.place.max_above_rim;
        let objects: Vec<ObjectOutcome> = order
            .iter()
            .map(|&i| {
                let placed = self.placed.contains(&i);
                let mut o = object_outcome(cell, &self.monitor, i, placed, max, |_| {
                    self.failure[i].clone()
                });
                o.turned = self.turned.contains(&i);
                o
            })
            .collect();
        let outcome = honest(outcome, &objects);
        for (k, o) in objects.iter().enumerate().skip(self.settled) {
            if o.placed {
                self.observer.settled(k, o);
            }
        }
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

impl Packer for Run<'_> {
    fn objects(&self) -> Vec<(String, String)> {
        self.cell
            .objects
            .iter()
            .map(|o| (o.spec.name.clone(), o.id.clone()))
            .collect()
    }

    fn try_pack(&mut self, i: usize, may_yield: bool) -> Result<Attempt, OrderFailure> {
        self.pick_and_place(i, may_yield)
    }

    fn table(&self) -> Vec<[f64; 2]> {
        if !self.config.send_layout {
            return Vec::new();
        }
        self.cell.objects.iter().map(|o| o.table_xy).collect()
    }

    fn straighten(&mut self) -> Result<(), OrderFailure> {
        if !self.config.repick_fallen {
            return Ok(());
        }
        self.note_leavers(false);
        let may_take: Vec<usize> = self
            .placed
            .iter()
            .copied()
            .filter(|&j| self.may_repick(j))
            .collect();
        // One still moving (a later placement nudged it) is waited for, a second at most.
        self.wait_while(STRAIGHTEN_WAIT, |run| {
            may_take.iter().any(|&j| run.sticks_out(j) && !run.still(j))
        });
        for j in may_take {
            // An earlier one taken out and put in again may have moved it.
            if self.sticks_out_within_reach(j) {
                self.put_in_again(j)?;
            }
        }
        Ok(())
    }

    fn settle(&mut self) {
        if !self.config.repick_fallen {
            return;
        }
        // Home first: the arm's way home moves what it passes near.
        self.go_home();
        self.wait_while(self.config.final_settle, |run| {
            run.placed.iter().any(|&j| !run.still(j))
        });
    }

    fn fallen(&mut self) -> Vec<usize> {
        let mut out = Vec::new();
        if !self.config.repick_fallen {
            return out;
        }
        for k in (0..self.placed.len()).rev() {
            let j = self.placed[k];
            if !self.may_repick(j) || !self.lies_on_the_table_within_reach(j) {
                continue;
            }
            log::debug!(
                "{} fell out onto the table: packed again",
                self.cell.objects[j].id
            );
            self.take_out(k);
            out.push(j);
        }
        out
    }
}

#[cfg(test)]
mod tests;
