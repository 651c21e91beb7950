//! Order validation: the intake node's logic, free of DDS so it can be tested directly.
//!
//! An order is processed once. It is accepted with every item's name made canonical, or rejected
//! with a reason a person can act on.

use catalog::Catalog;
use packing_msgs::msg::{Order, OrderStatus};
use std::collections::HashSet;

pub const MAX_ORDER_ID_CHARS: usize = 128;

pub struct Intake {
    catalog: Catalog,
    max_items: usize,
    seen_ids: HashSet<String>,
}

/// What the intake says of one order.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// The order with canonical item names, to republish on `/orders/accepted`.
    Accepted(Order),
    Rejected(String),
}

impl Intake {
    pub fn new(catalog: Catalog, max_items: usize) -> Self {
        Self {
            catalog,
            max_items,
            seen_ids: HashSet::new(),
        }
    }

    pub fn handle(&mut self, order: &Order) -> Verdict {
        let verdict = self.judge(order);
        let id_is_valid =
            !order.order_id.is_empty() && order.order_id.chars().count() <= MAX_ORDER_ID_CHARS;
        if id_is_valid {
            self.seen_ids.insert(order.order_id.clone());
        }
        verdict
    }

    fn judge(&self, order: &Order) -> Verdict {
        use Verdict::Rejected;
        let id_chars = order.order_id.chars().count();
        if id_chars == 0 {
            return Rejected("order_id is empty: give every order a unique id".into());
        }
        if id_chars > MAX_ORDER_ID_CHARS {
            return Rejected(format!(
                "order_id is {id_chars} characters long; at most {MAX_ORDER_ID_CHARS} are allowed"
            ));
        }
        if self.seen_ids.contains(&order.order_id) {
            return Rejected(format!(
                "duplicate order_id {}: that order was already processed; send a new id",
                shown(&order.order_id)
            ));
        }
        if order.items.is_empty() {
            return Rejected("the order has no items".into());
        }
        if order.items.len() > self.max_items {
            return Rejected(format!(
                "the order has {} items; at most {} are allowed",
                order.items.len(),
                self.max_items
            ));
        }
        let mut canonical = Vec::with_capacity(order.items.len());
        let mut unknown = Vec::new();
        for item in &order.items {
            match self.catalog.lookup(item) {
                Some(spec) => canonical.push(spec.name.clone()),
                None if unknown.len() < 5 => unknown.push(self.unknown_item(item)),
                None => unknown.push(String::new()),
            }
        }
        if !unknown.is_empty() {
            let count = unknown.len();
            let mut listed: Vec<String> = unknown.into_iter().filter(|u| !u.is_empty()).collect();
            if count > listed.len() {
                listed.push(format!("and {} more", count - listed.len()));
            }
            let noun = if count == 1 { "item" } else { "items" };
            return Rejected(format!("unknown {noun}: {}", listed.join(", ")));
        }
        let volume: f64 = canonical
            .iter()
            .filter_map(|name| self.catalog.get(name))
            .map(|object| object.volume())
            .sum();
        let box_volume = self.catalog.box_spec.volume();
        if volume > box_volume {
            return Rejected(format!(
                "the items need {:.1} L of bounding-box volume but the box holds {:.1} L; split the order",
                volume * 1000.0,
                box_volume * 1000.0
            ));
        }
        Verdict::Accepted(Order {
            stamp: order.stamp.clone(),
            order_id: order.order_id.clone(),
            items: canonical,
        })
    }

    fn unknown_item(&self, item: &str) -> String {
        match self.catalog.closest(item) {
            Some(spec) => format!("{} (did you mean '{}'?)", shown(item), spec.name),
            None => shown(item),
        }
    }
}

impl Verdict {
    pub fn status(&self, order_id: &str) -> OrderStatus {
        let (state, reason) = match self {
            Verdict::Accepted(_) => (OrderStatus::ACCEPTED, String::new()),
            Verdict::Rejected(reason) => (OrderStatus::REJECTED, reason.clone()),
        };
        OrderStatus {
            stamp: packing_msgs::builtin_interfaces::Time::now(),
            order_id: order_id.to_string(),
            state,
            reason,
        }
    }
}

/// A name as it may safely appear in a message: quoted, control characters escaped, cut short.
pub fn shown(text: &str) -> String {
    let mut out: String = text.chars().take(40).flat_map(char::escape_debug).collect();
    if text.chars().count() > 40 {
        out.push('…');
    }
    format!("'{out}'")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn order(id: &str, items: &[&str]) -> Order {
        Order {
            order_id: id.into(),
            items: items.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        }
    }

    fn reason(verdict: Verdict) -> String {
        match verdict {
            Verdict::Rejected(reason) => reason,
            Verdict::Accepted(_) => panic!("expected a rejection"),
        }
    }

    fn intake() -> Intake {
        Intake::new(Catalog::builtin(), 200)
    }

    #[test]
    fn accepts_and_canonicalizes_names() {
        let Verdict::Accepted(accepted) =
            intake().handle(&order("o1", &["sugar_box", "Cracker Box", "013 apple"]))
        else {
            panic!("rejected")
        };
        assert_eq!(
            accepted.items,
            ["004 sugar box", "003 cracker box", "013 apple"]
        );
    }

    #[test]
    fn rejects_bad_ids() {
        assert!(reason(intake().handle(&order("", &["apple"]))).contains("order_id is empty"));
        let long = "x".repeat(129);
        assert!(reason(intake().handle(&order(&long, &["apple"]))).contains("129 characters"));
        let mut intake = intake();
        assert!(matches!(
            intake.handle(&order("o1", &["apple"])),
            Verdict::Accepted(_)
        ));
        assert!(reason(intake.handle(&order("o1", &["apple"]))).contains("duplicate order_id 'o1'"));
    }

    #[test]
    fn rejects_empty_and_huge_orders() {
        assert!(reason(intake().handle(&order("o1", &[]))).contains("no items"));
        let many = vec!["golf ball"; 201];
        assert!(reason(intake().handle(&order("o2", &many))).contains("201 items; at most 200"));
    }

    #[test]
    fn names_unknown_items_and_suggests_the_closest() {
        let why = reason(intake().handle(&order("o1", &["suger box", "apple", "bannana"])));
        assert_eq!(why, "unknown items: 'suger box' (did you mean '004 sugar box'?), 'bannana' (did you mean '011 banana'?)");
        let many = vec!["zzz"; 9];
        assert!(reason(intake().handle(&order("o2", &many))).ends_with("and 4 more"));
    }

    #[test]
    fn rejects_what_does_not_fit_the_box() {
        let why = reason(intake().handle(&order("o1", &["bleach cleanser"; 8])));
        assert!(why.contains("need 13.9 L"), "{why}");
        assert!(why.contains("holds 13.0 L"), "{why}");
    }

    #[test]
    fn hostile_text_is_escaped_and_cut() {
        let why = reason(intake().handle(&order("o1", &["\u{1b}[2J\nrm -rf"])));
        assert!(!why.contains('\n') && !why.contains('\u{1b}'), "{why}");
        assert!(shown(&"é".repeat(100)).chars().count() < 50);
    }
}
