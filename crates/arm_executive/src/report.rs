//! What an order's end says: its final status and one placement per object, from what is seen.

use crate::order::{OrderFailure, OrderObjects};
use crate::request::pose_msg;
use crate::seen::Seen;
use packing_msgs::msg::{OrderStatus, PlacementResult};

/// The final state, reason and reason code of an order that ended with `end`, `in_box` saying
/// which of its objects are in the box as seen.
pub fn final_status(
    end: &Result<(), OrderFailure>,
    in_box: &[bool],
    order: &OrderObjects,
) -> (u8, String, u8) {
    match end {
        Err(e) => (OrderStatus::FAILED, e.to_string(), e.code()),
        Ok(()) if in_box.iter().all(|&b| b) => {
            (OrderStatus::DONE, String::new(), OrderStatus::REASON_NONE)
        }
        Ok(()) => {
            let outside: Vec<&str> = (0..in_box.len())
                .filter(|&i| !in_box[i])
                .map(|i| order.frames[i].as_str())
                .collect();
            let why = format!(
                "{} of {} objects in the box; outside: {}",
                in_box.len() - outside.len(),
                in_box.len(),
                outside.join(", ")
            );
            (
                OrderStatus::FAILED,
                why,
                OrderStatus::REASON_OUTSIDE_THE_BOX,
            )
        }
    }
}

/// One placement per object of `order`: those `placed` in packing order, then the others.
pub fn placements(
    order_id: &str,
    order: &OrderObjects,
    placed: &[usize],
    seen: &Seen,
    in_box: &[bool],
) -> Vec<PlacementResult> {
    let rest = (0..order.names.len()).filter(|i| !placed.contains(i));
    placed
        .iter()
        .copied()
        .chain(rest)
        .enumerate()
        .map(|(index, i)| {
            let frame = &order.frames[i];
            let note = match (placed.contains(&i), in_box[i]) {
                (true, true) => format!("frame {frame}: in the box"),
                (true, false) => format!("frame {frame}: placed, but ended outside the box"),
                (false, _) => format!("frame {frame}: not packed"),
            };
            PlacementResult {
                stamp: packing_msgs::builtin_interfaces::Time::now(),
                order_id: order_id.to_string(),
                object: order.names[i].clone(),
                index: index as u32,
                pose: seen.frame(frame).map(|p| pose_msg(&p)).unwrap_or_default(),
                in_box: in_box[i],
                note,
                ..Default::default()
            }
        })
        .collect()
}
