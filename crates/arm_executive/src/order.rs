//! One order packed through the controllers: ask the planner what comes next, ask the placer
//! where it goes, pack it; an object with no place now (or one that needs a regrasp) is passed
//! over for the next of the planner's remaining order and tried again once something new is in
//! the box.

use crate::controllers::Controllers;
use crate::pick_place::{PickPlace, PickPlaceError};
use crate::request::{place_request, Item};
use crate::seen::{bounds, resting, BoxSeen, Seen};
use catalog::Catalog;
use packing_msgs::msg::OrderStatus;
use packing_msgs::srv::{
    NextObjectRequest, NextObjectResponse, PlaceObjectRequest, PlaceObjectResponse,
};

/// The planner: `/next_object`.
pub trait Planner {
    fn next_object(&mut self, request: &NextObjectRequest) -> Result<NextObjectResponse, String>;
}

/// The placer: `/place_object`.
pub trait Placer {
    fn place_object(&mut self, request: &PlaceObjectRequest)
        -> Result<PlaceObjectResponse, String>;
}

/// How far (m) a carried object's bottom passes over the others' tops.
pub const CLEARANCE: f64 = 0.02;

/// Why an order failed, with its `OrderStatus` reason code.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrderFailure {
    #[error("no room left in the box for {} (box full); {packed} of {total} objects packed", left.join(", "))]
    BoxFull {
        left: Vec<String>,
        packed: usize,
        total: usize,
    },
    #[error("{0}")]
    Arm(String),
    #[error("{0}")]
    Planner(String),
    #[error("{0}")]
    Placer(String),
    #[error("{0}")]
    Interrupted(String),
}

impl OrderFailure {
    /// The `OrderStatus` reason code.
    pub fn code(&self) -> u8 {
        match self {
            OrderFailure::BoxFull { .. } => OrderStatus::REASON_BOX_FULL,
            OrderFailure::Arm(_) => OrderStatus::REASON_ARM_FAILED,
            OrderFailure::Planner(_) => OrderStatus::REASON_PLANNER_FAILED,
            OrderFailure::Placer(_) => OrderStatus::REASON_PLACER_FAILED,
            OrderFailure::Interrupted(_) => OrderStatus::REASON_INTERRUPTED,
        }
    }
}

/// The objects of an order: catalog names and their frame ids on `/tf`.
#[derive(Debug, Clone)]
pub struct OrderObjects {
    pub names: Vec<String>,
    pub frames: Vec<String>,
}

impl OrderObjects {
    /// The order's items (catalog names, repeated for copies) as the cell names their frames:
    /// `<name> #k`, k counting copies from 1, written as a frame id.
    pub fn of(items: &[String], catalog: &Catalog) -> Result<OrderObjects, String> {
        let mut names: Vec<String> = Vec::new();
        let mut frames = Vec::new();
        for item in items {
            let spec = catalog
                .lookup(item)
                .ok_or_else(|| format!("{item} is not in the catalog"))?;
            let k = names.iter().filter(|n| **n == spec.name).count() + 1;
            frames.push(packing_msgs::object_frame_id(&spec.object_id(k)));
            names.push(spec.name.clone());
        }
        Ok(OrderObjects { names, frames })
    }
}

/// What an order needs besides the arm: the planner, the placer, the catalog and the box.
pub struct Packing<'a> {
    pub order_id: &'a str,
    pub executive: &'a PickPlace<'a>,
    pub planner: &'a mut dyn Planner,
    pub placer: &'a mut dyn Placer,
    pub catalog: &'a Catalog,
    pub the_box: BoxSeen,
    pub max_above_rim: f64,
}

