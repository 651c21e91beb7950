//! Following one order: what `packing order` prints, in the order things happened to the order,
//! whatever order DDS delivered them in (statuses, the plan and the placements travel on three
//! topics, so EXECUTING can arrive before PLANNED).
//!
//! Lines come out in the order of the states (ACCEPTED, PLANNED, the sequence, EXECUTING, then
//! DONE / FAILED / REJECTED), a line only once everything before it is known; the placements
//! follow, by index. An order that was executed ends with one placement per item, so the follow
//! is complete when the final status and all of them are in.

use packing_msgs::msg::{OrderStatus, PackingSequence, PlacementResult};

/// The steps of an order's life, in the order they are printed.
const STEPS: [Step; 5] = [
    Step::Status(OrderStatus::ACCEPTED),
    Step::Status(OrderStatus::PLANNED),
    Step::Sequence,
    Step::Status(OrderStatus::EXECUTING),
    Step::Final,
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    Status(u8),
    Sequence,
    Final,
}

pub struct OrderFollower {
    id: String,
    items: usize,
    statuses: Vec<OrderStatus>,
    sequence: Option<PackingSequence>,
    placements: Vec<PlacementResult>,
    /// How many of [`STEPS`] have been printed.
    printed_steps: usize,
    printed_placements: usize,
}

impl OrderFollower {
    pub fn new(id: &str, items: usize) -> Self {
        OrderFollower {
            id: id.to_string(),
            items,
            statuses: Vec::new(),
            sequence: None,
            placements: Vec::new(),
            printed_steps: 0,
            printed_placements: 0,
        }
    }

    pub fn status(&mut self, status: OrderStatus) {
        if status.order_id == self.id && !self.statuses.iter().any(|s| s.state == status.state) {
            self.statuses.push(status);
        }
    }

    pub fn sequence(&mut self, sequence: PackingSequence) {
        if sequence.order_id == self.id {
            self.sequence = Some(sequence);
        }
    }

    pub fn placement(&mut self, placement: PlacementResult) {
        if placement.order_id == self.id {
            placement.replace_in(&mut self.placements);
        }
    }

    /// The placements heard so far, in packing order.
    pub fn placements(&self) -> &[PlacementResult] {
        &self.placements
    }

    pub fn final_state(&self) -> Option<u8> {
        self.statuses
            .iter()
            .map(|s| s.state)
            .find(|&state| OrderStatus::is_final(state))
    }

    /// The final status is in, and so is every placement an executed order announces.
    pub fn complete(&self) -> bool {
        let executed = self.has(OrderStatus::EXECUTING);
        self.final_state().is_some() && (!executed || self.placements.len() >= self.items)
    }

    fn has(&self, state: u8) -> bool {
        self.statuses.iter().any(|s| s.state == state)
    }

    /// The lines that can be printed now, in order; with `flush` (the follow ends) also those
    /// still waiting for an earlier step that never came.
    pub fn lines(&mut self, flush: bool) -> Vec<String> {
        let mut lines = Vec::new();
        let final_state = self.final_state();
        while let Some(&step) = STEPS.get(self.printed_steps) {
            let known = match step {
                Step::Status(state) => self.has(state),
                Step::Sequence => self.sequence.is_some(),
                Step::Final => final_state.is_some(),
            };
            // A step that is not known is skipped only when a later one shows it never comes:
            // a rejected order is never planned, a failed plan has no sequence.
            let skipped = !known && (flush || final_state.is_some_and(|f| !self.may_come(step, f)));
            if !known && !skipped {
                break;
            }
            if known {
                lines.push(self.line(step));
            }
            self.printed_steps += 1;
        }
        if self.printed_steps == STEPS.len() || flush {
            for placement in &self.placements[self.printed_placements..] {
                lines.push(placement_line(placement));
            }
            self.printed_placements = self.placements.len();
        }
        lines
    }

    /// Whether `step` can still arrive after the final status `final_state` was seen.
    fn may_come(&self, step: Step, final_state: u8) -> bool {
        match (step, final_state) {
            (_, OrderStatus::REJECTED) => false,
            // A plan that failed has no sequence and no execution; an executed one has both.
            (_, OrderStatus::FAILED) => self.has(OrderStatus::EXECUTING),
            _ => true,
        }
    }

    fn line(&self, step: Step) -> String {
        let status_line = |state: u8| {
            let status = self.statuses.iter().find(|s| s.state == state);
            let name = OrderStatus::state_name(state);
            match status.filter(|s| s.reason_code != OrderStatus::REASON_NONE) {
                Some(s) => {
                    let code = OrderStatus::reason_name(s.reason_code);
                    format!("status {name} ({code}): {}", s.reason)
                }
                None => format!("status {name}"),
            }
        };
        match step {
            Step::Status(state) => status_line(state),
            Step::Final => status_line(self.final_state().unwrap_or_default()),
            Step::Sequence => match &self.sequence {
                Some(sequence) => sequence_line(sequence),
                None => String::new(),
            },
        }
    }
}

