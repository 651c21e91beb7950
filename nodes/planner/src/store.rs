//! The planner's durable state: every planned order, in an append-only JSON-lines log that is
//! fsynced before the plan is published, so a kill -9 at any moment loses nothing acknowledged.
//!
//! Progress needs no record: `/next_object` requests carry what has been placed, and the answer
//! is a function of the stored order and that list.

use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredOrder {
    pub order_id: String,
    /// Canonical item names, as accepted.
    pub items: Vec<String>,
    pub method: String,
    /// The published packing sequence and its scores.
    pub objects: Vec<String>,
    pub scores: Vec<f64>,
}

pub struct OrderStore {
    path: PathBuf,
    file: File,
    orders: HashMap<String, StoredOrder>,
}

/// What loading found besides the orders: lines it had to skip, with why.
pub type Skipped = Vec<String>;

impl OrderStore {
    pub const FILE_NAME: &'static str = "orders.jsonl";

    /// Opens (creating) the store in `dir` and reads every order it holds. A torn last line
    /// (the crash happened mid-write, before the fsync that acknowledges it) is dropped.
    pub fn open(dir: &Path) -> anyhow::Result<(OrderStore, Skipped)> {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create state directory {}: {e}", dir.display()))?;
        let path = dir.join(Self::FILE_NAME);
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => anyhow::bail!("cannot read {}: {e}", path.display()),
        };
        let complete = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
        let mut skipped = Vec::new();
        if complete < bytes.len() {
            skipped.push(format!(
                "{}: dropped a torn last record ({} bytes)",
                path.display(),
                bytes.len() - complete
            ));
        }
        let mut orders = HashMap::new();
        for (number, line) in bytes[..complete].split(|b| *b == b'\n').enumerate() {
            if line.is_empty() {
                continue;
            }
            match serde_json::from_slice::<StoredOrder>(line) {
                Ok(order) => {
                    orders.insert(order.order_id.clone(), order);
                }
                Err(e) => skipped.push(format!("{}:{}: {e}", path.display(), number + 1)),
            }
        }
        let file = OpenOptions::new().create(true).append(true).open(&path)?;
        // Cut a torn tail so the next record starts on a line of its own.
        file.set_len(complete as u64)?;
        Ok((OrderStore { path, file, orders }, skipped))
    }

    pub fn get(&self, order_id: &str) -> Option<&StoredOrder> {
        self.orders.get(order_id)
    }

    pub fn len(&self) -> usize {
        self.orders.len()
    }

    pub fn is_empty(&self) -> bool {
        self.orders.is_empty()
    }

    /// Appends and fsyncs: when this returns Ok the order survives any crash.
    pub fn insert(&mut self, order: StoredOrder) -> anyhow::Result<()> {
        let mut line = serde_json::to_vec(&order)?;
        line.push(b'\n');
        self.file
            .write_all(&line)
            .and_then(|()| self.file.sync_data())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", self.path.display()))?;
        self.orders.insert(order.order_id.clone(), order);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn order(id: &str) -> StoredOrder {
        StoredOrder {
            order_id: id.into(),
            items: vec!["013 apple".into(), "101 bread".into()],
            method: "beam3".into(),
            objects: vec!["013 apple".into(), "101 bread".into()],
            scores: vec![0.5, 0.25],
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
