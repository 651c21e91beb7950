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
//! every object's final pose, whether it is in the box and below the rim ([`BoxFit`]), and the
//! peak load measured on each fragile object below it ([`cell_world::loads`]) are reported.
//!
//! The order fails (with the reason) when an item is unknown or not on the table, when the planner
//! fails, when what is left fits nowhere (box full), or when the arm cannot follow a path
//! (unreachable). A failed order never panics; the caller can go on with the next one.
//! Same config, items and planner answers give bitwise-identical results (the placement's physics
//! checks run in copies of the world, on this thread).

use crate::next_object::NextObject;
use crate::place::{self, PlaceObject};
use crate::sequencing::{self, Attempt, Packer};
use arm_motion::grasp;
use arm_motion::motion::{self, Move, PathKind, Speeds};
use catalog::Catalog;
use cell_world::box_fit::{self, BoxFit};
use cell_world::cell::{Cell, CellConfig, CellError};
use cell_world::convert::{self, FramePose};
use cell_world::loads::{self, FragileLoad, LoadMonitor};
use cell_world::touch;
use placement::service::{resting_rotation, NoRoom, Place, Placer};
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
            observe_hz: 50.0,
            final_settle: 1.0,
            max_tracking_error: 0.005,
            place: PlaceParams::default(),
            repick_fallen: true,
            send_layout: false,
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
    /// True if it was placed and ended in the box: within the inner walls (5 mm slack), resting on
    /// the box or on what is in it, its top at most `max_above_rim` over the rim.
    pub in_box: bool,
    /// In the box with its top at most 1 cm over the rim.
    pub below_rim: bool,
    /// How far (m) its top ended above the rim (negative: below).
    pub above_rim: f64,
    /// True if the arm placed it (false: still on the table: it fit nowhere, or the order failed).
    pub placed: bool,
    /// True if it was packed in a resting pose other than its table pose (a modelled regrasp).
    pub turned: bool,
    /// Fragile objects below it (transitively) with their peak load over the episode and limit.
    pub fragile_below: Vec<FragileLoad>,
    /// Why it is not in the box (`None` when it is).
    pub failure: Option<Failure>,
}

/// Why an object is not in the box.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Left out: the check that stopped its most promising places at its last try.
    NoPlace(placement::Cause),
    /// Placed, and out of the box at its own placement.
    OwnPlacement,
    /// Placed, and pushed out while the object with this id was packed.
    PushedOut(String),
    /// Placed, and out of the box in the final settle.
    FinalSettle,
    /// Never placed (people's own placements, replayed).
    NeverPlaced,
    /// Within the walls and resting in the box, its top over the limit.
    TopOverLimit,
}