fn sequence_line(sequence: &PackingSequence) -> String {
    let steps: Vec<String> = sequence
        .objects
        .iter()
        .zip(sequence.scores.iter().chain(std::iter::repeat(&f64::NAN)))
        .map(|(o, p)| format!("{o} ({p:.2})"))
        .collect();
    format!("sequence {}: {}", sequence.method, steps.join(", "))
}

fn placement_line(placement: &PlacementResult) -> String {
    let p = &placement.pose.position;
    let place = if placement.in_box {
        "in the box"
    } else {
        "NOT in the box"
    };
    let note = match placement.note.as_str() {
        "" => String::new(),
        note => format!(" ({note})"),
    };
    format!(
        "placed {} {}: ({:.3}, {:.3}, {:.3}) {place}{note}",
        placement.index + 1,
        placement.object,
        p.x,
        p.y,
        p.z
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(state: u8) -> OrderStatus {
        OrderStatus {
            order_id: "o1".into(),
            state,
            ..Default::default()
        }
    }

    fn placement(index: u32) -> PlacementResult {
        PlacementResult {
            order_id: "o1".into(),
            object: format!("item {index}"),
            index,
            in_box: true,
            ..Default::default()
        }
    }

    fn sequence() -> PackingSequence {
        PackingSequence {
            order_id: "o1".into(),
            method: "m".into(),
            objects: vec!["a".into(), "b".into()],
            scores: vec![0.5, 1.0],
            ..Default::default()
        }
    }

    #[test]
    fn statuses_print_in_the_order_of_the_states_whatever_their_arrival() {
        let mut follow = OrderFollower::new("o1", 2);
        follow.status(status(OrderStatus::EXECUTING));
        follow.status(status(OrderStatus::ACCEPTED));
        assert_eq!(follow.lines(false), ["status ACCEPTED"]);
        follow.sequence(sequence());
        follow.status(status(OrderStatus::PLANNED));
        let lines = follow.lines(false);
        assert_eq!(lines[0], "status PLANNED");
        assert!(lines[1].starts_with("sequence m: a (0.50)"));
        assert_eq!(lines[2], "status EXECUTING");
    }

    #[test]
    fn the_follow_waits_for_the_placements_that_come_after_the_final_status() {
        let mut follow = OrderFollower::new("o1", 2);
        for state in [
            OrderStatus::ACCEPTED,
            OrderStatus::PLANNED,
            OrderStatus::EXECUTING,
            OrderStatus::DONE,
        ] {
            follow.status(status(state));
        }
        follow.sequence(sequence());
        follow.placement(placement(1));
        assert!(!follow.complete());
        follow.placement(placement(0));
        follow.placement(placement(0));
        assert!(follow.complete());
        let lines = follow.lines(false);
        assert_eq!(
            lines.last().map(String::as_str),
            Some("placed 2 item 1: (0.000, 0.000, 0.000) in the box")
        );
        assert_eq!(lines.iter().filter(|l| l.starts_with("placed")).count(), 2);
    }

    #[test]
    fn a_rejected_order_is_complete_and_prints_its_reason() {
        let mut follow = OrderFollower::new("o1", 3);
        follow.status(OrderStatus {
            reason: "unknown item: x".into(),
            reason_code: OrderStatus::REASON_INVALID_ORDER,
            ..status(OrderStatus::REJECTED)
        });
        follow.status(status(OrderStatus::DONE).clone_for("other"));
        assert!(follow.complete());
        assert_eq!(follow.final_state(), Some(OrderStatus::REJECTED));
        assert_eq!(
            follow.lines(false),
            ["status REJECTED (INVALID_ORDER): unknown item: x"]
        );
    }

    #[test]
    fn a_plan_that_failed_needs_no_placements() {
        let mut follow = OrderFollower::new("o1", 3);
        follow.status(status(OrderStatus::ACCEPTED));
        follow.status(status(OrderStatus::FAILED));
        assert!(follow.complete());
        assert_eq!(follow.lines(false), ["status ACCEPTED", "status FAILED"]);
    }

    trait ForOrder {
        fn clone_for(self, id: &str) -> Self;
    }
    impl ForOrder for OrderStatus {
        fn clone_for(self, id: &str) -> Self {
            OrderStatus {
                order_id: id.into(),
                ..self
            }
        }
    }
}
