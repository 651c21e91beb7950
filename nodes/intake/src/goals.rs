//! `/pack_order` goals followed to their end, free of DDS: an accepted goal is its order, and what
//! the cell says of that order (`/order_status`, `/packing_sequence`, `/placements`) becomes the
//! goal's feedback and, at its final status, its result.
//!
//! The result carries every placement, the last one sent at each index: placements and the final
//! status travel on different topics, so a final status waits up to [`PLACEMENTS_GRACE`] for the
//! placements still to come.

use packing_msgs::action::{PackOrderFeedback, PackOrderResult};
use packing_msgs::msg::{Order, OrderStatus, PackingSequence, PlacementResult};
use std::time::{Duration, Instant};

/// How long a final status waits for the order's placements still on their way.
pub const PLACEMENTS_GRACE: Duration = Duration::from_secs(2);

/// How a goal ended, as ROS 2 actions say it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    Succeeded,
    Canceled,
    Aborted,
}

/// What to tell a goal's client.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress<H> {
    Feedback(H, PackOrderFeedback),
    Finished(H, End, PackOrderResult),
}

struct Goal<H> {
    handle: H,
    order_id: String,
    total: u32,
    state: u8,
    sequence: Vec<String>,
    /// In packing order, the last one heard at each index.
    placements: Vec<PlacementResult>,
    /// The placement heard last.
    last: PlacementResult,
    /// The final status and when it came.
    ended: Option<(OrderStatus, Instant)>,
}

/// The goals being followed; `H` is the action server's handle of a goal.
pub struct Goals<H> {
    goals: Vec<Goal<H>>,
}

impl<H: Clone> Default for Goals<H> {
    fn default() -> Self {
        Goals { goals: Vec::new() }
    }
}

impl<H: Clone> Goals<H> {
    /// Follows an accepted order (its items as intake made them canonical).
    pub fn follow(&mut self, handle: H, order: &Order) {
        self.goals.push(Goal {
            handle,
            order_id: order.order_id.clone(),
            total: order.items.len() as u32,
            state: OrderStatus::ACCEPTED,
            sequence: Vec::new(),
            placements: Vec::new(),
            last: PlacementResult::default(),
            ended: None,
        });
    }

    /// The order a goal packs, by the goal's handle (`same` compares handles).
    pub fn order_of(&self, same: impl Fn(&H) -> bool) -> Option<&str> {
        self.goals
            .iter()
            .find(|g| same(&g.handle))
            .map(|g| g.order_id.as_str())
    }

    pub fn len(&self) -> usize {
        self.goals.len()
    }

    pub fn is_empty(&self) -> bool {
        self.goals.is_empty()
    }

    pub fn on_status(&mut self, status: &OrderStatus, now: Instant) -> Vec<Progress<H>> {
        let Some(k) = self.index(&status.order_id) else {
            return Vec::new();
        };
        let goal = &mut self.goals[k];
        if goal.ended.is_some() {
            return Vec::new();
        }
        goal.state = status.state;
        if OrderStatus::is_final(status.state) {
            goal.ended = Some((status.clone(), now));
            return self.finish_if_complete(k);
        }
        vec![Progress::Feedback(goal.handle.clone(), goal.feedback())]
    }

    pub fn on_sequence(&mut self, sequence: &PackingSequence) -> Vec<Progress<H>> {
        match self.index(&sequence.order_id) {
            Some(k) if self.goals[k].ended.is_none() => {
                let goal = &mut self.goals[k];
                goal.sequence = sequence.objects.clone();
                vec![Progress::Feedback(goal.handle.clone(), goal.feedback())]
            }
            _ => Vec::new(),
        }
    }

    pub fn on_placement(&mut self, placement: &PlacementResult) -> Vec<Progress<H>> {
        let Some(k) = self.index(&placement.order_id) else {
            return Vec::new();
        };
        let goal = &mut self.goals[k];
        goal.last = placement.clone();
        placement.clone().replace_in(&mut goal.placements);
        let mut out = Vec::new();
        if goal.ended.is_none() {
            out.push(Progress::Feedback(goal.handle.clone(), goal.feedback()));
        }
        out.extend(self.finish_if_complete(k));
        out
    }

    /// Goals whose final status came more than [`PLACEMENTS_GRACE`] ago: finished with the
    /// placements they have.
    pub fn expired(&mut self, now: Instant) -> Vec<Progress<H>> {
        let mut out = Vec::new();
        while let Some(k) = self.goals.iter().position(|g| {
            g.ended
                .as_ref()
                .is_some_and(|(_, at)| now.duration_since(*at) >= PLACEMENTS_GRACE)
        }) {
            out.push(self.finish(k));
        }
        out
    }

    fn index(&self, order_id: &str) -> Option<usize> {
        self.goals.iter().position(|g| g.order_id == order_id)
    }

    fn finish_if_complete(&mut self, k: usize) -> Vec<Progress<H>> {
        let goal = &self.goals[k];
        let Some((status, _)) = &goal.ended else {
            return Vec::new();
        };
        // Only an order that reached the arm has placements to wait for.
        let expected = match status.state {
            OrderStatus::REJECTED => 0,
            _ if goal.sequence.is_empty() && goal.placements.is_empty() => 0,
            _ => goal.total as usize,
        };
        if goal.placements.len() >= expected {
            vec![self.finish(k)]
        } else {
            Vec::new()
        }
    }

