//! The planner's durable state: every planned order, in an append-only JSON-lines log that is
//! fsynced before the plan is published, so a kill -9 at any moment loses nothing acknowledged.
//!
//! Progress needs no record: `/next_object` requests carry what has been placed, and the answer
//! is a function of the stored order and that list.
//!
//! Bounded: an order is kept for `keep` after it was planned (a parameter of the planner;
//! expired orders are dropped at start and when the log is compacted), and the log is compacted (the live orders written to a new file, fsynced, renamed over the old
//! one) when it holds twice as many lines as live orders, and at every start. A crash during
//! compaction leaves the old log or the new one, never a mix.

use cell_runtime::journal::Journal;
/// What loading found besides the orders: lines it had to skip, with why.
pub use cell_runtime::journal::Skipped;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;
use std::time::Duration;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredOrder {
    pub order_id: String,
    /// Canonical item names, as accepted.
    pub items: Vec<String>,
    pub method: String,
    /// Planned carefully: each fragile object after whatever would crush it
    /// (`sequence::careful`); false in logs written before there was a choice.
    #[serde(default)]
    pub careful: bool,
    /// The published packing sequence and its scores.
    pub objects: Vec<String>,
    pub scores: Vec<f64>,
    /// Where the items lay on the table (name, x, y from the box's centre), when the order
    /// said; empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub table: Vec<(String, [f64; 2])>,
}

/// One line of the log: an order and when it was planned (ns since the epoch; 0 in logs written
/// before times were kept, taken as "when the log was opened").
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Record {
    #[serde(default)]
    at_ns: u64,
    #[serde(flatten)]
    order: StoredOrder,
}

pub struct OrderStore {
    journal: Journal<Record>,
    orders: HashMap<String, Record>,
    keep: Option<Duration>,
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

impl OrderStore {
    pub const FILE_NAME: &'static str = "orders.jsonl";

    /// Opens (creating) the store in `dir` and reads every order it holds. A torn last line
    /// (the crash happened mid-write, before the fsync that acknowledges it) is dropped.
    pub fn open(dir: &Path) -> anyhow::Result<(OrderStore, Skipped)> {
        Self::open_keeping(dir, None)
    }

    /// Like [`OrderStore::open`], keeping each order for `keep` after it was planned (None:
    /// for ever).
    pub fn open_keeping(
        dir: &Path,
        keep: Option<Duration>,
    ) -> anyhow::Result<(OrderStore, Skipped)> {
        let (journal, records, skipped) = Journal::<Record>::open(dir, Self::FILE_NAME)?;
        let opened = now_ns();
        let mut orders = HashMap::new();
        for mut record in records {
            if record.at_ns == 0 {
                record.at_ns = opened;
            }
            orders.insert(record.order.order_id.clone(), record);
        }
        let mut store = OrderStore {
            journal,
            orders,
            keep,
        };
        store.expire(opened);
        if store.journal.lines() > store.orders.len() {
            store.compact()?;
        }
        Ok((store, skipped))
    }

    pub fn get(&self, order_id: &str) -> Option<&StoredOrder> {
        self.orders.get(order_id).map(|r| &r.order)
    }

    /// Lines in the log file (live orders and ones replaced or expired since the last compaction).
    pub fn log_lines(&self) -> usize {
        self.journal.lines()
    }

    fn expire(&mut self, now: u64) {
        if let Some(keep) = self.keep {
            let keep = keep.as_nanos() as u64;
            self.orders
                .retain(|_, r| now.saturating_sub(r.at_ns) < keep);
        }
    }

    /// Rewrites the log with the live orders only, oldest first.
    fn compact(&mut self) -> anyhow::Result<()> {
        let mut live: Vec<&Record> = self.orders.values().collect();
        live.sort_by(|a, b| (a.at_ns, &a.order.order_id).cmp(&(b.at_ns, &b.order.order_id)));
        self.journal.rewrite(live)
    }

    pub fn len(&self) -> usize {
        self.orders.len()
    }

    pub fn is_empty(&self) -> bool {
        self.orders.is_empty()
    }