impl Packing<'_> {
    /// Packs `order` to its end: the indices packed, in order, or why it failed with them.
    pub fn pack(
        &mut self,
        arm: &mut dyn Controllers,
        order: &OrderObjects,
        placed: &mut Vec<usize>,
    ) -> Result<(), OrderFailure> {
        let n = order.names.len();
        // How many were packed when each object last found no room.
        let mut no_room: Vec<Option<usize>> = vec![None; n];
        // Why the arm could not get to each, when that was why it is left.
        let mut unreachable: Vec<Option<String>> = vec![None; n];
        loop {
            let names: Vec<String> = placed.iter().map(|&i| order.names[i].clone()).collect();
            let (next, remaining) = self.next(&names)?;
            let left: Vec<usize> = (0..n).filter(|i| !placed.contains(i)).collect();
            if next.is_none() && left.is_empty() {
                return Ok(());
            }
            let mut packed = false;
            for i in turn_order(order, next.iter().chain(&remaining), &left) {
                if no_room[i] == Some(placed.len()) {
                    continue;
                }
                match self.try_pack(arm, order, placed, i) {
                    Ok(true) => {
                        placed.push(i);
                        packed = true;
                        break;
                    }
                    Ok(false) => unreachable[i] = None,
                    Err(OrderFailure::Arm(why)) => unreachable[i] = Some(why),
                    Err(e) => return Err(e),
                }
                no_room[i] = Some(placed.len());
            }
            if let Some(why) = left
                .iter()
                .find_map(|&i| unreachable[i].clone())
                .filter(|_| !packed)
            {
                return Err(OrderFailure::Arm(why));
            }
            if !packed {
                return Err(OrderFailure::BoxFull {
                    left: left.iter().map(|&i| order.frames[i].clone()).collect(),
                    packed: placed.len(),
                    total: n,
                });
            }
        }
    }

    /// What the planner packs next after `placed` (catalog names, in order), and its remaining
    /// order; `None` when it says done.
    fn next(&mut self, placed: &[String]) -> Result<(Option<String>, Vec<String>), OrderFailure> {
        let request = NextObjectRequest {
            order_id: self.order_id.to_string(),
            placed: placed.to_vec(),
            layout: Default::default(),
        };
        let r = self
            .planner
            .next_object(&request)
            .map_err(OrderFailure::Planner)?;
        match (r.ok, r.done || r.object.is_empty()) {
            (false, _) => Err(OrderFailure::Planner(format!(
                "next_object failed: {}",
                r.error
            ))),
            (true, true) => Ok((None, Vec::new())),
            (true, false) => Ok((Some(r.object), r.remaining)),
        }
    }

    /// Tries object `i`: packed (true), or no place for it now without a regrasp (false).
    fn try_pack(
        &mut self,
        arm: &mut dyn Controllers,
        order: &OrderObjects,
        placed: &[usize],
        i: usize,
    ) -> Result<bool, OrderFailure> {
        let seen = arm.see();
        let item = |j: usize| item_of(&seen, order, j);
        // On the table, each as it rests (what it shows, less the tilt of how it settled).
        let on_table = |j: usize| {
            item(j).map(|it| Item {
                pose: resting(&it.pose),
                ..it
            })
        };
        let object = on_table(i)?;
        // What is in the box (within its walls, at any height): one knocked out is not.
        let within = |it: &Item| {
            let spec = self.catalog.lookup(&it.name);
            spec.is_some_and(|s| self.the_box.holds(s, &it.pose, f64::INFINITY))
        };
        let contents = placed
            .iter()
            .map(|&j| item(j))
            .collect::<Result<Vec<_>, _>>()?;
        let contents: Vec<Item> = contents.into_iter().filter(within).collect();
        let to_come = (0..order.names.len())
            .filter(|j| *j != i && !placed.contains(j))
            .map(on_table)
            .collect::<Result<Vec<_>, _>>()?;
        let request = place_request(&object, &contents, &to_come, self.max_above_rim);
        let answer = self
            .placer
            .place_object(&request)
            .map_err(OrderFailure::Placer)?;
        if !answer.ok {
            return Err(OrderFailure::Placer(format!(
                "/place_object refused: {}",
                answer.error
            )));
        }
        if answer.result != PlaceObjectResponse::PLACED || answer.regrasp {
            return Ok(false);
        }
        let what = &order.frames[i];
        let clear = self.clear_height(&seen, order, i, &object, &answer);
        match self.executive.pack(arm, &object.pose, &answer, what, clear) {
            Ok(()) => {}
            // It moved away from the fingers, or was let go on the way: tried again later, as
            // one with no room now.
            Err(PickPlaceError::NotGrasped(_) | PickPlaceError::Dropped(_)) => return Ok(false),
            Err(PickPlaceError::Lost(e)) => return Err(OrderFailure::Interrupted(e)),
            Err(e) => return Err(OrderFailure::Arm(e.to_string())),
        }
        arm.wait(0.5)
            .map_err(|e| OrderFailure::Interrupted(e.to_string()))?;
        Ok(true)
    }

    /// How high (world z) the TCP must carry object `i` so that it passes over every other
    /// object as seen (their catalog bounds), with [`CLEARANCE`] to spare.
    fn clear_height(
        &self,
        seen: &Seen,
        order: &OrderObjects,
        i: usize,
        object: &Item,
        answer: &PlaceObjectResponse,
    ) -> f64 {
        let top = |j: usize| {
            let spec = self.catalog.lookup(&order.names[j])?;
            Some(bounds(spec, &seen.frame(&order.frames[j])?).1.z)
        };
        let others = (0..order.names.len()).filter(|&j| j != i).filter_map(top);
        let highest = others.fold(f64::NEG_INFINITY, f64::max);
        let Some(spec) = self.catalog.lookup(&object.name) else {
            return highest;
        };
        let bottom = bounds(spec, &object.pose).0.z;
        let grasp = object.pose * crate::pick_place::pose_of(&answer.grasp);
        highest + (grasp.translation.z - bottom) + CLEARANCE
    }

    /// Whether each of `order` is in the box as seen now.
    pub fn in_box(&self, seen: &Seen, order: &OrderObjects) -> Vec<bool> {
        (0..order.names.len())
            .map(|i| {
                let spec = self.catalog.lookup(&order.names[i]);
                let pose = seen.frame(&order.frames[i]);
                matches!((spec, pose), (Some(s), Some(p)) if self.the_box.holds(s, &p, self.max_above_rim))
            })
            .collect()
    }
}

/// The objects of `left` in the order to try them: the planner's next and its remaining order,
/// then the others.
fn turn_order<'a>(
    order: &OrderObjects,
    planned: impl Iterator<Item = &'a String>,
    left: &[usize],
) -> Vec<usize> {
    let mut turn: Vec<usize> = Vec::new();
    for name in planned {
        let found = left
            .iter()
            .find(|&&i| order.names[i] == *name && !turn.contains(&i));
        turn.extend(found);
    }
    let rest: Vec<usize> = left.iter().copied().filter(|i| !turn.contains(i)).collect();
    turn.extend(rest);
    turn
}

/// Object `j` of `order` where it is seen.
fn item_of(seen: &Seen, order: &OrderObjects, j: usize) -> Result<Item, OrderFailure> {
    let pose = seen
        .frame(&order.frames[j])
        .ok_or_else(|| OrderFailure::Interrupted(format!("{} is not on /tf", order.frames[j])))?;
    Ok(Item {
        name: order.names[j].clone(),
        pose,
    })
}