    fn finish(&mut self, k: usize) -> Progress<H> {
        let goal = self.goals.remove(k);
        let status = goal.ended.map(|(s, _)| s).unwrap_or_default();
        let end = match status.state {
            OrderStatus::DONE => End::Succeeded,
            OrderStatus::CANCELED => End::Canceled,
            _ => End::Aborted,
        };
        let result = PackOrderResult {
            state: status.state,
            reason: status.reason,
            reason_code: status.reason_code,
            placements: goal.placements,
        };
        Progress::Finished(goal.handle, end, result)
    }
}

impl<H> Goal<H> {
    fn feedback(&self) -> PackOrderFeedback {
        let placed = self.placements.len();
        let current = match self.state {
            OrderStatus::EXECUTING => self.sequence.get(placed).cloned().unwrap_or_default(),
            _ => String::new(),
        };
        PackOrderFeedback {
            state: self.state,
            placed: placed as u32,
            total: self.total,
            current,
            last: self.last.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::order;

    fn status(id: &str, state: u8, reason: &str) -> OrderStatus {
        OrderStatus {
            order_id: id.into(),
            state,
            reason: reason.into(),
            ..Default::default()
        }
    }

    fn placed(id: &str, object: &str, in_box: bool) -> PlacementResult {
        PlacementResult {
            order_id: id.into(),
            object: object.into(),
            in_box,
            ..Default::default()
        }
    }

    fn feedback(p: &[Progress<u8>]) -> Vec<(u8, u32, String)> {
        p.iter()
            .filter_map(|p| match p {
                Progress::Feedback(_, f) => Some((f.state, f.placed, f.current.clone())),
                Progress::Finished(..) => None,
            })
            .collect()
    }

    #[test]
    fn a_goal_hears_each_step_and_each_placement_and_ends_with_every_placement() {
        let now = Instant::now();
        let mut goals = Goals::default();
        goals.follow(7u8, &order("o", &["a", "b"]));
        goals.follow(8u8, &order("other", &["c"]));
        let mut seen = goals.on_status(&status("o", OrderStatus::PLANNED, ""), now);
        seen.extend(goals.on_sequence(&PackingSequence {
            order_id: "o".into(),
            objects: vec!["b".into(), "a".into()],
            ..Default::default()
        }));
        seen.extend(goals.on_status(&status("o", OrderStatus::EXECUTING, ""), now));
        seen.extend(goals.on_placement(&placed("o", "b", true)));
        // Sent again at its index when it moved: it replaces the first.
        let mut pushed_out = placed("o", "b", false);
        pushed_out.index = 0;
        seen.extend(goals.on_placement(&pushed_out));
        assert_eq!(
            feedback(&seen),
            [
                (OrderStatus::PLANNED, 0, String::new()),
                (OrderStatus::PLANNED, 0, String::new()),
                (OrderStatus::EXECUTING, 0, "b".to_string()),
                (OrderStatus::EXECUTING, 1, "a".to_string()),
                (OrderStatus::EXECUTING, 1, "a".to_string()),
            ]
        );
        // The final status waits for the last placement, which may come after it.
        assert!(goals
            .on_status(&status("o", OrderStatus::DONE, ""), now)
            .is_empty());
        let mut last = placed("o", "a", true);
        last.index = 1;
        let end = goals.on_placement(&last);
        let [Progress::Finished(7, End::Succeeded, result)] = end.as_slice() else {
            panic!("{end:?}");
        };
        assert_eq!(result.state, OrderStatus::DONE);
        assert_eq!(result.placements.len(), 2);
        assert!(!result.placements[0].in_box, "the later word on b counts");
        assert_eq!(goals.order_of(|h| *h == 8), Some("other"));
        assert_eq!(goals.len(), 1);
    }

    #[test]
    fn a_final_status_without_its_placements_ends_the_goal_after_the_grace() {
        let now = Instant::now();
        let mut goals = Goals::default();
        goals.follow(1u8, &order("c", &["a", "b"]));
        goals.on_sequence(&PackingSequence {
            order_id: "c".into(),
            objects: vec!["a".into(), "b".into()],
            ..Default::default()
        });
        goals.on_placement(&placed("c", "a", true));
        let reason = "canceled on request: 1 of 2 objects in the box";
        assert!(goals
            .on_status(&status("c", OrderStatus::CANCELED, reason), now)
            .is_empty());
        assert!(goals.expired(now + PLACEMENTS_GRACE / 2).is_empty());
        let end = goals.expired(now + PLACEMENTS_GRACE);
        let [Progress::Finished(1, End::Canceled, result)] = end.as_slice() else {
            panic!("{end:?}");
        };
        assert_eq!(
            (result.reason.as_str(), result.placements.len()),
            (reason, 1)
        );
        assert!(goals.is_empty());
    }

    #[test]
    fn an_order_that_never_reached_the_arm_ends_at_its_status() {
        let now = Instant::now();
        let mut goals = Goals::default();
        goals.follow(2u8, &order("r", &["a"]));
        let end = goals.on_status(&status("r", OrderStatus::REJECTED, "no plan"), now);
        let [Progress::Finished(2, End::Aborted, result)] = end.as_slice() else {
            panic!("{end:?}");
        };
        assert_eq!(result.reason, "no plan");
        // What comes after is about no goal.
        assert!(goals
            .on_status(&status("r", OrderStatus::DONE, ""), now)
            .is_empty());
    }
}
