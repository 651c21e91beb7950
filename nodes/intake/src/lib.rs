//! Order validation: the intake node's logic, free of DDS so it can be tested directly.
//!
//! An order is processed once. It is accepted with every item's name made canonical, or rejected
//! with a reason a person can act on. Order ids are remembered for `order_id_memory_s` (a day by
//! default), so a resent order is not packed twice and memory stays bounded.

pub mod goals;

use catalog::Catalog;
use cell_runtime::params::check;
use cell_runtime::ParamValue;
use packing_msgs::msg::{Order, OrderStatus};
use std::collections::{HashSet, VecDeque};
use std::time::{Duration, Instant};

pub const MAX_ORDER_ID_CHARS: usize = 128;

const MAX_ITEMS: std::ops::RangeInclusive<i64> = 1..=100_000;
const ORDER_ID_MEMORY_S: std::ops::RangeInclusive<f64> = 0.0..=3.0e7;

/// The intake node's parameters, checked at start and when set at run time.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Catalog YAML; empty: the built-in one.
    pub catalog: String,
    pub max_items: usize,
    /// How long a processed order id is remembered (a duplicate within it is rejected).
    pub order_id_memory: Duration,
}

impl Params {
    pub fn defaults() -> Vec<(&'static str, ParamValue)> {
        vec![
            ("catalog", ParamValue::String(String::new())),
            ("max_items", ParamValue::Integer(200)),
            ("order_id_memory_s", ParamValue::Double(86_400.0)),
        ]
    }

    /// Whether `value` is good for the parameter `name`, and if not, why.
    pub fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
        match name {
            "catalog" => check::text(value).map(drop),
            "max_items" => check::integer(value, MAX_ITEMS).map(drop),
            "order_id_memory_s" => check::number(value, ORDER_ID_MEMORY_S).map(drop),
            _ => Err("is not a parameter of the intake".into()),
        }
    }

    /// The typed parameters (`get` gives a parameter's current value); each is checked once.
    pub fn read(get: impl Fn(&str) -> ParamValue) -> Result<Params, String> {
        fn named(name: &'static str) -> impl Fn(String) -> String {
            move |e| format!("parameter `{name}` {e}")
        }
        Ok(Params {
            catalog: check::text(&get("catalog"))
                .map_err(named("catalog"))?
                .to_string(),
            max_items: check::integer(&get("max_items"), MAX_ITEMS).map_err(named("max_items"))?
                as usize,
            order_id_memory: Duration::from_secs_f64(
                check::number(&get("order_id_memory_s"), ORDER_ID_MEMORY_S)
                    .map_err(named("order_id_memory_s"))?,
            ),
        })
    }
}

