//! How an order and each of its objects ended: in the box or why not, the fragile loads, and
//! the rule that an order is done only when every object is in the box.

use cell_world::box_fit::{self, BoxFit};
use cell_world::cell::Cell;
use cell_world::convert::{self, FramePose};
use cell_world::loads::{self, FragileLoad, LoadMonitor};

/// How an order ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum OrderOutcome {
    Done,
    Failed(OrderFailure),
}

/// Why an order failed: the kind a client branches on, and what happened in words (its
/// `Display` is the order's reason).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OrderFailure {
    /// An item is not in the catalog or not on the table, or the table has no room for it:
    /// nothing moved.
    InvalidOrder(String),
    /// The cell could not be set up (its URDF, its placer).
    Setup(String),
    /// What is left fits nowhere in the box now; everything else is packed.
    BoxFull(BoxFull),
    /// Everything was placed, but objects ended outside the box.
    OutsideTheBox(String),
    /// The arm could not follow a path.
    Arm(String),
    /// The planner erred, did not answer, asked for what is not on the table, or ended early.
    Planner(String),
    /// The placer refused the request or did not answer.
    Placer(String),
    /// Stopped on request, after the object in hand.
    Canceled(String),
    /// The node was asked to stop.
    Interrupted(String),
}

/// The objects no place was left for.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BoxFull {
    /// Their ids, and the check that stopped each one's most promising places.
    pub left_out: Vec<(String, Option<placement::Cause>)>,
    /// Reasons other than the box having no room (an object no pose fits, time that ran
    /// out), once each.
    pub other_reasons: Vec<String>,
    /// How many objects are packed, of how many.
    pub packed: usize,
    pub total: usize,
}

impl std::fmt::Display for OrderFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OrderFailure::BoxFull(b) => {
                let ids: Vec<&str> = b.left_out.iter().map(|(id, _)| id.as_str()).collect();
                write!(
                    f,
                    "no room left in the box for {} (box full)",
                    ids.join(", ")
                )?;
                for why in &b.other_reasons {
                    write!(f, "; {why}")?;
                }
                write!(f, "; {} of {} objects packed", b.packed, b.total)
            }
            OrderFailure::InvalidOrder(why)
            | OrderFailure::Setup(why)
            | OrderFailure::OutsideTheBox(why)
            | OrderFailure::Arm(why)
            | OrderFailure::Planner(why)
            | OrderFailure::Placer(why)
            | OrderFailure::Canceled(why)
            | OrderFailure::Interrupted(why) => f.write_str(why),
        }
    }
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

    /// Why the order failed, in words ("" when it is done).
    pub fn outcome_reason(&self) -> String {
        match &self.outcome {
            OrderOutcome::Done => String::new(),
            OrderOutcome::Failed(why) => why.to_string(),
        }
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
        OrderOutcome::Done if !outside.is_empty() => {
            OrderOutcome::Failed(OrderFailure::OutsideTheBox(format!(
                "{} of {} objects in the box; outside: {}",
                objects.len() - outside.len(),
                objects.len(),
                outside.join(", ")
            )))
        }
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