impl Failure {
    /// The cause, as the bench counts it.
    pub fn label(&self) -> &'static str {
        match self {
            Failure::NoPlace(cause) => cause.label(),
            Failure::OwnPlacement => "ended outside at its own placement",
            Failure::PushedOut(_) => "pushed out by a later placement",
            Failure::FinalSettle => "ended outside in the final settle",
            Failure::NeverPlaced => "never placed",
            Failure::TopOverLimit => "its top over the limit",
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::PushedOut(by) => write!(f, "pushed out while {by} was packed"),
            other => f.write_str(other.label()),
        }
    }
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
    /// How many objects ended in the box, and below the rim.
    pub fn in_box_count(&self) -> (usize, usize) {
        (
            self.objects.iter().filter(|o| o.in_box).count(),
            self.objects.iter().filter(|o| o.below_rim).count(),
        )
    }

    /// A digest of every object's final pose (FNV-1a over the bits of each coordinate): two runs
    /// that end with the same digest ended bit for bit alike.
    pub fn poses_digest(&self) -> u64 {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        let coordinates = self
            .objects
            .iter()
            .flat_map(|o| o.pose.position.iter().chain(&o.pose.orientation));
        for bits in coordinates.map(|c| c.to_bits()) {
            for byte in bits.to_le_bytes() {
                hash = (hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
        hash
    }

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
        Err(e) => failed(order_id, format!("cannot build the placer: {e}")),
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
                CellError::UnknownObject(_) | CellError::TableFull(_) => e.to_string(),
                _ => format!("cannot build the cell: {e}"),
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
fn failed(order_id: &str, reason: String) -> EpisodeOutcome {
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
        let mut frames =
            Vec::with_capacity(4 + self.cell.arm.links.len() + self.cell.objects.len());
        frames.push(("table".to_string(), convert::frame_pose(&self.cell.table)));
        frames.push(("box".to_string(), convert::frame_pose(&self.cell.box_frame)));
        for (name, link) in &self.cell.arm.links {
            let pose = self.cell.arm.link_pose(*link);
            frames.push((name.clone(), convert::frame_pose(&pose)));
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
        self.follow_until(mv, what, None).map(|_| ())
    }

    /// Follows a move, stopping early (after a short brake) once collider `touch` touches
    /// anything; how far (m) the TCP was from the move's end when it stopped.
    fn follow_until(
        &mut self,
        mv: &Move,
        what: &str,
        touch: Option<ColliderHandle>,
    ) -> Result<f64, String> {
        let n = (mv.duration / self.cell.dt).ceil() as usize;
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            // Landed early (a neighbour moved since the plan): let go there. Only in the last
            // [`BLOCKED_HIGH`]: higher up, a touch is a neighbour brushed on the way down.
            let left = (motion::tcp_pose(&self.cell).translation - mv.to.translation).length();
            let left = left as f64;
            if let Some(c) = touch.filter(|_| left < BLOCKED_HIGH) {
                if grasp::rests_on_something(&self.cell, c) {
                    return Ok(left);
                }
            }
            if touch.is_some() && self.pressing_down() {
                log::debug!("{what}: the held object presses on what is below it");
                return Ok(left);
            }
            let target = mv.at(k as f64 * self.cell.dt);
            self.step_to(&target);
            if log::log_enabled!(log::Level::Debug) {
                self.watch(what);
            }
            if let (Some((o, rel)), true) = (self.held, log::log_enabled!(log::Level::Debug)) {
                let want = motion::tcp_pose(&self.cell) * rel;
                let a = want
                    .rotation
                    .angle_between(self.cell.object_pose(o).rotation);
                if a > 0.02 {
                    log::debug!("{what} step {k}/{n}: the held object is off by {a:.3} rad");
                }
            }
            let actual =
                (motion::tcp_pose(&self.cell).translation - target.translation).length() as f64;
            worst = worst.max(actual);
            if actual > self.config.max_tracking_error {
                log::debug!(
                    "{what}: tracking lost at step {k}/{n} of {:?} from {:?} to {:?}, at {:?}",
                    mv.kind,
                    mv.from.translation,
                    mv.to.translation,
                    target.translation
                );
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
        Ok(0.0)
    }

    /// The held object presses on other objects with more than its weight and [`PRESS_LIMIT`]:
    /// the arm is pushing it into what is below it.
    fn pressing_down(&self) -> bool {
        let Some((o, _)) = self.held else {
            return false;
        };
        let press: f64 = (0..self.cell.objects.len())
            .filter(|&f| f != o)
            .map(|f| loads::downward_force(&self.cell, f, o))
            .sum();
        press > self.cell.objects[o].spec.mass * placement::load_book::GRAVITY + PRESS_LIMIT
    }

    /// Debugging: logs the first time a placed object has tilted by more than 0.2 rad from how it
    /// was placed, with the move under way.
    fn watch(&mut self, what: &str) {
        for k in 0..self.placed.len() {
            let j = self.placed[k];
            let now = self.cell.object_pose(j).rotation;
            let Some(was) = self.placed_pose.get(k) else {
                continue;
            };
            let tilt = (now * Vector::Z).angle_between(was.rotation * Vector::Z);
            if tilt > 0.2 && !self.tipped.contains(&j) {
                self.tipped.push(j);
                log::debug!(
                    "t {:.2}: {} tipped ({tilt:.2} rad) while moving to {what}",
                    self.cell.time,
                    self.cell.objects[j].id
                );
            }
        }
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

    /// Height (world z) the bottom of object `i` must clear when lifted from the table: the rim
    /// (it is carried over the box wall next) and the objects on the table within 25 cm of it
    /// (lifted from the box: every object within 25 cm).
    fn lift_bottom(&self, i: usize) -> f64 {
        let at = self.cell.object_pose(i).translation;
        let from_box = box_fit::over_the_box(&self.cell, i, box_fit::WALL_SLACK);
        let near = (0..self.cell.objects.len())
            .filter(|&j| j != i && (from_box || !self.placed.contains(&j)))
            .filter(|&j| {
                let d = self.cell.object_pose(j).translation - at;
                d.x * d.x + d.y * d.y < 0.25 * 0.25
            })
            .map(|j| {
                self.cell.objects[j]
                    .shape
                    .compute_aabb(&self.cell.shape_pose(j))
                    .maxs
                    .z as f64
            })
            .fold(self.cell.rim_z(), f64::max);
        near + placement::CARRY_CLEARANCE
    }

    /// Highest world z the TCP reaches pointing down at `p`'s horizontal position.
    fn reach_z(&self, p: Vector) -> f64 {
        let r = motion::radius(&self.cell, p);
        motion::max_tool_down_z(&self.cell, r).map_or(p.z as f64, |m| m - 0.005)
    }

    /// Draws the held object in towards the base, at its height, until the arm reaches a TCP
    /// height of `z` (it reaches higher nearer in), or as near as [`motion::NEAREST`]. Returns
    /// the TCP pose there.
    fn draw_in(&mut self, z: f64, what: &str) -> Result<Pose, String> {
        let mut r_in = motion::radius(&self.cell, motion::tcp_pose(&self.cell).translation);
        while r_in > motion::NEAREST
            && motion::max_tool_down_z(&self.cell, r_in).is_none_or(|top| top - 0.005 < z)
        {
            r_in -= 0.01;
        }
        self.move_to_radius(r_in, what)
    }

    /// Moves the TCP straight towards or away from the base axis, at its height, to `r` from
    /// it (not at all if it is there). Returns the TCP pose there.
    fn move_to_radius(&mut self, r: f64, what: &str) -> Result<Pose, String> {
        let here = motion::tcp_pose(&self.cell);
        if (motion::radius(&self.cell, here.translation) - r).abs() < 1e-4 {
            return Ok(here);
        }
        let axis = self.cell.arm.mount.translation;
        let there = Pose::from_parts(
            motion::at_radius(axis, here.translation, r, here.translation.z),
            here.rotation,
        );
        self.move_to(there, PathKind::Line, what)?;
        Ok(motion::tcp_pose(&self.cell))
    }

    /// The TCP at `p` raised to world height `z`, or as high as the arm reaches there.
    fn raised(&self, p: Pose, z: f64) -> Pose {
        let r = motion::radius(&self.cell, p.translation);
        let top = motion::max_tool_down_z(&self.cell, r).map_or(z, |m| m - 0.005);
        let z = z.min(top).max(p.translation.z as f64);
        Pose::from_parts(
            Vector::new(p.translation.x, p.translation.y, z as Real),
            p.rotation,
        )
    }

    /// True when placed object `j` has come to rest on the table outside the box, where a
    /// top-down grasp reaches it as it lies.
    fn lies_on_the_table_within_reach(&self, j: usize) -> bool {
        let o = &self.cell.objects[j];
        let aabb = o.shape.compute_aabb(&self.cell.shape_pose(j));
        let on_table = (aabb.mins.z as f64 - self.cell.table_top()).abs() < 0.01;
        on_table
            && !box_fit::box_fit(&self.cell, j).within_walls
            && self.still(j)
            && self.within_reach(j)
    }

    /// True when placed object `j` is out of the box but over it (leaning over a wall, or its
    /// top over the limit) with nothing resting on it, where a top-down grasp reaches it as it
    /// lies: taken out and put in again, it disturbs nothing else. It need not be at rest: the
    /// arm has waited for it, and one that still rocks (an egg carton wedged between a wall and
    /// a mug, turning at 1 rad/s for more than a minute) is taken as it is.
    fn sticks_out_within_reach(&self, j: usize) -> bool {
        self.sticks_out(j) && loads::resting_on(&self.cell, j).is_empty() && self.within_reach(j)
    }

    /// True when placed object `j` is out of the box but over it.
    fn sticks_out(&self, j: usize) -> bool {
        let max = self.config.place.max_above_rim;
        !box_fit::in_box(&self.cell, j, max)
            && box_fit::over_the_box(&self.cell, j, box_fit::WALL_SLACK)
    }

    fn still(&self, j: usize) -> bool {
        let body = &self.cell.world.bodies[self.cell.objects[j].body];
        body.linvel().length() < 0.01 && body.angvel().length() < 0.1
    }

    /// True when a top-down grasp reaches object `j` as it lies.
    fn within_reach(&self, j: usize) -> bool {
        let o = &self.cell.objects[j];
        let aabb = o.shape.compute_aabb(&self.cell.shape_pose(j));
        let top = Vector::new(
            (aabb.mins.x + aabb.maxs.x) * 0.5,
            (aabb.mins.y + aabb.maxs.y) * 0.5,
            aabb.maxs.z,
        );
        orient::graspable(o, self.lying(j).1) && motion::reaches(&self.cell, top)
    }

    /// Object `j`'s yaw and resting pose (before yaw) as it lies now: the yaw of its most
    /// nearly horizontal axis.
    fn lying(&self, j: usize) -> (f64, Rotation) {
        cell_world::cell::yaw_and_rest(self.cell.object_pose(j).rotation)
    }

    /// Makes object `j`'s pose as it lies now its table pose, for the next pick.
    fn reseat(&mut self, j: usize) {
        let (yaw, rest) = self.lying(j);
        let o = &mut self.cell.objects[j];
        o.table_yaw = yaw;
        o.rest = rest;
    }

    /// Takes placed object `j`, which sticks out of the box, out and packs it again (not at a
    /// place it was released at). No room for it now: it is left as it lies, as it was.
    fn put_in_again(&mut self, j: usize) -> Result<(), String> {
        let Some(k) = self.placed.iter().position(|&x| x == j) else {
            return Ok(());
        };
        log::debug!(
            "{} sticks out of the box: packed again",
            self.cell.objects[j].id
        );
        let taken = self.take_out(k);
        if self.pick_and_place(j, false)? != Attempt::Packed {
            self.put_back(taken);
        }
        Ok(())
    }

    /// True while object `j` has been picked again fewer than [`REPICKS`] times.
    fn may_repick(&self, j: usize) -> bool {
        self.repicked.iter().filter(|&&x| x == j).count() < REPICKS
    }

    /// Counts `placed[k]` as not packed, to be picked again as it lies now, and not at
    /// the place it was released at. Returns what [`Run::put_back`] needs to undo it.
    fn take_out(&mut self, k: usize) -> TakenOut {
        let j = self.placed.remove(k);
        let o = &self.cell.objects[j];
        let taken = TakenOut {
            j,
            k,
            released_at: self.placed_pose.remove(k),
            failure: self.failure[j].take(),
            turned: self.turned.contains(&j),
            table_pose: (o.table_yaw, o.rest),
        };
        self.settled = self.settled.min(k);
        self.fell_from.push((j, taken.released_at));
        self.turned.retain(|&x| x != j);
        self.repicked.push(j);
        self.reseat(j);
        taken
    }

    /// Undoes [`Run::take_out`] of the object last taken out (it stays as it lies, and is not
    /// picked again).
    fn put_back(&mut self, t: TakenOut) {
        let j = t.j;
        if let Some(last) = self.fell_from.iter().rposition(|&(x, _)| x == j) {
            self.fell_from.remove(last);
        }
        self.placed.insert(t.k, j);
        self.placed_pose.insert(t.k, t.released_at);
        self.failure[j] = t.failure;
        if t.turned {
            self.turned.push(j);
        }
        let o = &mut self.cell.objects[j];
        (o.table_yaw, o.rest) = t.table_pose;
    }

    /// Tells the observer of each placed object not told yet how it lies now.
    fn tell_settled(&mut self) {
        let max = self.config.place.max_above_rim;
        while self.settled < self.placed.len() {
            let i = self.placed[self.settled];
            let mut o = object_outcome(&self.cell, &self.monitor, i, true, max, |_| {
                self.failure[i].clone()
            });
            o.turned = self.turned.contains(&i);
            self.observer.settled(self.settled, &o);
            self.settled += 1;
        }
    }

    /// Notes the placed objects that have left the box since the last look, and why.
    fn note_leavers(&mut self, final_settle: bool) {
        let max = self.config.place.max_above_rim;
        let cell = &self.cell;
        note_leavers(cell, &self.placed, &mut self.failure, final_settle, |j| {
            !box_fit::in_box(cell, j, max)
        });
    }

    /// Packs object `i`: `NoRoom` (and the object where it was) when it fits nowhere now; with
    /// `may_yield`, `Yield(j)` (and it where it was) when its place takes the last of object j.
    fn pick_and_place(&mut self, i: usize, may_yield: bool) -> Result<Attempt, String> {
        self.note_leavers(false);
        let id = self.cell.objects[i].id.clone();
        // Room at all? Asked before the arm moves, so an object that fits nowhere costs no motion.
        if let Err(no) = self.place(i, true)? {
            self.failure[i] = Some(Failure::NoPlace(no.cause));
            return Ok(Attempt::NoRoom(no.reason));
        }
        let PickedUp {
            plan,
            above_pick,
            lift,
            mut joint,
            mut obj_in_tcp,
        } = self.pick_up(i, &id)?;

        // Where to? The box has settled while the arm was away.
        self.tell_settled();
        let place = match self.place(i, false)? {
            Ok(p) if !may_yield || p.displaces.is_empty() => p,
            result => {
                // Put it back where it was.
                self.move_to(plan.tcp, PathKind::Line, &id)?;
                grasp::release(&mut self.cell, i, joint);
                self.held = None;
                self.finger = plan.open;
                self.move_to(above_pick, PathKind::Line, &id)?;
                return Ok(match result {
                    Ok(p) => {
                        // Not empty: the arm above takes the others.
                        let j = p.displaces[0];
                        log::debug!("{id} yields to {}", self.cell.objects[j].id);
                        Attempt::Yield(j)
                    }
                    Err(no) => {
                        self.failure[i] = Some(Failure::NoPlace(no.cause));
                        Attempt::NoRoom(no.reason)
                    }
                });
            }
        };
        if place.turned {
            (joint, obj_in_tcp) = self.regrasp(i, joint, &place, lift, &id)?;
            self.turned.push(i);
        }
        let (place, tcp_place, above_place) = self.lower_onto(i, place, obj_in_tcp, &id)?;
        let held = self.cell.object_pose(i);
        grasp::release(&mut self.cell, i, joint);
        self.held = None;
        self.finger = plan.open;
        self.wait(0.05);
        self.log_placed(i, &id, &place, held);
        self.failure[i] = None;
        self.cell.objects[i].rest = place.rest;
        self.placed.push(i);
        self.placed_pose.push(place.pose);
        self.back_out(tcp_place, above_place)?;
        Ok(Attempt::Packed)
    }

    /// Approaches object `i` from above, grasps it and lifts it clear of the table.
    fn pick_up(&mut self, i: usize, id: &str) -> Result<PickedUp, String> {
        let axis = self.cell.arm.mount.translation;
        let tcp_now = motion::tcp_pose(&self.cell);
        let plan = grasp::plan(&self.cell, i, grasp::tool_yaw(&tcp_now));
        let lift = self.lift_bottom(i);
        let above_pick = self.raised(plan.tcp, lift + self.hang(i, plan.tcp.translation.z as f64));
        self.finger = plan.open;
        self.move_to(above_pick, PathKind::Arc { axis }, id)?;
        self.move_to(plan.tcp, PathKind::Line, id)?;
        self.finger = plan.closed;
        self.wait(0.1);
        let (joint, obj_in_tcp) = grasp::attach(&mut self.cell, i);
        self.held = Some((i, obj_in_tcp));
        self.move_to(above_pick, PathKind::Line, id)?;
        Ok(PickedUp {
            plan,
            above_pick,
            lift,
            joint,
            obj_in_tcp,
        })
    }

    /// Carries held object `i` (at `obj_in_tcp`) in and lowers it onto `place`; if it touches
    /// something on the way (a neighbour moved since the plan), it is let go there. Blocked more
    /// than [`BLOCKED_HIGH`] above the place, it goes back up and is lowered once onto the
    /// placer's next place instead, when that one is held the same way. Returns the place it is
    /// let go at, the TCP's pose there and above it.
    fn lower_onto(
        &mut self,
        i: usize,
        mut place: Chosen,
        obj_in_tcp: Pose,
        id: &str,
    ) -> Result<(Chosen, Pose, Pose), String> {
        let mut tried_again = false;
        loop {
            let tcp_place = place.pose * obj_in_tcp.inverse();
            // Carried in with its bottom at `carry_bottom` over the box floor.
            let above_place = placement::carried_above(
                &self.cell,
                i,
                &place.pose,
                &tcp_place,
                place.carry_bottom,
            );
            self.carry_in(i, tcp_place, above_place, id)?;
            let from = motion::tcp_pose(&self.cell);
            let descend = Move::new(from, tcp_place, PathKind::Line, self.config.speeds);
            let collider = Some(self.cell.objects[i].collider);
            let left = self.follow_until(&descend, &format!("the place of {id}"), collider)?;
            if tried_again || left <= BLOCKED_HIGH {
                return Ok((place, tcp_place, above_place));
            }
            tried_again = true;
            log::debug!("{id}: blocked {left:.3} m above its place; going back up");
            self.move_to(above_place, PathKind::Line, id)?;
            self.fell_from.push((i, place.pose));
            match self.place(i, false)? {
                Ok(next) if next.rest.angle_between(place.rest) < 1e-3 => place = next,
                _ => {
                    self.fell_from.pop();
                }
            }
        }
    }

    /// Carries held object `i` in to `above_place` (the TCP there; at release `tcp_place`).
    fn carry_in(
        &mut self,
        i: usize,
        tcp_place: Pose,
        above_place: Pose,
        id: &str,
    ) -> Result<(), String> {
        let axis = self.cell.arm.mount.translation;
        // Carried in along the place's bearing: drawn in towards the base to [`TURN_RADIUS`],
        // turned round the base there above what the turn passes, then out to above the place.
        // On the way out it passes over only what stands between the arm's wall and the place,
        // which `carry_bottom` clears (the placement made sure the arm reaches that high
        // there): tall things beside the way are not swept over, as a direct arc from the table
        // swept over them. Near the base the arm reaches highest, and the reach falls off
        // concavely with the radius, so it reaches every point of the line out.
        let hang = self.hang(i, motion::tcp_pose(&self.cell).translation.z as f64);
        let inner = self.move_to_radius(TURN_RADIUS, id)?;
        let inner_place = Pose::from_parts(
            motion::at_radius(
                axis,
                tcp_place.translation,
                TURN_RADIUS,
                inner.translation.z,
            ),
            tcp_place.rotation,
        );
        let turn_z = (motion::Sweep::of(&self.cell, i)
            .top(inner.translation, inner_place.translation)
            + placement::CARRY_CLEARANCE
            + hang)
            .max(above_place.translation.z as f64);
        let high = self.raised(inner, turn_z);
        if high.translation.z > inner.translation.z + 1e-4 {
            self.move_to(high, PathKind::Line, id)?;
        }
        self.move_to(
            self.raised(inner_place, turn_z),
            PathKind::Arc { axis },
            &format!("the box with {id}"),
        )?;
        self.move_to(above_place, PathKind::Line, &format!("the box with {id}"))
    }

    /// Back the way it came from `tcp_place`: up, then in towards the base, clear of what
    /// stands beside the way.
    fn back_out(&mut self, tcp_place: Pose, above_place: Pose) -> Result<(), String> {
        let axis = self.cell.arm.mount.translation;
        let up = self.raised(
            tcp_place,
            above_place
                .translation
                .z
                .max(tcp_place.translation.z + 0.08) as f64,
        );
        self.move_to(up, PathKind::Line, "above the box")?;
        let back = Pose::from_parts(
            motion::at_radius(axis, up.translation, TURN_RADIUS, up.translation.z),
            up.rotation,
        );
        self.move_to(back, PathKind::Line, "above the box")
    }

    /// Debugging: where object `i` was held at release, where it went, what is out of the box.
    fn log_placed(&self, i: usize, id: &str, place: &Chosen, held: Pose) {
        log::debug!(
            "{id}: target {:?} held {:?} (err {:.4} m) after release {:?}; {:?}",
            place.pose.translation,
            held.translation,
            (held.translation - place.pose.translation).length(),
            self.cell.object_pose(i).translation,
            place.drop
        );
        if log::log_enabled!(log::Level::Debug) {
            let now = self.cell.object_pose(i);
            let moved: Vec<String> = self
                .placed
                .iter()
                .filter(|&&j| !box_fit::in_box(&self.cell, j, self.config.place.max_above_rim))
                .map(|&j| self.cell.objects[j].id.clone())
                .collect();
            log::debug!(
                "{id} placed at t {:.2}: yaw {:.2} turned {} top {:+.3} over the rim at {:.3?}, released {:.3?}; out of the box now: {moved:?}",
                self.cell.time,
                place.yaw,
                place.turned,
                place.top_above_rim,
                place.pose.translation,
                now.translation
            );
        }
    }

    /// Asks the placer where object `i` goes (`quick`: only whether it fits anywhere now).
    /// `Err`: the placer refused the request or did not answer, and the order ends.
    fn place(&mut self, i: usize, quick: bool) -> Result<Result<Chosen, NoRoom>, String> {
        let avoid: Vec<Pose> = self
            .fell_from
            .iter()
            .filter(|(j, _)| *j == i)
            .map(|&(_, p)| p)
            .collect();
        let max = self.config.place.max_above_rim;
        let (request, to_come) = place::request(&self.cell, i, &self.placed, &avoid, max, quick);
        let answer = place::ask(self.placer, &request)?;
        Ok(answer.map(|p| Chosen::of(&p, &to_come)))
    }

    /// How far (m) object i's bottom hangs below a TCP at height `tcp_z` holding it as it is now.
    fn hang(&self, i: usize, tcp_z: f64) -> f64 {
        tcp_z
            - self.cell.objects[i]
                .shape
                .compute_aabb(&self.cell.shape_pose(i))
                .mins
                .z as f64
    }

    /// Turns held object `i` into the resting pose of `place` and holds it the way that pose is
    /// grasped top-down. Modelled, not simulated: a real cell would set it down on a regrasp
    /// station (or tip it against a fixture) and pick it again; here, above where it was picked
    /// and high enough for its new pose, the arm holds still for [`REGRASP_TIME`] while the object
    /// turns smoothly under the gripper (on `/tf`), touching nothing. `lift`: the height its
    /// bottom must clear there. Returns the new joint and the object's pose in the TCP frame.
    fn regrasp(
        &mut self,
        i: usize,
        joint: ImpulseJointHandle,
        place: &Chosen,
        lift: f64,
        id: &str,
    ) -> Result<(ImpulseJointHandle, Pose), String> {
        let tcp = motion::tcp_pose(&self.cell);
        let world_yaw = convert::yaw(self.cell.box_frame.rotation) + place.yaw;
        let (new_rel, closed) = grasp::hold_in(
            &self.cell.objects[i],
            place.rest,
            world_yaw,
            grasp::tool_yaw(&tcp),
        );
        let old_rel = tcp.inv_mul(&self.cell.object_pose(i));
        // High enough that the object clears everything in its old and its new pose.
        let new_hang = {
            let o = &self.cell.objects[i];
            let aabb = o.shape.compute_aabb(&(tcp * new_rel * o.shape_local));
            tcp.translation.z as f64 - aabb.mins.z as f64
        };
        let old_hang = self.hang(i, tcp.translation.z as f64);
        let mut here = tcp;
        // Where the arm does not reach that high, it first draws the object in towards the
        // base: turned low, the object would end up inside its neighbours on the table.
        let clear = lift + new_hang.max(old_hang);
        if clear > self.reach_z(tcp.translation) {
            here = self.draw_in(clear, id)?;
        }
        let high = self.raised(here, clear);
        if high.translation.z > here.translation.z + 1e-4 {
            self.move_to(high, PathKind::Line, id)?;
            here = motion::tcp_pose(&self.cell);
        }
        grasp::release(&mut self.cell, i, joint);
        touch::set_touches_nothing(&mut self.cell, i);
        let body = self.cell.objects[i].body;
        self.cell.world.bodies[body].set_body_type(RigidBodyType::KinematicPositionBased, true);
        let n = ((REGRASP_TIME / self.cell.dt).ceil() as usize).max(1);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let s = (s * s * (3.0 - 2.0 * s)) as Real;
            let rel = Pose::from_parts(
                old_rel.translation.lerp(new_rel.translation, s),
                old_rel.rotation.slerp(new_rel.rotation, s),
            );
            self.cell.world.bodies[body].set_next_kinematic_position(here * rel);
            self.step_to(&here);
        }
        let b = &mut self.cell.world.bodies[body];
        b.set_body_type(RigidBodyType::Dynamic, true);
        b.set_position(here * new_rel, true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
        let (joint, rel) = grasp::attach(&mut self.cell, i);
        self.held = Some((i, rel));
        self.finger = closed;
        Ok((joint, rel))
    }

    /// Waits in steps of [`SETTLE_STEP`], `seconds` at most, while `moving` holds.
    fn wait_while(&mut self, seconds: f64, moving: impl Fn(&Self) -> bool) {
        for _ in 0..(seconds / SETTLE_STEP).ceil() as usize {
            if !moving(self) {
                break;
            }
            self.wait(SETTLE_STEP);
        }
    }

    /// Moves the arm home, best effort (a failed move leaves it where it stopped).
    fn go_home(&mut self) {
        let home = motion::home_pose(&self.cell);
        let axis = self.cell.arm.mount.translation;
        let _ = self.move_to(home, PathKind::Arc { axis }, "home");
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

/// An order is done only when every object ended in the box: otherwise it failed, naming each
/// object outside and why.
pub fn honest(outcome: OrderOutcome, objects: &[ObjectOutcome]) -> OrderOutcome {
    let outside: Vec<String> = objects
        .iter()
        .filter(|o| !o.in_box)
        .map(|o| match &o.failure {
            Some(why) => format!("{} ({why})", o.object),
            None => o.object.clone(),
        })
        .collect();
    match outcome {
        OrderOutcome::Done if !outside.is_empty() => OrderOutcome::Failed(format!(
            "{} of {} objects in the box; outside: {}",
            objects.len() - outside.len(),
            objects.len(),
            outside.join(", ")
        )),
        other => other,
    }
}

/// Notes why each object of `placed` that `gone` says has left the box has left it, unless that
/// is noted already: the last one placed fell out at its own placement, the others were pushed
/// out while packing it, or all in the final settle.
pub fn note_leavers(
    cell: &Cell,
    placed: &[usize],
    failure: &mut [Option<Failure>],
    final_settle: bool,
    gone: impl Fn(usize) -> bool,
) {
    let Some(&last) = placed.last() else {
        return;
    };
    for &j in placed {
        if failure[j].is_some() || !gone(j) {
            continue;
        }
        failure[j] = Some(if final_settle {
            Failure::FinalSettle
        } else if j == last {
            Failure::OwnPlacement
        } else {
            Failure::PushedOut(cell.objects[last].id.clone())
        });
    }
}

/// How object `i` ended, as the bench and the executor count it: in the box only if `placed`;
/// when it is not, `failure` (given where it is against the box) says why.
pub fn object_outcome(
    cell: &Cell,
    monitor: &LoadMonitor,
    i: usize,
    placed: bool,
    max_above_rim: f64,
    failure: impl FnOnce(&BoxFit) -> Option<Failure>,
) -> ObjectOutcome {
    let fit = box_fit::box_fit(cell, i);
    let in_box = placed && fit.in_box(max_above_rim);
    ObjectOutcome {
        object: cell.objects[i].id.clone(),
        name: cell.objects[i].spec.name.clone(),
        pose: convert::frame_pose(&cell.object_pose(i)),
        in_box,
        below_rim: placed && fit.below_rim(max_above_rim),
        above_rim: fit.above_rim,
        placed,
        turned: false,
        failure: if in_box { None } else { failure(&fit) },
        fragile_below: loads::below(cell, i)
            .into_iter()
            .filter_map(|f| monitor.peak(cell, f))
            .collect(),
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

    fn try_pack(&mut self, i: usize, may_yield: bool) -> Result<Attempt, String> {
        self.pick_and_place(i, may_yield)
    }

    fn table(&self) -> Vec<[f64; 2]> {
        if !self.config.send_layout {
            return Vec::new();
        }
        self.cell.objects.iter().map(|o| o.table_xy).collect()
    }

    fn straighten(&mut self) -> Result<(), String> {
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
            &mut policy::scripted(order),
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

    /// Bounding volume 21.5 l: more than the box holds even with every top at the limit
    /// (0.346 x 0.228 x (0.165 + 0.10) m = 20.9 l).
    pub(crate) fn impossible_items() -> Vec<String> {
        let mut items = vec!["003 cracker box".to_string(); 5];
        items.extend(vec!["021 bleach cleanser".to_string(); 2]);
        items.extend(vec!["008 pudding box".to_string(); 8]);
        items
    }

    #[test]
    fn an_impossible_order_fails_with_the_objects_left_out_and_everything_else_packed() {
        let out = run(&impossible_items(), 1);
        let OrderOutcome::Failed(reason) = &out.outcome else {
            panic!("21.5 l of bounding boxes cannot fit a 20.9 l box");
        };
        assert!(reason.contains("box full"), "{reason}");
        let left: Vec<&ObjectOutcome> = out.objects.iter().filter(|o| !o.placed).collect();
        assert!(!left.is_empty());
        for o in &left {
            assert!(
                reason.contains(&o.object),
                "{} not named in: {reason}",
                o.object
            );
        }
        let packed: Vec<&ObjectOutcome> = out.objects.iter().filter(|o| o.placed).collect();
        assert!(packed.len() >= 3, "only {} packed: {reason}", packed.len());
        assert!(
            packed.iter().all(|o| o.in_box),
            "outside: {:?}",
            out.outside_box()
        );
        assert!(reason.contains(&format!("{} of 15 objects packed", packed.len())));
    }

    fn outcome_of(object: &str, in_box: bool, failure: Option<Failure>) -> ObjectOutcome {
        ObjectOutcome {
            object: object.to_string(),
            name: object.to_string(),
            pose: FramePose::IDENTITY,
            in_box,
            below_rim: in_box,
            above_rim: -0.05,
            placed: true,
            turned: false,
            fragile_below: Vec::new(),
            failure,
        }
    }

    #[test]
    fn an_order_is_done_only_when_every_object_is_in_the_box() {
        let packed = [
            outcome_of("apple #1", true, None),
            outcome_of("pear #1", true, None),
        ];
        assert_eq!(honest(OrderOutcome::Done, &packed), OrderOutcome::Done);
        let pushed = Failure::PushedOut("bread #1".into());
        let one_out = [
            outcome_of("apple #1", true, None),
            outcome_of("pear #1", false, Some(pushed)),
        ];
        let OrderOutcome::Failed(reason) = honest(OrderOutcome::Done, &one_out) else {
            panic!("a pear outside the box is not done");
        };
        assert_eq!(
            reason,
            "1 of 2 objects in the box; outside: pear #1 (pushed out while bread #1 was packed)"
        );
        let failed = OrderOutcome::Failed("box full".into());
        assert_eq!(honest(failed.clone(), &one_out), failed);
    }

    fn upright(o: &ObjectOutcome) -> bool {
        let q = convert::pose(&o.pose).rotation;
        (q * Vector::Z).z.abs() > 0.99
    }

    #[test]
    fn tall_items_stand_upright_above_the_rim_and_count_as_in_the_box() {
        let items = names(&[
            "021 bleach cleanser",
            "003 cracker box",
            "006 mustard bottle",
        ]);
        // No regrasps: everything goes in as it stands on the table, upright. The bleach goes
        // first: after the cracker box, which stands against the arm's wall, no place the arm
        // carries a standing bleach to is left, and it lies down.
        let catalog = Catalog::builtin();
        let mut config = EpisodeConfig::default();
        config.cell.seed = 2;
        config.place.weights.turn = 1.0;
        let order = items.clone();
        let out = run_order(
            &config,
            &catalog,
            "tall",
            &items,
            &mut policy::scripted(order),
            &mut NoObserver,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let Some(bleach) = out.objects.iter().find(|o| o.name == "021 bleach cleanser") else {
            panic!("no bleach in {:?}", out.objects);
        };
        assert!(bleach.in_box && upright(bleach), "{bleach:?}");
        // 25.1 cm tall in a 16.5 cm box: in the box, not below the rim.
        assert!((bleach.above_rim - 0.086).abs() < 0.01, "{bleach:?}");
        assert!(!bleach.below_rim);
        assert_eq!(out.in_box_count().0, 3);
    }

    #[test]
    fn a_regrasp_turns_the_object_smoothly_on_tf_and_costs_five_seconds() {
        // Make every other resting pose cheaper, so the soup can goes in lying on its side.
        let catalog = Catalog::builtin();
        let items = names(&["005 tomato soup can"]);
        let mut config = EpisodeConfig::default();
        config.place.weights.turn = -1.0;
        let mut poses = Vec::new();
        let mut obs = |s: &Snapshot| {
            if let Some((_, p)) = s.frames.iter().find(|(id, _)| id.starts_with("005")) {
                poses.push(convert::pose(p).rotation);
            }
        };
        let out = run_order(
            &config,
            &catalog,
            "turn",
            &items,
            &mut policy::scripted(items.clone()),
            &mut obs,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let can = &out.objects[0];
        assert!(can.turned && can.in_box && !upright(can), "{can:?}");
        assert!(out.sim_time > REGRASP_TIME + 2.0, "{}", out.sim_time);
        // At 50 Hz no frame jumps: the turn is spread over the 5 s.
        let jump = poses
            .windows(2)
            .map(|w| w[0].angle_between(w[1]))
            .fold(0.0, f32::max);
        assert!(jump < 0.05, "largest turn between frames {jump} rad");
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
            &mut policy::scripted(vec![]),
            &mut NoObserver,
        );
        assert!(
            matches!(&out.outcome, OrderOutcome::Failed(r) if r.contains("999 anvil")),
            "{:?}",
            out.outcome
        );
        let items = names(&["004 sugar box"]);
        let mut ask =
            |_: &[String]| -> Result<Option<String>, String> { Ok(Some("013 apple".into())) };
        let out = run_order(&config, &catalog, "y", &items, &mut ask, &mut NoObserver);
        assert!(
            matches!(&out.outcome, OrderOutcome::Failed(r) if r.contains("none is left")),
            "{:?}",
            out.outcome
        );
        let mut fail =
            |_: &[String]| -> Result<Option<String>, String> { Err("planner down".into()) };
        let out = run_order(&config, &catalog, "z", &items, &mut fail, &mut NoObserver);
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
        config.cell.layout = cell_world::cell::Layout::Given(vec![([0.85, 0.45], 0.0)]);
        let items = names(&["007 tuna fish can"]);
        let out = run_order(
            &config,
            &catalog,
            "far",
            &items,
            &mut policy::scripted(items.clone()),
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
            &mut policy::scripted(items.clone()),
            &mut obs,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let rate = (times.len() - 1) as f64 / (times.last().unwrap() - times[0]);
        assert!((rate - 50.0).abs() < 1.0, "rate {rate}");
        assert!(frames > 2 + 12, "frames {frames}");
    }

    /// Told of each placed object once, in packing order, as it settles: before the next is
    /// placed, the last at the end; what it is told is what the order ends with.
    #[test]
    fn the_observer_is_told_each_object_as_it_settles() {
        struct Settled {
            told: Vec<(usize, String, bool, f64)>,
            time: f64,
        }
        impl Observer for Settled {
            fn observe(&mut self, s: &Snapshot) {
                self.time = s.time;
            }
            fn settled(&mut self, index: usize, o: &ObjectOutcome) {
                self.told.push((index, o.name.clone(), o.in_box, self.time));
            }
        }
        let items = names(&["007 tuna fish can", "058 golf ball", "013 apple"]);
        let mut seen = Settled {
            told: Vec::new(),
            time: 0.0,
        };
        let out = run_order(
            &EpisodeConfig::default(),
            &Catalog::builtin(),
            "o",
            &items,
            &mut policy::scripted(items.clone()),
            &mut seen,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let told: Vec<(usize, &str, bool)> = seen
            .told
            .iter()
            .map(|(k, name, in_box, _)| (*k, name.as_str(), *in_box))
            .collect();
        let ended: Vec<(usize, &str, bool)> = out
            .objects
            .iter()
            .enumerate()
            .map(|(k, o)| (k, o.name.as_str(), o.in_box))
            .collect();
        assert_eq!(told, ended);
        assert!(seen.told[0].3 < seen.told[1].3 && seen.told[1].3 < seen.told[2].3);
        assert!(
            seen.told[1].3 < out.sim_time - 1.0,
            "told while the order ran"
        );
    }
}

#[cfg(test)]
mod straighten_tests {
    use super::*;

    /// Runs `check` on a run that has packed a bleach bottle (object 0).
    fn with_a_packed_bleach(check: impl FnOnce(&mut Run, f64)) {
        let catalog = Catalog::builtin();
        let config = EpisodeConfig::default();
        let items = vec!["021 bleach cleanser".to_string()];
        let cell = Cell::new(&config.cell, &catalog, &items).expect("cell");
        let mut placer = Placer::new(catalog.clone(), config.cell.clone(), config.place.clone())
            .expect("placer");
        let mut observer = NoObserver;
        let mut run = Run::new(&config, cell, &mut placer, &mut observer);
        assert_eq!(run.try_pack(0, false), Ok(Attempt::Packed));
        check(&mut run, config.place.max_above_rim);
    }

    /// A bleach bottle packed, then laid across the box on both long walls' tops (out of the
    /// box, over it): taken out and packed again, it ends in the box.
    #[test]
    fn an_object_left_across_the_walls_is_packed_again() {
        with_a_packed_bleach(|run, max_above_rim| {
            lay_across_the_walls(&mut run.cell, 0);
            run.wait(1.0);
            assert!(
                run.sticks_out_within_reach(0),
                "{:?}",
                box_fit::box_fit(&run.cell, 0)
            );
            // Still rocking, it would be taken all the same.
            let body = run.cell.objects[0].body;
            run.cell.world.bodies[body].set_angvel(Vector::new(0.0, 1.0, 0.0), true);
            assert!(run.sticks_out_within_reach(0));
            run.cell.world.bodies[body].set_angvel(Vector::ZERO, true);
            run.straighten().expect("the arm follows its paths");
            assert_eq!(run.repicked, vec![0], "taken out once");
            assert!(box_fit::in_box(&run.cell, 0, max_above_rim));
            assert_eq!(run.placed, vec![0]);
        });
    }

    #[test]
    fn an_object_is_put_in_again_at_most_twice() {
        with_a_packed_bleach(|run, max_above_rim| {
            for times in 1..=REPICKS + 1 {
                lay_across_the_walls(&mut run.cell, 0);
                run.wait(1.0);
                run.straighten().expect("the arm follows its paths");
                let in_box = box_fit::in_box(&run.cell, 0, max_above_rim);
                assert_eq!(in_box, times <= REPICKS, "laid across {times} times");
            }
            assert_eq!(run.repicked, vec![0; REPICKS]);
        });
    }

    /// Lays object `i` on its side across the box's width, its bottom 2 mm over the rim.
    fn lay_across_the_walls(cell: &mut Cell, i: usize) {
        let across =
            cell.box_frame.rotation * Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2);
        let body = cell.objects[i].body;
        cell.world.bodies[body].set_position(Pose::from_parts(Vector::ZERO, across), true);
        let aabb = cell.objects[i].shape.compute_aabb(&cell.shape_pose(i));
        let centre = cell.box_frame.translation;
        let shift = Vector::new(
            centre.x - (aabb.mins.x + aabb.maxs.x) * 0.5,
            centre.y - (aabb.mins.y + aabb.maxs.y) * 0.5,
            cell.rim_z() as Real + 0.002 - aabb.mins.z,
        );
        let b = &mut cell.world.bodies[body];
        b.set_position(Pose::from_parts(shift, across), true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
    }
}

#[cfg(test)]
mod descent_tests {
    use super::*;

    /// A can lowered onto its place meets a lemon hanging 6 cm over it (as a pile that moved
    /// since the plan would put one there): the arm goes back up and lowers it onto another
    /// place, not onto the lemon.
    #[test]
    fn blocked_high_above_its_place_the_arm_goes_back_up_and_takes_another() {
        let catalog = Catalog::builtin();
        let config = EpisodeConfig::default();
        let items = ["005 tomato soup can", "014 lemon"]
            .map(String::from)
            .to_vec();
        let cell = Cell::new(&config.cell, &catalog, &items).expect("cell");
        let mut placer = Placer::new(catalog.clone(), config.cell.clone(), config.place.clone())
            .expect("placer");
        let mut observer = NoObserver;
        let mut run = Run::new(&config, cell, &mut placer, &mut observer);
        let picked = run.pick_up(0, "can").expect("picked");
        let first = run.place(0, false).expect("placer").expect("a place");
        // The lemon's bottom 6 cm over the can's top at its place.
        let can_top = first.pose.translation.z + run.cell.objects[0].aabb_at(0.0).1.z;
        let lemon_z = can_top + 0.06 - run.cell.objects[1].aabb_at(0.0).0.z;
        let over = Vector::new(first.pose.translation.x, first.pose.translation.y, lemon_z);
        let b = &mut run.cell.world.bodies[run.cell.objects[1].body];
        b.set_body_type(RigidBodyType::Fixed, true);
        b.set_translation(over, true);
        let (taken, _, _) = run
            .lower_onto(0, first.clone(), picked.obj_in_tcp, "can")
            .expect("the arm follows its paths");
        let apart = (taken.pose.translation - first.pose.translation).length();
        assert!(apart > 0.02, "let go {apart:.3} m from the blocked place");
        assert!(run
            .fell_from
            .iter()
            .any(|&(o, p)| o == 0 && p == first.pose));
    }
}

#[cfg(test)]
mod hull_tests {
    use super::*;

    /// 20 objects as convex hulls of the BoxED meshes (skipped when the meshes are absent): all end
    /// in the box. Guards against hulls sinking into the floor (rapier's contact recycling).
    #[test]
    fn twenty_hull_objects_end_in_the_box() {
        let Some(dir) = boxed::dataset::default_meshes_dir() else {
            eprintln!("skipped: no BoxED meshes (BOXED_MESHES, or shared/boxed/meshes above here)");
            return;
        };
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
            &mut crate::policy::scripted(order),
            &mut NoObserver,
        );
        assert_eq!(out.outcome, OrderOutcome::Done);
        let outside = out.outside_box();
        assert!(outside.is_empty(), "outside the box: {outside:?}");
    }
}