    /// Appends and fsyncs: when this returns Ok the order survives any crash.
    pub fn insert(&mut self, order: StoredOrder) -> anyhow::Result<()> {
        let record = Record {
            at_ns: now_ns(),
            order,
        };
        let now = record.at_ns;
        self.journal.append(&record)?;
        self.orders.insert(record.order.order_id.clone(), record);
        // Amortised, off the per-order path: expiry and a rewrite after as many new lines as
        // there are live orders (at least 1000).
        if self.journal.lines() > 2 * self.orders.len().max(1000) {
            self.expire(now);
            self.compact()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs::OpenOptions;
    use std::io::Write;

    fn order(id: &str) -> StoredOrder {
        StoredOrder {
            order_id: id.into(),
            items: vec!["013 apple".into(), "101 bread".into()],
            method: "beam3".into(),
            careful: true,
            objects: vec!["013 apple".into(), "101 bread".into()],
            scores: vec![0.5, 0.25],
            table: Vec::new(),
        }
    }

    #[test]
    fn orders_survive_reopening() {
        let dir = tempfile::tempdir().unwrap();
        let (mut store, _) = OrderStore::open(dir.path()).unwrap();
        store.insert(order("a")).unwrap();
        store.insert(order("b")).unwrap();
        drop(store);
        let (store, skipped) = OrderStore::open(dir.path()).unwrap();
        assert_eq!(store.len(), 2);
        assert_eq!(store.get("b"), Some(&order("b")));
        assert!(skipped.is_empty());
    }

    #[test]
    fn expired_orders_are_forgotten_and_the_log_is_compacted_at_start() {
        let dir = tempfile::tempdir().unwrap();
        let (mut store, _) = OrderStore::open(dir.path()).unwrap();
        for id in ["a", "b", "a"] {
            store.insert(order(id)).unwrap();
        }
        assert_eq!((store.len(), store.log_lines()), (2, 3));
        drop(store);
        let (store, _) = OrderStore::open(dir.path()).unwrap();
        assert_eq!(
            (store.len(), store.log_lines()),
            (2, 2),
            "compacted at start"
        );
        drop(store);
        let (store, _) = OrderStore::open_keeping(dir.path(), Some(Duration::ZERO)).unwrap();
        assert_eq!((store.len(), store.log_lines()), (0, 0), "all expired");
        let text = std::fs::read_to_string(dir.path().join(OrderStore::FILE_NAME)).unwrap();
        assert!(text.is_empty());
    }

    #[test]
    fn logs_without_times_still_load() {
        let dir = tempfile::tempdir().unwrap();
        let line = serde_json::to_string(&order("old")).unwrap();
        std::fs::write(dir.path().join(OrderStore::FILE_NAME), line + "\n").unwrap();
        let keep = Some(Duration::from_secs(60));
        let (store, skipped) = OrderStore::open_keeping(dir.path(), keep).unwrap();
        assert!(skipped.is_empty(), "{skipped:?}");
        assert_eq!(store.get("old"), Some(&order("old")));
    }

    #[test]
    fn the_log_stays_bounded_under_repeated_orders() {
        let dir = tempfile::tempdir().unwrap();
        let (mut store, _) = OrderStore::open(dir.path()).unwrap();
        for i in 0..2500 {
            store.insert(order(&format!("o{}", i % 10))).unwrap();
        }
        assert_eq!(store.len(), 10);
        assert!(store.log_lines() <= 2001, "{}", store.log_lines());
        drop(store);
        let (store, _) = OrderStore::open(dir.path()).unwrap();
        assert_eq!(store.len(), 10);
    }

    #[test]
    fn a_torn_last_line_is_dropped_and_the_log_goes_on() {
        let dir = tempfile::tempdir().unwrap();
        let (mut store, _) = OrderStore::open(dir.path()).unwrap();
        store.insert(order("a")).unwrap();
        drop(store);
        let path = dir.path().join(OrderStore::FILE_NAME);
        let mut file = OpenOptions::new().append(true).open(&path).unwrap();
        file.write_all(br#"{"order_id":"torn","ite"#).unwrap();
        drop(file);

        let (mut store, skipped) = OrderStore::open(dir.path()).unwrap();
        assert_eq!(skipped.len(), 1, "{skipped:?}");
        assert_eq!(store.len(), 1);
        store.insert(order("c")).unwrap();
        drop(store);
        let (store, skipped) = OrderStore::open(dir.path()).unwrap();
        assert!(skipped.is_empty(), "{skipped:?}");
        assert!(store.get("a").is_some() && store.get("c").is_some());
    }
}
