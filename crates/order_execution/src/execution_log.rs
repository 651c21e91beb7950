//! What the executor has done, kept across restarts, so a restarted `arm_sim` that hears the
//! latched `/packing_sequence` again does not pack a customer's box twice.
//!
//! Each order is recorded when it starts and when it ends (fsynced, `cell_runtime::journal`).
//! On opening, an order that started and never ended was cut off mid-episode by a crash: its box
//! holds part of the order, in a state nobody planned, so it is not re-executed on its own. It
//! ends FAILED ("interrupted"), and the operator resends the order under a new id once the box
//! is cleared. An order stopped by SIGTERM ends FAILED "interrupted" the same way, at once.

use cell_runtime::journal::{Journal, Skipped};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Started,
    Done,
    Failed,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Entry {
    order_id: String,
    phase: Phase,
    #[serde(default)]
    reason: String,
}

/// The reason an order cut off by a crash ends with.
pub const INTERRUPTED: &str =
    "interrupted: arm_sim stopped mid-order; clear the box and send the order again with a new id";

pub struct ExecutionLog {
    journal: Journal<Entry>,
    orders: BTreeMap<String, Phase>,
}

impl ExecutionLog {
    pub const FILE_NAME: &'static str = "executions.jsonl";

    /// Opens the log in `dir`; also returns the orders that a crash cut off (now FAILED with
    /// [`INTERRUPTED`]), for the node to report.
    pub fn open(dir: &Path) -> anyhow::Result<(ExecutionLog, Vec<String>, Skipped)> {
        let (journal, entries, skipped) = Journal::<Entry>::open(dir, Self::FILE_NAME)?;
        let mut orders = BTreeMap::new();
        for entry in entries {
            orders.insert(entry.order_id, entry.phase);
        }
        let mut log = ExecutionLog { journal, orders };
        let cut_off: Vec<String> = log
            .orders
            .iter()
            .filter(|(_, phase)| **phase == Phase::Started)
            .map(|(id, _)| id.clone())
            .collect();
        for id in &cut_off {
            log.finish(id, false, INTERRUPTED)?;
        }
        // Only the last phase of each order matters: compact when the file holds more.
        if log.journal.lines() > log.orders.len() {
            let entries: Vec<Entry> = log
                .orders
                .iter()
                .map(|(id, phase)| Entry {
                    order_id: id.clone(),
                    phase: *phase,
                    reason: String::new(),
                })
                .collect();
            log.journal.rewrite(&entries)?;
        }
        Ok((log, cut_off, skipped))
    }

    /// Whether the order was ever started here (then it is not executed again).
    pub fn phase(&self, order_id: &str) -> Option<Phase> {
        self.orders.get(order_id).copied()
    }

    /// Records that the order starts; fsynced before the arm moves.
    pub fn start(&mut self, order_id: &str) -> anyhow::Result<()> {
        self.record(order_id, Phase::Started, "")
    }

    /// Records how the order ended.
    pub fn finish(&mut self, order_id: &str, done: bool, reason: &str) -> anyhow::Result<()> {
        let phase = if done { Phase::Done } else { Phase::Failed };
        self.record(order_id, phase, reason)
    }

    fn record(&mut self, order_id: &str, phase: Phase, reason: &str) -> anyhow::Result<()> {
        self.journal.append(&Entry {
            order_id: order_id.to_string(),
            phase,
            reason: reason.to_string(),
        })?;
        self.orders.insert(order_id.to_string(), phase);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finished_orders_are_remembered_and_a_cut_off_one_ends_failed() {
        let dir = std::env::temp_dir().join(format!("execution_log_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (mut log, cut_off, _) = ExecutionLog::open(&dir).unwrap();
        assert!(cut_off.is_empty());
        log.start("a").unwrap();
        log.finish("a", true, "").unwrap();
        log.start("b").unwrap();
        drop(log); // a crash mid-order b
        let (log, cut_off, skipped) = ExecutionLog::open(&dir).unwrap();
        assert!(skipped.is_empty(), "{skipped:?}");
        assert_eq!(cut_off, ["b"]);
        assert_eq!(log.phase("a"), Some(Phase::Done));
        assert_eq!(log.phase("b"), Some(Phase::Failed));
        assert_eq!(log.phase("c"), None);
        drop(log);
        let (log, cut_off, _) = ExecutionLog::open(&dir).unwrap();
        assert!(cut_off.is_empty(), "reported once");
        assert_eq!(log.phase("b"), Some(Phase::Failed));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