pub struct Intake {
    catalog: Catalog,
    max_items: usize,
    memory: Duration,
    seen_ids: HashSet<String>,
    /// The remembered ids, oldest first, to forget them when their time is up.
    seen_order: VecDeque<(Instant, String)>,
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
        Self::with_memory(catalog, max_items, Duration::from_secs(86_400))
    }

    /// An intake that remembers processed order ids for `memory`.
    pub fn with_memory(catalog: Catalog, max_items: usize, memory: Duration) -> Self {
        Self {
            catalog,
            max_items,
            memory,
            seen_ids: HashSet::new(),
            seen_order: VecDeque::new(),
        }
    }

    pub fn handle(&mut self, order: &Order) -> Verdict {
        self.handle_at(order, Instant::now())
    }

    /// [`Intake::handle`] at the time `now`.
    pub fn handle_at(&mut self, order: &Order, now: Instant) -> Verdict {
        while let Some((seen_at, id)) = self.seen_order.front() {
            if now.saturating_duration_since(*seen_at) < self.memory {
                break;
            }
            self.seen_ids.remove(id);
            self.seen_order.pop_front();
        }
        let verdict = self.judge(order);
        let id_is_valid =
            !order.order_id.is_empty() && order.order_id.chars().count() <= MAX_ORDER_ID_CHARS;
        if id_is_valid && self.seen_ids.insert(order.order_id.clone()) {
            self.seen_order.push_back((now, order.order_id.clone()));
        }
        verdict
    }

    /// New limits for the orders from now on.
    pub fn configure(&mut self, max_items: usize, memory: Duration) {
        self.max_items = max_items;
        self.memory = memory;
    }

    /// How many order ids are remembered now.
    pub fn remembered(&self) -> usize {
        self.seen_ids.len()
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
        if let Some(problem) = packing_msgs::layout_problem(&order.layout, order.items.len()) {
            return Rejected(problem);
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
            layout: order.layout.clone(),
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
        let (state, reason, reason_code) = match self {
            Verdict::Accepted(_) => (
                OrderStatus::ACCEPTED,
                String::new(),
                OrderStatus::REASON_NONE,
            ),
            Verdict::Rejected(reason) => (
                OrderStatus::REJECTED,
                reason.clone(),
                OrderStatus::REASON_INVALID_ORDER,
            ),
        };
        OrderStatus {
            stamp: packing_msgs::builtin_interfaces::Time::now(),
            order_id: order_id.to_string(),
            state,
            reason,
            reason_code,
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

    pub(crate) fn order(id: &str, items: &[&str]) -> Order {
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
    fn a_layout_is_kept_and_a_bad_one_is_refused_with_the_reason() {
        use packing_msgs::geometry_msgs::Pose;
        let laid_out = |frame: &str, poses: usize| {
            let mut o = order("o1", &["apple", "sugar box"]);
            o.layout.header.frame_id = frame.into();
            o.layout.poses = vec![Pose::default(); poses];
            o
        };
        let Verdict::Accepted(accepted) = intake().handle(&laid_out("world", 2)) else {
            panic!("rejected")
        };
        assert_eq!(accepted.layout, laid_out("world", 2).layout);
        assert!(reason(intake().handle(&laid_out("camera", 2))).contains("frame \"camera\""));
        assert!(reason(intake().handle(&laid_out("world", 3))).contains("3 poses for 2 items"));
        let mut nan = laid_out("box", 2);
        nan.layout.poses[0].position.x = f64::NAN;
        assert!(reason(intake().handle(&nan)).contains("not finite"));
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
    fn order_ids_are_forgotten_after_their_memory() {
        let mut intake = Intake::with_memory(Catalog::builtin(), 200, Duration::from_secs(60));
        let t0 = Instant::now();
        assert!(matches!(
            intake.handle_at(&order("o1", &["apple"]), t0),
            Verdict::Accepted(_)
        ));
        let later = t0 + Duration::from_secs(30);
        assert!(reason(intake.handle_at(&order("o1", &["apple"]), later)).contains("duplicate"));
        intake.handle_at(&order("o2", &["apple"]), later);
        assert_eq!(intake.remembered(), 2);
        let after = t0 + Duration::from_secs(61);
        assert!(matches!(
            intake.handle_at(&order("o1", &["apple"]), after),
            Verdict::Accepted(_)
        ));
        assert_eq!(
            intake.remembered(),
            2,
            "o1 forgotten and remembered anew, o2 kept"
        );
    }

    #[test]
    fn parameters_are_checked_and_typed() {
        let get = |name: &str| {
            Params::defaults()
                .into_iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v)
                .unwrap_or(ParamValue::NotSet)
        };
        let params = Params::read(get).unwrap();
        assert_eq!(params.max_items, 200);
        assert_eq!(params.order_id_memory, Duration::from_secs(86_400));
        assert!(Params::validate("max_items", &ParamValue::Integer(0)).is_err());
        assert!(Params::validate("max_items", &ParamValue::String("9".into())).is_err());
        assert!(Params::validate("order_id_memory_s", &ParamValue::Double(f64::NAN)).is_err());
        assert!(Params::validate("order_id_memory_s", &ParamValue::Integer(10)).is_ok());
        assert!(Params::validate("colour", &ParamValue::Integer(1)).is_err());
    }

    #[test]
    fn hostile_text_is_escaped_and_cut() {
        let why = reason(intake().handle(&order("o1", &["\u{1b}[2J\nrm -rf"])));
        assert!(!why.contains('\n') && !why.contains('\u{1b}'), "{why}");
        assert!(shown(&"é".repeat(100)).chars().count() < 50);
    }
}
